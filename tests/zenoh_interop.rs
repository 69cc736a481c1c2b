//! Our rmw_zenoh mapping (crates/zenoh) against an independent Zenoh peer: Python's
//! eclipse-zenoh, speaking rmw_zenoh's key expressions, attachment and liveliness tokens as
//! tests/interop/zenoh_peer.py writes them, with CDR and type hashes from rosbags. All through
//! an `a2v zenohd` router on a loopback port of the test's own.

mod common;

use std::io::{BufRead as _, BufReader};
use std::process::{Child, ChildStdout, Command, Stdio};
use std::time::Duration;

use a2v_msgs::sensor_msgs::JointState;
use a2v_msgs::std_msgs::String as RosString;
use a2v_msgs::Message as _;
use a2v_zenoh::{EntityKind, Qos, Session, TopicInfo};
use common::zenoh::{endpoint, Router};
use common::*;

/// Our session, a peer connecting to the router on `port`.
fn session(port: u16, domain: u16) -> Session {
    let connect = format!("connect/endpoints=[\"{}\"]", endpoint(port));
    let config = a2v_zenoh::config::session_from_vars(|name| {
        (name == "ZENOH_CONFIG_OVERRIDE").then(|| connect.clone())
    })
    .unwrap();
    Session::with_config(domain, config).unwrap()
}

fn topic<M: a2v_msgs::Message>(name: &str, qos: Qos) -> TopicInfo {
    TopicInfo {
        name: name.into(),
        dds_type: M::dds_type_name(),
        type_hash: a2v_msgs::type_hash(M::TYPE_NAME).unwrap(),
        qos,
    }
}

const RELIABLE: Qos = Qos {
    reliable: true,
    transient_local: false,
    keep_all: false,
    depth: 10,
};
const LATCHED: Qos = Qos {
    reliable: true,
    transient_local: true,
    keep_all: false,
    depth: 1,
};

fn peer(args: &[&str]) -> (Child, BufReader<ChildStdout>) {
    let mut child = Command::new(python())
        .arg(interop_script("zenoh_peer.py"))
        .args(args)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let out = BufReader::new(child.stdout.take().unwrap());
    (child, out)
}

/// The peer's next line; it ends itself (30 s at most for a sample) rather than hang a test.
fn next_json(out: &mut BufReader<ChildStdout>) -> serde_json::Value {
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    assert!(
        !line.is_empty(),
        "the Zenoh peer ended before its next line (see its stderr)"
    );
    serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {line:?}"))
}

fn finished(mut child: Child) {
    let status = wait_with_timeout(&mut child, Duration::from_secs(30)).expect("the peer ended");
    assert!(status.success(), "the Zenoh peer failed: {status}");
}

#[tokio::test(flavor = "multi_thread")]
async fn joint_states_reach_a_python_zenoh_subscriber_with_rmw_zenohs_attachment_and_tokens() {
    let (port, domain) = (7461, 91);
    let _router = Router::start(port);
    let (listener, mut out) = peer(&[
        "listen",
        &endpoint(port),
        "91",
        "/joint_states",
        JointState::TYPE_NAME,
        "20",
    ]);
    let session = session(port, domain);
    let node = session.node("", "/", "motion_generator").unwrap();
    let publisher = node
        .publisher(topic::<JointState>("/joint_states", RELIABLE))
        .unwrap();
    let subscribed =
        |g: &a2v_zenoh::Graph| g.count(EntityKind::Subscription, "/joint_states", None) > 0;
    tokio::time::timeout(
        Duration::from_secs(20),
        session.graph().wait_until(subscribed),
    )
    .await
    .expect("the Python subscription's token within 20 s");
    let sent: Vec<JointState> = (0..20).map(joint_state).collect();
    for message in &sent {
        publisher.put(a2v_msgs::to_cdr(message)).await.unwrap();
    }
    let tokens = next_json(&mut out)["tokens"].clone();
    let ours = tokens
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|t| t.as_str())
        .find(|t| t.contains("/MP/"))
        .expect("our publisher's token");
    assert!(
        ours.starts_with(&format!("@ros2_lv/91/{}/", session_zid(&session)))
            && ours.ends_with(&format!(
                "/MP/%/%/motion_generator/%joint_states/sensor_msgs::msg::dds_::JointState_/{}/::,10:,:,:,,",
                a2v_msgs::type_hash(JointState::TYPE_NAME).unwrap()
            )),
        "{ours}"
    );
    let gid: String = publisher.gid().iter().map(|b| format!("{b:02x}")).collect();
    for (i, message) in sent.iter().enumerate() {
        let got = next_json(&mut out);
        assert_eq!(
            got["value"],
            serde_json::to_value(message).unwrap(),
            "sample {i}"
        );
        assert_eq!(got["sequence"], i as i64 + 1);
        assert_eq!(got["gid"], gid.as_str());
        assert!(got["key"]
            .as_str()
            .unwrap()
            .ends_with(&a2v_msgs::type_hash(JointState::TYPE_NAME).unwrap()));
    }
    finished(listener);
}

fn session_zid(session: &Session) -> String {
    let node_token = session
        .graph()
        .entities()
        .into_iter()
        .find(|e| e.kind == EntityKind::Node && e.ids.node == "motion_generator")
        .expect("our node's token in our own graph");
    node_token.ids.zid
}

#[tokio::test(flavor = "multi_thread")]
async fn a_python_zenoh_publisher_reaches_our_subscriber() {
    let (port, domain) = (7462, 92);
    let _router = Router::start(port);
    let session = session(port, domain);
    let node = session.node("", "/", "recorder").unwrap();
    let subscriber = node
        .subscriber(topic::<JointState>("/joint_states", RELIABLE))
        .unwrap();
    let value = serde_json::to_string(&joint_state(3)).unwrap();
    let (talker, mut out) = peer(&[
        "talk",
        &endpoint(port),
        "92",
        "/joint_states",
        JointState::TYPE_NAME,
        "20",
        &value,
    ]);
    for sequence in 1..=20 {
        let got = tokio::time::timeout(Duration::from_secs(20), subscriber.recv())
            .await
            .expect("a sample within 20 s")
            .expect("the subscriber open")
            .unwrap();
        assert_eq!(got.attachment.sequence, sequence);
        let message: JointState = a2v_msgs::from_cdr(&got.cdr).unwrap();
        assert_eq!(message, joint_state(3));
    }
    assert_eq!(next_json(&mut out)["sent"], 20);
    assert_eq!(
        session
            .graph()
            .count(EntityKind::Publisher, "/joint_states", None),
        1,
        "the Python publisher's token"
    );
    finished(talker);
}

#[tokio::test(flavor = "multi_thread")]
async fn latched_samples_reach_late_subscribers_both_ways() {
    let (port, domain) = (7463, 93);
    let _router = Router::start(port);
    let session = session(port, domain);
    let node = session.node("", "/", "avatar").unwrap();
    // Ours, put before the Python subscriber exists.
    let description = RosString {
        data: "<robot name=\"a2v\"/>".into(),
    };
    let publisher = node
        .publisher(topic::<RosString>("/robot_description", LATCHED))
        .unwrap();
    publisher.put(a2v_msgs::to_cdr(&description)).await.unwrap();
    let (listener, mut out) = peer(&[
        "listen",
        &endpoint(port),
        "93",
        "/robot_description",
        RosString::TYPE_NAME,
        "1",
        "--latched",
    ]);
    next_json(&mut out);
    assert_eq!(next_json(&mut out)["value"]["data"], description.data);
    finished(listener);
    // Theirs, put before our subscriber exists.
    let value = serde_json::to_string(&RosString {
        data: "late".into(),
    })
    .unwrap();
    let (talker, mut out) = peer(&[
        "talk",
        &endpoint(port),
        "93",
        "/clip_name",
        RosString::TYPE_NAME,
        "1",
        &value,
        "--latched",
    ]);
    assert_eq!(next_json(&mut out)["sent"], 1);
    let subscriber = node
        .subscriber(topic::<RosString>("/clip_name", LATCHED))
        .unwrap();
    let got = tokio::time::timeout(Duration::from_secs(20), subscriber.recv())
        .await
        .expect("the cached sample within 20 s")
        .expect("the subscriber open")
        .unwrap();
    assert_eq!(
        a2v_msgs::from_cdr::<RosString>(&got.cdr).unwrap().data,
        "late"
    );
    finished(talker);
}
