//! The graph spread over hosts: network namespaces that the test makes, with addresses of their
//! own, stand for three machines. The motion generator runs on the first, the avatar on the
//! second, the renderer and the recorder on the third, each an `a2v run` of its own; the bag on
//! the third must hold every frame of every topic. On one subnet the nodes find each other by
//! multicast (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET); on subnets of their own behind a router,
//! which forwards no multicast, through ROS_STATIC_PEERS alone.
//!
//! Making namespaces takes root (or CAP_NET_ADMIN), as CI has.

mod common;

use std::fs::File;
use std::path::Path;
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use common::bags::*;
use common::*;

/// Network namespaces made for one test, removed with whatever still runs in them when dropped.
struct Hosts {
    prefix: String,
    namespaces: Vec<String>,
    /// Each host's namespace and address.
    hosts: Vec<(String, String)>,
}

fn ip(args: &[&str]) {
    let out = Command::new("ip")
        .args(args)
        .output()
        .expect("runs ip (iproute2)");
    assert!(
        out.status.success(),
        "ip {}: {} (network namespaces take root or CAP_NET_ADMIN)",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr).trim()
    );
}

impl Hosts {
    /// Three hosts on one subnet, 10.231.0.1–3/24, cabled to a bridge in a namespace of its
    /// own, multicast routed onto it as on a LAN.
    fn one_subnet() -> Hosts {
        let mut net = Hosts::empty("lan");
        let hub = net.make("switch");
        ip(&["-n", &hub, "link", "add", "br0", "type", "bridge"]);
        ip(&["-n", &hub, "link", "set", "br0", "up"]);
        for i in 1..=3 {
            let host = net.cable(&hub, i, &format!("10.231.0.{i}/24"));
            let port = format!("p{i}");
            ip(&["-n", &hub, "link", "set", &port, "master", "br0", "up"]);
            ip(&["-n", &host, "route", "add", "224.0.0.0/4", "dev", "eth0"]);
        }
        net
    }

    /// Three hosts on subnets of their own, 10.232.N.2/24, behind a router (10.232.N.1) that
    /// forwards unicast and, as routers do unless told otherwise, no multicast.
    fn routed() -> Hosts {
        let mut net = Hosts::empty("wan");
        let hub = net.make("router");
        ip(&[
            "netns",
            "exec",
            &hub,
            "sysctl",
            "-qw",
            "net.ipv4.ip_forward=1",
        ]);
        for i in 1..=3 {
            let host = net.cable(&hub, i, &format!("10.232.{i}.2/24"));
            let (port, gateway) = (format!("p{i}"), format!("10.232.{i}.1"));
            ip(&[
                "-n",
                &hub,
                "addr",
                "add",
                &format!("{gateway}/24"),
                "dev",
                &port,
            ]);
            ip(&["-n", &hub, "link", "set", &port, "up"]);
            ip(&["-n", &host, "route", "add", "default", "via", &gateway]);
        }
        net
    }

    fn empty(tag: &str) -> Hosts {
        Hosts {
            prefix: format!("a2v-{tag}-{}", std::process::id()),
            namespaces: Vec::new(),
            hosts: Vec::new(),
        }
    }

    /// A namespace of this net, its loopback up.
    fn make(&mut self, role: &str) -> String {
        let ns = format!("{}-{role}", self.prefix);
        ip(&["netns", "add", &ns]);
        self.namespaces.push(ns.clone());
        ip(&["-n", &ns, "link", "set", "lo", "up"]);
        ns
    }

    /// Host `i`: a namespace whose eth0, at `address`, is cabled (a veth pair) to the hub's
    /// port p`i`.
    fn cable(&mut self, hub: &str, i: usize, address: &str) -> String {
        let host = self.make(&format!("host{i}"));
        let port = format!("p{i}");
        ip(&[
            "-n", hub, "link", "add", &port, "type", "veth", "peer", "name", "eth0", "netns", &host,
        ]);
        ip(&["-n", &host, "addr", "add", address, "dev", "eth0"]);
        ip(&["-n", &host, "link", "set", "eth0", "up"]);
        let bare = address.split('/').next().unwrap().to_owned();
        self.hosts.push((host.clone(), bare));
        host
    }

    /// `a2v` on host `i` (from 0), with the discovery variables given and nothing else of
    /// this process's.
    fn a2v(&self, i: usize, discovery: &[(&str, String)]) -> Command {
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &self.hosts[i].0, A2V, "--threads", "1"])
            .env("ROS_DOMAIN_ID", "70")
            .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .env_remove("ROS_STATIC_PEERS")
            .envs(discovery.iter().map(|(k, v)| (k, v)));
        cmd
    }

    /// Every other host's address, as ROS_STATIC_PEERS lists them.
    fn peers_of(&self, i: usize) -> String {
        let others = self.hosts.iter().enumerate().filter(|(j, _)| *j != i);
        others
            .map(|(_, (_, address))| address.as_str())
            .collect::<Vec<_>>()
            .join(";")
    }
}

impl Drop for Hosts {
    fn drop(&mut self) {
        for ns in &self.namespaces {
            if let Ok(pids) = Command::new("ip").args(["netns", "pids", ns]).output() {
                for pid in String::from_utf8_lossy(&pids.stdout).split_whitespace() {
                    let _ = Command::new("kill").args(["-KILL", pid]).status();
                }
            }
            let _ = Command::new("ip").args(["netns", "del", ns]).status();
        }
    }
}

/// Waits until the log file at `path` says `text`.
fn wait_for_log(path: &Path, text: &str, limit: Duration) {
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

fn interrupt(child: &Child) {
    let pid = child.id().to_string();
    let sent = Command::new("kill").args(["-INT", &pid]).status().unwrap();
    assert!(sent.success());
}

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
