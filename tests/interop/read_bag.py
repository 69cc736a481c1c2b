"""Reads a bag with two independent real implementations and prints every message once.

- rosbags: rosbags.rosbag2.Reader (metadata.yaml and its MCAP storage plugin), decoding with
  the Jazzy type store extended with action2video_msgs;
- mcap: mcap.reader with mcap_ros2's decoder, which builds its decoders from the ros2msg
  schemas stored in the file, and checks the header profile and the summary statistics.

Each topic's type hash (metadata.yaml, MCAP channel) must be rosbags' RIHS01 of its type, as our
recorder writes it (empty for a type recorded without a definition, as rosbag2 leaves it);
`--no-type-hashes` skips that for bags without them (rosbags' writer leaves them out).

Both must agree on every message; then prints JSON lines {topic, type, log_time, value}."""
import json
import pathlib
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.rosbag2 import Reader

from ros_types import dumps, plain, plain_mcap, typestore

bag = pathlib.Path(sys.argv[1])
check_hashes = '--no-type-hashes' not in sys.argv[2:]
store = typestore()
from_rosbags = []
with Reader(bag) as reader:
    digests = {conn.topic: conn.digest for conn in reader.connections}
    for conn, timestamp, raw in reader.messages():
        from_rosbags.append((conn.topic, conn.msgtype, timestamp, plain(store.deserialize_cdr(raw, conn.msgtype))))

from_mcap = []
for path in sorted(bag.glob('*.mcap')):
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == 'ros2', f'{path}: profile {header.profile!r}, expected ros2'
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None, f'{path}: no summary statistics'
        for channel in summary.channels.values() if check_hashes else []:
            schema = summary.schemas[channel.schema_id]
            # A type recorded without a definition (an empty schema) has no hash, as in rosbag2.
            expected = store.hash_rihs01(schema.name) if schema.data else ''
            hashed = channel.metadata.get('topic_type_hash')
            assert hashed == expected, f'{channel.topic}: topic_type_hash {hashed!r}, expected {expected!r}'
            assert digests[channel.topic] == expected, f'{channel.topic}: metadata.yaml type_description_hash {digests[channel.topic]!r}, expected {expected!r}'
        count = 0
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
            from_mcap.append((channel.topic, schema.name, message.log_time, plain_mcap(decoded)))
            count += 1
        assert summary.statistics.message_count == count, f'{path}: statistics say {summary.statistics.message_count}, file holds {count}'

key = lambda m: (m[2], m[0])
from_rosbags.sort(key=key)
from_mcap.sort(key=key)
assert len(from_rosbags) == len(from_mcap), f'rosbags read {len(from_rosbags)} messages, mcap {len(from_mcap)}'
for a, b in zip(from_rosbags, from_mcap):
    assert a[:3] == b[:3], f'{a[:3]} != {b[:3]}'
    assert dumps(a[3]) == dumps(b[3]), f'{a[0]}: rosbags and mcap_ros2 decode differently:\n{dumps(a[3])[:500]}\n{dumps(b[3])[:500]}'
for topic, msgtype, t, value in from_rosbags:
    print(json.dumps({'topic': topic, 'type': msgtype, 'log_time': t, 'value': value}))
