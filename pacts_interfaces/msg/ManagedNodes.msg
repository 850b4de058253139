# The lifecycle manager's view of the nodes it brings up, in bring-up order (latched).
std_msgs/Header header
string[] nodes         # fully qualified node names
string[] states        # each node's lifecycle state label; "unknown" while it does not answer
bool all_active        # every node is active
