# Simulator ground truth for the grasped object.
std_msgs/Header header
string name
geometry_msgs/Pose pose
float64 height_above_table
bool lifted
# Extent across the finger axis divided by the extent at rest (1 = undeformed).
float64 compression
# Object displacement relative to the hand since contact [m].
float64 slip
bool in_contact
# Largest squeeze since reset (1 - extent / rest extent, or by the finger gap where the pads sank
# in); damaged once it reached the object's damage limit (latched until reset).
float64 peak_squeeze
bool damaged
