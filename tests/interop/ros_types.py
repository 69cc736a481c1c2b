"""Shared helpers for the interop tests: the rosbags Jazzy type store extended with
action2video_msgs, and conversion between rosbags messages and plain JSON-like values."""
import dataclasses
import hashlib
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
    # rosbags keeps ServiceEventInfo's char[16] as char; rosidl reads a .msg char as uint8,
    # and hashes it so (rmw_zenoh_cpp's service keys show it).
    info = 'service_msgs/msg/ServiceEventInfo'
    store.types.pop(info), store.fielddefs.pop(info), store.cache.clear()
    store.register(get_types_from_msg(_as_rosidl_reads(ROOT / f'msgs/ros2msg/{info}.msg'), info))
    return store


def _as_rosidl_reads(path):
    return path.read_text().replace('char[', 'uint8[').replace('\nchar ', '\nuint8 ')


def register_service(store, srv):
    """Registers the service type `srv` (pkg/srv/Name, from msgs/ros2msg) as rosidl describes
    one, so that its RIHS01 hash is the one rmw_zenoh keys it by: the request and response,
    the event (service_msgs' info with at most one of each) and the service (the three)."""
    name = srv.split('/')[-1]

    def rosidl_name(v):
        # rosbags reads a name in a .srv as pkg/srv/msg/Name; rosidl's are pkg/srv/<the
        # service's own types> and pkg/msg/<the rest>.
        if isinstance(v, str) and '/srv/msg/' in v:
            package, _, _, type_name = v.split('/')
            kind = 'srv' if type_name.split('_')[0] == name else 'msg'
            return f'{package}/{kind}/{type_name}'
        return type(v)(rosidl_name(x) for x in v) if isinstance(v, (tuple, list)) else v

    def register(definition, type_name):
        store.register(dict(rosidl_name(list(get_types_from_msg(definition, type_name).items()))))

    request, response = _as_rosidl_reads(ROOT / f'msgs/ros2msg/{srv}.srv').split('\n---')
    register(request, f'{srv}_Request')
    register(response, f'{srv}_Response')
    info = 'service_msgs/msg/ServiceEventInfo'
    register(f'{info} info\n{srv}_Request[<=1] request\n{srv}_Response[<=1] response\n', f'{srv}_Event')
    register(f'{srv}_Request request_message\n{srv}_Response response_message\n{srv}_Event event_message\n', srv)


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


# Byte arrays longer than this come as {sha256, len}: a list of 50 million ints is gigabytes.
DIGEST_BYTES_OVER = 16 << 20


def digest(data):
    return {'sha256': hashlib.sha256(data).hexdigest(), 'len': len(data)}


def plain(msg):
    """A rosbags message as plain Python values, numpy arrays as lists. ROS field names are
    lower case and constant names upper case, so upper-case attributes are constants."""
    if dataclasses.is_dataclass(msg):
        return {f.name: plain(getattr(msg, f.name)) for f in dataclasses.fields(msg) if f.name != '__msgtype__' and not f.name.isupper()}
    if isinstance(msg, np.ndarray):
        if msg.dtype == np.uint8 and msg.size > DIGEST_BYTES_OVER:
            return digest(msg.tobytes())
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
        return digest(o) if len(o) > DIGEST_BYTES_OVER else list(o)
    if isinstance(o, (list, tuple)):
        return [plain_mcap(v) for v in o]
    if hasattr(o, '__slots__') and not isinstance(o, (int, float, str, bool)):
        return {k: plain_mcap(getattr(o, k)) for k in o.__slots__ if not k.startswith('_')}
    if hasattr(o, '__dict__'):
        return {k: plain_mcap(v) for k, v in vars(o).items() if not k.startswith('_')}
    return plain(o)
