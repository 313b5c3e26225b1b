# Controller state, published once per TrackedPoints frame.
std_msgs/Header header

uint8 MODE_DEFORMABLE=0
uint8 MODE_RIGID=1
uint8 mode

uint8 PHASE_IDLE=0
uint8 PHASE_WAITING_FOR_POINTS=1
uint8 PHASE_GRASPING=2
uint8 PHASE_CONVERGED=3
uint8 PHASE_FAULT=4
uint8 phase

uint32 epoch
uint32 valid_points

float64 dissimilarity
float64 reference_dissimilarity
float64 scaling_factor

# Deformable law held at its max_squeeze floor (never below a fraction of the contact width)
# or, after contact, at w_min.
bool squeeze_limited

# Rigid mode: the fingers stopped on the object and the gripper client is turning that into a
# grasp goal (contact); that grasp goal succeeded (grasped). Both false otherwise.
bool gripper_contact
bool gripper_grasped

# Gripper opening in metres.
float64 commanded_width
float64 measured_width

# Machine-readable code of the last frame ("ok", "too_few_points", ...) and human-readable text.
string status
string fault
