# The demo graph, on embedded defaults: `a2v launch launch_configs/demo.launch.yaml`.
#
# action → motion → video, as the paper's pipeline: the motion generator (the built-in models:
# the motion capture's GLMI-M, then the procedural set's) plays each action of `actions` in
# turn, one clip each, blending into the next; the avatar
# (the bundled one, built from assets/avatar/person.png) follows it as rigidly as possible;
# the renderer draws it from the paper's four cameras with a spot and a directional light and
# their shadows; the recorder writes every topic into a rosbag2 MCAP bag. The generator waits
# for each frame's images before the next (pace), so nothing is dropped however slow the
# render (two frames in flight: the next is deformed while this one renders), and the graph
# stops when the clips end, leaving under `out`:
#   bag/              the rosbag2 bag (joint states, tf, meshes, images, camera infos, logs)
#   videos/           a video per view (MP4 where ffmpeg is installed, else GIF), and
#                     videos/contact_sheet.png
#
#   a2v launch launch_configs/demo.launch.yaml out:=out/jump actions:=walk,jump size:=256   (jump: the procedural model)
#   a2v launch launch_configs/demo.launch.yaml pace:= rate:=30 every_mesh:=false   (real time, 30 Hz)
launch:
- arg: {name: out, default: out/demo, description: "folder for the bag and the videos; its bag/ must not exist"}
- arg: {name: actions, default: "walk,run,wave_right_hand", description: "actions to play in turn, comma-separated (`a2v generate --list` names them)"}
- arg: {name: length, default: "60", description: "frames per action (rate of them a second)"}
- arg: {name: seed, default: "0", description: "seed of the first clip"}
- arg: {name: size, default: "512", description: "width and height of each view, in pixels"}
- arg: {name: cameras, default: "", description: "a YAML cameras file for the renderer (empty: the paper's four views at size)"}
- arg: {name: avatar, default: bundled, description: "bundled, template, a .glb or a photo"}
- arg: {name: video, default: auto, description: "videos: mp4 (through ffmpeg), gif, or auto (mp4 where ffmpeg runs, else gif)"}
- arg: {name: compression, default: "", description: "also record image_raw/compressed: png or jpeg (empty: no)"}
- arg: {name: bag_compression, default: none, description: "the bag's chunks: none (as ros2 bag record), zstd (a sixth the size, for about a tenth more CPU at 30 Hz) or lz4"}
- arg: {name: rate, default: "20", description: "frames per second the generator streams at (its training data's rate is 20)"}
- arg: {name: pace, default: /camera/front/camera_info, description: "camera_info topic each frame waits for (empty: stream in real time at rate, dropping what the renderer cannot keep up with)"}
- arg: {name: every_mesh, default: "true", description: "the renderer draws every mesh in order (paced); false: it keeps up, as in real time"}
- arg: {name: max_lag, default: "2", description: "without every_mesh: meshes that may wait behind the one rendering, drawn in turn to catch up (0: the newest only)"}
- arg: {name: marker_rate, default: "1.0", description: "RViz markers of the whole mesh per second of motion (0: none)"}

- node:
    pkg: a2v
    exec: motion_generator
    on_exit: shutdown
    param:
    - {name: action, value: $(var actions)}
    - {name: length, value: $(var length)}
    - {name: seed, value: $(var seed)}
    - {name: loop, value: false}
    - {name: rate, value: $(var rate)}
    - {name: pace, value: $(var pace)}
    # The next frame is deformed while this one renders.
    - {name: pace_window, value: 2}

- node:
    pkg: a2v
    exec: avatar
    # A node that fails stops the graph, its error the launch's (the generator would otherwise
    # wait for the images of each frame in turn).
    on_exit: shutdown
    param:
    - {name: avatar, value: $(var avatar)}
    - {name: marker_rate, value: $(var marker_rate)}

- node:
    pkg: a2v
    exec: renderer
    on_exit: shutdown
    param:
    - {name: size, value: $(var size)}
    - {name: cameras, value: $(var cameras)}
    - {name: compression, value: $(var compression)}
    - {name: video, value: $(var video)}
    # The videos play at the rate the motion is streamed.
    - {name: video_fps, value: $(var rate)}
    # Paced, it is never sent more than it can draw: draw each mesh.
    - {name: every_mesh, value: $(var every_mesh)}
    - {name: max_lag, value: $(var max_lag)}
    - {name: output, value: $(var out)/videos}

- node:
    pkg: a2v
    exec: recorder
    name: recorder
    on_exit: shutdown
    param:
    - {name: output, value: $(var out)/bag}
    - {name: topics, value: []}
    - {name: compression, value: $(var bag_compression)}
