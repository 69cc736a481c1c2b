# The demo graph, on embedded defaults: `a2v launch launch_configs/demo.launch.yaml`.
#
# Until the motion generator, avatar and renderer nodes land (issues 3-5), the graph replays the
# sample walk in bags/sample_walk (written by rosbags, see bags/README.md) through the player and
# records every topic it carries, /rosout included, into a new rosbag2 MCAP bag.
launch:
- arg: {name: bag, default: bags/sample_walk, description: "bag to replay"}
- arg: {name: output, default: out/demo_bag, description: "bag folder to record into; must not exist"}
- arg: {name: rate, default: "1.0", description: "playback speed"}

- node:
    pkg: a2v
    exec: player
    name: player
    param:
    - {name: bag, value: $(var bag)}
    - {name: rate, value: $(var rate)}
    - {name: wait_for_subscribers, value: 10.0}
    - {name: delay, value: 0.5}

- node:
    pkg: a2v
    exec: recorder
    name: recorder
    param:
    - {name: output, value: $(var output)}
    - {name: topics, value: [/joint_states, /tf, /rosout]}
    - {name: duration, value: 10.0}
