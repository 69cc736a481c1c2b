//! Helpers shared by the whole-graph and interop tests.
#![allow(dead_code)]

pub mod bags;
pub mod gltf;
pub mod netns;
pub mod zenoh;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use a2v_graph::{Context, Discovery, Node, NodeArgs, Shutdown};
use a2v_msgs::builtin_interfaces::Time;
use a2v_msgs::geometry_msgs::{Quaternion, Transform, TransformStamped, Vector3};
use a2v_msgs::sensor_msgs::{Image, JointState};
use a2v_msgs::std_msgs::Header;
use a2v_msgs::tf2_msgs::TFMessage;

pub const A2V: &str = env!("CARGO_BIN_EXE_a2v");

/// Each test talks on its own DDS domain so tests running side by side never cross.
pub fn discovery(domain_id: u16) -> Discovery {
    Discovery::localhost(domain_id)
}

pub fn context(domain_id: u16) -> Context {
    a2v_graph::context(&discovery(domain_id)).expect("DDS context on loopback")
}

pub fn node(context: &Context, name: &str) -> Node {
    Node::new(context, name, &[], &NodeArgs::default(), Shutdown::new()).expect("test node")
}

pub fn python() -> String {
    std::env::var("A2V_PYTHON")
        .expect("A2V_PYTHON is unset: run scripts/setup.sh and source the env file it prints")
}

/// The native Fast DDS peer (tests/interop/fastdds_peer.cpp) that set-up builds.
pub fn fastdds_peer() -> String {
    std::env::var("A2V_FASTDDS_PEER")
        .expect("A2V_FASTDDS_PEER is unset: run scripts/setup.sh and source the env file it prints")
}

pub fn interop_script(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/interop")
        .join(name)
}

/// A Python interop script, on the given domain, with loopback-only Cyclone settings.
pub fn python_command(script: &str, domain_id: u16) -> Command {
    let mut cmd = Command::new(python());
    cmd.arg(interop_script(script))
        .env("ROS_DOMAIN_ID", domain_id.to_string());
    cmd
}

/// How a child failed, for an assertion's message: its exit status and the end of its stderr,
/// where the error is (the start is DDS start-up chatter, and CI shows a message's start only).
pub fn failure(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    let tail = lines[lines.len().saturating_sub(25)..].join("\n");
    format!("{}; the end of its stderr:\n{tail}", out.status)
}

/// The a2v binary, on the given domain, discovering on loopback only.
pub fn a2v(domain_id: u16) -> Command {
    let mut cmd = Command::new(A2V);
    cmd.env("ROS_DOMAIN_ID", domain_id.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST");
    cmd
}

/// A test's folder under the temporary directory, removed when the test passes (kept, for a
/// look, when it fails).
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

pub fn scratch_dir(tag: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!(
        "a2v-test-{tag}-{}-{}",
        std::process::id(),
        now_nanos()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

pub fn now_nanos() -> u128 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos()
}

pub fn wait_output(mut child: Child, limit: Duration) -> Output {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().unwrap();
            panic!(
                "child ran past {limit:?}:\nstdout: {}\nstderr: {}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

pub fn stamp(i: u32) -> Time {
    Time {
        sec: 1_700_000_000 + i as i32,
        nanosec: i * 1000 + 7,
    }
}

pub fn joint_state(i: u32) -> JointState {
    JointState {
        header: Header {
            stamp: stamp(i),
            frame_id: "pelvis".into(),
        },
        name: vec![
            "left_hip_x".into(),
            "left_hip_y".into(),
            "left_knee_x".into(),
        ],
        position: vec![0.1 * i as f64, -0.5, (i as f64).sin()],
        velocity: vec![],
        effort: vec![],
    }
}

pub fn tf(i: u32) -> TFMessage {
    TFMessage {
        transforms: vec![TransformStamped {
            header: Header {
                stamp: stamp(i),
                frame_id: "world".into(),
            },
            child_frame_id: "pelvis".into(),
            transform: Transform {
                translation: Vector3 {
                    x: 0.01 * i as f64,
                    y: 0.0,
                    z: 0.9,
                },
                rotation: Quaternion::IDENTITY,
            },
        }],
    }
}

/// A 512×512 rgb8 image whose every byte depends on the frame index.
pub fn image(i: u32, size: u32) -> Image {
    Image {
        header: Header {
            stamp: stamp(i),
            frame_id: "camera_front".into(),
        },
        height: size,
        width: size,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: size * 3,
        data: (0..size * size * 3)
            .map(|k| ((k / 3 + i * 31 + (k % 3) * 85) % 256) as u8)
            .collect(),
    }
}

/// Publishes `count` frames of joint states, /tf and `image_size`² images from our runtime once a
/// subscriber has matched each of the three topics, one frame every `period`.
pub async fn publish_frames(domain_id: u16, period: Duration, count: u32, image_size: u32) {
    use a2v_graph::qos;
    let context = context(domain_id);
    let mut node = node(&context, "talker");
    let js = node
        .publisher::<JointState>("/joint_states", qos::reliable())
        .unwrap();
    let tf_pub = node.publisher::<TFMessage>("tf", qos::reliable()).unwrap();
    let img = node
        .publisher::<Image>("/camera/front/image_raw", qos::reliable())
        .unwrap();
    let limit = Duration::from_secs(20);
    let matched = node.wait_for_subscribers(&js, 1, limit).await
        && node.wait_for_subscribers(&tf_pub, 1, limit).await
        && node.wait_for_subscribers(&img, 1, limit).await;
    assert!(matched, "a subscriber matches all three topics");
    tokio::time::sleep(Duration::from_millis(300)).await;
    for i in 0..count {
        js.async_publish(joint_state(i)).await.unwrap();
        tf_pub.async_publish(tf(i)).await.unwrap();
        img.async_publish(image(i, image_size)).await.unwrap();
        tokio::time::sleep(period).await;
    }
    // Let reliable retransmissions finish before the writers go away.
    tokio::time::sleep(Duration::from_millis(500)).await;
}

/// Starts a Cyclone subscriber (`cyclone_peer.py sub`, with `extra` arguments) and waits until
/// its readers exist.
pub fn cyclone_subscriber(
    domain: u16,
    topics: &[(&str, &str)],
    count: usize,
    extra: &[&str],
) -> (Child, BufReader<std::process::ChildStdout>) {
    let mut cmd = python_command("cyclone_peer.py", domain);
    cmd.arg("sub")
        .args(topics.iter().map(|(t, ty)| format!("{t}={ty}")))
        .args(["--count", &count.to_string(), "--timeout", "40"])
        .args(extra);
    let mut child = cmd.stdout(Stdio::piped()).spawn().unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    assert!(
        line.contains("ready"),
        "the Cyclone subscriber did not start: {line:?}"
    );
    (child, out)
}

/// Publishes `lines` (JSON lines, as tests/interop/cyclone_peer.py `pub` reads them) from a
/// Cyclone DDS peer on `domain`, and waits until every reader has acknowledged them.
pub fn cyclone_publish(domain_id: u16, lines: &str, limit: Duration) -> Output {
    let mut publisher = python_command("cyclone_peer.py", domain_id)
        .args(["pub", "--timeout", &limit.as_secs().to_string()])
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = publisher.stdin.take().unwrap();
    std::io::Write::write_all(&mut stdin, lines.as_bytes()).unwrap();
    drop(stdin);
    wait_output(publisher, limit + Duration::from_secs(30))
}

pub fn received(
    out: BufReader<std::process::ChildStdout>,
    mut child: Child,
) -> Vec<serde_json::Value> {
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(&l.unwrap()).unwrap())
        .collect();
    let status = child.wait().unwrap();
    assert!(
        status.success(),
        "the Cyclone subscriber missed samples ({} received)",
        lines.len()
    );
    lines
}

/// The child's exit status, or None if it is still running after `limit`.
pub fn wait_with_timeout(child: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let start = Instant::now();
    while start.elapsed() < limit {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(status);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    None
}

/// The next `count` messages of `subscription`, within 30 s.
pub async fn next_messages<M: a2v_msgs::Message>(
    subscription: &a2v_graph::Subscription<M>,
    count: usize,
) -> Vec<M> {
    use futures::StreamExt;
    let messages = subscription
        .async_stream()
        .take(count)
        .map(|r| r.expect("a readable message").0)
        .collect();
    tokio::time::timeout(Duration::from_secs(30), messages)
        .await
        .unwrap_or_else(|_| panic!("{count} messages within 30 s"))
}

/// Waits until the log file at `path` says `text`.
pub fn wait_for_log(path: &Path, text: &str, limit: Duration) {
    let start = Instant::now();
    while !std::fs::read_to_string(path)
        .unwrap_or_default()
        .contains(text)
    {
        assert!(
            start.elapsed() < limit,
            "{} did not say {text:?} within {limit:?}:\n{}",
            path.display(),
            std::fs::read_to_string(path).unwrap_or_default()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Sends SIGINT, as Ctrl-C does.
pub fn interrupt(child: &Child) {
    let pid = child.id().to_string();
    let sent = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(sent.success());
}
