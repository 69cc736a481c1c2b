//! `a2v-bench soak`: the demo graph for minutes in real time, each node a process of its own
//! (`--processes`), its RSS and CPU sampled every few seconds; at the end, the frames
//! streamed, drawn and recorded. Memory that grows, CPU that climbs or frames that go missing
//! show in its table; every sample is kept in `soak.csv`.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _, Result};

pub struct Soak {
    pub launch: PathBuf,
    pub minutes: f64,
    pub rate: f64,
    pub size: u32,
    pub interval: Duration,
    pub out: PathBuf,
}

/// One node's readings: (seconds since streaming began, RSS in bytes, CPU in ns so far).
type Samples = Vec<(f64, u64, u64)>;

/// The demo's three actions in turn, one clip each, as long as the soak.
const ACTIONS: usize = 3;

pub fn soak(s: &Soak) -> Result<String> {
    let _ = std::fs::remove_dir_all(&s.out);
    std::fs::create_dir_all(&s.out)?;
    let length = (s.rate * s.minutes * 60.0 / ACTIONS as f64).round() as usize;
    let log_path = s.out.join("launch.log");
    let mut launcher = Command::new(crate::a2v()?)
        .args(["--threads", "1", "launch", "--processes"])
        .arg(&s.launch)
        .args([
            "pace:=".to_owned(),
            format!("rate:={}", s.rate),
            "every_mesh:=false".into(),
            "video:=gif".into(),
            format!("size:={}", s.size),
            format!("length:={length}"),
            format!("out:={}", s.out.join("run").display()),
        ])
        .env("ROS_DOMAIN_ID", "94")
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log_path)?)
        .spawn()?;
    let said = || std::fs::read_to_string(&log_path).unwrap_or_default();
    let started = Instant::now();
    while !said().contains("streaming '") {
        if launcher.try_wait()?.is_some() || started.elapsed() > Duration::from_secs(300) {
            bail!("the graph never streamed; see {}", log_path.display());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let nodes: BTreeMap<String, u32> = a2v_graph::launcher::launched_processes(launcher.id())
        .into_iter()
        .collect();
    if nodes.is_empty() {
        bail!("no node processes under the launcher {}", launcher.id());
    }
    let total = Duration::from_secs_f64(s.minutes * 60.0);
    let (t0, mut samples) = (Instant::now(), BTreeMap::<String, Samples>::new());
    let mut next = t0;
    while launcher.try_wait()?.is_none() {
        let t = t0.elapsed().as_secs_f64();
        for (name, pid) in &nodes {
            if let (Ok(rss), Ok(cpu)) = (rss_bytes(*pid), crate::stream::cpu_ns(*pid)) {
                samples.entry(name.clone()).or_default().push((t, rss, cpu));
            }
        }
        let done = (t / total.as_secs_f64()).min(1.0);
        eprint!(
            "\r[soak] {:>5.1} of {:.0} min ({:>3.0} %), {:.1} min left",
            t / 60.0,
            s.minutes,
            done * 100.0,
            (total.as_secs_f64() - t).max(0.0) / 60.0
        );
        next += s.interval;
        std::thread::sleep(next.saturating_duration_since(Instant::now()));
    }
    eprintln!();
    let status = launcher.wait()?;
    if !status.success() {
        bail!("the launch failed ({status}); see {}", log_path.display());
    }
    write_csv(&s.out.join("soak.csv"), &samples)?;
    let frames = frames(&said(), &s.out.join("run/bag"), length * ACTIONS)?;
    Ok(report(s, &samples, &frames))
}

fn rss_bytes(pid: u32) -> Result<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status"))?;
    let kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .context("no VmRSS")?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()?;
    Ok(kb * 1024)
}

fn write_csv(path: &Path, samples: &BTreeMap<String, Samples>) -> Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "node,seconds,rss_bytes,cpu_ns")?;
    for (name, rows) in samples {
        for (t, rss, cpu) in rows {
            writeln!(f, "{name},{t:.1},{rss},{cpu}")?;
        }
    }
    Ok(())
}

struct Frames {
    streamed: usize,
    drawn: usize,
    /// Messages in the bag, by topic.
    recorded: BTreeMap<String, usize>,
}

/// The renderer's count of frames drawn (its last words) and the bag's counts (`bag info`).
fn frames(said: &str, bag: &Path, streamed: usize) -> Result<Frames> {
    let drawn = said
        .lines()
        .filter_map(|l| l.split("]: rendered ").nth(1))
        .find_map(|rest| rest.split(' ').next()?.parse().ok())
        .context("the renderer never said how many frames it drew")?;
    let info = Command::new(crate::a2v()?)
        .args(["bag", "info"])
        .arg(bag)
        .output()?;
    let text = String::from_utf8_lossy(&info.stdout);
    let recorded = text
        .lines()
        .filter_map(|l| {
            let topic = l.split("Topic: ").nth(1)?.split(' ').next()?;
            let count = l.split("Count: ").nth(1)?.split(' ').next()?.parse().ok()?;
            Some((topic.to_owned(), count))
        })
        .collect();
    Ok(Frames {
        streamed,
        drawn,
        recorded,
    })
}

fn report(s: &Soak, samples: &BTreeMap<String, Samples>, frames: &Frames) -> String {
    // The first minute (or tenth) is warm-up: caches filled, the first clip's model run.
    let warm = (s.minutes * 6.0).min(60.0);
    let mut table = "| node | RSS after warm-up (MB) | RSS at the end (MB) | growth | peak RSS (MB) | CPU (% of a core), per minute: first, last, lowest, highest |\n|---|---|---|---|---|---|\n".to_owned();
    for (name, rows) in samples {
        let after: Vec<&(f64, u64, u64)> = rows.iter().filter(|r| r.0 >= warm).collect();
        let (Some(first), Some(last)) = (after.first(), after.last()) else {
            continue;
        };
        let mb = |b: u64| b as f64 / 1e6;
        let peak = rows.iter().map(|r| r.1).max().unwrap_or(0);
        let minutes = per_minute_cpu(&after);
        let (lo, hi) = minutes
            .iter()
            .fold((f64::INFINITY, 0f64), |(a, b), &v| (a.min(v), b.max(v)));
        table += &format!(
            "| {name} | {:.0} | {:.0} | {:+.1} % | {:.0} | {} |\n",
            mb(first.1),
            mb(last.1),
            (last.1 as f64 / first.1 as f64 - 1.0) * 100.0,
            mb(peak),
            match (minutes.first(), minutes.last()) {
                (Some(a), Some(b)) => format!("{a:.0}, {b:.0}, {lo:.0}, {hi:.0}"),
                _ => "(under a minute)".into(),
            }
        );
    }
    let count = |topic: &str| frames.recorded.get(topic).copied().unwrap_or(0);
    format!(
        "{} for {} min at {} Hz in real time, {}² views, each node a process (`--processes`), sampled every {:?}; warm-up the first {warm:.0} s:\n\n{table}\nFrames: {} streamed; the renderer drew {}; the bag holds {} joint states, {} meshes, {} front images and {} front camera infos.\n",
        s.launch.display(),
        s.minutes,
        s.rate,
        s.size,
        s.interval,
        frames.streamed,
        frames.drawn,
        count("/joint_states"),
        count("/avatar/mesh"),
        count("/camera/front/image_raw"),
        count("/camera/front/camera_info"),
    )
}

/// CPU in % of one core over each whole minute of the samples.
fn per_minute_cpu(rows: &[&(f64, u64, u64)]) -> Vec<f64> {
    let Some(start) = rows.first() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut from = *start;
    for r in rows {
        if r.0 - from.0 >= 60.0 {
            out.push((r.2 - from.2) as f64 / 1e9 / (r.0 - from.0) * 100.0);
            from = *r;
        }
    }
    out
}
