//! The avatar node against Cyclone DDS, driven by the motion generator: a Cyclone subscriber
//! gets the latched topology with the bundled avatar's texture, meshes stamped like the joint
//! states that posed them, and RViz markers; joint states Cyclone sends with unknown names or
//! NaN are logged on /rosout and skipped while the meshes go on. And `a2v avatar build` on a
//! real photo: a .glb the Khronos validator passes, and its preview.

mod common;

use std::io::Write;
use std::process::Stdio;
use std::time::Duration;

use common::*;

#[test]
fn deforms_the_bundled_avatar_by_the_generators_stream_and_skips_bad_joint_states() {
    let domain = 62;
    let (sub, out) = cyclone_subscriber(
        domain,
        &[
            ("/avatar/mesh", "action2video_msgs/msg/DeformedMesh"),
            (
                "/avatar/topology",
                "action2video_msgs/msg/AvatarTopology@latched",
            ),
            ("/rosout", "rcl_interfaces/msg/Log"),
        ],
        0,
        &["--seconds", "10"],
    );
    // Markers and joint states in subscribers of their own: Python takes a second or more to
    // decode a marker (80,268 points and colours) and tens of ms a mesh, which would hold back
    // one loop reading them all. The marker subscriber waits for its two however long that takes.
    let (marker_sub, marker_out) = cyclone_subscriber(
        domain,
        &[("/avatar/marker", "visualization_msgs/msg/Marker")],
        2,
        &[],
    );
    let (joint_sub, joint_out) = cyclone_subscriber(
        domain,
        &[("/joint_states", "sensor_msgs/msg/JointState")],
        0,
        &["--seconds", "10"],
    );
    let mut avatar = a2v(domain)
        .args(["run", "avatar", "--ros-args", "-p", "marker_rate:=0.5"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut generator = a2v(domain)
        .args([
            "--threads",
            "1",
            "run",
            "motion_generator",
            "--ros-args",
            "-p",
            "action:=walk",
            "-p",
            "length:=400",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_secs(4));
    let mut sender = python_command("cyclone_peer.py", domain)
        .args(["pub", "--timeout", "20"])
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut stdin = sender.stdin.take().unwrap();
        let header = serde_json::json!({"stamp": {"sec": 7, "nanosec": 0}, "frame_id": ""});
        for (name, position) in [("no_such_joint", 0.1), ("left_hip_x", f64::NAN)] {
            let state = serde_json::json!({"header": header, "name": [name], "position": [position], "velocity": [], "effort": []});
            // JSON has no NaN (serde writes null); Python's json reads the bare NaN.
            let line = serde_json::json!({"topic": "/joint_states", "type": "sensor_msgs/msg/JointState", "value": state}).to_string().replace("null", "NaN");
            writeln!(stdin, "{line}").unwrap();
        }
    }
    assert!(
        sender.wait().unwrap().success(),
        "Cyclone could not send the bad joint states"
    );
    let lines = received(out, sub);
    let markers: Vec<serde_json::Value> = received(marker_out, marker_sub)
        .into_iter()
        .map(|l| l["value"].clone())
        .collect();
    let joint_states: Vec<serde_json::Value> = received(joint_out, joint_sub)
        .into_iter()
        .map(|l| l["value"].clone())
        .collect();
    for child in [&mut avatar, &mut generator] {
        child.kill().unwrap();
        let _ = child.wait();
    }
    let on = |topic: &str| {
        lines
            .iter()
            .filter(|l| l["topic"] == topic)
            .map(|l| l["value"].clone())
            .collect::<Vec<_>>()
    };

    let topology = on("/avatar/topology");
    assert_eq!(topology.len(), 1, "one latched topology");
    let t = &topology[0];
    let vertices = t["vertex_count"].as_u64().unwrap();
    assert_eq!(vertices, 14_517, "the bundled avatar's render vertices");
    assert_eq!(t["colors"]["len"].as_u64(), Some(vertices));
    assert_eq!(
        (
            t["texture"]["width"].as_u64(),
            t["texture"]["height"].as_u64(),
            t["texture"]["encoding"].as_str()
        ),
        (Some(512), Some(512), Some("rgb8"))
    );
    assert_eq!(t["texture"]["data"]["len"].as_u64(), Some(512 * 512 * 3));

    let meshes = on("/avatar/mesh");
    // Reliable QoS lets the Python subscriber, which turns every 43,551-float mesh into Python
    // objects, hold the stream back; recorded in Rust the node keeps up with the generator's
    // 20 Hz (tests/launch_lifecycle.rs).
    assert!(
        meshes.len() >= 40,
        "only {} meshes in ~6 s of a 20 Hz stream",
        meshes.len()
    );
    let stamp = |m: &serde_json::Value| {
        m["header"]["stamp"]["sec"].as_i64().unwrap() * 1_000_000_000
            + m["header"]["stamp"]["nanosec"].as_i64().unwrap()
    };
    let joint_stamps: std::collections::HashSet<i64> = joint_states.iter().map(stamp).collect();
    let grid = *joint_stamps.iter().min().expect("joint states");
    // Each mesh carries the stamp of the joint state that posed it, in order: on the
    // generator's 50 ms frame grid, and where the joint-state subscriber heard that frame too,
    // the same stamp. (Six processes share two cores here, so that subscriber misses frames.)
    assert!(
        meshes.windows(2).all(|w| stamp(&w[1]) > stamp(&w[0])),
        "mesh stamps out of order"
    );
    assert!(
        meshes.iter().any(|m| joint_stamps.contains(&stamp(m))),
        "no mesh stamped like a heard joint state"
    );
    for m in &meshes {
        assert_eq!(m["positions"]["len"].as_u64(), Some(3 * vertices));
        assert_eq!(m["normals"]["len"].as_u64(), Some(3 * vertices));
        assert_eq!(m["positions"]["finite"], true);
        let off_grid = (stamp(m) - grid).rem_euclid(50_000_000);
        assert!(
            off_grid <= 1 || off_grid >= 49_999_999,
            "a mesh stamped {} off the frames' grid",
            stamp(m)
        );
        // A whole body near the ground. (Not upright to the centimetre: the shipped model's walk
        // crouches and sinks by 15 cm over the first two seconds, and the avatar follows it.)
        let (lo, hi) = (
            m["positions"]["min"][2].as_f64().unwrap(),
            m["positions"]["max"][2].as_f64().unwrap(),
        );
        assert!(
            lo.abs() < 0.4 && (1.2..2.1).contains(&(hi - lo)),
            "z from {lo} to {hi}"
        );
        assert_eq!(m["header"]["frame_id"], "world");
    }

    // Rate-limited to 0.5 Hz of stream time: at the stream's 20 Hz they would be 50 ms apart.
    // (The subscriber stops after two, or after the batch that brought the second.)
    assert!(markers.len() >= 2);
    for pair in markers.windows(2) {
        let apart = stamp(&pair[1]) - stamp(&pair[0]);
        assert!(
            (2_000_000_000..2_100_000_000).contains(&apart),
            "markers {apart} ns apart at 0.5 Hz"
        );
    }
    assert_eq!(markers[0]["type"], 11, "TRIANGLE_LIST");
    assert_eq!(
        markers[0]["points"]["len"].as_u64(),
        markers[0]["colors"]["len"].as_u64()
    );

    let skipped: Vec<String> = on("/rosout")
        .iter()
        .map(|l| l["msg"].as_str().unwrap().to_owned())
        .filter(|m| m.contains("skipped a joint state"))
        .collect();
    assert!(
        skipped.iter().any(|m| m.contains("no_such_joint")),
        "{skipped:?}"
    );
    assert!(
        skipped.iter().any(|m| m.contains("left_hip_x")),
        "{skipped:?}"
    );
    let last_bad = lines
        .iter()
        .rposition(|l| {
            l["topic"] == "/rosout"
                && l["value"]["msg"]
                    .as_str()
                    .unwrap()
                    .contains("skipped a joint state")
        })
        .unwrap();
    assert!(
        lines[last_bad..]
            .iter()
            .any(|l| l["topic"] == "/avatar/mesh"),
        "no meshes after the bad joint states"
    );
}

#[test]
fn an_avatar_built_from_a_real_photo_passes_the_khronos_validator_and_its_preview_shows_the_fit() {
    let dir = scratch_dir("avatar-build");
    let photos = std::path::PathBuf::from(
        std::env::var_os("A2V_TEST_PHOTOS")
            .expect("A2V_TEST_PHOTOS: source the env file scripts/setup.sh prints"),
    );
    let glb = dir.join("b2.glb");
    let out = a2v(0)
        .args([
            "--threads",
            "1",
            "avatar",
            "build",
            "--height",
            "1.8",
            "--preview",
            "--image",
        ])
        .arg(photos.join("basketball2.png"))
        .arg("-o")
        .arg(&glb)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("2 people found: took the one with the hips at"),
        "{stderr}"
    );

    let report = common::gltf::validated(&glb);
    assert_eq!(
        (
            report["info"]["hasSkins"].as_bool(),
            report["info"]["hasTextures"].as_bool()
        ),
        (Some(true), Some(true))
    );
    let avatar = a2v_avatar::formats::gltf::read(&std::fs::read(&glb).unwrap()).unwrap();
    let (lo, hi) = avatar
        .body
        .positions
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p.z), hi.max(p.z))
        });
    assert!(
        (hi - lo - 1.8).abs() < 0.05,
        "{:.2} m tall, asked for 1.8",
        hi - lo
    );

    // The preview: mask, landmarks, fitted body and the avatar's three views. The photo is grey:
    // what is green is the fitted body's outline.
    let sheet = image::open(dir.join("b2.png")).unwrap().to_rgb8();
    assert!(
        sheet.width() > 3 * sheet.height(),
        "{}×{}",
        sheet.width(),
        sheet.height()
    );
    let green = sheet
        .pixels()
        .filter(|p| p.0[1] as i32 > p.0[0] as i32 + 60 && p.0[1] as i32 > p.0[2] as i32 + 60)
        .count();
    assert!(green > 500, "{green} pixels of the fitted body's outline");

    // A refused photo still shows what was found: the astronaut, cut off at the chest.
    let found = dir.join("astronaut.jpg");
    let out = a2v(0)
        .args(["--threads", "1", "avatar", "build", "--image"])
        .arg(photos.join("astronaut.png"))
        .arg("-o")
        .arg(dir.join("a.glb"))
        .arg("--preview")
        .arg(&found)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("cut off") && stderr.contains("ankle"),
        "{stderr}"
    );
    assert!(!dir.join("a.glb").exists());
    let found = image::open(&found).unwrap();
    assert!(
        found.width() > 2 * found.height() - 100,
        "mask and landmarks side by side: {}×{}",
        found.width(),
        found.height()
    );
}
