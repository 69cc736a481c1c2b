//! `a2v-bench bag-read`: `a2v bag info` and `a2v bag play` on a bag of gigabytes, their time
//! and peak memory, beside rosbags (Python) reading the same bag.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use a2v_bag::{BagOptions, BagWriter};
use a2v_msgs::to_cdr;
use anyhow::{ensure, Context as _, Result};

use crate::dds::image;

const IMAGES: &str = "/camera/front/image_raw";
const JOINTS: &str = "/joint_states";

/// Writes a bag of about `gigabytes` (768 KiB images and joint states, at 30 Hz), then times
/// each reader on it.
pub fn bench(dir: &Path, gigabytes: f64, python: Option<&str>) -> Result<String> {
    let bag = dir.join("big");
    let _ = std::fs::remove_dir_all(&bag);
    let frames = write(&bag, gigabytes)?;
    let size: u64 = std::fs::read_dir(&bag)?
        .map(|f| Ok(f?.metadata()?.len()))
        .sum::<Result<u64>>()?;
    let a2v = crate::a2v()?;
    let bag_arg = bag.to_str().context("a bag path that is not UTF-8")?;
    let play = |topics: &[&str]| {
        let mut args = vec!["bag", "play", bag_arg, "--rate", "1000", "--delay", "0"];
        if !topics.is_empty() {
            args.push("--topics");
            args.extend(topics);
        }
        args.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let info = ["bag", "info", bag_arg].map(String::from).to_vec();
    let mut runs = vec![
        // libtorch's libraries, loaded at start, are most of any a2v process's memory.
        (
            "`a2v --version` (the binary's floor)",
            a2v.clone(),
            vec!["--version".to_owned()],
        ),
        ("`a2v bag info`", a2v.clone(), info),
        (
            "`a2v bag play --topics /joint_states`",
            a2v.clone(),
            play(&[JOINTS]),
        ),
        ("`a2v bag play` (every topic)", a2v.clone(), play(&[])),
    ];
    if let Some(python) = python {
        let script = crate::repo().join("tools/bench/rosbags_read.py");
        let script = script.to_string_lossy().into_owned();
        for topic in [JOINTS, ""] {
            let label = if topic.is_empty() {
                "rosbags, every message read"
            } else {
                "rosbags, /joint_states read"
            };
            let args = vec![script.clone(), bag_arg.to_owned(), topic.to_owned()];
            runs.push((label, python.into(), args));
        }
    }
    let mut out = format!(
        "{frames} frames, {:.2} GB in {}\n\n| reader | s | peak RSS MB |\n|---|---|---|\n",
        size as f64 / 1e9,
        bag.display()
    );
    for (label, program, args) in runs {
        let (seconds, peak) = measure(Command::new(&program).args(&args))
            .with_context(|| format!("{label}: {} {}", program.display(), args.join(" ")))?;
        out += &format!("| {label} | {seconds:.2} | {:.0} |\n", peak as f64 / 1e6);
    }
    std::fs::remove_dir_all(&bag)?;
    Ok(out)
}

/// The bag: one 512² rgb8 image and one joint state per 33 ms frame, until it holds `gigabytes`.
fn write(bag: &Path, gigabytes: f64) -> Result<u64> {
    let image = to_cdr(&image(512));
    let joints = to_cdr(&a2v_msgs::sensor_msgs::JointState {
        name: (0..22).map(|i| format!("joint_{i}")).collect(),
        position: vec![0.1; 22],
        ..Default::default()
    });
    let frames = (gigabytes * 1e9 / image.len() as f64).ceil() as u64;
    let mut writer = BagWriter::create(bag, BagOptions::default())?;
    writer.add_topic(IMAGES, "sensor_msgs/msg/Image", vec![])?;
    writer.add_topic(JOINTS, "sensor_msgs/msg/JointState", vec![])?;
    for i in 0..frames {
        let t = 1_000_000_000 + i * 33_333_333;
        writer.write(IMAGES, t, t, &image)?;
        writer.write(JOINTS, t, t, &joints)?;
    }
    writer.close()?;
    Ok(frames)
}

/// Runs the command to its end: its wall time and its peak resident memory (the kernel's
/// high-water mark, VmHWM, read every 5 ms while it runs).
fn measure(command: &mut Command) -> Result<(f64, u64)> {
    let start = Instant::now();
    let mut child = command
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()?;
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break status;
        }
        if let Ok(status) = std::fs::read_to_string(&status_file) {
            peak = peak.max(high_water_mark(&status).unwrap_or(0));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let seconds = start.elapsed().as_secs_f64();
    let mut stderr = String::new();
    if let Some(mut e) = child.stderr.take() {
        std::io::Read::read_to_string(&mut e, &mut stderr)?;
    }
    ensure!(status.success(), "{status}: {stderr}");
    Ok((seconds, peak))
}

/// VmHWM of a /proc/<pid>/status, in bytes.
fn high_water_mark(status: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}
