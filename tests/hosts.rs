//! The graph spread over hosts: network namespaces that the test makes, with addresses of their
//! own, stand for three machines. The motion generator runs on the first, the avatar on the
//! second, the renderer and the recorder on the third, each an `a2v run` of its own; the bag on
//! the third must hold every frame of every topic. On one subnet the nodes find each other by
//! multicast (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET); on subnets of their own behind a router,
//! which forwards no multicast, through ROS_STATIC_PEERS alone, or over Zenoh through a router
//! on each host.

mod common;

use std::fs::File;
use std::process::Child;
use std::time::Duration;

use common::bags::*;
use common::netns::Hosts;
use common::*;

const FRAMES: usize = 12;

/// Runs the graph over the hosts, each node with the discovery variables `discovery` gives its
/// host, and returns the bag as rosbags and mcap read it.
fn graph_across(
    hosts: &Hosts,
    discovery: impl Fn(usize) -> Vec<(&'static str, String)>,
) -> Vec<serde_json::Value> {
    let out = scratch_dir("hosts");
    let bag = out.join("bag");
    let log = |name: &str| File::create(out.join(name)).unwrap();
    let spawn = |host: usize, node: &str, params: &[&str], name: &str| -> Child {
        let mut cmd = hosts.a2v(host, &discovery(host));
        cmd.args(["run", node, "--ros-args"]);
        for p in params {
            cmd.args(["-p", p]);
        }
        cmd.stdout(log(&format!("{name}.out")))
            .stderr(log(&format!("{name}.log")))
            .spawn()
            .unwrap()
    };
    let output = format!("output:={}", bag.display());
    let recorder = spawn(2, "recorder", &[&output], "recorder");
    let renderer = spawn(2, "renderer", &["size:=96", "every_mesh:=true"], "renderer");
    let avatar = spawn(
        1,
        "avatar",
        &["avatar:=template", "marker_rate:=0.0"],
        "avatar",
    );
    let limit = Duration::from_secs(120);
    wait_for_log(&out.join("recorder.log"), "recording to", limit);
    wait_for_log(
        &out.join("renderer.log"),
        "waiting for avatar/topology",
        limit,
    );
    wait_for_log(
        &out.join("avatar.log"),
        "waiting for robot_description",
        limit,
    );
    // The generator waits for its two subscribers of joint_states (the avatar and the
    // recorder); the avatar and the renderer have had the time it takes to load to find each
    // other.
    let length = format!("length:={FRAMES}");
    let generator = spawn(
        0,
        "motion_generator",
        &[
            "action:=walk",
            &length,
            "loop:=false",
            "pace:=/camera/front/camera_info",
            "pace_window:=2",
            "wait_matching_subscriptions:=2",
        ],
        "generator",
    );
    let ended = wait_output(generator, limit);
    let logs = |name: &str| std::fs::read_to_string(out.join(format!("{name}.log"))).unwrap();
    assert!(
        ended.status.success(),
        "the generator failed: {}",
        logs("generator")
    );
    for node in [&avatar, &renderer, &recorder] {
        interrupt(node);
    }
    for (mut node, name) in [
        (avatar, "avatar"),
        (renderer, "renderer"),
        (recorder, "recorder"),
    ] {
        let status = wait_with_timeout(&mut node, Duration::from_secs(30));
        assert!(
            status.is_some_and(|s| s.success()),
            "{name} did not end cleanly on SIGINT ({status:?}): {}",
            logs(name)
        );
    }
    read_with_peers(&bag)
}

/// Every frame of the generator's on every topic downstream, stamped alike, in order.
fn assert_complete(recorded: &[serde_json::Value]) {
    let joints = values_on(recorded, "/joint_states");
    assert_eq!(joints.len(), FRAMES, "joint states recorded");
    let stamps: Vec<(i64, i64)> = joints.iter().map(stamp_of).collect();
    let topics = ["/avatar/mesh"].into_iter().map(str::to_owned).chain(
        ["front", "left", "back", "right"].iter().flat_map(|v| {
            [
                format!("/camera/{v}/image_raw"),
                format!("/camera/{v}/camera_info"),
            ]
        }),
    );
    for topic in topics {
        let got: Vec<(i64, i64)> = values_on(recorded, &topic).iter().map(stamp_of).collect();
        assert_eq!(got, stamps, "{topic}: a message per joint state, in order");
    }
    for latched in ["/robot_description", "/avatar/topology", "/clip_info"] {
        assert_eq!(values_on(recorded, latched).len(), 1, "{latched}");
    }
}

#[test]
fn three_hosts_on_one_subnet_discover_by_multicast() {
    let hosts = Hosts::one_subnet();
    let recorded = graph_across(&hosts, |_| {
        vec![("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET".into())]
    });
    assert_complete(&recorded);
}

#[test]
fn three_hosts_behind_a_router_discover_through_static_peers() {
    let hosts = Hosts::routed();
    let recorded = graph_across(&hosts, |i| {
        vec![
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST".into()),
            ("ROS_STATIC_PEERS", hosts.peers_of(i)),
        ]
    });
    assert_complete(&recorded);
}

/// As rmw_zenoh spreads a graph over hosts: a Zenoh router on each (`a2v zenohd`, as
/// rmw_zenohd), the first two connected to the third's; each node a peer of its own host's
/// router, with Zenoh's defaults.
#[test]
fn three_hosts_behind_a_router_meet_over_zenoh_through_a_zenoh_router_each() {
    let hosts = Hosts::routed();
    let scratch = scratch_dir("zenohd");
    let hub = format!("tcp/{}:7447", hosts.hosts[2].1);
    let mut routers = Vec::new();
    for host in [2, 0, 1] {
        let config = if host == 2 {
            format!("listen/endpoints=[\"tcp/127.0.0.1:7447\",\"{hub}\"]")
        } else {
            format!("connect/endpoints=[\"{hub}\"]")
        };
        let log = scratch.join(format!("zenohd{host}.log"));
        let router = hosts
            .a2v(host, &[("ZENOH_CONFIG_OVERRIDE", config)])
            .arg("zenohd")
            .stderr(File::create(&log).unwrap())
            .spawn()
            .unwrap();
        routers.push(router);
        wait_for_log(&log, "listening on", Duration::from_secs(20));
    }
    let recorded = graph_across(&hosts, |_| {
        vec![("RMW_IMPLEMENTATION", "rmw_zenoh_cpp".into())]
    });
    for mut router in routers {
        let _ = router.kill();
        let _ = router.wait();
    }
    assert_complete(&recorded);
}
