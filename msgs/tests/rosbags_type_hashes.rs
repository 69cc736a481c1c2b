//! Every message and service type's RIHS01 hash is the one rosbags computes: for the standard
//! types from its own ROS 2 Jazzy definitions (so our .msg copies are Jazzy's too), for
//! action2video_msgs from our .msg files, for services from our .srv files (rosbags has none).

use std::io::Write;
use std::process::{Command, Stdio};

#[test]
fn every_type_hashes_as_rosbags_does() {
    let python = std::env::var("A2V_PYTHON")
        .expect("A2V_PYTHON is unset: run scripts/setup.sh and source its env file");
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/interop/type_hashes.py"
    );
    let mut child = Command::new(python)
        .arg(script)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start the rosbags hasher");
    let types: Vec<&str> = a2v_msgs::msg_syntax::known_types()
        .chain(a2v_msgs::msg_syntax::known_services())
        .collect();
    {
        let mut stdin = child.stdin.take().unwrap();
        types.iter().for_each(|t| writeln!(stdin, "{t}").unwrap());
    }
    let output = child.wait_with_output().unwrap();
    assert!(output.status.success(), "rosbags could not hash every type");
    let theirs: Vec<(String, String)> = String::from_utf8(output.stdout)
        .unwrap()
        .lines()
        .map(|l| {
            l.split_once(' ')
                .map(|(t, h)| (t.to_owned(), h.to_owned()))
                .unwrap()
        })
        .collect();
    assert_eq!(theirs.len(), types.len());
    for (name, hash) in &theirs {
        assert_eq!(a2v_msgs::type_hash(name).as_ref(), Some(hash), "{name}");
    }
}
