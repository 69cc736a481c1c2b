# One frame of the avatar's surface, deformed to the pose of one joint state (topic /avatar/mesh).
# Connectivity, UVs and texture do not change per frame: they travel once, latched, as
# AvatarTopology, and topology_id ties the two together.

# The stamp of the JointState that produced this frame; frame_id is the body's frame.
std_msgs/Header header

# AvatarTopology.topology_id this frame belongs to.
uint32 topology_id

# Vertex positions, x y z per vertex, metres.
float32[] positions

# Unit vertex normals, x y z per vertex.
float32[] normals
