"""Writes bags/sample_walk: 3 s (60 frames at 20 Hz) of a procedural walk cycle on the
HumanAct12 skeleton, as sensor_msgs/JointState (each ball joint as three revolute joints
`<joint>_x|_y|_z`) and /tf (world -> pelvis), written by rosbags, a real rosbag2 writer.

It is a sample for the demo graph to replay until the motion generator streams real
action2motion output; nothing in it is learned.

    $A2V_PYTHON bags/make_sample_bag.py bags/sample_walk
"""
import math
import pathlib
import shutil
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'tests' / 'interop'))
from rosbags.rosbag2 import StoragePlugin, Writer  # noqa: E402

from ros_types import build, typestore  # noqa: E402

JOINTS = ['left_hip', 'right_hip', 'spine1', 'left_knee', 'right_knee', 'spine2', 'left_ankle', 'right_ankle',
          'spine3', 'left_foot', 'right_foot', 'neck', 'left_collar', 'right_collar', 'head', 'left_shoulder',
          'right_shoulder', 'left_elbow', 'right_elbow', 'left_wrist', 'right_wrist', 'left_hand', 'right_hand']
RATE, FRAMES, STRIDE_HZ, SPEED = 20.0, 60, 0.9, 1.1


def angles(t):
    phase = 2 * math.pi * STRIDE_HZ * t
    a = {f'{j}_{ax}': 0.0 for j in JOINTS for ax in 'xyz'}
    a['left_hip_x'], a['right_hip_x'] = 0.45 * math.sin(phase), -0.45 * math.sin(phase)
    a['left_knee_x'] = 0.6 * max(0.0, -math.sin(phase - 0.6))
    a['right_knee_x'] = 0.6 * max(0.0, math.sin(phase - 0.6))
    a['left_shoulder_x'], a['right_shoulder_x'] = -0.35 * math.sin(phase), 0.35 * math.sin(phase)
    a['left_elbow_x'] = a['right_elbow_x'] = -0.3
    a['spine1_y'] = 0.08 * math.sin(phase)
    return a


def main(out):
    out = pathlib.Path(out)
    shutil.rmtree(out, ignore_errors=True)
    store = typestore()
    start = 1_765_584_000_000_000_000  # 2025-12-13T00:00:00Z, a fixed stamp so the bag is reproducible
    with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        js = writer.add_connection('/joint_states', 'sensor_msgs/msg/JointState', typestore=store)
        tf = writer.add_connection('/tf', 'tf2_msgs/msg/TFMessage', typestore=store)
        for i in range(FRAMES):
            t = i / RATE
            ns = start + round(t * 1e9)
            stamp = {'sec': ns // 1_000_000_000, 'nanosec': ns % 1_000_000_000}
            a = angles(t)
            joint_state = {'header': {'stamp': stamp, 'frame_id': ''}, 'name': list(a), 'position': list(a.values()), 'velocity': [], 'effort': []}
            bob = 0.02 * math.cos(4 * math.pi * STRIDE_HZ * t)
            transform = {'header': {'stamp': stamp, 'frame_id': 'world'}, 'child_frame_id': 'pelvis',
                         'transform': {'translation': {'x': SPEED * t, 'y': 0.0, 'z': 0.93 + bob}, 'rotation': {'x': 0.0, 'y': 0.0, 'z': 0.0, 'w': 1.0}}}
            writer.write(js, ns, store.serialize_cdr(build(store, 'sensor_msgs/msg/JointState', joint_state), 'sensor_msgs/msg/JointState'))
            writer.write(tf, ns, store.serialize_cdr(build(store, 'tf2_msgs/msg/TFMessage', {'transforms': [transform]}), 'tf2_msgs/msg/TFMessage'))


if __name__ == '__main__':
    main(sys.argv[1] if len(sys.argv) > 1 else 'bags/sample_walk')
