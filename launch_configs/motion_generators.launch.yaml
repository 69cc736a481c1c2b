# One motion generator per action, each in its own namespace (/walk/joint_states,
# /walk/robot_description, /walk/clip_info, /walk/a2v/command, ...), side by side on a 4 × 3 grid
# of 2 m in the shared world frame, their tf frames prefixed with the action ("walk/pelvis").
#   a2v launch launch_configs/motion_generators.launch.yaml length:=90 seed:=3
launch:
- arg: {name: length, default: "60", description: "frames per clip"}
- arg: {name: seed, default: "0", description: "seed of each generator's first clip"}
- arg: {name: rate, default: "20.0", description: "frames per second"}
- arg: {name: model, default: "", description: "checkpoint folder; empty uses the shipped GLMI-M"}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: warm_up
    param:
    - {name: action, value: warm_up}
    - {name: frame_prefix, value: warm_up/}
    - {name: origin_x, value: 0.0}
    - {name: origin_y, value: 0.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: walk
    param:
    - {name: action, value: walk}
    - {name: frame_prefix, value: walk/}
    - {name: origin_x, value: 2.0}
    - {name: origin_y, value: 0.0}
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
    - {name: origin_x, value: 4.0}
    - {name: origin_y, value: 0.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: jump
    param:
    - {name: action, value: jump}
    - {name: frame_prefix, value: jump/}
    - {name: origin_x, value: 6.0}
    - {name: origin_y, value: 0.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: drink
    param:
    - {name: action, value: drink}
    - {name: frame_prefix, value: drink/}
    - {name: origin_x, value: 0.0}
    - {name: origin_y, value: -2.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: lift_dumbbell
    param:
    - {name: action, value: lift_dumbbell}
    - {name: frame_prefix, value: lift_dumbbell/}
    - {name: origin_x, value: 2.0}
    - {name: origin_y, value: -2.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: sit
    param:
    - {name: action, value: sit}
    - {name: frame_prefix, value: sit/}
    - {name: origin_x, value: 4.0}
    - {name: origin_y, value: -2.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: eat
    param:
    - {name: action, value: eat}
    - {name: frame_prefix, value: eat/}
    - {name: origin_x, value: 6.0}
    - {name: origin_y, value: -2.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: turn_steering_wheel
    param:
    - {name: action, value: turn_steering_wheel}
    - {name: frame_prefix, value: turn_steering_wheel/}
    - {name: origin_x, value: 0.0}
    - {name: origin_y, value: -4.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: phone
    param:
    - {name: action, value: phone}
    - {name: frame_prefix, value: phone/}
    - {name: origin_x, value: 2.0}
    - {name: origin_y, value: -4.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: boxing
    param:
    - {name: action, value: boxing}
    - {name: frame_prefix, value: boxing/}
    - {name: origin_x, value: 4.0}
    - {name: origin_y, value: -4.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}

- node:
    pkg: a2v
    exec: motion_generator
    namespace: throw
    param:
    - {name: action, value: throw}
    - {name: frame_prefix, value: throw/}
    - {name: origin_x, value: 6.0}
    - {name: origin_y, value: -4.0}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: rate, value: $(var rate)}
    - {name: model, value: $(var model)}
