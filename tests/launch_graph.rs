//! Whole-graph tests of the launcher: the replay launch file plays the sample bag through the
//! player and records it, in one process and as one process per node; the demo graph records
//! every action's generator; SIGINT shuts the graph down cleanly, leaving a finished bag.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::*;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(path)
}

fn read_with_peers(bag: &Path) -> Vec<serde_json::Value> {
    let out = std::process::Command::new(python()).arg(interop_script("read_bag.py")).arg(bag).output().unwrap();
    assert!(out.status.success(), "rosbags/mcap could not read {}: {}", bag.display(), String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

fn values_on(messages: &[serde_json::Value], topic: &str) -> Vec<serde_json::Value> {
    messages.iter().filter(|m| m["topic"] == topic).map(|m| m["value"].clone()).collect()
}

fn replay_records_the_sample_bag(domain: u16, extra: &[&str]) {
    let out_bag = scratch_dir("launch").join("demo_bag");
    let run = a2v(domain)
        .arg("launch")
        .args(extra)
        .arg(repo("launch_configs/replay.launch.yaml"))
        .arg(format!("bag:={}", repo("bags/sample_walk").display()))
        .arg(format!("output:={}", out_bag.display()))
        .output()
        .unwrap();
    assert!(run.status.success(), "launch failed: {}", String::from_utf8_lossy(&run.stderr));
    let sample = read_with_peers(&repo("bags/sample_walk"));
    let recorded = read_with_peers(&out_bag);
    for topic in ["/joint_states", "/tf"] {
        let expected = values_on(&sample, topic);
        let got = values_on(&recorded, topic);
        assert_eq!(expected.len(), 60);
        let missing: Vec<usize> = (0..expected.len()).filter(|i| !got.contains(&expected[*i])).collect();
        assert_eq!(got.len(), expected.len(), "{topic}: recorded {} of the {} messages played; missing {missing:?}", got.len(), expected.len());
        assert!(got == expected, "{topic} recorded differs from the bag played");
    }
    assert!(recorded.iter().any(|m| m["topic"] == "/rosout"), "the nodes' logs reach /rosout");
}

#[test]
fn replay_graph_in_one_process_records_what_it_plays() {
    replay_records_the_sample_bag(51, &[]);
}

#[test]
fn replay_graph_as_processes_records_what_it_plays() {
    replay_records_the_sample_bag(52, &["--processes"]);
}

#[test]
fn demo_graph_records_a_stream_of_every_action() {
    let out_bag = scratch_dir("demo").join("demo_bag");
    let run = a2v(56)
        .args(["--threads", "1", "launch"])
        .arg(repo("launch_configs/demo.launch.yaml"))
        .args([format!("output:={}", out_bag.display()), "duration:=5.0".into()])
        .output()
        .unwrap();
    assert!(run.status.success(), "launch failed: {}", String::from_utf8_lossy(&run.stderr));
    let recorded = read_with_peers(&out_bag);
    for action in ["warm_up", "walk", "run", "jump", "drink", "lift_dumbbell", "sit", "eat", "turn_steering_wheel", "phone", "boxing", "throw"] {
        let joints = values_on(&recorded, &format!("/{action}/joint_states"));
        assert!(joints.len() >= 40, "/{action}/joint_states: {} messages in 5 s at 20 Hz", joints.len());
        let clips = values_on(&recorded, &format!("/{action}/clip_info"));
        assert!(clips.first().is_some_and(|c| c["action"] == action), "/{action}/clip_info announces its action: {clips:?}");
        assert_eq!(values_on(&recorded, &format!("/{action}/robot_description")).len(), 1, "/{action}: one URDF");
    }
    let tf = values_on(&recorded, "/tf");
    let frames: std::collections::BTreeSet<&str> = tf.iter().flat_map(|m| m["transforms"].as_array().unwrap()).map(|t| t["child_frame_id"].as_str().unwrap()).collect();
    assert!(frames.contains("walk/base_link") && frames.contains("throw/left_knee_x_link"), "tf frames are prefixed per action");
}

#[test]
fn nodes_in_one_process_hear_each_other() {
    // The avatar hears the generator it shares a process with (each node has a participant of
    // its own), and the recorder hears them both.
    let out_bag = scratch_dir("avatar").join("avatar_bag");
    let run = a2v(57)
        .args(["--threads", "1", "launch"])
        .arg(repo("launch_configs/avatar.launch.yaml"))
        .args([format!("output:={}", out_bag.display()), "duration:=4.0".into(), "avatar:=template".into(), "resolution:=3pc".into()])
        .output()
        .unwrap();
    assert!(run.status.success(), "launch failed: {}", String::from_utf8_lossy(&run.stderr));
    let recorded = read_with_peers(&out_bag);
    let topology = values_on(&recorded, "/avatar/topology");
    assert_eq!(topology.len(), 1, "one latched topology");
    let vertices = topology[0]["vertex_count"].as_u64().unwrap() as usize;
    let meshes = values_on(&recorded, "/avatar/mesh");
    assert!(meshes.len() >= 30, "/avatar/mesh: {} messages in 4 s at 20 Hz", meshes.len());
    let joint_stamps: Vec<serde_json::Value> = values_on(&recorded, "/joint_states").iter().map(|j| j["header"]["stamp"].clone()).collect();
    for m in &meshes {
        assert_eq!(m["positions"].as_array().unwrap().len(), 3 * vertices);
        assert!(joint_stamps.contains(&m["header"]["stamp"]), "a mesh stamped like no joint state");
    }
}

#[test]
fn sigint_closes_the_bag_cleanly() {
    let domain = 53;
    let out_bag = scratch_dir("sigint").join("bag");
    let child = a2v(domain)
        .args(["run", "recorder", "--ros-args", "-p"])
        .arg(format!("output:={}", out_bag.display()))
        .args(["-p", "topics:=[/joint_states]"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let player = a2v(domain).args(["bag", "play"]).arg(repo("bags/sample_walk")).args(["--wait-for-subscribers", "10", "--delay", "0.3", "--topics", "/joint_states"]).output().unwrap();
    assert!(player.status.success());
    std::thread::sleep(Duration::from_millis(300));
    let pid = child.id().to_string();
    assert!(std::process::Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
    let out = wait_output(child, Duration::from_secs(10));
    assert!(out.status.success(), "the recorder did not exit cleanly on SIGINT: {}", String::from_utf8_lossy(&out.stderr));
    let scan = a2v_recorder::reader::scan_file(&out_bag.join("bag_0.mcap")).unwrap();
    assert!(scan.has_summary && scan.truncated.is_none(), "SIGINT must leave a finished file (summary and footer)");
    assert_eq!(read_with_peers(&out_bag).len(), 60);
}

#[test]
fn unknown_parameters_are_refused_with_the_known_ones() {
    let out = a2v(54).args(["run", "recorder", "--ros-args", "-p", "outptu:=x"]).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no parameter 'outptu'") && err.contains("output"), "{err}");
    let out = a2v(54).args(["run", "player", "--ros-args", "-p", "rate:=fast"]).output().unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("expects double, got string \"fast\""));
}

#[test]
fn sigint_to_the_launcher_reaches_every_node_process() {
    let domain = 55;
    let dir = scratch_dir("launch-sigint");
    let out_bag = dir.join("bag");
    let launch_file = dir.join("record.launch.yaml");
    std::fs::write(
        &launch_file,
        format!(
            "launch:\n- node:\n    pkg: a2v\n    exec: recorder\n    param:\n    - {{name: output, value: {}}}\n    - {{name: topics, value: [/joint_states]}}\n",
            out_bag.display()
        ),
    )
    .unwrap();
    let launcher = a2v(domain).args(["launch", "--processes"]).arg(&launch_file).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let player = a2v(domain).args(["bag", "play"]).arg(repo("bags/sample_walk")).args(["--wait-for-subscribers", "10", "--delay", "0.3", "--topics", "/joint_states"]).output().unwrap();
    assert!(player.status.success());
    std::thread::sleep(Duration::from_millis(300));
    assert!(std::process::Command::new("kill").args(["-INT", &launcher.id().to_string()]).status().unwrap().success());
    let out = wait_output(launcher, Duration::from_secs(10));
    assert!(out.status.success(), "launcher: {}", String::from_utf8_lossy(&out.stderr));
    let scan = a2v_recorder::reader::scan_file(&out_bag.join("bag_0.mcap")).unwrap();
    assert!(scan.has_summary, "the recorder process finished its bag on the forwarded SIGINT");
    assert_eq!(scan.messages.len(), 60);
}
