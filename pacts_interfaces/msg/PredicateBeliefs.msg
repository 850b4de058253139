# The predicate-belief trajectory of one sample.
std_msgs/Header header
string skill
string[] names
uint32 horizon
float32[] beliefs        # row-major horizon x len(names), in [0,1]; row 0 = step t+1
bool[] next_state        # row 0 thresholded
