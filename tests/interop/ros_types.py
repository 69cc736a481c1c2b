"""Shared helpers for the interop tests: the rosbags Jazzy type store extended with
action2video_msgs, and conversion between rosbags messages and plain JSON-like values."""
import dataclasses
import json
import pathlib

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROOT = pathlib.Path(__file__).resolve().parents[2]
NUMPY = {
    'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8, 'int8': np.int8, 'uint8': np.uint8,
    'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32, 'uint32': np.uint32,
    'int64': np.int64, 'uint64': np.uint64, 'float32': np.float32, 'float64': np.float64,
}


def typestore():
    store = get_typestore(Stores.ROS2_JAZZY)
    for msg in sorted((ROOT / 'msgs' / 'action2video_msgs' / 'msg').glob('*.msg')):
        store.register(get_types_from_msg(msg.read_text(), f'action2video_msgs/msg/{msg.stem}'))
    return store


def build(store, typename, value):
    """A rosbags message of `typename` from a plain dict (as serde_json writes our structs)."""
    fields = store.fielddefs[typename][1]
    return store.types[typename](**{name: _build_field(store, spec, value[name]) for name, spec in fields})


def _build_field(store, spec, value):
    kind, detail = spec
    if kind == Nodetype.BASE:
        base = detail[0]
        return value if base == 'string' else NUMPY[base](value).item() if base != 'bool' else bool(value)
    if kind == Nodetype.NAME:
        return build(store, detail, value)
    inner, _ = detail
    if inner[0] == Nodetype.BASE and inner[1][0] != 'string':
        return np.array(value, dtype=NUMPY[inner[1][0]])
    return [_build_field(store, inner, v) for v in value]


def plain(msg):
    """A rosbags message as plain Python values, numpy arrays as lists. ROS field names are
    lower case and constant names upper case, so upper-case attributes are constants."""
    if dataclasses.is_dataclass(msg):
        return {f.name: plain(getattr(msg, f.name)) for f in dataclasses.fields(msg) if f.name != '__msgtype__' and not f.name.isupper()}
    if isinstance(msg, np.ndarray):
        return msg.tolist()
    if isinstance(msg, (list, tuple)):
        return [plain(v) for v in msg]
    if isinstance(msg, np.generic):
        return msg.item()
    return msg


def dumps(value):
    return json.dumps(value, sort_keys=True)


def plain_mcap(o):
    """A message mcap_ros2 decoded as plain Python values (bytes as lists of ints)."""
    if isinstance(o, (bytes, bytearray)):
        return list(o)
    if isinstance(o, (list, tuple)):
        return [plain_mcap(v) for v in o]
    if hasattr(o, '__slots__') and not isinstance(o, (int, float, str, bool)):
        return {k: plain_mcap(getattr(o, k)) for k in o.__slots__ if not k.startswith('_')}
    if hasattr(o, '__dict__'):
        return {k: plain_mcap(v) for k, v in vars(o).items() if not k.startswith('_')}
    return plain(o)
