# One motion generator and the avatar it drives, in one process, recorded:
#   a2v launch launch_configs/avatar.launch.yaml action:=sit output:=out/sit_bag
# publishes /joint_states, /tf, /robot_description and /avatar/{mesh,topology,marker}.
launch:
- arg: {name: action, default: walk, description: "the action to stream"}
- arg: {name: seed, default: "0", description: "seed of the first clip"}
- arg: {name: avatar, default: bundled, description: "bundled, template, a .glb or a photo"}
- arg: {name: resolution, default: full, description: "the template's mesh resolution"}
- arg: {name: output, default: out/avatar_bag, description: "bag folder to record into; must not exist"}
- arg: {name: duration, default: "10.0", description: "seconds to record"}

- node:
    pkg: a2v
    exec: motion_generator
    # A node that fails (an unknown action or avatar) stops the graph at once, its error the
    # launch's, rather than leaving the recorder to the end of its duration.
    on_exit: shutdown
    param:
    - {name: action, value: $(var action)}
    - {name: seed, value: $(var seed)}

- node:
    pkg: a2v
    exec: avatar
    on_exit: shutdown
    param:
    - {name: avatar, value: $(var avatar)}
    - {name: resolution, value: $(var resolution)}

- node:
    pkg: a2v
    exec: recorder
    name: recorder
    param:
    - {name: output, value: $(var output)}
    - {name: topics, value: []}
    - {name: duration, value: $(var duration)}
