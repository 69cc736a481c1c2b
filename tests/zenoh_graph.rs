//! The nodes over Zenoh (RMW_IMPLEMENTATION=rmw_zenoh_cpp), each process a peer of an
//! `a2v zenohd` router on a loopback port of the test's own: the demo graph as processes
//! records every frame; the player reaches an independent eclipse-zenoh subscriber
//! (tests/interop/zenoh_peer.py) message for message; the recorder records an eclipse-zenoh
//! publisher's samples; `ros2 param` over rmw_zenoh (an eclipse-zenoh client keyed by the
//! service type's hash) lists, describes and gets a node's parameters and is told why a set
//! is refused.

mod common;

use std::io::{BufRead as _, BufReader};
use std::process::Stdio;
use std::time::Duration;

use common::bags::*;
use common::zenoh::{endpoint, over_zenoh, Router};
use common::*;
use serde_json::json;

#[test]
fn demo_graph_as_processes_over_zenoh_records_every_frame() {
    let port = 7464;
    let _router = Router::start(port);
    let n = 8;
    let out = scratch_dir("zenoh-demo");
    let run = a2v(94)
        .envs(over_zenoh(&endpoint(port)))
        // DDS could not carry it: with discovery off, its processes never meet.
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "OFF")
        .args(["--threads", "1", "launch", "--processes"])
        .arg(repo("launch_configs/demo.launch.yaml"))
        .args([
            format!("out:={}", out.display()),
            "actions:=walk,jump".into(),
            format!("length:={n}"),
            "size:=96".into(),
            "avatar:=template".into(),
            "marker_rate:=0".into(),
            "video:=gif".into(),
        ])
        .output()
        .unwrap();
    assert!(run.status.success(), "launch failed: {}", failure(&run));
    let recorded = read_with_peers(&out.join("bag"));
    let stamps: Vec<(i64, i64)> = values_on(&recorded, "/joint_states")
        .iter()
        .map(stamp_of)
        .collect();
    assert_eq!(stamps.len(), 2 * n, "joint states recorded");
    for topic in [
        "/avatar/mesh",
        "/camera/front/image_raw",
        "/camera/left/camera_info",
        "/camera/back/image_raw",
        "/camera/right/image_raw",
    ] {
        let got: Vec<(i64, i64)> = values_on(&recorded, topic).iter().map(stamp_of).collect();
        assert_eq!(got, stamps, "{topic}: a message per joint state, in order");
    }
    for latched in ["/robot_description", "/avatar/topology"] {
        assert_eq!(values_on(&recorded, latched).len(), 1, "{latched}");
    }
    assert!(
        recorded.iter().any(|m| m["topic"] == "/rosout"),
        "the nodes' logs reach /rosout over Zenoh"
    );
}

#[test]
fn the_player_reaches_an_eclipse_zenoh_subscriber_message_for_message() {
    let port = 7465;
    let _router = Router::start(port);
    let sample = repo("bags/sample_walk");
    let expected = values_on(&read_bag(&sample, &["--no-type-hashes"]), "/joint_states");
    let mut listener = python_command("zenoh_peer.py", 95)
        .args(["listen", &endpoint(port), "95", "/joint_states"])
        .args(["sensor_msgs/msg/JointState", &expected.len().to_string()])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let lines = BufReader::new(listener.stdout.take().unwrap());
    let play = a2v(95)
        .envs(over_zenoh(&endpoint(port)))
        .args(["bag", "play"])
        .arg(&sample)
        .args(["--topics", "/joint_states", "--rate", "4"])
        .args(["--wait-for-subscribers", "20"])
        .output()
        .unwrap();
    assert!(play.status.success(), "play failed: {}", failure(&play));
    let heard: Vec<serde_json::Value> = lines
        .lines()
        .map(|l| serde_json::from_str(&l.unwrap()).unwrap())
        .filter(|j: &serde_json::Value| j.get("value").is_some())
        .collect();
    let status = wait_with_timeout(&mut listener, Duration::from_secs(30));
    assert!(status.is_some_and(|s| s.success()), "the listener failed");
    let values: Vec<&serde_json::Value> = heard.iter().map(|j| &j["value"]).collect();
    assert_eq!(values.len(), expected.len(), "joint states heard");
    assert!(
        values.iter().zip(&expected).all(|(a, b)| *a == b),
        "eclipse-zenoh heard other values than the bag holds"
    );
    let sequences: Vec<i64> = heard
        .iter()
        .map(|j| j["sequence"].as_i64().unwrap())
        .collect();
    assert_eq!(sequences, (1..=expected.len() as i64).collect::<Vec<_>>());
}

#[test]
fn the_recorder_records_an_eclipse_zenoh_publisher() {
    let port = 7466;
    let _router = Router::start(port);
    let out = scratch_dir("zenoh-record");
    let bag = out.join("bag");
    let recorder = a2v(96)
        .envs(over_zenoh(&endpoint(port)))
        .args(["bag", "record", "/joint_states", "--max-messages", "20"])
        .arg("--output")
        .arg(&bag)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let value = serde_json::to_value(joint_state(3)).unwrap();
    let talk = python_command("zenoh_peer.py", 96)
        .args(["talk", &endpoint(port), "96", "/joint_states"])
        .args(["sensor_msgs/msg/JointState", "20", &value.to_string()])
        .output()
        .unwrap();
    assert!(
        talk.status.success(),
        "the talker failed: {}",
        failure(&talk)
    );
    let recorded = wait_output(recorder, Duration::from_secs(30));
    assert!(
        recorded.status.success(),
        "record failed: {}",
        failure(&recorded)
    );
    let got = values_on(&read_with_peers(&bag), "/joint_states");
    assert_eq!(got.len(), 20, "joint states recorded");
    assert!(got.iter().all(|v| *v == value), "recorded {:?}", got[0]);
}

/// Calls the parameter service `service` of /recorder from eclipse-zenoh, as rmw_zenoh's client
/// does (`ros2 param` over rmw_zenoh_cpp), with the request as the .srv names its fields.
fn call_recorder(port: u16, service: &str, request: serde_json::Value) -> serde_json::Value {
    let type_name = service
        .split('_')
        .map(|w| w[..1].to_uppercase() + &w[1..])
        .collect::<String>();
    let call = python_command("zenoh_peer.py", 97)
        .args(["call", &endpoint(port), "97"])
        .arg(format!("/recorder/{service}"))
        .arg(format!("rcl_interfaces/srv/{type_name}"))
        .arg(request.to_string())
        .output()
        .unwrap();
    assert!(call.status.success(), "{service}: {}", failure(&call));
    let answer: serde_json::Value = serde_json::from_slice(&call.stdout).unwrap();
    let token = answer["token"].as_str().unwrap();
    assert!(
        token.contains(&format!("/rcl_interfaces::srv::dds_::{type_name}_/RIHS01_")),
        "{service}'s server token names its type and hash: {token}"
    );
    answer["response"].clone()
}

#[test]
fn ros2_param_over_zenoh_lists_describes_and_gets_and_is_told_why_a_set_is_refused() {
    let port = 7467;
    let _router = Router::start(port);
    let out = scratch_dir("zenoh-params");
    let mut recorder = a2v(97)
        .envs(over_zenoh(&endpoint(port)))
        .args(["run", "recorder", "--ros-args", "-p"])
        .arg(format!("output:={}", out.join("bag").display()))
        .args(["-p", "compression_level:=5"])
        .spawn()
        .unwrap();

    let listed = call_recorder(port, "list_parameters", json!({"prefixes": [], "depth": 0}));
    let names = &listed["result"]["names"];
    for name in ["output", "compression", "compression_level"] {
        assert!(
            names.as_array().unwrap().contains(&json!(name)),
            "{name} in {names}"
        );
    }
    let described = call_recorder(
        port,
        "describe_parameters",
        json!({"names": ["compression_level", "compression"]}),
    );
    let (level, compression) = (&described["descriptors"][0], &described["descriptors"][1]);
    assert_eq!(level["type"], 2, "an integer");
    assert!(level["description"]
        .as_str()
        .unwrap()
        .starts_with("zstd's level"));
    assert_eq!(level["integer_range"][0]["from_value"], -7);
    assert_eq!(level["integer_range"][0]["to_value"], 22);
    assert_eq!(level["read_only"], true);
    assert_eq!(
        compression["additional_constraints"],
        "one of: none, zstd or lz4"
    );
    let got = call_recorder(
        port,
        "get_parameters",
        json!({"names": ["compression_level"]}),
    );
    assert_eq!(
        got["values"][0]["integer_value"], 5,
        "the value it started with"
    );
    let value = json!({
        "type": 2, "bool_value": false, "integer_value": 9, "double_value": 0.0,
        "string_value": "", "byte_array_value": [], "bool_array_value": [],
        "integer_array_value": [], "double_array_value": [], "string_array_value": [],
    });
    let set = call_recorder(
        port,
        "set_parameters",
        json!({"parameters": [{"name": "compression_level", "value": value}]}),
    );
    assert_eq!(set["results"][0]["successful"], false);
    assert!(
        set["results"][0]["reason"]
            .as_str()
            .unwrap()
            .contains("read only"),
        "{set}"
    );
    recorder.kill().unwrap();
    recorder.wait().unwrap();
}
