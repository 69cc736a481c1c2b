//! The foxglove_bridge node against a Foxglove WebSocket client in Python (the websockets
//! package, speaking the protocol the Foxglove app speaks), which decodes every message with
//! mcap_ros2's decoders built from the schemas the server advertised, as the app builds its own.

mod common;

use std::io::{BufRead as _, BufReader};
use std::process::Stdio;
use std::time::Duration;

use common::bags::repo;
use common::*;

#[test]
fn foxglove_gets_images_tf_the_marker_and_joint_states_it_can_decode() {
    let mut graph = a2v(91)
        .args(["--threads", "1", "launch"])
        .arg(repo("launch_configs/live.launch.yaml"))
        .args([
            "size:=32",
            "avatar:=template",
            "resolution:=3pc",
            "marker_rate:=2",
            "port:=0",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The port the server took, from its log line; the rest of the log is kept for a failure.
    let (lines, log) = std::sync::mpsc::channel();
    let stderr = BufReader::new(graph.stderr.take().unwrap());
    std::thread::spawn(move || {
        stderr
            .lines()
            .map_while(Result::ok)
            .for_each(|l| drop(lines.send(l)))
    });
    let mut seen = Vec::new();
    let url = loop {
        let line = log
            .recv_timeout(Duration::from_secs(60))
            .unwrap_or_else(|_| {
                let _ = graph.kill();
                panic!("no Foxglove server logged:\n{}", seen.join("\n"))
            });
        if let Some(at) = line.find("serving Foxglove on ") {
            break line[at + "serving Foxglove on ".len()..].trim().to_owned();
        }
        seen.push(line);
    };
    let topics = [
        "/joint_states",
        // Twenty: the generator and the renderer both send /tf, in no order to each other.
        "/tf=20",
        "/robot_description",
        "/avatar/marker",
        "/camera/front/image_raw",
    ];
    let client = python_command("foxglove_client.py", 91)
        .arg(&url)
        // One each: robot_description is sent once, latched.
        .arg("1")
        .args(topics)
        .output()
        .unwrap();
    let _ = std::process::Command::new("kill")
        .args(["-INT", &graph.id().to_string()])
        .status();
    let graph_exit = wait_with_timeout(&mut graph, Duration::from_secs(20));
    assert!(
        client.status.success(),
        "client: {}\ngraph:\n{}",
        String::from_utf8_lossy(&client.stderr),
        log.try_iter().collect::<Vec<_>>().join("\n")
    );
    assert!(
        graph_exit.is_some_and(|s| s.success()),
        "the graph ends cleanly on SIGINT"
    );

    let received: Vec<serde_json::Value> = String::from_utf8_lossy(&client.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let on = |topic: &str| -> Vec<&serde_json::Value> {
        received
            .iter()
            .filter(|m| m["topic"] == topic)
            .map(|m| &m["value"])
            .collect()
    };
    let schema =
        |topic: &str| received.iter().find(|m| m["topic"] == topic).unwrap()["schemaName"].clone();
    assert_eq!(schema("/camera/front/image_raw"), "sensor_msgs/msg/Image");
    assert_eq!(schema("/avatar/marker"), "visualization_msgs/msg/Marker");

    for joints in on("/joint_states") {
        let (names, positions) = (
            joints["name"].as_array().unwrap(),
            joints["position"].as_array().unwrap(),
        );
        assert_eq!(
            (names.len(), positions.len()),
            (69, 69),
            "the skeleton's revolute joints"
        );
        assert!(positions.iter().all(|p| p.as_f64().unwrap().is_finite()));
    }
    let children: Vec<&str> = on("/tf")
        .iter()
        .flat_map(|tf| tf["transforms"].as_array().unwrap())
        .map(|t| t["child_frame_id"].as_str().unwrap())
        .collect();
    assert!(
        children.contains(&"base_link"),
        "the root's transform: {children:?}"
    );
    assert!(on("/robot_description")[0]["data"]
        .as_str()
        .unwrap()
        .contains("<robot"));
    for marker in on("/avatar/marker") {
        let (points, colors) = (
            marker["points"].as_array().unwrap(),
            marker["colors"].as_array().unwrap(),
        );
        assert_eq!(marker["type"], 11, "TRIANGLE_LIST");
        assert!(!points.is_empty() && points.len() % 3 == 0 && colors.len() == points.len());
    }
    for image in on("/camera/front/image_raw") {
        assert_eq!(
            (image["width"].as_u64(), image["height"].as_u64()),
            (Some(32), Some(32))
        );
        assert_eq!(image["encoding"], "rgb8");
        let data = image["data"].as_array().unwrap();
        assert_eq!(data.len(), 32 * 32 * 3);
        assert!(
            data.iter().any(|v| v.as_u64() != data[0].as_u64()),
            "an image, not a blank"
        );
    }
}
