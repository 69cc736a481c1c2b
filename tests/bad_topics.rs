//! Bad messages on the graph's topics from a real peer, a Cyclone DDS publisher
//! (tests/interop/cyclone_peer.py): the node drops each, says why once per kind (throttled, as
//! RCLCPP_WARN_THROTTLE), and goes on with the rest.

mod common;

use std::fs::File;
use std::time::Duration;

use a2v_kinematics::{urdf, Skeleton};
use common::bags::*;
use common::*;
use serde_json::{json, Value};

/// Stand for NaN and infinity in the JSON lines, which serde_json cannot write and Python's
/// json reads.
const NAN: &str = "__NaN__";
const INFINITY: &str = "__Infinity__";

fn nanos(state: &Value) -> i64 {
    let (sec, nanosec) = stamp_of(state);
    sec * 1_000_000_000 + nanosec
}

/// A copy of `state` stamped `by` ns later (earlier where negative).
fn restamped(state: &Value, by: i64) -> Value {
    let mut copy = state.clone();
    let ns = nanos(state) + by;
    copy["header"]["stamp"] =
        json!({"sec": ns.div_euclid(1_000_000_000), "nanosec": ns.rem_euclid(1_000_000_000)});
    copy
}

/// A copy of `state`, stamped 1 ms after it, changed by `spoil`.
fn spoilt(state: &Value, spoil: impl FnOnce(&mut Value)) -> Value {
    let mut bad = restamped(state, 1_000_000);
    spoil(&mut bad);
    bad
}

#[test]
fn the_avatar_drops_bad_joint_states_from_a_cyclone_publisher_says_why_once_and_poses_the_rest() {
    let domain = 62;
    // The sample bag's joint states (written before bags carried type hashes).
    let sample = read_bag(&repo("bags/sample_walk"), &["--no-type-hashes"]);
    let good = values_on(&sample, "/joint_states");
    let dir = scratch_dir("bad-topics");
    let bag = dir.join("bag");
    let log = |name: &str| File::create(dir.join(name)).unwrap();
    let mut recorder = a2v(domain)
        .args(["run", "recorder", "--ros-args", "-p"])
        .arg(format!("output:={}", bag.display()))
        .args(["-p", "topics:=[/avatar/mesh]"])
        .stderr(log("recorder.log"))
        .spawn()
        .unwrap();
    let mut avatar = a2v(domain)
        .args(["run", "avatar", "--ros-args", "-p", "avatar:=template"])
        .args(["-p", "resolution:=5pc", "-p", "marker_rate:=0.0"])
        .stderr(log("avatar.log"))
        .spawn()
        .unwrap();
    let limit = Duration::from_secs(60);
    wait_for_log(&dir.join("recorder.log"), "recording to", limit);
    wait_for_log(
        &dir.join("avatar.log"),
        "waiting for robot_description",
        limit,
    );

    // The good joint states with bad ones among them, each stamped in order unless its stamp
    // is what is wrong with it.
    let skeleton = Skeleton::humanact12();
    let description = urdf::to_urdf(&skeleton, &skeleton.rest_lengths);
    let mut lines = vec![
        json!({"topic": "/robot_description", "type": "std_msgs/msg/String",
        "latched": true, "value": {"data": description}}),
    ];
    for (i, state) in good.iter().enumerate() {
        lines.push(
            json!({"topic": "/joint_states", "type": "sensor_msgs/msg/JointState", "value": state}),
        );
        let bad: Vec<Value> = match i {
            3 => vec![spoilt(state, |s| s["position"][0] = json!(NAN))],
            6 => vec![spoilt(state, |s| s["position"][1] = json!(INFINITY))],
            9 => vec![spoilt(state, |s| s["name"][2] = json!("tail"))],
            12 => vec![spoilt(state, |s| {
                s["name"].as_array_mut().unwrap().pop();
            })],
            15 => vec![state.clone()],
            17 => vec![restamped(state, -20_000_000)],
            // A flood of one kind: said once.
            20 => (0..20)
                .map(|k| spoilt(&restamped(state, -k), |s| s["position"][0] = json!(NAN)))
                .rev()
                .collect(),
            _ => vec![],
        };
        lines.extend(bad.into_iter().map(|value| {
            json!({"topic": "/joint_states", "type": "sensor_msgs/msg/JointState", "value": value})
        }));
    }
    let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
    let text = text
        .replace(&format!("\"{NAN}\""), "NaN")
        .replace(&format!("\"{INFINITY}\""), "Infinity");
    let published = cyclone_publish(domain, &text, Duration::from_secs(30));
    assert!(
        published.status.success(),
        "publisher: {}",
        failure(&published)
    );
    std::thread::sleep(Duration::from_secs(1));
    for node in [&avatar, &recorder] {
        interrupt(node);
    }
    for (node, name) in [(&mut avatar, "avatar"), (&mut recorder, "recorder")] {
        let status = wait_with_timeout(node, Duration::from_secs(30));
        assert!(
            status.is_some_and(|s| s.success()),
            "{name} did not stop cleanly"
        );
    }

    let meshes: Vec<(i64, i64)> = values_on(&read_with_peers(&bag), "/avatar/mesh")
        .iter()
        .map(stamp_of)
        .collect();
    let stamps: Vec<(i64, i64)> = good.iter().map(stamp_of).collect();
    assert_eq!(
        meshes, stamps,
        "a mesh for every good joint state, in order"
    );
    let said = std::fs::read_to_string(dir.join("avatar.log")).unwrap();
    let warnings: Vec<&str> = said
        .lines()
        .filter(|l| l.contains("skipped a joint state"))
        .collect();
    let expected = [
        "has position NaN",
        "has position inf",
        "robot 'humanact12' does not have: tail",
        "names but",
        "repeats the last one",
        "0.020 s before the last one",
    ];
    for why in expected {
        let times = warnings.iter().filter(|w| w.contains(why)).count();
        assert_eq!(times, 1, "warnings saying {why:?}: {warnings:#?}");
    }
    assert_eq!(warnings.len(), expected.len(), "{warnings:#?}");
}

/// A 4096² rgb8 image (50 MB, some 37 000 fragments) among small ones: the recorder takes it
/// whole and goes on recording.
#[test]
fn a_50_mb_image_from_a_cyclone_publisher_is_recorded_whole_and_the_next_one_too() {
    let domain = 63;
    let dir = scratch_dir("huge-image");
    let bag = dir.join("bag");
    let mut recorder = a2v(domain)
        .args(["run", "recorder", "--ros-args", "-p"])
        .arg(format!("output:={}", bag.display()))
        .args(["-p", "topics:=[/camera/huge/image_raw]"])
        .stderr(File::create(dir.join("recorder.log")).unwrap())
        .spawn()
        .unwrap();
    wait_for_log(
        &dir.join("recorder.log"),
        "recording to",
        Duration::from_secs(60),
    );
    let image = |i: u32, side: u32| {
        let len = side * side * 3;
        json!({"topic": "/camera/huge/image_raw", "type": "sensor_msgs/msg/Image", "value": {
            "header": {"stamp": {"sec": i, "nanosec": 0}, "frame_id": "camera"},
            "height": side, "width": side, "encoding": "rgb8", "is_bigendian": 0,
            "step": side * 3, "data": {"pattern": len}}})
    };
    let lines = format!("{}\n{}\n{}\n", image(1, 16), image(2, 4096), image(3, 16));
    let published = cyclone_publish(domain, &lines, Duration::from_secs(60));
    assert!(
        published.status.success(),
        "publisher: {}",
        failure(&published)
    );
    interrupt(&recorder);
    let status = wait_with_timeout(&mut recorder, Duration::from_secs(30));
    assert!(
        status.is_some_and(|s| s.success()),
        "the recorder did not stop cleanly"
    );

    let images = values_on(&read_with_peers(&bag), "/camera/huge/image_raw");
    let stamps: Vec<(i64, i64)> = images.iter().map(stamp_of).collect();
    assert_eq!(stamps, [(1, 0), (2, 0), (3, 0)]);
    let pattern: Vec<u8> = (0..4096 * 4096 * 3).map(|i| (i % 251) as u8).collect();
    use sha2::Digest as _;
    let sha = format!("{:x}", sha2::Sha256::digest(&pattern));
    assert_eq!(
        images[1]["data"],
        json!({"sha256": sha, "len": pattern.len()})
    );
    assert_eq!(images[2]["data"].as_array().unwrap().len(), 16 * 16 * 3);
}
