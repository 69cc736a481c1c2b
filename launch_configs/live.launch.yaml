# The graph live, for the Foxglove app: `a2v launch launch_configs/live.launch.yaml`, then in
# Foxglove, Open connection → Foxglove WebSocket → ws://localhost:8765.
#
# The motion generator streams `action` in real time, a new clip when one ends; the avatar
# follows it as rigidly as possible and sends its RViz/Foxglove marker; the renderer draws the
# paper's four views; the foxglove_bridge serves every topic (the images, /tf, the marker, the
# joint states, the URDF) as Foxglove channels. Nothing is recorded: add a recorder node, or run
# `a2v bag record --all` beside it.
launch:
- arg: {name: action, default: walk, description: "action to stream (`a2v generate --list` names them), or a comma-separated list played in turn"}
- arg: {name: rate, default: "20", description: "frames per second"}
- arg: {name: size, default: "512", description: "width and height of each view, in pixels"}
- arg: {name: avatar, default: bundled, description: "bundled, template, a .glb or a photo"}
- arg: {name: resolution, default: full, description: "the template's mesh: full, notoes, 10pc, 5pc or 3pc"}
- arg: {name: marker_rate, default: "5.0", description: "markers of the whole mesh per second (0: none)"}
- arg: {name: address, default: 127.0.0.1, description: "address the Foxglove server listens on (0.0.0.0: every interface)"}
- arg: {name: port, default: "8765", description: "port the Foxglove server listens on (0: a free one, logged)"}

- node:
    pkg: a2v
    exec: motion_generator
    param:
    - {name: action, value: $(var action)}
    - {name: rate, value: $(var rate)}

- node:
    pkg: a2v
    exec: avatar
    param:
    - {name: avatar, value: $(var avatar)}
    - {name: resolution, value: $(var resolution)}
    - {name: marker_rate, value: $(var marker_rate)}

- node:
    pkg: a2v
    exec: renderer
    param:
    - {name: size, value: $(var size)}

- node:
    pkg: a2v
    exec: foxglove_bridge
    param:
    - {name: address, value: $(var address)}
    - {name: port, value: $(var port)}
