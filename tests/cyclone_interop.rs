//! Our runtime against Eclipse Cyclone DDS (the DDS of rmw_cyclonedds), with ROS 2 type names
//! and loopback discovery: Cyclone receives what we publish, we receive what Cyclone publishes,
//! a bag written by rosbags plays through `a2v bag play` to a Cyclone subscriber, and the DDS
//! library's own logs reach /rosout.

mod common;

use std::io::Write;
use std::process::Stdio;
use std::time::Duration;

use a2v_graph::qos;
use a2v_msgs::sensor_msgs::{Image, JointState};
use a2v_msgs::tf2_msgs::TFMessage;
use a2v_msgs::Message;
use common::*;
use sha2::{Digest, Sha256};

fn image_as_cyclone_reports(image: &Image) -> serde_json::Value {
    let mut v = serde_json::to_value(image).unwrap();
    v["data"] = serde_json::json!({"data_sha256": format!("{:x}", Sha256::digest(&image.data)), "len": image.data.len()});
    v
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cyclone_receives_joint_states_tf_and_images_we_publish() {
    let domain = 41;
    let n = 10;
    let (child, out) = cyclone_subscriber(
        domain,
        &[
            ("/joint_states", JointState::TYPE_NAME),
            ("/tf", TFMessage::TYPE_NAME),
            ("/camera/front/image_raw", Image::TYPE_NAME),
        ],
        n,
        &[],
    );
    publish_frames(domain, Duration::from_millis(33), n as u32, 512).await;
    let lines = tokio::task::spawn_blocking(move || received(out, child))
        .await
        .unwrap();
    let on = |topic: &str| {
        lines
            .iter()
            .filter(|l| l["topic"] == topic)
            .map(|l| l["value"].clone())
            .collect::<Vec<_>>()
    };
    let expected_js: Vec<_> = (0..n as u32)
        .map(|i| serde_json::to_value(joint_state(i)).unwrap())
        .collect();
    let expected_tf: Vec<_> = (0..n as u32)
        .map(|i| serde_json::to_value(tf(i)).unwrap())
        .collect();
    let expected_img: Vec<_> = (0..n as u32)
        .map(|i| image_as_cyclone_reports(&image(i, 512)))
        .collect();
    assert_eq!(on("/joint_states"), expected_js);
    assert_eq!(on("/tf"), expected_tf);
    assert_eq!(on("/camera/front/image_raw"), expected_img);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn we_receive_what_a_cyclone_publisher_sends() {
    let domain = 42;
    let context = context(domain);
    let mut node = node(&context, "listener");
    let js_sub = node
        .subscription::<JointState>("/joint_states", qos::reliable())
        .unwrap();
    let img_sub = node
        .subscription::<Image>("/camera/front/image_raw", qos::reliable())
        .unwrap();

    let mut publisher = python_command("cyclone_peer.py", domain)
        .args(["pub", "--timeout", "30"])
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut stdin = publisher.stdin.take().unwrap();
        for i in 0..5 {
            writeln!(stdin, "{}", serde_json::json!({"topic": "/joint_states", "type": JointState::TYPE_NAME, "value": joint_state(i)})).unwrap();
        }
        writeln!(stdin, "{}", serde_json::json!({"topic": "/camera/front/image_raw", "type": Image::TYPE_NAME, "value": image(3, 512)})).unwrap();
    }
    let got_js = next_messages(&js_sub, 5).await;
    let got_img = next_messages(&img_sub, 1).await.remove(0);
    assert_eq!(got_js, (0..5).map(joint_state).collect::<Vec<_>>());
    assert!(
        got_img == image(3, 512),
        "the 512×512 image from Cyclone differs"
    );
    assert!(publisher.wait().unwrap().success());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bag_written_by_rosbags_plays_to_a_cyclone_subscriber() {
    let domain = 43;
    let dir = scratch_dir("play");
    let bag = dir.join("rosbags_bag");
    let n = 12u32;
    let mut writer = std::process::Command::new(python())
        .arg(interop_script("write_bag.py"))
        .arg(&bag)
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut stdin = writer.stdin.take().unwrap();
        for i in 0..n {
            let t = 1_000_000_000u64 + i as u64 * 50_000_000; // 20 Hz
            writeln!(stdin, "{}", serde_json::json!({"topic": "/joint_states", "type": JointState::TYPE_NAME, "log_time": t, "value": joint_state(i)})).unwrap();
            writeln!(stdin, "{}", serde_json::json!({"topic": "/tf", "type": TFMessage::TYPE_NAME, "log_time": t + 1, "value": tf(i)})).unwrap();
        }
    }
    assert!(
        writer.wait().unwrap().success(),
        "rosbags could not write the bag"
    );

    let (child, out) = cyclone_subscriber(
        domain,
        &[
            ("/joint_states", JointState::TYPE_NAME),
            ("/tf", TFMessage::TYPE_NAME),
        ],
        n as usize,
        &[],
    );
    let start = std::time::Instant::now();
    let player = a2v(domain)
        .args(["bag", "play"])
        .arg(&bag)
        .args([
            "--rate",
            "2",
            "--wait-for-subscribers",
            "10",
            "--delay",
            "0.5",
        ])
        .output()
        .unwrap();
    let elapsed = start.elapsed();
    assert!(
        player.status.success(),
        "bag play failed: {}",
        common::failure(&player)
    );
    let lines = tokio::task::spawn_blocking(move || received(out, child))
        .await
        .unwrap();
    let js: Vec<_> = lines
        .iter()
        .filter(|l| l["topic"] == "/joint_states")
        .map(|l| l["value"].clone())
        .collect();
    assert_eq!(
        js,
        (0..n)
            .map(|i| serde_json::to_value(joint_state(i)).unwrap())
            .collect::<Vec<_>>()
    );
    assert_eq!(
        lines.iter().filter(|l| l["topic"] == "/tf").count(),
        n as usize
    );
    // 11 intervals of 50 ms at rate 2 take 275 ms of playback after the 0.5 s delay.
    assert!(
        elapsed >= Duration::from_millis(500 + 275),
        "played faster than the bag's timing allows: {elapsed:?}"
    );
}

#[test]
fn the_libraries_logs_reach_rosout_under_their_own_names() {
    // RustDDS logs its discovery at debug level once the node exists; Cyclone hears those
    // records on /rosout beside the node's own, each under its logger's name.
    let domain = 44;
    let (sub, out) = cyclone_subscriber(
        domain,
        &[("/rosout", "rcl_interfaces/msg/Log")],
        0,
        &["--seconds", "8"],
    );
    let dir = scratch_dir("library-logs");
    let mut node = a2v(domain)
        .args([
            "run",
            "recorder",
            "--ros-args",
            "--log-level",
            "debug",
            "-p",
        ])
        .arg(format!("output:={}", dir.join("bag").display()))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_secs(5));
    let _ = std::process::Command::new("kill")
        .args(["-INT", &node.id().to_string()])
        .status();
    let stderr = std::io::read_to_string(node.stderr.take().unwrap()).unwrap();
    node.wait().unwrap();
    let names: std::collections::BTreeSet<String> = received(out, sub)
        .iter()
        .filter_map(|l| l["value"]["name"].as_str().map(str::to_owned))
        .collect();
    assert!(names.contains("recorder"), "{names:?}");
    assert!(names.iter().any(|n| n.starts_with("rustdds.")), "{names:?}");
    assert!(stderr.contains("] [rustdds."), "{stderr}");
}
