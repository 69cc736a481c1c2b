"""RIHS01 type hashes from rosbags (Typestore.hash_rihs01), for the type names on stdin, one a
line: the Jazzy type store's own definitions, and action2video_msgs from its .msg files.
Prints "type hash" lines."""
import sys

from ros_types import typestore

store = typestore()
for line in sys.stdin:
    name = line.strip()
    print(name, store.hash_rihs01(name), flush=True)
