# Announces a clip when a motion generator starts streaming it (latched, so late joiners see
# what the joint states they receive belong to).

# Stamp of the clip's first frame; frame_id is the skeleton's root frame.
std_msgs/Header header

# Increases by one with every clip a generator starts, switches included.
uint32 clip_id

# The action label the clip was generated for, and its class index in the model.
string action
uint32 action_index

# Random seed the clip was sampled with.
uint64 seed

# Number of frames, and the rate they are published at.
uint32 length
float64 frame_rate

# Decoder variant (for example "glmi_m") and the weights file it was loaded from.
string model

# Skeleton name ("humanact12") and the JointState names, in publishing order.
string skeleton
string[] joint_names

# True when the clip began as a SWITCH from the previous clip rather than from rest.
bool is_transition
