//! DDS Security (SROS2): keystores that `a2v security` makes, nodes that take their enclave
//! with `--enclave` and the ROS_SECURITY_* variables, each test in a network namespace of its
//! own, whose loopback a packet capture can watch. A bag's joint states (and meshes, which go
//! in fragments) go from a player in one enclave to a recorder in another.

mod common;

use std::path::Path;
use std::time::Duration;

use common::bags::*;
use common::netns::Hosts;
use common::*;

const TALKER: &str = "/a2v/talker";
/// 60 joint states.
const SAMPLE: &str = "bags/sample_walk";
/// 20 frames of the demo graph, with its 13,380-vertex meshes.
const DEMO: &str = "bags/demo_walk";
const JOINTS: &str = "[/joint_states]";
const JOINTS_AND_MESHES: &str = "[/joint_states, /avatar/mesh]";
const LISTENER: &str = "/a2v/listener";

/// A keystore in `dir` with the enclaves given.
fn keystore(dir: &Path, enclaves: &[&str]) {
    let run = |args: &[&str]| {
        let out = std::process::Command::new(A2V)
            .arg("security")
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "a2v security {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let dir = dir.to_str().unwrap();
    run(&["create-keystore", dir]);
    for enclave in enclaves {
        run(&["create-enclave", dir, enclave]);
    }
}

/// The variables that turn security on, with `keystore`'s keys.
fn secured(keystore: &Path) -> Vec<(&'static str, String)> {
    vec![
        ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST".into()),
        ("ROS_SECURITY_ENABLE", "true".into()),
        ("ROS_SECURITY_STRATEGY", "Enforce".into()),
        ("ROS_SECURITY_KEYSTORE", keystore.display().to_string()),
    ]
}

fn unsecured() -> Vec<(&'static str, String)> {
    vec![("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST".into())]
}

/// A recorder of `topics` on the host, with these variables and enclave.
struct Recorder {
    child: std::process::Child,
    bag: std::path::PathBuf,
    log: std::path::PathBuf,
}

impl Recorder {
    fn start(
        host: &Hosts,
        vars: &[(&str, String)],
        enclave: &str,
        topics: &str,
        scratch: &Path,
        tag: &str,
    ) -> Self {
        let (bag, log) = (
            scratch.join(format!("{tag}_bag")),
            scratch.join(format!("{tag}.log")),
        );
        let child = host
            .a2v(0, vars)
            .args(["run", "recorder", "--ros-args", "--enclave", enclave])
            .args(["-p", &format!("output:={}", bag.display())])
            .args(["-p", &format!("topics:={topics}")])
            .stderr(std::fs::File::create(&log).unwrap())
            .spawn()
            .unwrap();
        wait_for_log(&log, "recording to", Duration::from_secs(60));
        Recorder { child, bag, log }
    }

    /// Stops it and counts the joint states in its bag, as rosbags and mcap read it.
    fn joint_states(self) -> usize {
        self.counts(&["/joint_states"])[0]
    }

    /// Stops it and counts the messages of each topic in its bag, as rosbags and mcap read it.
    fn counts(mut self, topics: &[&str]) -> Vec<usize> {
        interrupt(&self.child);
        let status = wait_with_timeout(&mut self.child, Duration::from_secs(30));
        let log = std::fs::read_to_string(&self.log).unwrap();
        assert!(
            status.is_some_and(|s| s.success()),
            "the recorder failed: {log}"
        );
        let recorded = read_with_peers(&self.bag);
        topics
            .iter()
            .map(|t| values_on(&recorded, t).len())
            .collect()
    }
}

/// Plays `topics` of `bag` from enclave TALKER with `keystore`'s keys, once every topic has a
/// subscriber or `wait` has passed.
fn play(host: &Hosts, keystore: &Path, bag: &str, topics: &str, wait: u32) {
    // To a file: a pipe nobody reads until the end would stall the player once full.
    let log = keystore.with_extension(format!("player{}.log", std::process::id()));
    let player = host
        .a2v(0, &secured(keystore))
        .args(["run", "player", "--ros-args", "--enclave", TALKER])
        .args(["-p", &format!("bag:={}", repo(bag).display())])
        .args(["-p", &format!("wait_for_subscribers:={wait}")])
        .args(["-p", &format!("topics:={topics}")])
        .stdout(std::process::Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    let out = wait_output(player, Duration::from_secs(90));
    assert!(
        out.status.success(),
        "the player failed: {}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    // What is still in flight reaches the recorder.
    std::thread::sleep(Duration::from_secs(1));
}

/// Everything on the host's loopback while `f` runs.
fn captured(host: &Hosts, scratch: &Path, tag: &str, f: impl FnOnce()) -> Vec<u8> {
    let file = scratch.join(format!("{tag}.pcap"));
    let mut capture = host
        .exec(0, &python())
        .arg(interop_script("capture.py"))
        .args(["lo", file.to_str().unwrap()])
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut ready = String::new();
    std::io::BufRead::read_line(
        &mut std::io::BufReader::new(capture.stdout.as_mut().unwrap()),
        &mut ready,
    )
    .unwrap();
    assert_eq!(ready.trim(), "capturing", "the capture did not start");
    f();
    let _ = capture.kill();
    let _ = capture.wait();
    std::fs::read(&file).unwrap()
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

#[test]
fn enclaves_exchange_data_encrypted() {
    let scratch = scratch_dir("security");
    let keys = scratch.join("keystore");
    keystore(&keys, &[TALKER, LISTENER]);
    let host = Hosts::alone("sec");
    // A joint's name is in every JointState: plaintext if the payload is.
    let needle = b"left_knee_x";

    let mut got = vec![];
    let wire = captured(&host, &scratch, "secured", || {
        let vars = secured(&keys);
        let recorder = Recorder::start(
            &host,
            &vars,
            LISTENER,
            JOINTS_AND_MESHES,
            &scratch,
            "secured",
        );
        play(&host, &keys, DEMO, JOINTS_AND_MESHES, 30);
        got = recorder.counts(&["/joint_states", "/avatar/mesh"]);
    });
    assert_eq!(
        got,
        [20, 20],
        "every joint state and mesh between the enclaves"
    );
    assert!(contains(&wire, b"RTPS"), "the capture saw the DDS traffic");
    assert!(
        !contains(&wire, needle),
        "a payload crossed the wire in plaintext"
    );

    // The capture would have seen it: unsecured, the names are on the wire.
    let wire = captured(&host, &scratch, "plain", || {
        let recorder = Recorder::start(&host, &unsecured(), LISTENER, JOINTS, &scratch, "plain");
        let player = host
            .a2v(0, &unsecured())
            .args(["run", "player", "--ros-args"])
            .args(["-p", &format!("bag:={}", repo(SAMPLE).display())])
            .args([
                "-p",
                "wait_for_subscribers:=30",
                "-p",
                &format!("topics:={JOINTS}"),
            ])
            .output()
            .unwrap();
        assert!(player.status.success());
        std::thread::sleep(Duration::from_secs(1));
        assert_eq!(recorder.joint_states(), 60);
    });
    assert!(
        contains(&wire, needle),
        "unsecured, the capture sees the payload"
    );
}

#[test]
fn fast_dds_security_plugins_interoperate_both_ways() {
    let scratch = scratch_dir("security");
    let keys = scratch.join("keystore");
    keystore(&keys, &[TALKER, LISTENER]);
    let host = Hosts::alone("secfast");
    let fastdds = |enclave: &str| {
        let mut cmd = host.exec(0, &fastdds_peer());
        cmd.env("ROS_DOMAIN_ID", "70")
            .envs(secured(&keys))
            .env("ROS_SECURITY_ENCLAVE_OVERRIDE", enclave);
        cmd
    };
    let joint_state = "sensor_msgs::msg::dds_::JointState_";

    // Ours → Fast DDS (what it prints to a file: 60 payloads would fill a pipe).
    let printed = scratch.join("fastdds_sub.out");
    let sub = fastdds(LISTENER)
        .args(["sub", &format!("/joint_states={joint_state}@reliable=60")])
        .args(["--timeout", "50"])
        .stdout(std::fs::File::create(&printed).unwrap())
        .spawn()
        .unwrap();
    play(&host, &keys, SAMPLE, JOINTS, 30);
    let out = wait_output(sub, Duration::from_secs(90));
    let stdout = std::fs::read_to_string(&printed).unwrap();
    let payloads: Vec<&str> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("/joint_states "))
        .filter_map(|l| l.split(' ').nth(1))
        .collect();
    assert!(
        out.status.success(),
        "Fast DDS's secured subscriber: {stdout}"
    );
    assert_eq!(
        payloads.len(),
        60,
        "every joint state, through Fast DDS's plugins"
    );

    // Fast DDS → ours: ten of them back.
    let recorder = Recorder::start(
        &host,
        &secured(&keys),
        LISTENER,
        JOINTS,
        &scratch,
        "from_fastdds",
    );
    let mut publisher = fastdds(TALKER)
        .args(["pub", "--timeout", "60"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let lines: String = payloads[..10]
        .iter()
        .map(|hex| format!("/joint_states {joint_state} reliable {hex}\n"))
        .collect();
    std::io::Write::write_all(&mut publisher.stdin.take().unwrap(), lines.as_bytes()).unwrap();
    let out = wait_output(publisher, Duration::from_secs(90));
    assert!(
        out.status.success(),
        "Fast DDS's secured publisher: every sample acknowledged"
    );
    assert_eq!(recorder.joint_states(), 10);
}

#[test]
fn participants_without_the_keystores_certificates_receive_nothing() {
    let scratch = scratch_dir("security");
    let (keys, other) = (scratch.join("keystore"), scratch.join("other_ca"));
    keystore(&keys, &[TALKER]);
    keystore(&other, &[LISTENER]);
    let host = Hosts::alone("secdeny");
    let plain = Recorder::start(&host, &unsecured(), LISTENER, JOINTS, &scratch, "plain");
    let foreign = Recorder::start(
        &host,
        &secured(&other),
        LISTENER,
        JOINTS,
        &scratch,
        "foreign",
    );
    // Nothing matches: the player waits 5 s, then plays anyway.
    play(&host, &keys, SAMPLE, JOINTS, 5);
    assert_eq!(plain.joint_states(), 0, "an unsecured participant");
    assert_eq!(foreign.joint_states(), 0, "a participant of another CA");
}

#[test]
fn enforce_refuses_to_start_without_keys_and_permissive_runs_unsecured() {
    let scratch = scratch_dir("security");
    let keys = scratch.join("keystore");
    keystore(&keys, &[TALKER]);
    let run = |strategy: &str| {
        let mut vars = secured(&keys);
        vars.retain(|(k, _)| *k != "ROS_SECURITY_STRATEGY");
        vars.push(("ROS_SECURITY_STRATEGY", strategy.into()));
        let bag = scratch.join(format!("{strategy}_bag"));
        let mut cmd = a2v(71);
        cmd.envs(vars)
            .args(["run", "recorder", "--ros-args", "--enclave", "/a2v/nobody"])
            .args([
                "-p",
                &format!("output:={}", bag.display()),
                "-p",
                "duration:=0.5",
            ]);
        let out = cmd.output().unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (ok, err) = run("Enforce");
    assert!(!ok, "Enforce started without keys");
    assert!(
        err.contains("/a2v/nobody") && err.contains("cert.pem") && err.contains("Enforce"),
        "the error names the enclave, what it lacks and why: {err}"
    );
    let (ok, err) = run("Permissive");
    assert!(ok, "Permissive runs without keys: {err}");
    assert!(err.contains("running unsecured"), "and says so: {err}");
}
