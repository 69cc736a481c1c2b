//! Whole-graph tests of the launcher: the replay launch file plays the sample bag through the
//! player and records it, in one process and as one process per node; the demo graph, action to
//! video, records every frame of every topic, in one process and as processes, and stops when a
//! node fails; the skeletons graph records every action's generator.

mod common;

use common::bags::*;
use common::*;

fn replay_records_the_sample_bag(domain: u16, extra: &[&str]) {
    let scratch = scratch_dir("launch");
    let out_bag = scratch.join("demo_bag");
    let run = a2v(domain)
        .arg("launch")
        .args(extra)
        .arg(repo("launch_configs/replay.launch.yaml"))
        .arg(format!("bag:={}", repo("bags/sample_walk").display()))
        .arg(format!("output:={}", out_bag.display()))
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "launch failed: {}",
        common::failure(&run)
    );
    // (Written by rosbags, which leaves the type hashes out.)
    let sample = read_bag(&repo("bags/sample_walk"), &["--no-type-hashes"]);
    let recorded = read_with_peers(&out_bag);
    for topic in ["/joint_states", "/tf"] {
        let expected = values_on(&sample, topic);
        let got = values_on(&recorded, topic);
        assert_eq!(expected.len(), 60);
        let missing: Vec<usize> = (0..expected.len())
            .filter(|i| !got.contains(&expected[*i]))
            .collect();
        assert_eq!(
            got.len(),
            expected.len(),
            "{topic}: recorded {} of the {} messages played; missing {missing:?}",
            got.len(),
            expected.len()
        );
        assert!(
            got == expected,
            "{topic} recorded differs from the bag played"
        );
    }
    assert!(
        recorded.iter().any(|m| m["topic"] == "/rosout"),
        "the nodes' logs reach /rosout"
    );
}

#[test]
fn replay_graph_in_one_process_records_what_it_plays() {
    replay_records_the_sample_bag(51, &[]);
}

#[test]
fn replay_graph_as_processes_records_what_it_plays() {
    replay_records_the_sample_bag(52, &["--processes"]);
}

#[test]
fn skeletons_graph_records_a_stream_of_every_action() {
    let scratch = scratch_dir("skeletons");
    let out_bag = scratch.join("bag");
    let run = a2v(56)
        .args(["--threads", "1", "launch"])
        .arg(repo("launch_configs/skeletons.launch.yaml"))
        .args([
            format!("output:={}", out_bag.display()),
            "duration:=5.0".into(),
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "launch failed: {}",
        common::failure(&run)
    );
    let recorded = read_with_peers(&out_bag);
    for action in [
        "walk",
        "walk_turn_left",
        "walk_turn_right",
        "run",
        "wave_both_hands",
        "wave_left_hand",
        "wave_right_hand",
        "raise_up_both_hands",
        "raise_up_left_hand",
        "raise_up_right_hand",
        "bow",
        "bye",
        "byebye",
        "dash",
        "guide",
        "walk_back",
        "walk_left",
        "walk_right",
    ] {
        let joints = values_on(&recorded, &format!("/{action}/joint_states"));
        assert!(
            joints.len() >= 40,
            "/{action}/joint_states: {} messages in 5 s at 20 Hz",
            joints.len()
        );
        let clips = values_on(&recorded, &format!("/{action}/clip_info"));
        assert!(
            clips.first().is_some_and(|c| c["action"] == action),
            "/{action}/clip_info announces its action: {clips:?}"
        );
        assert_eq!(
            values_on(&recorded, &format!("/{action}/robot_description")).len(),
            1,
            "/{action}: one URDF"
        );
    }
    let tf = values_on(&recorded, "/tf");
    let frames: std::collections::BTreeSet<&str> = tf
        .iter()
        .flat_map(|m| m["transforms"].as_array().unwrap())
        .map(|t| t["child_frame_id"].as_str().unwrap())
        .collect();
    assert!(
        frames.contains("walk/base_link") && frames.contains("bow/left_knee_x_link"),
        "tf frames are prefixed per action"
    );
}

const VIEWS: [&str; 4] = ["front", "left", "back", "right"];

/// The demo graph for two actions of `length` frames, small views of the untextured template
/// (one skin colour, which the checks can tell from sky and ground), with the launcher's `flags`
/// and more launch arguments; returns the output folder.
fn run_demo(domain: u16, length: usize, flags: &[&str], more: &[&str]) -> Scratch {
    let out = scratch_dir("demo");
    let args = [
        format!("out:={}", out.display()),
        "actions:=walk,jump".into(),
        format!("length:={length}"),
        "size:=96".into(),
        "avatar:=template".into(),
        "marker_rate:=0".into(),
        "video:=gif".into(),
    ];
    let run = a2v(domain)
        .args(["--threads", "1", "launch"])
        .args(flags)
        .arg(repo("launch_configs/demo.launch.yaml"))
        .args(args)
        .args(more)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "launch failed: {}",
        common::failure(&run)
    );
    out
}

#[test]
fn demo_graph_records_every_frame_from_action_to_images() {
    let n = 12;
    let out = run_demo(58, n, &[], &[]);
    let recorded = read_with_peers(&out.join("bag"));
    let joints = values_on(&recorded, "/joint_states");
    assert_eq!(joints.len(), 2 * n, "two clips of {n} frames");
    let clips = values_on(&recorded, "/clip_info");
    assert_eq!(
        clips
            .iter()
            .map(|c| c["action"].as_str().unwrap())
            .collect::<Vec<_>>(),
        ["walk", "jump"]
    );
    let meshes = values_on(&recorded, "/avatar/mesh");
    assert_eq!(meshes.len(), 2 * n, "a mesh per joint state");
    let stamps: Vec<(i64, i64)> = joints.iter().map(stamp_of).collect();
    assert_eq!(
        meshes.iter().map(stamp_of).collect::<Vec<_>>(),
        stamps,
        "meshes stamped like the joint states, in order"
    );
    let tf: Vec<serde_json::Value> = values_on(&recorded, "/tf")
        .iter()
        .flat_map(|m| m["transforms"].as_array().unwrap().clone())
        .collect();
    for view in VIEWS {
        let images = values_on(&recorded, &format!("/camera/{view}/image_raw"));
        let infos = values_on(&recorded, &format!("/camera/{view}/camera_info"));
        // Every frame, every view, stamped alike: the views line up in the bag.
        assert_eq!(
            images.iter().map(stamp_of).collect::<Vec<_>>(),
            stamps,
            "/camera/{view}/image_raw"
        );
        assert_eq!(
            infos.iter().map(stamp_of).collect::<Vec<_>>(),
            stamps,
            "/camera/{view}/camera_info"
        );
        for (frame, (image, info)) in images.iter().zip(&infos).enumerate().step_by(5) {
            body_where_the_mesh_projects(view, image, info, &meshes[frame], &tf);
        }
    }
    // The videos and the contact sheet (every 6th frame × 4 views).
    use image::AnimationDecoder as _;
    for view in VIEWS {
        let gif = std::fs::File::open(out.join(format!("videos/{view}.gif"))).unwrap();
        let frames = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(gif))
            .unwrap()
            .into_frames()
            .collect_frames()
            .unwrap();
        assert_eq!(frames.len(), 2 * n, "{view}.gif");
        // Each frame as shown (laid over the one before) is the recorded image, to the palette's
        // few levels: what a frame leaves out is what stayed.
        for (k, (frame, image)) in frames
            .iter()
            .zip(values_on(&recorded, &format!("/camera/{view}/image_raw")))
            .enumerate()
        {
            let data = image["data"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap() as i64);
            let shown = frame
                .buffer()
                .pixels()
                .flat_map(|p| [p[0], p[1], p[2]].map(i64::from));
            let errors: Vec<i64> = shown.zip(data).map(|(a, b)| (a - b).abs()).collect();
            let mean = errors.iter().sum::<i64>() as f64 / errors.len() as f64;
            assert!(
                errors.len() == 96 * 96 * 3 && mean < 3.0,
                "{view}.gif frame {k}: mean error {mean} over {} values",
                errors.len()
            );
        }
    }
    let sheet = image::open(out.join("videos/contact_sheet.png")).unwrap();
    assert_eq!(
        (sheet.width(), sheet.height()),
        (160 * (2 * n as u32).div_ceil(6), 4 * 160)
    );
}

/// Skin-coloured pixels (the template's one colour) where the
/// mesh projects through the camera's K and its optical frame on /tf, and nowhere else.
fn body_where_the_mesh_projects(
    view: &str,
    image: &serde_json::Value,
    info: &serde_json::Value,
    mesh: &serde_json::Value,
    tf: &[serde_json::Value],
) {
    use nalgebra::{Quaternion, UnitQuaternion, Vector3};
    let (w, h) = (
        image["width"].as_u64().unwrap() as usize,
        image["height"].as_u64().unwrap() as usize,
    );
    let k: Vec<f64> = info["k"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let frame = format!("{view}_optical_frame");
    let camera = tf
        .iter()
        .find(|t| t["child_frame_id"] == frame.as_str() && stamp_of(t) == stamp_of(image))
        .unwrap_or_else(|| panic!("no {frame} on /tf at the image's stamp"));
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let (t, q) = (
        &camera["transform"]["translation"],
        &camera["transform"]["rotation"],
    );
    let rotation = UnitQuaternion::from_quaternion(Quaternion::new(
        f(&q["w"]),
        f(&q["x"]),
        f(&q["y"]),
        f(&q["z"]),
    ));
    let origin = Vector3::new(f(&t["x"]), f(&t["y"]), f(&t["z"]));
    let positions: Vec<f64> = mesh["positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    let mut projected = vec![false; w * h];
    for p in positions.chunks_exact(3) {
        let c = rotation.inverse() * (Vector3::new(p[0], p[1], p[2]) - origin);
        assert!(c.z > 0.3, "{view}: a vertex behind the camera");
        let (u, v) = (k[0] * c.x / c.z + k[2], k[4] * c.y / c.z + k[5]);
        assert!(
            u >= 0.0 && v >= 0.0 && u < w as f64 && v < h as f64,
            "{view}: the body leaves the frame at ({u:.1}, {v:.1})"
        );
        // The vertex's pixel and its neighbours (vertices lie up to a pixel apart).
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                let (x, y) = (u as i64 + dx, v as i64 + dy);
                if (0..w as i64).contains(&x) && (0..h as i64).contains(&y) {
                    projected[y as usize * w + x as usize] = true;
                }
            }
        }
    }
    let data: Vec<u8> = image["data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as u8)
        .collect();
    // Warm against the grey ground (red over blue at most 1.1 there, under the warm sun) and
    // the blue sky, lit or in shadow.
    let skin: Vec<usize> = (0..w * h)
        .filter(|&i| {
            let [r, g, b] = [0, 1, 2].map(|k| data[3 * i + k] as f64);
            r > 30.0 && r > g && r > 1.22 * b
        })
        .collect();
    let outside = skin.iter().filter(|&&i| !projected[i]).count();
    let covered = projected.iter().filter(|&&p| p).count();
    // (The projection is dilated by a pixel, and the side in shadow is too dark to tell.)
    assert!(
        skin.len() * 4 > covered,
        "{view}: {} skin pixels where {covered} pixels hold the mesh",
        skin.len()
    );
    assert!(
        outside * 50 <= skin.len(),
        "{view}: {outside} of {} skin pixels away from the mesh",
        skin.len()
    );
    let rows = |pixels: &mut dyn Iterator<Item = usize>| {
        pixels.fold((h, 0), |(lo, hi), i| (lo.min(i / w), hi.max(i / w)))
    };
    let (mesh_top, mesh_bottom) = rows(&mut (0..w * h).filter(|&i| projected[i]));
    let (skin_top, skin_bottom) = rows(&mut skin.iter().copied());
    assert!(
        (skin_bottom - skin_top) * 10 >= (mesh_bottom - mesh_top) * 8,
        "{view}: skin rows {skin_top}..{skin_bottom}, mesh rows {mesh_top}..{mesh_bottom}"
    );
}

#[test]
fn demo_graph_in_real_time_records_every_joint_state_and_mesh() {
    // Streaming on the clock, the generator waits for its readers (the avatar and the recorder)
    // before its first frame; the renderer may skip meshes, never invent them.
    let n = 12;
    let out = run_demo(60, n, &[], &["pace:=", "every_mesh:=false"]);
    let recorded = read_with_peers(&out.join("bag"));
    let stamps: Vec<(i64, i64)> = values_on(&recorded, "/joint_states")
        .iter()
        .map(stamp_of)
        .collect();
    assert_eq!(stamps.len(), 2 * n, "two clips of {n} frames");
    assert_eq!(
        values_on(&recorded, "/avatar/mesh")
            .iter()
            .map(stamp_of)
            .collect::<Vec<_>>(),
        stamps,
        "a mesh per joint state"
    );
    let drawn: Vec<(i64, i64)> = values_on(&recorded, "/camera/front/image_raw")
        .iter()
        .map(stamp_of)
        .collect();
    assert!(
        !drawn.is_empty() && drawn.iter().all(|s| stamps.contains(s)),
        "images stamped like meshes: {drawn:?}"
    );
    // Catching up draws queued meshes in turn: never one twice, never out of order.
    assert!(
        drawn.windows(2).all(|w| w[0] < w[1]),
        "images out of order: {drawn:?}"
    );
}

/// A node that fails stops the demo graph, its error the launch's: without that, the generator
/// went on waiting five seconds for each frame's images from a renderer that had gone.
#[test]
fn demo_graph_stops_when_a_node_fails() {
    let n = 12;
    let out = scratch_dir("demo_fails");
    let args = [
        format!("out:={}", out.display()),
        format!("length:={n}"),
        "size:=96".into(),
        "avatar:=template".into(),
        "marker_rate:=0".into(),
        "video:=gif".into(),
        "cameras:=/nonexistent/cameras.yaml".into(),
    ];
    let run = a2v(67)
        .args(["--threads", "1", "launch"])
        .arg(repo("launch_configs/demo.launch.yaml"))
        .args(args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        !run.status.success()
            && stderr.contains("node /renderer")
            && stderr.contains("/nonexistent/cameras.yaml"),
        "{stderr}"
    );
    // The recorder closed its bag on the way out, before the clips were through.
    let joints = values_on(&read_with_peers(&out.join("bag")), "/joint_states");
    assert!(
        joints.len() < 2 * n,
        "{} joint states: the graph ran on",
        joints.len()
    );
}

#[test]
fn demo_graph_as_processes_records_every_frame_too() {
    let n = 8;
    let out = run_demo(59, n, &["--processes"], &[]);
    let recorded = read_with_peers(&out.join("bag"));
    let stamps: Vec<(i64, i64)> = values_on(&recorded, "/joint_states")
        .iter()
        .map(stamp_of)
        .collect();
    assert_eq!(stamps.len(), 2 * n);
    for topic in [
        "/avatar/mesh",
        "/camera/front/image_raw",
        "/camera/left/image_raw",
        "/camera/back/camera_info",
        "/camera/right/image_raw",
    ] {
        assert_eq!(
            values_on(&recorded, topic)
                .iter()
                .map(stamp_of)
                .collect::<Vec<_>>(),
            stamps,
            "{topic}"
        );
    }
}
