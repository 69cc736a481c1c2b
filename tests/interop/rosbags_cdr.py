"""CDR cross-check against the rosbags codec (Jazzy type store).

Reads JSON lines {"type", "value", "cdr"} on stdin, where `cdr` is the hex of the payload our
msgs crate wrote for `value`. For each, decodes our bytes with rosbags and compares with the
value, re-encodes the value with rosbags, and prints {"type", "cdr"} with rosbags' bytes, so the
Rust side can compare byte for byte and decode them in turn. Exits non-zero on any mismatch."""
import json
import sys

from ros_types import build, dumps, plain, typestore

store = typestore()
failures = 0
for line in sys.stdin:
    case = json.loads(line)
    typename, ours = case['type'], bytes.fromhex(case['cdr'])
    expected = plain(build(store, typename, case['value']))
    decoded = plain(store.deserialize_cdr(ours, typename))
    if dumps(decoded) != dumps(expected):
        failures += 1
        print(f'{typename}: rosbags decodes our CDR as\n  {dumps(decoded)[:800]}\nexpected\n  {dumps(expected)[:800]}', file=sys.stderr)
    theirs = bytes(store.serialize_cdr(build(store, typename, case['value']), typename))
    print(json.dumps({'type': typename, 'cdr': theirs.hex()}), flush=True)
sys.exit(1 if failures else 0)
