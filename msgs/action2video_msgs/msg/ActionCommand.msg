# A request to a motion generator (topic /a2v/command) to change the motion it streams.
#
# SWITCH blends into the new action with the model's own transition: the generator keeps its
# recurrent state and only the action label changes (the paper's "action transition").
# RESTART starts a fresh clip of the action from frame 0.

uint8 SWITCH=0
uint8 RESTART=1

# Time of the request; frame_id is unused.
std_msgs/Header header

# SWITCH or RESTART.
uint8 mode

# A coarse action ("walk", "lift_dumbbell") or a fine-grained one ("lift_dumbbell_left").
# A generator refuses names it does not know and keeps streaming what it streamed before.
string action

# Random seed of the new clip; negative keeps the generator's own seed sequence.
int64 seed

# Length of the new clip in frames; 0 keeps the current length.
uint32 length

# Multiplies every bone length (body scale); 0 keeps the current scale.
float64 bone_scale
