# An action chunk sampled by a skill; the bridge executes the first execute_steps rows.
std_msgs/Header header
string skill
uint32 horizon
uint32 action_dim
float32[] actions        # row-major horizon x action_dim
uint32 execute_steps
