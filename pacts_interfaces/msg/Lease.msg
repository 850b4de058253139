# The planner's heartbeat on /planner/lease, a few times a second. Only `holder` may command
# the robot, and only while heartbeats keep coming: a skill and the robot that hear none for
# their `lease_s` stop (the skill publishes no chunk, the robot holds where it is).
std_msgs/Header header
string holder          # the skill the planner enabled; empty: no skill may command the robot
