//! Bags our recorder writes open in rosbags and in mcap + mcap-ros2-support, every message
//! equal to what was published; a recording cut off by SIGKILL stays readable after reindex.

mod common;

use std::time::Duration;

use a2v_graph::qos;
use a2v_msgs::Message;
use common::*;

const COUNT: u32 = 20;

fn read_with_peers(bag: &std::path::Path) -> Vec<serde_json::Value> {
    let out = std::process::Command::new(python())
        .arg(interop_script("read_bag.py"))
        .arg(bag)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "rosbags/mcap could not read the bag: {}",
        common::failure(&out)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn expected(topic: &str, i: u32) -> serde_json::Value {
    match topic {
        "/joint_states" => serde_json::to_value(joint_state(i)).unwrap(),
        "/tf" => serde_json::to_value(tf(i)).unwrap(),
        _ => serde_json::to_value(image(i, 64)).unwrap(),
    }
}

fn type_of(topic: &str) -> &'static str {
    match topic {
        "/joint_states" => a2v_msgs::sensor_msgs::JointState::TYPE_NAME,
        "/tf" => a2v_msgs::tf2_msgs::TFMessage::TYPE_NAME,
        _ => a2v_msgs::sensor_msgs::Image::TYPE_NAME,
    }
}

/// Every message read back is the i-th one published on its topic, in order, with no gaps.
fn assert_prefix_of_published(
    messages: &[serde_json::Value],
) -> std::collections::BTreeMap<String, u32> {
    let mut next = std::collections::BTreeMap::<String, u32>::new();
    for m in messages {
        let topic = m["topic"].as_str().unwrap().to_owned();
        let i = next.entry(topic.clone()).or_default();
        assert_eq!(m["type"], type_of(&topic));
        assert_eq!(
            m["value"],
            expected(&topic, *i),
            "{topic} message {i} differs from what was published"
        );
        *i += 1;
    }
    next
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn recorded_bag_opens_in_rosbags_and_mcap_with_every_message() {
    let domain = 31;
    let dir = scratch_dir("record");
    let bag = dir.join("bag");
    let recorder = a2v(domain)
        .args(["bag", "record", "-o"])
        .arg(&bag)
        .args([
            "/joint_states",
            "/tf",
            "/camera/front/image_raw",
            "--max-bag-size",
            "40000",
            "--compression",
            "lz4",
        ])
        .args(["--max-messages", &(3 * COUNT).to_string()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    publish_frames(domain, Duration::from_millis(10), COUNT, 64).await;
    let out = wait_output(recorder, Duration::from_secs(20));
    assert!(
        out.status.success(),
        "recorder failed: {}",
        common::failure(&out)
    );

    let meta = a2v_bag::metadata::BagMetadata::read(&bag).unwrap();
    assert_eq!(meta.message_count, 3 * COUNT as u64);
    assert!(
        meta.relative_file_paths.len() > 1,
        "--max-bag-size splits the bag: {:?}",
        meta.relative_file_paths
    );
    let messages = read_with_peers(&bag);
    let counts = assert_prefix_of_published(&messages);
    assert_eq!(
        counts.values().copied().collect::<Vec<_>>(),
        [COUNT; 3],
        "{counts:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn recording_killed_with_sigkill_reads_after_reindex() {
    let domain = 32;
    let dir = scratch_dir("sigkill");
    let bag = dir.join("bag");
    let mut recorder = a2v(domain)
        .args(["bag", "record", "-o"])
        .arg(&bag)
        // zstd here, lz4 above, none (the default) in the graph tests: each read by the peers.
        .args([
            "/joint_states",
            "/tf",
            "/camera/front/image_raw",
            "--compression",
            "zstd",
        ])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // About 3 s of traffic: the recorder flushes a complete chunk every second.
    publish_frames(domain, Duration::from_millis(20), 150, 64).await;
    recorder.kill().unwrap(); // SIGKILL: no chance to finish the file
    recorder.wait().unwrap();

    let out = std::process::Command::new(A2V)
        .args(["bag", "reindex"])
        .arg(&bag)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "reindex failed: {}",
        common::failure(&out)
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).contains("repaired bag_0.mcap"),
        "the killed file needed repair: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let messages = read_with_peers(&bag);
    let counts = assert_prefix_of_published(&messages);
    // Everything older than the last flush survives: at least two of the three seconds.
    assert!(
        counts.values().all(|&n| n >= 60),
        "too little survived the kill: {counts:?}"
    );
    let meta = a2v_bag::metadata::BagMetadata::read(&bag).unwrap();
    assert_eq!(meta.message_count as usize, messages.len());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn latched_topics_published_before_recording_are_recorded() {
    let domain = 33;
    let context = context(domain);
    let mut node = node(&context, "describer");
    let description = a2v_msgs::std_msgs::String {
        data: "<robot name=\"humanact12\"/>".into(),
    };
    let latched = node
        .publisher::<a2v_msgs::std_msgs::String>("/robot_description", qos::latched())
        .unwrap();
    latched.async_publish(description.clone()).await.unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;

    let scratch = scratch_dir("latched");
    let bag = scratch.join("bag");
    let recorder = a2v(domain)
        .args(["bag", "record", "-o"])
        .arg(&bag)
        .args([
            "/robot_description",
            "--max-messages",
            "1",
            "--duration",
            "15",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let out = tokio::task::spawn_blocking(move || wait_output(recorder, Duration::from_secs(20)))
        .await
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("reliable, transient local"),
        "the recorder matches the latched QoS"
    );
    let messages = read_with_peers(&bag);
    assert_eq!(
        messages.len(),
        1,
        "the late-joining recorder gets the latched message"
    );
    assert_eq!(
        messages[0]["value"],
        serde_json::to_value(&description).unwrap()
    );
    let meta = a2v_bag::metadata::BagMetadata::read(&bag).unwrap();
    assert_eq!(
        meta.topics_with_message_count[0]
            .topic_metadata
            .offered_qos_profiles[0]
            .durability,
        "transient_local"
    );
    drop(latched);
}
