# One observation of the environment at the control rate.
std_msgs/Header header
float32[] state
string[] state_names
