"""ROS 2 message types as Cyclone DDS IDL structs, with the DDS names rmw_cyclonedds uses, and
the loopback-only discovery settings rmw_cyclonedds applies for ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST.
Import this before anything else from cyclonedds."""
import os
from dataclasses import dataclass

# A2V_CYCLONE_RCVBUF (e.g. 4MB) sets Cyclone's socket receive buffer, as ROS 2's DDS tuning
# guide advises for large messages; unset, Cyclone keeps its default.
_rcvbuf = os.environ.get('A2V_CYCLONE_RCVBUF')
# A2V_CYCLONE_ADDRESS and A2V_CYCLONE_PEER put the peer on a test's own network namespace: the
# interface it talks on, and the address it looks for participants at (as ROS_STATIC_PEERS).
_address = os.environ.get('A2V_CYCLONE_ADDRESS', '127.0.0.1')
_peer = os.environ.get('A2V_CYCLONE_PEER', 'localhost')
os.environ['CYCLONEDDS_URI'] = (
    f'<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface address="{_address}"/></Interfaces>'
    '<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>'
    f'<MaxAutoParticipantIndex>32</MaxAutoParticipantIndex><Peers><Peer address="{_peer}"/></Peers>'
    '</Discovery>'
    + (f'<Internal><SocketReceiveBufferSize min="{_rcvbuf}"/></Internal>' if _rcvbuf else '')
    + '</Domain></CycloneDDS>'
)

from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import array, float32, float64, int32, int64, sequence, uint8, uint32, uint64  # noqa: E402
from cyclonedds.util import duration  # noqa: E402


@dataclass
class Time(IdlStruct, typename='builtin_interfaces::msg::dds_::Time_'):
    sec: int32
    nanosec: uint32


@dataclass
class Header(IdlStruct, typename='std_msgs::msg::dds_::Header_'):
    stamp: Time
    frame_id: str


@dataclass
class JointState(IdlStruct, typename='sensor_msgs::msg::dds_::JointState_'):
    header: Header
    name: sequence[str]
    position: sequence[float64]
    velocity: sequence[float64]
    effort: sequence[float64]


@dataclass
class Vector3(IdlStruct, typename='geometry_msgs::msg::dds_::Vector3_'):
    x: float64
    y: float64
    z: float64


@dataclass
class Quaternion(IdlStruct, typename='geometry_msgs::msg::dds_::Quaternion_'):
    x: float64
    y: float64
    z: float64
    w: float64


@dataclass
class Transform(IdlStruct, typename='geometry_msgs::msg::dds_::Transform_'):
    translation: Vector3
    rotation: Quaternion


@dataclass
class TransformStamped(IdlStruct, typename='geometry_msgs::msg::dds_::TransformStamped_'):
    header: Header
    child_frame_id: str
    transform: Transform


@dataclass
class TFMessage(IdlStruct, typename='tf2_msgs::msg::dds_::TFMessage_'):
    transforms: sequence[TransformStamped]


@dataclass
class Image(IdlStruct, typename='sensor_msgs::msg::dds_::Image_'):
    header: Header
    height: uint32
    width: uint32
    encoding: str
    is_bigendian: uint8
    step: uint32
    data: sequence[uint8]


@dataclass
class String(IdlStruct, typename='std_msgs::msg::dds_::String_'):
    data: str


@dataclass
class Log(IdlStruct, typename='rcl_interfaces::msg::dds_::Log_'):
    stamp: Time
    level: uint8
    name: str
    msg: str
    file: str
    function: str
    line: uint32


@dataclass
class ActionCommand(IdlStruct, typename='action2video_msgs::msg::dds_::ActionCommand_'):
    header: Header
    mode: uint8
    action: str
    seed: int64
    length: uint32
    bone_scale: float64


@dataclass
class MotionClipInfo(IdlStruct, typename='action2video_msgs::msg::dds_::MotionClipInfo_'):
    header: Header
    clip_id: uint32
    action: str
    action_index: uint32
    seed: uint64
    length: uint32
    frame_rate: float64
    model: str
    skeleton: str
    joint_names: sequence[str]
    is_transition: bool


@dataclass
class ColorRGBA(IdlStruct, typename='std_msgs::msg::dds_::ColorRGBA_'):
    r: float32
    g: float32
    b: float32
    a: float32


@dataclass
class DeformedMesh(IdlStruct, typename='action2video_msgs::msg::dds_::DeformedMesh_'):
    header: Header
    topology_id: uint32
    positions: sequence[float32]
    normals: sequence[float32]


@dataclass
class AvatarTopology(IdlStruct, typename='action2video_msgs::msg::dds_::AvatarTopology_'):
    header: Header
    topology_id: uint32
    vertex_count: uint32
    triangles: sequence[uint32]
    uvs: sequence[float32]
    colors: sequence[ColorRGBA]
    texture: Image


@dataclass
class Point(IdlStruct, typename='geometry_msgs::msg::dds_::Point_'):
    x: float64
    y: float64
    z: float64


@dataclass
class Pose(IdlStruct, typename='geometry_msgs::msg::dds_::Pose_'):
    position: Point
    orientation: Quaternion


@dataclass
class Duration(IdlStruct, typename='builtin_interfaces::msg::dds_::Duration_'):
    sec: int32
    nanosec: uint32


@dataclass
class CompressedImage(IdlStruct, typename='sensor_msgs::msg::dds_::CompressedImage_'):
    header: Header
    format: str
    data: sequence[uint8]


@dataclass
class RegionOfInterest(IdlStruct, typename='sensor_msgs::msg::dds_::RegionOfInterest_'):
    x_offset: uint32
    y_offset: uint32
    height: uint32
    width: uint32
    do_rectify: bool


@dataclass
class CameraInfo(IdlStruct, typename='sensor_msgs::msg::dds_::CameraInfo_'):
    header: Header
    height: uint32
    width: uint32
    distortion_model: str
    d: sequence[float64]
    k: array[float64, 9]
    r: array[float64, 9]
    p: array[float64, 12]
    binning_x: uint32
    binning_y: uint32
    roi: RegionOfInterest


@dataclass
class UVCoordinate(IdlStruct, typename='visualization_msgs::msg::dds_::UVCoordinate_'):
    u: float32
    v: float32


@dataclass
class MeshFile(IdlStruct, typename='visualization_msgs::msg::dds_::MeshFile_'):
    filename: str
    data: sequence[uint8]


@dataclass
class Marker(IdlStruct, typename='visualization_msgs::msg::dds_::Marker_'):
    header: Header
    ns: str
    id: int32
    type: int32
    action: int32
    pose: Pose
    scale: Vector3
    color: ColorRGBA
    lifetime: Duration
    frame_locked: bool
    points: sequence[Point]
    colors: sequence[ColorRGBA]
    texture_resource: str
    texture: CompressedImage
    uv_coordinates: sequence[UVCoordinate]
    text: str
    mesh_resource: str
    mesh_file: MeshFile
    mesh_use_embedded_materials: bool


TYPES = {
    'action2video_msgs/msg/DeformedMesh': DeformedMesh,
    'action2video_msgs/msg/AvatarTopology': AvatarTopology,
    'visualization_msgs/msg/Marker': Marker,
    'sensor_msgs/msg/JointState': JointState,
    'tf2_msgs/msg/TFMessage': TFMessage,
    'sensor_msgs/msg/Image': Image,
    'sensor_msgs/msg/CompressedImage': CompressedImage,
    'sensor_msgs/msg/CameraInfo': CameraInfo,
    'std_msgs/msg/String': String,
    'rcl_interfaces/msg/Log': Log,
    'action2video_msgs/msg/ActionCommand': ActionCommand,
    'action2video_msgs/msg/MotionClipInfo': MotionClipInfo,
}

# rclcpp's default: reliable, volatile, keep last 10.
RELIABLE = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile, Policy.History.KeepLast(10))
# rmw's sensor-data profile: best effort, volatile, keep last 5.
BEST_EFFORT = Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile, Policy.History.KeepLast(5))
# Latched topics (/robot_description, /tf_static): the last sample reaches late joiners.
LATCHED = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.TransientLocal, Policy.History.KeepLast(1))


def domain_id():
    return int(os.environ.get('ROS_DOMAIN_ID', '0'))


def build(cls, value):
    """An IDL struct from a plain dict as serde_json writes our messages."""
    kwargs = {}
    for name, ftype in cls.__annotations__.items():
        v = value[name]
        if isinstance(ftype, type) and issubclass(ftype, IdlStruct):
            v = build(ftype, v)
        elif name == 'transforms':
            v = [build(TransformStamped, t) for t in v]
        kwargs[name] = v
    return cls(**kwargs)


def plain(o):
    if isinstance(o, IdlStruct):
        return {k: plain(getattr(o, k)) for k in type(o).__annotations__}
    if isinstance(o, (bytes, bytearray)):
        return list(o)
    if isinstance(o, (list, tuple)):
        # Numbers need no conversion: meshes carry tens of thousands per message.
        if o and isinstance(o[0], (int, float)):
            return list(o)
        return [plain(v) for v in o]
    return o
