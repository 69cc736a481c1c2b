//! Whole-graph tests of the launcher's lifecycle: nodes in one process hear each other, SIGINT
//! closes the bag cleanly and reaches every node process, unknown parameters are refused.

mod common;

use std::time::Duration;

use common::bags::*;
use common::*;

#[test]
fn nodes_in_one_process_hear_each_other() {
    // The avatar hears the generator it shares a process with (each node has a participant of
    // its own), and the recorder hears them both.
    let scratch = scratch_dir("avatar");
    let out_bag = scratch.join("avatar_bag");
    let run = a2v(57)
        .args(["--threads", "1", "launch"])
        .arg(repo("launch_configs/avatar.launch.yaml"))
        .args([
            format!("output:={}", out_bag.display()),
            "duration:=4.0".into(),
            "avatar:=template".into(),
            "resolution:=3pc".into(),
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "launch failed: {}",
        common::failure(&run)
    );
    let recorded = read_with_peers(&out_bag);
    let topology = values_on(&recorded, "/avatar/topology");
    assert_eq!(topology.len(), 1, "one latched topology");
    let vertices = topology[0]["vertex_count"].as_u64().unwrap() as usize;
    let meshes = values_on(&recorded, "/avatar/mesh");
    assert!(
        meshes.len() >= 30,
        "/avatar/mesh: {} messages in 4 s at 20 Hz",
        meshes.len()
    );
    let joint_stamps: Vec<(i64, i64)> = values_on(&recorded, "/joint_states")
        .iter()
        .map(stamp_of)
        .collect();
    // The recorder matches each stream in its own time and stops them all at once: a mesh made
    // from a joint state sent before it heard /joint_states, or left unwritten at the stop, has
    // no twin in the bag. Between the first and the last recorded joint state, every mesh has.
    let (first, last) = (
        *joint_stamps.iter().min().expect("joint states recorded"),
        *joint_stamps.iter().max().unwrap(),
    );
    let mut twins = 0;
    for m in &meshes {
        assert_eq!(m["positions"].as_array().unwrap().len(), 3 * vertices);
        let stamp = stamp_of(m);
        if (first..=last).contains(&stamp) {
            assert!(
                joint_stamps.contains(&stamp),
                "a mesh stamped {stamp:?}, like no joint state recorded ({first:?} to {last:?})"
            );
            twins += 1;
        }
    }
    assert!(
        twins >= 30,
        "{twins} meshes stamped like recorded joint states"
    );
}

#[test]
fn sigint_closes_the_bag_cleanly() {
    let domain = 53;
    let scratch = scratch_dir("sigint");
    let out_bag = scratch.join("bag");
    let child = a2v(domain)
        .args(["run", "recorder", "--ros-args", "-p"])
        .arg(format!("output:={}", out_bag.display()))
        .args(["-p", "topics:=[/joint_states]"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let player = a2v(domain)
        .args(["bag", "play"])
        .arg(repo("bags/sample_walk"))
        .args([
            "--wait-for-subscribers",
            "10",
            "--delay",
            "0.3",
            "--topics",
            "/joint_states",
        ])
        .output()
        .unwrap();
    assert!(player.status.success());
    std::thread::sleep(Duration::from_millis(300));
    let pid = child.id().to_string();
    assert!(std::process::Command::new("kill")
        .args(["-INT", &pid])
        .status()
        .unwrap()
        .success());
    let out = wait_output(child, Duration::from_secs(10));
    assert!(
        out.status.success(),
        "the recorder did not exit cleanly on SIGINT: {}",
        common::failure(&out)
    );
    let scan = a2v_bag::reader::contents(&out_bag.join("bag_0.mcap")).unwrap();
    assert!(
        scan.has_summary && scan.truncated.is_none(),
        "SIGINT must leave a finished file (summary and footer)"
    );
    assert_eq!(read_with_peers(&out_bag).len(), 60);
}

#[test]
fn unknown_parameters_are_refused_with_the_known_ones() {
    let out = a2v(54)
        .args(["run", "recorder", "--ros-args", "-p", "outptu:=x"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no parameter 'outptu'") && err.contains("output"),
        "{err}"
    );
    let out = a2v(54)
        .args(["run", "player", "--ros-args", "-p", "rate:=fast"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stderr).contains("expects double, got string \"fast\""));
}

#[test]
fn sigint_to_the_launcher_reaches_every_node_process() {
    let domain = 55;
    let dir = scratch_dir("launch-sigint");
    let out_bag = dir.join("bag");
    let launch_file = dir.join("record.launch.yaml");
    std::fs::write(
        &launch_file,
        format!(
            "launch:\n- node:\n    pkg: a2v\n    exec: recorder\n    param:\n    - {{name: output, value: {}}}\n    - {{name: topics, value: [/joint_states]}}\n",
            out_bag.display()
        ),
    )
    .unwrap();
    let launcher = a2v(domain)
        .args(["launch", "--processes"])
        .arg(&launch_file)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let player = a2v(domain)
        .args(["bag", "play"])
        .arg(repo("bags/sample_walk"))
        .args([
            "--wait-for-subscribers",
            "10",
            "--delay",
            "0.3",
            "--topics",
            "/joint_states",
        ])
        .output()
        .unwrap();
    assert!(player.status.success());
    std::thread::sleep(Duration::from_millis(300));
    assert!(std::process::Command::new("kill")
        .args(["-INT", &launcher.id().to_string()])
        .status()
        .unwrap()
        .success());
    let out = wait_output(launcher, Duration::from_secs(10));
    assert!(out.status.success(), "launcher: {}", common::failure(&out));
    let scan = a2v_bag::reader::contents(&out_bag.join("bag_0.mcap")).unwrap();
    assert!(
        scan.has_summary,
        "the recorder process finished its bag on the forwarded SIGINT"
    );
    assert_eq!(scan.message_count, 60);
}
