//! Our runtime against eProsima Fast DDS, the DDS of rmw_fastrtps (ROS 2's default middleware),
//! through a native peer (tests/interop/fastdds_peer.cpp, built by scripts/setup.sh) with the
//! participant settings rmw_fastrtps uses on the loopback: message for message both ways, for
//! the standard types and the project's own, latched topics included.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::time::Duration;

use a2v_graph::qos;
use a2v_msgs::action2video_msgs::{ActionCommand, DeformedMesh, MotionClipInfo};
use a2v_msgs::sensor_msgs::{Image, JointState};
use a2v_msgs::std_msgs::Header;
use a2v_msgs::tf2_msgs::TFMessage;
use a2v_msgs::{from_cdr, to_cdr, Message};
use common::*;

fn peer(domain: u16) -> Command {
    let mut cmd = Command::new(fastdds_peer());
    cmd.env("ROS_DOMAIN_ID", domain.to_string());
    cmd
}

/// A Fast DDS subscriber that waits for `count` samples of each of `topics` (name, type, QoS
/// profile), started and with its readers made.
fn fastdds_subscriber(
    domain: u16,
    topics: &[(&str, &str, &str, usize)],
) -> (Child, BufReader<ChildStdout>) {
    let mut cmd = peer(domain);
    cmd.arg("sub");
    for (name, ros_type, profile, count) in topics {
        let dds_type = a2v_msgs::dds_type_name(ros_type).unwrap();
        cmd.arg(format!("{name}={dds_type}@{profile}={count}"));
    }
    cmd.args(["--timeout", "40"]);
    let mut child = cmd.stdout(Stdio::piped()).spawn().unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    assert_eq!(
        line.trim(),
        "ready",
        "the Fast DDS subscriber did not start"
    );
    (child, out)
}

/// Every sample the subscriber printed, as (topic, CDR payload), once it has exited.
fn payloads(out: BufReader<ChildStdout>, mut child: Child) -> Vec<(String, Vec<u8>)> {
    let samples: Vec<(String, Vec<u8>)> = out
        .lines()
        .map(|line| {
            let line = line.unwrap();
            let mut fields = line.split(' ');
            let topic = fields.next().unwrap().to_owned();
            let _received_ns = fields.next().unwrap();
            (topic, from_hex(fields.next().unwrap()))
        })
        .collect();
    let status = child.wait().unwrap();
    assert!(
        status.success(),
        "the Fast DDS subscriber missed samples ({} received)",
        samples.len()
    );
    samples
}

fn from_hex(hex: &str) -> Vec<u8> {
    (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
        .collect()
}

fn to_hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn decoded<M: Message>(samples: &[(String, Vec<u8>)], topic: &str) -> Vec<M> {
    samples
        .iter()
        .filter(|(t, _)| t == topic)
        .map(|(_, payload)| from_cdr(payload).unwrap_or_else(|e| panic!("{topic}: {e}")))
        .collect()
}

fn mesh(i: u32) -> DeformedMesh {
    let n = 13_380 * 3; // the bundled avatar's vertices
    DeformedMesh {
        header: Header {
            stamp: stamp(i),
            frame_id: "world".into(),
        },
        topology_id: 1,
        positions: (0..n)
            .map(|k| (k as f32 * 0.001 + i as f32).sin())
            .collect(),
        normals: (0..n)
            .map(|k| (k as f32 * 0.002 - i as f32).cos())
            .collect(),
    }
}

fn clip_info() -> MotionClipInfo {
    MotionClipInfo {
        header: Header {
            stamp: stamp(0),
            frame_id: "world".into(),
        },
        clip_id: 3,
        action: "walk".into(),
        action_index: 0,
        seed: 42,
        length: 60,
        frame_rate: 20.0,
        model: "bandai_namco/glmi_m".into(),
        skeleton: "humanact12".into(),
        joint_names: (0..24).map(|j| format!("joint_{j}")).collect(),
        is_transition: false,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fastdds_receives_every_type_we_publish_latched_ones_late() {
    let domain = 51;
    let n = 10u32;
    let context = context(domain);
    let mut node = node(&context, "talker");
    let info = node
        .publisher::<MotionClipInfo>("/clip_info", qos::latched())
        .unwrap();
    info.async_publish(clip_info()).await.unwrap();
    let js = node
        .publisher::<JointState>("/joint_states", qos::reliable())
        .unwrap();
    let tf = node.publisher::<TFMessage>("/tf", qos::reliable()).unwrap();
    let img = node
        .publisher::<Image>("/camera/front/image_raw", qos::reliable())
        .unwrap();
    let meshes = node
        .publisher::<DeformedMesh>("/avatar/mesh", qos::reliable())
        .unwrap();

    // The subscriber starts after the latched sample was written, as RViz joins a running graph.
    let (child, out) = fastdds_subscriber(
        domain,
        &[
            ("/clip_info", MotionClipInfo::TYPE_NAME, "latched", 1),
            (
                "/joint_states",
                JointState::TYPE_NAME,
                "reliable",
                n as usize,
            ),
            ("/tf", TFMessage::TYPE_NAME, "reliable", n as usize),
            (
                "/camera/front/image_raw",
                Image::TYPE_NAME,
                "reliable",
                n as usize,
            ),
            (
                "/avatar/mesh",
                DeformedMesh::TYPE_NAME,
                "reliable",
                n as usize,
            ),
        ],
    );
    let limit = Duration::from_secs(20);
    assert!(
        node.wait_for_subscribers(&js, 1, limit).await
            && node.wait_for_subscribers(&tf, 1, limit).await
            && node.wait_for_subscribers(&img, 1, limit).await
            && node.wait_for_subscribers(&meshes, 1, limit).await,
        "Fast DDS's readers match ours"
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    for i in 0..n {
        js.async_publish(joint_state(i)).await.unwrap();
        tf.async_publish(common::tf(i)).await.unwrap();
        img.async_publish(image(i, 512)).await.unwrap();
        meshes.async_publish(mesh(i)).await.unwrap();
        tokio::time::sleep(Duration::from_millis(33)).await;
    }
    let samples = tokio::task::spawn_blocking(move || payloads(out, child))
        .await
        .unwrap();
    let frames = || 0..n;
    assert_eq!(
        decoded::<MotionClipInfo>(&samples, "/clip_info"),
        vec![clip_info()]
    );
    assert_eq!(
        decoded::<JointState>(&samples, "/joint_states"),
        frames().map(joint_state).collect::<Vec<_>>()
    );
    assert_eq!(
        decoded::<TFMessage>(&samples, "/tf"),
        frames().map(common::tf).collect::<Vec<_>>()
    );
    assert!(
        decoded::<Image>(&samples, "/camera/front/image_raw")
            == frames().map(|i| image(i, 512)).collect::<Vec<_>>(),
        "the ten 512×512 images reach Fast DDS as sent"
    );
    assert!(
        decoded::<DeformedMesh>(&samples, "/avatar/mesh") == frames().map(mesh).collect::<Vec<_>>(),
        "the ten meshes reach Fast DDS as sent"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn we_receive_what_a_fastdds_publisher_sends() {
    let domain = 52;
    let context = context(domain);
    let mut node = node(&context, "listener");
    let js_sub = node
        .subscription::<JointState>("/joint_states", qos::reliable())
        .unwrap();
    let img_sub = node
        .subscription::<Image>("/camera/front/image_raw", qos::reliable())
        .unwrap();
    let command_sub = node
        .subscription::<ActionCommand>("/a2v/command", qos::reliable())
        .unwrap();
    let command = ActionCommand {
        header: Header {
            stamp: stamp(9),
            frame_id: String::new(),
        },
        mode: 1,
        action: "wave_right_hand".into(),
        seed: -3,
        length: 80,
        bone_scale: 1.1,
    };

    let mut publisher = peer(domain)
        .args(["pub", "--timeout", "30"])
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut stdin = publisher.stdin.take().unwrap();
        let mut send = |topic: &str, ros_type: &str, payload: Vec<u8>| {
            let dds_type = a2v_msgs::dds_type_name(ros_type).unwrap();
            writeln!(stdin, "{topic} {dds_type} reliable {}", to_hex(&payload)).unwrap();
        };
        for i in 0..5 {
            send(
                "/joint_states",
                JointState::TYPE_NAME,
                to_cdr(&joint_state(i)),
            );
        }
        send(
            "/camera/front/image_raw",
            Image::TYPE_NAME,
            to_cdr(&image(3, 512)),
        );
        send("/a2v/command", ActionCommand::TYPE_NAME, to_cdr(&command));
    }
    let got_js = next_messages(&js_sub, 5).await;
    let got_img = next_messages(&img_sub, 1).await.remove(0);
    let got_command = next_messages(&command_sub, 1).await.remove(0);
    assert_eq!(got_js, (0..5).map(joint_state).collect::<Vec<_>>());
    assert!(
        got_img == image(3, 512),
        "the 512×512 image from Fast DDS differs"
    );
    assert_eq!(got_command, command);
    assert!(
        publisher.wait().unwrap().success(),
        "Fast DDS saw every sample acknowledged"
    );
}
