# Replays a bag and records what the graph carries: `a2v launch launch_configs/replay.launch.yaml`.
#
# The player republishes bags/sample_walk (written by rosbags, see bags/README.md) with its timing
# and QoS, and the recorder writes what it carries, /rosout included, into a new rosbag2 MCAP bag.
launch:
- arg: {name: bag, default: bags/sample_walk, description: "bag to replay"}
- arg: {name: output, default: out/replay_bag, description: "bag folder to record into; must not exist"}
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
