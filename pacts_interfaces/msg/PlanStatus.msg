# Progress of the planner (published reliable + transient_local).
uint8 IDLE=0
uint8 PLANNING=1
uint8 EXECUTING=2
uint8 SUCCEEDED=3
uint8 FAILED=4
uint8 CANCELED=5
# What happened: one constant per executor event kind (pacts_core.planning.events.EventKind);
# empty for a status that reports no event (the planner coming up, its skills' readiness).
string EVENT_GOAL_ACCEPTED="goal_accepted"
string EVENT_ATOMS_CHANGED="atoms_changed"
string EVENT_WAITING="waiting"
string EVENT_SKILL_STARTED="skill_started"
string EVENT_SKILL_STOPPED="skill_stopped"
string EVENT_STEP_SUCCEEDED="step_succeeded"
string EVENT_VIOLATION="violation"
string EVENT_SKILL_TIMEOUT="skill_timeout"
string EVENT_SKILL_FAULT="skill_fault"
string EVENT_REPLANNING="replanning"
string EVENT_REPLANNED="replanned"
string EVENT_SUCCEEDED="succeeded"
string EVENT_FAILED="failed"
string EVENT_CANCELED="canceled"
std_msgs/Header header
string goal
uint8 state
string[] plan
uint32 step
string active_skill
uint32 replans
string message
string event           # one of the EVENT_* constants, or empty
