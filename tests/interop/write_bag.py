"""Writes a rosbag2 bag (version 9, MCAP storage) with rosbags, from JSON lines
{topic, type, log_time, value} on stdin: a bag made by a real rosbag2 implementation."""
import json
import sys

from rosbags.rosbag2 import StoragePlugin, Writer

from ros_types import build, typestore

store = typestore()
messages = [json.loads(line) for line in sys.stdin if line.strip()]
with Writer(sys.argv[1], version=9, storage_plugin=StoragePlugin.MCAP) as writer:
    connections = {}
    for m in messages:
        if m['topic'] not in connections:
            connections[m['topic']] = writer.add_connection(m['topic'], m['type'], typestore=store)
        raw = store.serialize_cdr(build(store, m['type'], m['value']), m['type'])
        writer.write(connections[m['topic']], m['log_time'], raw)
