//! Faults a running graph meets: a node process killed outright, and a lossy, slow network
//! between hosts. What was recorded before stays, the stream comes back, and the bag shows the
//! gap with every stamp in order and none twice.

mod common;

use std::fs::File;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::bags::*;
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

/// The launched process running `a2v run EXEC`, a child of the launcher's.
fn node_process(launcher: u32, exec: &str) -> u32 {
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let stat = std::fs::read_to_string(entry.path().join("stat")).unwrap_or_default();
        // The parent's pid is the second field after the command's name in parentheses.
        let parent = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|p| p.parse::<u32>().ok());
        let cmdline = std::fs::read(entry.path().join("cmdline")).unwrap_or_default();
        let args: Vec<&[u8]> = cmdline.split(|&b| b == 0).collect();
        if parent == Some(launcher) && args.get(1..3) == Some(&[b"run", exec.as_bytes()][..]) {
            return pid;
        }
    }
    panic!("no process of {exec} under the launcher {launcher}");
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
