//! Network namespaces a test makes, with addresses of its own, standing for hosts: nothing
//! run in them reaches a real interface. Making them takes root (or CAP_NET_ADMIN), as CI has.

use std::process::Command;

use super::A2V;

/// Network namespaces made for one test, removed with whatever still runs in them when dropped.
pub struct Hosts {
    prefix: String,
    namespaces: Vec<String>,
    /// Each host's namespace and address.
    pub hosts: Vec<(String, String)>,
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
    pub fn one_subnet() -> Hosts {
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
    pub fn routed() -> Hosts {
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

    /// Two hosts, 10.233.0.1 and 10.233.0.2, joined point to point by a wire that drops each
    /// packet with probability `loss` and delays the rest by `delay`, as `tc netem` would
    /// (tests/interop/lossy_wire.py; this machine's kernel has no sch_netem).
    pub fn lossy_pair(loss: f64, delay: std::time::Duration) -> (Hosts, Wire) {
        let mut net = Hosts::empty("lossy");
        let hub = net.make("wire");
        let mut wire = Command::new("ip");
        wire.args(["netns", "exec", &hub, &super::python()])
            .arg(super::interop_script("lossy_wire.py"))
            .args(["tun0", "tun1", "--loss", &loss.to_string()])
            .args(["--delay", &delay.as_secs_f64().to_string()])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped());
        let mut child = wire.spawn().expect("runs the lossy wire");
        let mut ready = String::new();
        std::io::BufRead::read_line(
            &mut std::io::BufReader::new(child.stdout.as_mut().unwrap()),
            &mut ready,
        )
        .unwrap();
        assert!(ready.contains("ready"), "the wire did not start: {ready:?}");
        for (i, tun) in ["tun0", "tun1"].into_iter().enumerate() {
            let host = net.make(&format!("host{i}"));
            let (own, far) = (format!("10.233.0.{}", i + 1), format!("10.233.0.{}", 2 - i));
            ip(&["-n", &hub, "link", "set", tun, "netns", &host]);
            ip(&["-n", &host, "addr", "add", &own, "peer", &far, "dev", tun]);
            ip(&["-n", &host, "link", "set", tun, "up"]);
            net.hosts.push((host, own));
        }
        (net, Wire(child))
    }

    /// One host, with its loopback only: a machine of its own for a test's traffic.
    pub fn alone(tag: &str) -> Hosts {
        let mut net = Hosts::empty(tag);
        let ns = net.make("host");
        net.hosts.push((ns, "127.0.0.1".into()));
        net
    }

    fn empty(tag: &str) -> Hosts {
        // Tests of one binary run side by side: each net is named apart.
        static NETS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = NETS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Hosts {
            prefix: format!("a2v-{tag}-{}-{n}", std::process::id()),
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
    pub fn a2v(&self, i: usize, discovery: &[(&str, String)]) -> Command {
        let mut cmd = self.exec(i, A2V);
        cmd.args(["--threads", "1"])
            .env("ROS_DOMAIN_ID", "70")
            .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .env_remove("ROS_STATIC_PEERS")
            .envs(discovery.iter().map(|(k, v)| (k, v)));
        cmd
    }

    /// `program` on host `i`.
    pub fn exec(&self, i: usize, program: &str) -> Command {
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &self.hosts[i].0, program]);
        cmd
    }

    /// Every other host's address, as ROS_STATIC_PEERS lists them.
    pub fn peers_of(&self, i: usize) -> String {
        let others = self.hosts.iter().enumerate().filter(|(j, _)| *j != i);
        others
            .map(|(_, (_, address))| address.as_str())
            .collect::<Vec<_>>()
            .join(";")
    }
}

/// The lossy wire's program.
pub struct Wire(std::process::Child);

impl Wire {
    /// Stops the wire: the packets it passed and dropped, first host to second and back.
    pub fn stop(self) -> [[u64; 2]; 2] {
        let Wire(child) = self;
        let _ = Command::new("kill")
            .args(["-TERM", &child.id().to_string()])
            .status();
        let out = child.wait_with_output().unwrap();
        let counts: serde_json::Value = String::from_utf8_lossy(&out.stderr)
            .lines()
            .find_map(|l| serde_json::from_str(l).ok())
            .expect("the wire's counts");
        ["a_to_b", "b_to_a"]
            .map(|way| serde_json::from_value(counts[way].clone()).expect("passed and dropped"))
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
