# Every action's skeleton, side by side: `a2v launch launch_configs/skeletons.launch.yaml`.
#
# One motion generator per action of the motion capture model built into the binary streams
# joint states, tf and URDFs side by side; the recorder writes every topic of the graph, /rosout
# included, into a new rosbag2 MCAP bag, for RViz or Foxglove.
launch:
- arg: {name: output, default: out/skeletons_bag, description: "bag folder to record into; must not exist"}
- arg: {name: duration, default: "10.0", description: "seconds to record"}
- arg: {name: seed, default: "0", description: "seed of each generator's first clip"}

- include:
    file: motion_generators.launch.yaml
    arg:
    - {name: seed, value: $(var seed)}

- node:
    pkg: a2v
    exec: recorder
    name: recorder
    param:
    - {name: output, value: $(var output)}
    - {name: topics, value: []}
    - {name: duration, value: $(var duration)}
