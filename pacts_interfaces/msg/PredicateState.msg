# A symbolic state: one truth value per ground atom, e.g. "(packed red)".
std_msgs/Header header
string[] names
bool[] values
