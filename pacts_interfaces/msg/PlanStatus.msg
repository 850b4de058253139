# Progress of the planner (published reliable + transient_local).
uint8 IDLE=0
uint8 PLANNING=1
uint8 EXECUTING=2
uint8 SUCCEEDED=3
uint8 FAILED=4
uint8 CANCELED=5
std_msgs/Header header
string goal
uint8 state
string[] plan
uint32 step
string active_skill
uint32 replans
string message
