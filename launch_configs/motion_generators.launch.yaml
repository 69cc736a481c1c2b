# One motion generator per action of the built-in motion capture model, each in its own
# namespace (/walk/joint_states, /walk/robot_description, /walk/clip_info, /walk/a2v/command,
# ...), side by side on a grid in the shared world frame (rows 2 m apart, columns 6 m apart
# along the way they walk), their tf frames prefixed with the action ("walk/pelvis").
#   a2v launch launch_configs/motion_generators.launch.yaml length:=90 seed:=3
launch:
- arg: {name: length, default: "60", description: "frames per clip"}
- arg: {name: seed, default: "0", description: "seed of each generator's first clip"}
- arg: {name: rate, default: "20.0", description: "frames per second"}
- arg: {name: model, default: "", description: "checkpoint folder; empty uses the models built into the binary"}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: walk
    param:
    - {name: action, value: walk}
    - {name: frame_prefix, value: walk/}
    - {name: origin_x, value: 0.0}
    - {name: origin_y, value: -0.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: walk_turn_left
    param:
    - {name: action, value: walk_turn_left}
    - {name: frame_prefix, value: walk_turn_left/}
    - {name: origin_x, value: 0.0}
    - {name: origin_y, value: -2.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: walk_turn_right
    param:
    - {name: action, value: walk_turn_right}
    - {name: frame_prefix, value: walk_turn_right/}
    - {name: origin_x, value: 0.0}
    - {name: origin_y, value: -4.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: run
    param:
    - {name: action, value: run}
    - {name: frame_prefix, value: run/}
    - {name: origin_x, value: 0.0}
    - {name: origin_y, value: -6.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: wave_both_hands
    param:
    - {name: action, value: wave_both_hands}
    - {name: frame_prefix, value: wave_both_hands/}
    - {name: origin_x, value: 0.0}
    - {name: origin_y, value: -8.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: wave_left_hand
    param:
    - {name: action, value: wave_left_hand}
    - {name: frame_prefix, value: wave_left_hand/}
    - {name: origin_x, value: 0.0}
    - {name: origin_y, value: -10.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: wave_right_hand
    param:
    - {name: action, value: wave_right_hand}
    - {name: frame_prefix, value: wave_right_hand/}
    - {name: origin_x, value: 6.0}
    - {name: origin_y, value: -0.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: raise_up_both_hands
    param:
    - {name: action, value: raise_up_both_hands}
    - {name: frame_prefix, value: raise_up_both_hands/}
    - {name: origin_x, value: 6.0}
    - {name: origin_y, value: -2.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: raise_up_left_hand
    param:
    - {name: action, value: raise_up_left_hand}
    - {name: frame_prefix, value: raise_up_left_hand/}
    - {name: origin_x, value: 6.0}
    - {name: origin_y, value: -4.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: raise_up_right_hand
    param:
    - {name: action, value: raise_up_right_hand}
    - {name: frame_prefix, value: raise_up_right_hand/}
    - {name: origin_x, value: 6.0}
    - {name: origin_y, value: -6.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: bow
    param:
    - {name: action, value: bow}
    - {name: frame_prefix, value: bow/}
    - {name: origin_x, value: 6.0}
    - {name: origin_y, value: -8.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: bye
    param:
    - {name: action, value: bye}
    - {name: frame_prefix, value: bye/}
    - {name: origin_x, value: 6.0}
    - {name: origin_y, value: -10.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: byebye
    param:
    - {name: action, value: byebye}
    - {name: frame_prefix, value: byebye/}
    - {name: origin_x, value: 12.0}
    - {name: origin_y, value: -0.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: dash
    param:
    - {name: action, value: dash}
    - {name: frame_prefix, value: dash/}
    - {name: origin_x, value: 12.0}
    - {name: origin_y, value: -2.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: guide
    param:
    - {name: action, value: guide}
    - {name: frame_prefix, value: guide/}
    - {name: origin_x, value: 12.0}
    - {name: origin_y, value: -4.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: walk_back
    param:
    - {name: action, value: walk_back}
    - {name: frame_prefix, value: walk_back/}
    - {name: origin_x, value: 12.0}
    - {name: origin_y, value: -6.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: walk_left
    param:
    - {name: action, value: walk_left}
    - {name: frame_prefix, value: walk_left/}
    - {name: origin_x, value: 12.0}
    - {name: origin_y, value: -8.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: walk_right
    param:
    - {name: action, value: walk_right}
    - {name: frame_prefix, value: walk_right/}
    - {name: origin_x, value: 12.0}
    - {name: origin_y, value: -10.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}
