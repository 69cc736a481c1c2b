//! Every message type, with non-trivial values, round-trips byte for byte through the
//! `rosbags` CDR codec and its Jazzy type store (a real ROS 2 implementation, not ours).

use std::io::Write;
use std::process::{Command, Stdio};

use a2v_msgs::action2video_msgs::*;
use a2v_msgs::builtin_interfaces::{Duration, Time};
use a2v_msgs::geometry_msgs::*;
use a2v_msgs::rcl_interfaces::Log;
use a2v_msgs::rosgraph_msgs::Clock;
use a2v_msgs::sensor_msgs::*;
use a2v_msgs::shape_msgs::*;
use a2v_msgs::std_msgs::{self, ColorRGBA, Header};
use a2v_msgs::tf2_msgs::TFMessage;
use a2v_msgs::visualization_msgs::*;
use a2v_msgs::{from_cdr, to_cdr, Message};

/// Decodes rosbags' CDR of a value and says whether it equals the value.
type Decoder = Box<dyn Fn(&[u8]) -> Result<bool, String>>;

/// One value of one type, with what the Rust side needs to check rosbags' answer.
struct Case {
    type_name: &'static str,
    value: serde_json::Value,
    ours: Vec<u8>,
    decode_theirs: Decoder,
}

fn case<M: Message + PartialEq>(value: M) -> Case {
    let ours = to_cdr(&value);
    let json = serde_json::to_value(&value).unwrap();
    Case {
        type_name: M::TYPE_NAME,
        value: json,
        ours,
        decode_theirs: Box::new(move |bytes| {
            from_cdr::<M>(bytes)
                .map(|m| m == value)
                .map_err(|e| e.to_string())
        }),
    }
}

fn header(sec: i32, frame: &str) -> Header {
    Header {
        stamp: Time {
            sec,
            nanosec: 123_456_789,
        },
        frame_id: frame.into(),
    }
}

fn quat() -> Quaternion {
    Quaternion {
        x: 0.1,
        y: -0.2,
        z: 0.3,
        w: 0.927_361_849_549_570_4,
    }
}

fn image(width: u32, height: u32) -> Image {
    Image {
        header: header(7, "camera_front"),
        height,
        width,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: width * 3,
        data: (0..width * height * 3)
            .map(|i| (i * 7 % 251) as u8)
            .collect(),
    }
}

fn cases() -> Vec<Case> {
    let color = || ColorRGBA {
        r: 0.25,
        g: 0.5,
        b: 0.75,
        a: 1.0,
    };
    let transform = TransformStamped {
        header: header(3, "world"),
        child_frame_id: "pelvis".into(),
        transform: Transform {
            translation: Vector3 {
                x: 1.5,
                y: -0.25,
                z: 0.9,
            },
            rotation: quat(),
        },
    };
    let marker = Marker {
        header: header(11, "body"),
        ns: "avatar".into(),
        id: -4,
        r#type: Marker::TRIANGLE_LIST,
        action: Marker::ADD,
        pose: Pose {
            position: Point {
                x: 0.5,
                y: 0.0,
                z: -1.0,
            },
            orientation: quat(),
        },
        scale: Vector3 {
            x: 1.0,
            y: 1.0,
            z: 1.0,
        },
        color: color(),
        lifetime: Duration {
            sec: 0,
            nanosec: 500_000_000,
        },
        frame_locked: true,
        points: vec![
            Point {
                x: 0.0,
                y: 1.0,
                z: 2.0,
            },
            Point {
                x: 3.0,
                y: 4.0,
                z: 5.0,
            },
            Point {
                x: -1.0,
                y: 0.5,
                z: 9.0,
            },
        ],
        colors: vec![
            color(),
            ColorRGBA {
                r: 1.0,
                g: 0.0,
                b: 0.1,
                a: 0.5,
            },
            color(),
        ],
        texture_resource: "embedded://skin".into(),
        texture: CompressedImage {
            header: header(1, "tex"),
            format: "png".into(),
            data: vec![137, 80, 78, 71, 13],
        },
        uv_coordinates: vec![
            UVCoordinate { u: 0.1, v: 0.9 },
            UVCoordinate { u: 0.5, v: 0.5 },
            UVCoordinate { u: 1.0, v: 0.0 },
        ],
        text: "ünïcode ✓".into(),
        mesh_resource: String::new(),
        mesh_file: MeshFile {
            filename: "body.glb".into(),
            data: vec![1, 2, 3],
        },
        mesh_use_embedded_materials: false,
    };
    vec![
        case(Time {
            sec: -12,
            nanosec: 999_999_999,
        }),
        case(Duration {
            sec: 86_400,
            nanosec: 1,
        }),
        case(header(1_700_000_000, "map")),
        case(std_msgs::String {
            data: "walk → run".into(),
        }),
        case(color()),
        case(Point {
            x: 1e-300,
            y: -0.0,
            z: 42.5,
        }),
        case(Point32 {
            x: 0.1,
            y: -2.5,
            z: 3.25e8,
        }),
        case(Vector3 {
            x: 1.0,
            y: 2.0,
            z: f64::MAX,
        }),
        case(quat()),
        case(Pose {
            position: Point {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
            orientation: quat(),
        }),
        case(transform.transform.clone()),
        case(transform.clone()),
        case(JointState {
            header: header(5, "a"),
            name: vec!["left_hip_x".into(), "left_hip_y".into(), "k".into()],
            position: vec![0.1, -1.2, std::f64::consts::PI],
            velocity: vec![],
            effort: vec![0.5],
        }),
        case(image(5, 3)),
        case(image(512, 512)),
        case(CompressedImage {
            header: header(2, "c"),
            format: "jpeg".into(),
            data: vec![0xff, 0xd8, 0xff, 0xe0, 0],
        }),
        case(RegionOfInterest {
            x_offset: 3,
            y_offset: 4,
            height: 100,
            width: 200,
            do_rectify: true,
        }),
        case(CameraInfo {
            header: header(9, "camera_left_optical"),
            height: 512,
            width: 512,
            distortion_model: "plumb_bob".into(),
            d: vec![0.0, 0.1, -0.01, 0.0, 0.0],
            k: [443.4, 0.0, 256.0, 0.0, 443.4, 256.0, 0.0, 0.0, 1.0],
            r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            p: [
                443.4, 0.0, 256.0, 0.0, 0.0, 443.4, 256.0, 0.0, 0.0, 0.0, 1.0, 0.0,
            ],
            binning_x: 1,
            binning_y: 2,
            roi: RegionOfInterest {
                x_offset: 1,
                y_offset: 2,
                height: 3,
                width: 4,
                do_rectify: false,
            },
        }),
        case(TFMessage {
            transforms: vec![transform.clone(), transform],
        }),
        case(UVCoordinate { u: 0.125, v: 0.875 }),
        case(MeshFile {
            filename: "x.obj".into(),
            data: b"v 0 0 0\n".to_vec(),
        }),
        case(marker.clone()),
        case(MarkerArray {
            markers: vec![marker.clone(), Marker { id: 2, ..marker }],
        }),
        case(MeshTriangle {
            vertex_indices: [0, 1, 4_000_000_000],
        }),
        case(Mesh {
            triangles: vec![
                MeshTriangle {
                    vertex_indices: [0, 1, 2],
                },
                MeshTriangle {
                    vertex_indices: [2, 1, 3],
                },
            ],
            vertices: vec![
                Point {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                },
                Point {
                    x: 1.0,
                    y: 0.0,
                    z: 0.0,
                },
                Point {
                    x: 0.0,
                    y: 1.0,
                    z: 0.0,
                },
                Point {
                    x: 1.0,
                    y: 1.0,
                    z: 0.5,
                },
            ],
        }),
        case(Log {
            stamp: Time {
                sec: 10,
                nanosec: 20,
            },
            level: Log::WARN,
            name: "motion_generator".into(),
            msg: "unknown action 'fly'".into(),
            file: "node.rs".into(),
            function: "on_command".into(),
            line: 321,
        }),
        case(Clock {
            clock: Time {
                sec: 100,
                nanosec: 5,
            },
        }),
        case(ActionCommand {
            header: header(4, ""),
            mode: ActionCommand::SWITCH,
            action: "drink".into(),
            seed: -1,
            length: 60,
            bone_scale: 1.1,
        }),
        case(MotionClipInfo {
            header: header(4, "pelvis"),
            clip_id: 7,
            action: "sit".into(),
            action_index: 6,
            seed: u64::MAX,
            length: 60,
            frame_rate: 20.0,
            model: "glmi_m".into(),
            skeleton: "humanact12".into(),
            joint_names: vec!["pelvis".into(), "left_hip".into()],
            is_transition: true,
        }),
        case(DeformedMesh {
            header: header(8, "body"),
            topology_id: 3,
            positions: vec![0.1, 0.2, 0.3, -1.0, 2.0, 1e-7],
            normals: vec![0.0, 0.0, 1.0, 1.0, 0.0, 0.0],
        }),
        case(AvatarTopology {
            header: header(8, "body"),
            topology_id: 3,
            vertex_count: 3,
            triangles: vec![0, 1, 2],
            uvs: vec![0.0, 0.0, 1.0, 0.0, 0.0, 1.0],
            colors: vec![color(); 3],
            texture: image(2, 2),
        }),
    ]
}

#[test]
fn every_type_round_trips_through_rosbags_byte_for_byte() {
    let cases = cases();
    let types: std::collections::BTreeSet<_> = cases.iter().map(|c| c.type_name).collect();
    // The parameter services' messages are defined here for their type hashes only: their CDR
    // is ros2-client's, which tests/zenoh_graph.rs checks against a real rmw_zenoh peer.
    let service_only = [
        "rcl_interfaces/msg/FloatingPointRange",
        "rcl_interfaces/msg/IntegerRange",
        "rcl_interfaces/msg/ListParametersResult",
        "rcl_interfaces/msg/Parameter",
        "rcl_interfaces/msg/ParameterDescriptor",
        "rcl_interfaces/msg/ParameterType",
        "rcl_interfaces/msg/ParameterValue",
        "rcl_interfaces/msg/SetParametersResult",
        "service_msgs/msg/ServiceEventInfo",
    ];
    let known: std::collections::BTreeSet<_> = a2v_msgs::msg_syntax::known_types()
        .filter(|t| !service_only.contains(t))
        .collect();
    assert_eq!(
        types, known,
        "every message type the crate defines needs a case here"
    );

    let python = std::env::var("A2V_PYTHON")
        .expect("A2V_PYTHON is unset: run scripts/setup.sh and source its env file");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/interop/rosbags_cdr.py"
    );
    let mut child = Command::new(python)
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start the rosbags checker");
    {
        let mut stdin = child.stdin.take().unwrap();
        for c in &cases {
            let line =
                serde_json::json!({"type": c.type_name, "value": c.value, "cdr": hex(&c.ours)});
            writeln!(stdin, "{line}").unwrap();
        }
    }
    let output = child.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "rosbags decoded some of our payloads differently (see stderr)"
    );
    let answers: Vec<serde_json::Value> = String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(answers.len(), cases.len());
    for (c, answer) in cases.iter().zip(&answers) {
        let theirs = unhex(answer["cdr"].as_str().unwrap());
        assert_eq!(
            hex(&theirs),
            hex(&c.ours),
            "{}: rosbags' CDR differs from ours",
            c.type_name
        );
        assert_eq!(
            (c.decode_theirs)(&theirs),
            Ok(true),
            "{}: rosbags' CDR decodes to another value",
            c.type_name
        );
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}
