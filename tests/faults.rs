//! Faults a running graph meets: a node process killed outright, and a lossy, slow network
//! between hosts. What was recorded before stays, the stream comes back, and the bag shows the
//! gap with every stamp in order and none twice.

mod common;

use std::fs::File;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::bags::*;
use common::netns;
use common::*;

/// The graph in real time at 10 Hz, each node a process of its own that is respawned.
fn respawning_graph(bag: &std::path::Path) -> String {
    let respawn = "respawn: true\n    respawn_delay: 0.2";
    format!(
        "launch:
- node:
    pkg: a2v
    exec: motion_generator
    {respawn}
    param:
    - {{name: rate, value: 10.0}}
    - {{name: length, value: 1000}}
- node:
    pkg: a2v
    exec: avatar
    {respawn}
    param:
    - {{name: avatar, value: template}}
    - {{name: resolution, value: 5pc}}
    - {{name: marker_rate, value: 0.0}}
- node:
    pkg: a2v
    exec: renderer
    {respawn}
    param:
    - {{name: size, value: 32}}
    - {{name: shadows, value: false}}
    - {{name: threads, value: 1}}
- node:
    pkg: a2v
    exec: recorder
    param:
    - {{name: output, value: {}}}
    - {{name: topics, value: [/joint_states, /avatar/mesh, /camera/front/image_raw, /robot_description, /avatar/topology]}}
",
        bag.display()
    )
}

/// The launched process running `a2v run EXEC`.
fn node_process(launcher: u32, exec: &str) -> u32 {
    let processes = a2v_graph::launcher::launched_processes(launcher);
    let found = processes.iter().find(|(e, _)| e == exec);
    found
        .unwrap_or_else(|| panic!("no {exec} under the launcher: {processes:?}"))
        .1
}

fn seconds_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .unwrap()
        .as_secs_f64()
}

fn stamp_seconds(m: &serde_json::Value) -> f64 {
    let (sec, nanosec) = stamp_of(m);
    sec as f64 + nanosec as f64 * 1e-9
}

/// Stamps of a topic's messages, in the order recorded: each later than the one before.
fn stamps_in_order(recorded: &[serde_json::Value], topic: &str) -> Vec<f64> {
    let stamps: Vec<f64> = values_on(recorded, topic)
        .iter()
        .map(stamp_seconds)
        .collect();
    assert!(stamps.len() > 20, "{topic}: {} messages", stamps.len());
    for pair in stamps.windows(2) {
        assert!(
            pair[1] > pair[0],
            "{topic}: stamp {} recorded after {}: repeated or out of order",
            pair[1],
            pair[0]
        );
    }
    stamps
}

/// The stream of `topic` stopped when its node was killed at `killed` and was back within 2 s.
fn resumed_within_2_s(stamps: &[f64], killed: f64, topic: &str) {
    let before = stamps.iter().rev().find(|&&s| s < killed);
    let after = stamps.iter().find(|&&s| s > killed);
    let (Some(before), Some(after)) = (before, after) else {
        panic!("{topic}: no messages around the kill at {killed}: {stamps:?}");
    };
    assert!(
        after - before > 0.15,
        "{topic}: no gap at the kill ({before} then {after}); was the node killed?"
    );
    assert!(
        after - killed < 2.0,
        "{topic}: back {:.2} s after the kill",
        after - killed
    );
    println!("{topic}: back {:.2} s after the kill", after - killed);
}

#[test]
fn killed_nodes_are_respawned_and_the_streams_resume_within_2_s() {
    let dir = scratch_dir("respawn");
    let bag = dir.join("bag");
    let launch_file = dir.join("respawn.launch.yaml");
    std::fs::write(&launch_file, respawning_graph(&bag)).unwrap();
    let log = dir.join("launch.log");
    let launcher = a2v(60)
        .args(["--threads", "1", "launch", "--processes"])
        .arg(&launch_file)
        .stdout(File::create(dir.join("launch.out")).unwrap())
        .stderr(File::create(&log).unwrap())
        .spawn()
        .unwrap();
    wait_for_log(&log, "retargeting from robot", Duration::from_secs(120));
    std::thread::sleep(Duration::from_secs(3));
    // Each node in turn: the avatar must pick up the latched URDF again, the renderer the
    // latched topology, and the generator starts its clips afresh.
    let mut kills = Vec::new();
    for exec in ["avatar", "renderer", "motion_generator"] {
        let pid = node_process(launcher.id(), exec);
        kills.push((exec, seconds_now()));
        let killed = std::process::Command::new("kill")
            .args(["-KILL", &pid.to_string()])
            .status()
            .unwrap();
        assert!(killed.success());
        let respawned = Instant::now();
        wait_for_log(
            &log,
            &format!("{exec} exited (signal: 9 (SIGKILL)); respawning"),
            Duration::from_secs(5),
        );
        std::thread::sleep(Duration::from_secs(4).saturating_sub(respawned.elapsed()));
    }
    interrupt(&launcher);
    let out = wait_output(launcher, Duration::from_secs(30));
    let logged = std::fs::read_to_string(&log).unwrap();
    assert!(out.status.success(), "launcher: {}\n{logged}", out.status);

    let recorded = read_with_peers(&bag);
    let joints = stamps_in_order(&recorded, "/joint_states");
    let meshes = stamps_in_order(&recorded, "/avatar/mesh");
    let images = stamps_in_order(&recorded, "/camera/front/image_raw");
    let [(_, avatar), (_, renderer), (_, generator)] = kills[..] else {
        unreachable!()
    };
    resumed_within_2_s(&meshes, avatar, "/avatar/mesh (avatar killed)");
    resumed_within_2_s(
        &images,
        renderer,
        "/camera/front/image_raw (renderer killed)",
    );
    resumed_within_2_s(&joints, generator, "/joint_states (generator killed)");
    resumed_within_2_s(&meshes, generator, "/avatar/mesh (generator killed)");
    // The generator's stream went on through the avatar's and the renderer's deaths.
    let gaps: Vec<&[f64]> = joints
        .windows(2)
        .filter(|p| p[1] < generator && p[1] - p[0] > 0.15)
        .collect();
    assert!(
        gaps.is_empty(),
        "joint states missing before the generator was killed: {gaps:?} (kills: {kills:?})"
    );
    // The restarted avatar and generator published their latched topics anew.
    assert_eq!(values_on(&recorded, "/avatar/topology").len(), 2);
    assert_eq!(values_on(&recorded, "/robot_description").len(), 2);
}

/// A small file system of its own (a tmpfs), unmounted when dropped. Mounting takes root, as
/// CI has.
struct SmallDisk(std::path::PathBuf);

impl SmallDisk {
    fn mount(at: std::path::PathBuf, size: &str) -> SmallDisk {
        std::fs::create_dir_all(&at).unwrap();
        let out = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(&at)
            .output()
            .unwrap();
        assert!(out.status.success(), "mount a tmpfs: {}", failure(&out));
        SmallDisk(at)
    }
}

impl Drop for SmallDisk {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
    }
}

#[test]
fn a_recorder_whose_disk_fills_up_stops_with_the_bag_closed() {
    let dir = scratch_dir("disk-full");
    let disk = SmallDisk::mount(dir.join("disk"), "16m");
    let bag = disk.0.join("bag");
    let mut recorder = a2v(61)
        .args(["run", "recorder", "--ros-args", "-p"])
        .arg(format!("output:={}", bag.display()))
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The demo's bag (7.6 MiB of images and meshes) until the recorder has had enough.
    let start = Instant::now();
    while recorder.try_wait().unwrap().is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the recorder never stopped"
        );
        let played = a2v(61)
            .args(["bag", "play", "--wait-for-subscribers", "10"])
            .arg(repo("bags/demo_walk"))
            .output()
            .unwrap();
        assert!(played.status.success(), "play: {}", failure(&played));
    }
    let out = recorder.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "the recorder went on past a full disk"
    );
    let error = stderr
        .lines()
        .find(|l| l.starts_with("error: "))
        .unwrap_or_else(|| panic!("no error line: {stderr}"));
    assert!(error.contains("MiB free, less than"), "{error}");
    let kept: usize = error
        .split("the ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no count of messages kept in {error:?}"));
    // rosbags and mcap read every message the recorder says it kept, the images among them.
    let recorded = read_with_peers(&bag);
    assert_eq!(recorded.len(), kept);
    assert!(!values_on(&recorded, "/camera/front/image_raw").is_empty());
    let info = a2v(61).args(["bag", "info"]).arg(&bag).output().unwrap();
    assert!(info.status.success() && !String::from_utf8_lossy(&info.stderr).contains("warning"));
}

/// Two hosts over a wire that loses 5 % of the packets and delays the rest by 20 ms: the
/// generator and the recorder on one, the avatar and a best-effort Cyclone DDS subscriber on
/// the other. Joint states and the latched URDF go over it one way, the avatar's meshes (each
/// about a hundred fragments) the other: the bag has every one, and the best-effort subscriber
/// loses some without the stream stalling.
#[test]
fn over_a_lossy_slow_wire_reliable_topics_lose_nothing_and_best_effort_ones_go_on() {
    const FRAMES: usize = 60;
    let (hosts, wire) = netns::Hosts::lossy_pair(0.05, Duration::from_millis(20));
    let dir = scratch_dir("lossy");
    let bag = dir.join("bag");
    let discovery = |i: usize| {
        vec![
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST".to_owned()),
            ("ROS_STATIC_PEERS", hosts.peers_of(i)),
        ]
    };
    let spawn = |host: usize, node: &str, params: &[String]| {
        let mut cmd = hosts.a2v(host, &discovery(host));
        cmd.args(["run", node, "--ros-args"]);
        for p in params {
            cmd.args(["-p", p]);
        }
        cmd.stdout(File::create(dir.join(format!("{node}.out"))).unwrap())
            .stderr(File::create(dir.join(format!("{node}.log"))).unwrap())
            .spawn()
            .unwrap()
    };
    let limit = Duration::from_secs(120);
    let topics = "[/joint_states, /avatar/mesh, /robot_description]";
    let recorder = spawn(
        0,
        "recorder",
        &[
            format!("output:={}", bag.display()),
            format!("topics:={topics}"),
        ],
    );
    let avatar = spawn(
        1,
        "avatar",
        &["avatar:=template".into(), "marker_rate:=0.0".into()],
    );
    wait_for_log(&dir.join("recorder.log"), "recording to", limit);
    wait_for_log(
        &dir.join("avatar.log"),
        "waiting for robot_description",
        limit,
    );
    let mut best_effort = hosts.exec(1, &python());
    best_effort
        .arg(interop_script("cyclone_peer.py"))
        .args([
            "sub",
            "/joint_states=sensor_msgs/msg/JointState@best_effort",
        ])
        .args(["--count", "1", "--timeout", "1", "--seconds", "600"])
        .env("ROS_DOMAIN_ID", "70")
        .env("A2V_CYCLONE_ADDRESS", &hosts.hosts[1].1)
        .env("A2V_CYCLONE_PEER", &hosts.hosts[0].1)
        .stdout(File::create(dir.join("best_effort.out")).unwrap());
    let mut best_effort = best_effort.spawn().unwrap();
    // The stream starts once the avatar, the recorder and the Cyclone subscriber are matched.
    let generator = spawn(
        0,
        "motion_generator",
        &[
            format!("length:={FRAMES}"),
            "loop:=false".into(),
            "wait_matching_subscriptions:=3".into(),
            "linger:=3.0".into(),
        ],
    );
    let ended = wait_output(generator, limit);
    let log = |node: &str| std::fs::read_to_string(dir.join(format!("{node}.log"))).unwrap();
    assert!(
        ended.status.success(),
        "generator: {}",
        log("motion_generator")
    );
    for node in [&avatar, &recorder, &best_effort] {
        interrupt(node);
    }
    for (mut node, name) in [(avatar, "avatar"), (recorder, "recorder")] {
        let status = wait_with_timeout(&mut node, Duration::from_secs(30));
        assert!(status.is_some_and(|s| s.success()), "{name}: {}", log(name));
    }
    let _ = best_effort.wait();
    let heard: Vec<serde_json::Value> = std::fs::read_to_string(dir.join("best_effort.out"))
        .unwrap()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|l| l["topic"] == "/joint_states")
        .collect();
    let [there, back] = wire.stop();
    assert!(
        there[1] > 0 && back[1] > 0,
        "the wire dropped nothing (passed, dropped: {there:?} there, {back:?} back)"
    );

    let recorded = read_with_peers(&bag);
    let joints: Vec<(i64, i64)> = values_on(&recorded, "/joint_states")
        .iter()
        .map(stamp_of)
        .collect();
    assert_eq!(joints.len(), FRAMES, "joint states recorded");
    let meshes: Vec<(i64, i64)> = values_on(&recorded, "/avatar/mesh")
        .iter()
        .map(stamp_of)
        .collect();
    assert_eq!(
        meshes, joints,
        "a mesh per joint state, in order, over the wire and back"
    );
    assert_eq!(values_on(&recorded, "/robot_description").len(), 1);
    // How late the meshes came back, stamp to the recorder's receipt (one clock, one host).
    let mut late: Vec<f64> = recorded
        .iter()
        .filter(|m| m["topic"] == "/avatar/mesh")
        .map(|m| m["log_time"].as_f64().unwrap() * 1e-9 - stamp_seconds(&m["value"]))
        .collect();
    late.sort_by(f64::total_cmp);
    println!(
        "wire: {there:?} passed/dropped there, {back:?} back; meshes back after {:.3} s (median), {:.3} s (most)",
        late[late.len() / 2],
        late[late.len() - 1]
    );
    // Best effort: some lost, none repeated or reordered, and the end of the stream heard.
    let heard: Vec<(i64, i64)> = heard.iter().map(|l| stamp_of(&l["value"])).collect();
    let frames: Vec<Option<usize>> = heard
        .iter()
        .map(|s| joints.iter().position(|j| j == s))
        .collect();
    assert!(
        heard.len() >= FRAMES / 4,
        "best effort heard {} of {FRAMES}: {frames:?}",
        heard.len()
    );
    assert!(
        heard.windows(2).all(|p| p[0] < p[1]),
        "best effort: {heard:?}"
    );
    let last = joints.iter().position(|s| s == heard.last().unwrap());
    assert!(
        last.is_some_and(|i| i >= FRAMES - 5),
        "best effort stalled: its last sample is frame {last:?} of {FRAMES}"
    );
    println!("best effort heard {} of {FRAMES}: {frames:?}", heard.len());
}
