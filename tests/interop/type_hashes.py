"""RIHS01 type hashes from rosbags (Typestore.hash_rihs01), for the type names on stdin, one a
line: the Jazzy type store's own definitions, action2video_msgs from its .msg files and
services (pkg/srv/Name) from msgs/ros2msg's .srv files. Prints "type hash" lines."""
import sys

from ros_types import register_service, typestore

store = typestore()
for line in sys.stdin:
    name = line.strip()
    if '/srv/' in name:
        register_service(store, name)
    print(name, store.hash_rihs01(name), flush=True)
