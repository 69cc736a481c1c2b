"""The peer of `a2v-bench bag-read`: rosbags' rosbag2 reader (metadata.yaml and its MCAP
storage plugin) reads every message of TOPIC (every topic if it is empty) of BAG, raw, as
`a2v bag play` does, and prints how many it read."""
import pathlib
import sys

from rosbags.rosbag2 import Reader

bag, topic = pathlib.Path(sys.argv[1]), sys.argv[2]
with Reader(bag) as reader:
    connections = [c for c in reader.connections if not topic or c.topic == topic]
    print(sum(1 for _ in reader.messages(connections=connections)))
