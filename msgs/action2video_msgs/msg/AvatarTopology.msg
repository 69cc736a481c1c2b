# The parts of an avatar mesh that stay fixed while it moves (topic /avatar/topology, latched).

std_msgs/Header header

# Changes whenever a new avatar is loaded; DeformedMesh frames name the topology they use.
uint32 topology_id

uint32 vertex_count

# Triangles as vertex indices, three per triangle, counter-clockwise seen from outside.
uint32[] triangles

# Texture coordinates, u v per vertex, origin at the image's bottom-left as in OpenGL.
float32[] uvs

# Per-vertex colours sampled from the texture, for viewers that do not texture-map.
std_msgs/ColorRGBA[] colors

# The texture image (rgb8), empty when the avatar has none.
sensor_msgs/Image texture
