# An action chunk sampled by a skill. header.stamp is that of the Observation it was sampled
# from: row 0 is the command for the control step after that observation, so the robot drops
# the rows of steps that ran while the chunk was computed. The skill samples its next chunk
# after execute_steps rows; the rows past them bridge the wait for it.
std_msgs/Header header
string skill
uint32 horizon
uint32 action_dim
float32[] actions        # row-major horizon x action_dim
uint32 execute_steps
