//! The .msg files this crate knows and the bits of .msg syntax that both the complete
//! definitions (definition.rs) and the type hashes (type_hash.rs) read: type names and which
//! field types are primitives.

/// `.msg` text of every type this crate knows, keyed by `pkg/msg/Type`.
const MSG_FILES: &[(&str, &str)] = &[
    (
        "action2video_msgs/msg/ActionCommand",
        include_str!("../action2video_msgs/msg/ActionCommand.msg"),
    ),
    (
        "action2video_msgs/msg/AvatarTopology",
        include_str!("../action2video_msgs/msg/AvatarTopology.msg"),
    ),
    (
        "action2video_msgs/msg/DeformedMesh",
        include_str!("../action2video_msgs/msg/DeformedMesh.msg"),
    ),
    (
        "action2video_msgs/msg/MotionClipInfo",
        include_str!("../action2video_msgs/msg/MotionClipInfo.msg"),
    ),
    (
        "builtin_interfaces/msg/Duration",
        include_str!("../ros2msg/builtin_interfaces/msg/Duration.msg"),
    ),
    (
        "builtin_interfaces/msg/Time",
        include_str!("../ros2msg/builtin_interfaces/msg/Time.msg"),
    ),
    (
        "geometry_msgs/msg/Point",
        include_str!("../ros2msg/geometry_msgs/msg/Point.msg"),
    ),
    (
        "geometry_msgs/msg/Point32",
        include_str!("../ros2msg/geometry_msgs/msg/Point32.msg"),
    ),
    (
        "geometry_msgs/msg/Pose",
        include_str!("../ros2msg/geometry_msgs/msg/Pose.msg"),
    ),
    (
        "geometry_msgs/msg/Quaternion",
        include_str!("../ros2msg/geometry_msgs/msg/Quaternion.msg"),
    ),
    (
        "geometry_msgs/msg/Transform",
        include_str!("../ros2msg/geometry_msgs/msg/Transform.msg"),
    ),
    (
        "geometry_msgs/msg/TransformStamped",
        include_str!("../ros2msg/geometry_msgs/msg/TransformStamped.msg"),
    ),
    (
        "geometry_msgs/msg/Vector3",
        include_str!("../ros2msg/geometry_msgs/msg/Vector3.msg"),
    ),
    (
        "rcl_interfaces/msg/FloatingPointRange",
        include_str!("../ros2msg/rcl_interfaces/msg/FloatingPointRange.msg"),
    ),
    (
        "rcl_interfaces/msg/IntegerRange",
        include_str!("../ros2msg/rcl_interfaces/msg/IntegerRange.msg"),
    ),
    (
        "rcl_interfaces/msg/ListParametersResult",
        include_str!("../ros2msg/rcl_interfaces/msg/ListParametersResult.msg"),
    ),
    (
        "rcl_interfaces/msg/Log",
        include_str!("../ros2msg/rcl_interfaces/msg/Log.msg"),
    ),
    (
        "rcl_interfaces/msg/Parameter",
        include_str!("../ros2msg/rcl_interfaces/msg/Parameter.msg"),
    ),
    (
        "rcl_interfaces/msg/ParameterDescriptor",
        include_str!("../ros2msg/rcl_interfaces/msg/ParameterDescriptor.msg"),
    ),
    (
        "rcl_interfaces/msg/ParameterType",
        include_str!("../ros2msg/rcl_interfaces/msg/ParameterType.msg"),
    ),
    (
        "rcl_interfaces/msg/ParameterValue",
        include_str!("../ros2msg/rcl_interfaces/msg/ParameterValue.msg"),
    ),
    (
        "rcl_interfaces/msg/SetParametersResult",
        include_str!("../ros2msg/rcl_interfaces/msg/SetParametersResult.msg"),
    ),
    (
        "rosgraph_msgs/msg/Clock",
        include_str!("../ros2msg/rosgraph_msgs/msg/Clock.msg"),
    ),
    (
        "sensor_msgs/msg/CameraInfo",
        include_str!("../ros2msg/sensor_msgs/msg/CameraInfo.msg"),
    ),
    (
        "sensor_msgs/msg/CompressedImage",
        include_str!("../ros2msg/sensor_msgs/msg/CompressedImage.msg"),
    ),
    (
        "sensor_msgs/msg/Image",
        include_str!("../ros2msg/sensor_msgs/msg/Image.msg"),
    ),
    (
        "sensor_msgs/msg/JointState",
        include_str!("../ros2msg/sensor_msgs/msg/JointState.msg"),
    ),
    (
        "sensor_msgs/msg/RegionOfInterest",
        include_str!("../ros2msg/sensor_msgs/msg/RegionOfInterest.msg"),
    ),
    (
        "service_msgs/msg/ServiceEventInfo",
        include_str!("../ros2msg/service_msgs/msg/ServiceEventInfo.msg"),
    ),
    (
        "shape_msgs/msg/Mesh",
        include_str!("../ros2msg/shape_msgs/msg/Mesh.msg"),
    ),
    (
        "shape_msgs/msg/MeshTriangle",
        include_str!("../ros2msg/shape_msgs/msg/MeshTriangle.msg"),
    ),
    (
        "std_msgs/msg/ColorRGBA",
        include_str!("../ros2msg/std_msgs/msg/ColorRGBA.msg"),
    ),
    (
        "std_msgs/msg/Header",
        include_str!("../ros2msg/std_msgs/msg/Header.msg"),
    ),
    (
        "std_msgs/msg/String",
        include_str!("../ros2msg/std_msgs/msg/String.msg"),
    ),
    (
        "tf2_msgs/msg/TFMessage",
        include_str!("../ros2msg/tf2_msgs/msg/TFMessage.msg"),
    ),
    (
        "visualization_msgs/msg/Marker",
        include_str!("../ros2msg/visualization_msgs/msg/Marker.msg"),
    ),
    (
        "visualization_msgs/msg/MarkerArray",
        include_str!("../ros2msg/visualization_msgs/msg/MarkerArray.msg"),
    ),
    (
        "visualization_msgs/msg/MeshFile",
        include_str!("../ros2msg/visualization_msgs/msg/MeshFile.msg"),
    ),
    (
        "visualization_msgs/msg/UVCoordinate",
        include_str!("../ros2msg/visualization_msgs/msg/UVCoordinate.msg"),
    ),
];

/// `.srv` text of every service type this crate knows (the parameter services every node
/// serves), keyed by `pkg/srv/Type`.
const SRV_FILES: &[(&str, &str)] = &[
    (
        "rcl_interfaces/srv/DescribeParameters",
        include_str!("../ros2msg/rcl_interfaces/srv/DescribeParameters.srv"),
    ),
    (
        "rcl_interfaces/srv/GetParameterTypes",
        include_str!("../ros2msg/rcl_interfaces/srv/GetParameterTypes.srv"),
    ),
    (
        "rcl_interfaces/srv/GetParameters",
        include_str!("../ros2msg/rcl_interfaces/srv/GetParameters.srv"),
    ),
    (
        "rcl_interfaces/srv/ListParameters",
        include_str!("../ros2msg/rcl_interfaces/srv/ListParameters.srv"),
    ),
    (
        "rcl_interfaces/srv/SetParameters",
        include_str!("../ros2msg/rcl_interfaces/srv/SetParameters.srv"),
    ),
    (
        "rcl_interfaces/srv/SetParametersAtomically",
        include_str!("../ros2msg/rcl_interfaces/srv/SetParametersAtomically.srv"),
    ),
];

/// The `.msg` text of one type (`pkg/msg/Type` or `pkg/Type`), or of a service's request or
/// response (`pkg/srv/Type_Request`, `pkg/srv/Type_Response`: its `.srv` text before or after
/// the `---` line).
pub fn msg_text(type_name: &str) -> Option<&'static str> {
    let canonical = canonical_name(type_name)?;
    if let Some(service) = canonical.strip_suffix("_Request") {
        return srv_text(service)?
            .split_once("\n---")
            .map(|(request, _)| request);
    }
    if let Some(service) = canonical.strip_suffix("_Response") {
        return srv_text(service)?
            .split_once("\n---")
            .map(|(_, response)| response);
    }
    MSG_FILES
        .iter()
        .find(|(name, _)| *name == canonical)
        .map(|(_, text)| *text)
}

/// The `.srv` text of one service type, `pkg/srv/Type`.
pub fn srv_text(service_name: &str) -> Option<&'static str> {
    SRV_FILES
        .iter()
        .find(|(name, _)| *name == service_name)
        .map(|(_, text)| *text)
}

/// Every message type name this crate has a definition for.
pub fn known_types() -> impl Iterator<Item = &'static str> {
    MSG_FILES.iter().map(|(name, _)| *name)
}

/// Every service type name this crate has a definition for.
pub fn known_services() -> impl Iterator<Item = &'static str> {
    SRV_FILES.iter().map(|(name, _)| *name)
}

/// `pkg/msg/Type` for `pkg/msg/Type` or `pkg/Type`; `pkg/srv/Type` stays as it is.
pub fn canonical_name(type_name: &str) -> Option<String> {
    match type_name.split('/').collect::<Vec<_>>()[..] {
        [pkg, "msg", name] | [pkg, name] => Some(format!("{pkg}/msg/{name}")),
        [pkg, "srv", name] => Some(format!("{pkg}/srv/{name}")),
        _ => None,
    }
}

/// The .msg primitive types (bounded strings are `string<=N`, read where they are met).
pub const PRIMITIVES: [&str; 15] = [
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

pub fn is_primitive(name: &str) -> bool {
    PRIMITIVES.contains(&name)
}
