//! `a2v-bench zenoh`: the image streams of `a2v-bench dds` over Zenoh, as rmw_zenoh carries
//! them, through one `a2v zenohd` router on a loopback port of its own: ours → ours
//! (crates/zenoh both ends), ours → eclipse-zenoh, and eclipse-zenoh → eclipse-zenoh (the
//! Python peer's own pair, the baseline, in the same run). Reliable, blocking when congested.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

use a2v_msgs::sensor_msgs::Image;
use a2v_msgs::Message as _;
use a2v_zenoh::{EntityKind, Qos, Session, TopicInfo};
use anyhow::{bail, Context as _, Result};

use crate::dds::{image, python_result, Outcome, StreamSpec};

const ENDPOINT: &str = "tcp/127.0.0.1:7480";
const RELIABLE: Qos = Qos {
    reliable: true,
    transient_local: false,
    keep_all: false,
    depth: 10,
};

/// The router, stopped when dropped.
struct Router(Child);

impl Drop for Router {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn router() -> Result<Router> {
    let a2v = std::env::current_exe()?.with_file_name("a2v");
    let mut child = Command::new(a2v)
        .arg("zenohd")
        .env(
            "ZENOH_CONFIG_OVERRIDE",
            format!("listen/endpoints=[\"{ENDPOINT}\"]"),
        )
        .stderr(Stdio::piped())
        .spawn()?;
    let mut said = String::new();
    BufReader::new(child.stderr.take().unwrap()).read_line(&mut said)?;
    if !said.contains("listening on") {
        bail!("the Zenoh router did not start: {said}");
    }
    Ok(Router(child))
}

fn session() -> Result<Session> {
    let connect = format!("connect/endpoints=[\"{ENDPOINT}\"]");
    let config = a2v_zenoh::config::session_from_vars(|name| {
        (name == "ZENOH_CONFIG_OVERRIDE").then(|| connect.clone())
    })?;
    Session::with_config(0, config)
}

fn topic(k: usize) -> TopicInfo {
    TopicInfo {
        name: format!("/bench/image_{k}"),
        dds_type: Image::dds_type_name(),
        type_hash: a2v_msgs::type_hash(Image::TYPE_NAME).expect("Image's hash"),
        qos: RELIABLE,
    }
}

fn now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

/// The stamp of an Image's CDR, where its header begins (after the encapsulation).
fn stamp_ns(cdr: &[u8]) -> i64 {
    let sec = i32::from_le_bytes(cdr[4..8].try_into().unwrap()) as i64;
    let nanosec = u32::from_le_bytes(cdr[8..12].try_into().unwrap()) as i64;
    sec * 1_000_000_000 + nanosec
}

async fn publish_ours(spec: StreamSpec) -> Result<()> {
    let session = session()?;
    let node = session.node("", "/", "bench_pub")?;
    let mut publishers = Vec::new();
    for k in 0..spec.streams {
        publishers.push(node.publisher(topic(k))?);
    }
    let subscribed = |g: &a2v_zenoh::Graph| {
        (0..spec.streams).all(|k| g.count(EntityKind::Subscription, &topic(k).name, None) > 0)
    };
    tokio::time::timeout(
        Duration::from_secs(20),
        session.graph().wait_until(subscribed),
    )
    .await
    .context("no subscriber on the benchmark topics")?;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let mut cdr = a2v_msgs::to_cdr(&image(spec.size));
    let start = tokio::time::Instant::now();
    for i in 0..spec.count() {
        tokio::time::sleep_until(start + Duration::from_secs_f64(i as f64 / spec.rate)).await;
        for p in &publishers {
            let now = now_ns();
            cdr[4..8].copy_from_slice(&((now / 1_000_000_000) as i32).to_le_bytes());
            cdr[8..12].copy_from_slice(&((now % 1_000_000_000) as u32).to_le_bytes());
            p.put(cdr.clone()).await?;
        }
    }
    tokio::time::sleep(Duration::from_secs(2)).await;
    Ok(())
}

async fn receive_ours(spec: StreamSpec, limit: Duration) -> Result<(usize, f64, Vec<u64>)> {
    let session = session()?;
    let node = session.node("", "/", "bench_sub")?;
    let (tx, mut rx) = tokio::sync::mpsc::unbounded_channel();
    let mut tasks = Vec::new();
    for k in 0..spec.streams {
        let subscriber = node.subscriber(topic(k))?;
        let tx = tx.clone();
        tasks.push(tokio::spawn(async move {
            while let Some(Ok(sample)) = subscriber.recv().await {
                let _ = tx.send((now_ns() - stamp_ns(&sample.cdr)).max(0) as u64);
            }
        }));
    }
    let total = spec.streams * spec.count();
    let (mut latency, mut first, mut last) = (Vec::with_capacity(total), None, None);
    let deadline = tokio::time::Instant::now() + limit;
    while latency.len() < total {
        match tokio::time::timeout_at(deadline, rx.recv()).await {
            Ok(Some(age)) => {
                latency.push(age);
                first.get_or_insert_with(Instant::now);
                last = Some(Instant::now());
            }
            _ => break,
        }
    }
    tasks.iter().for_each(tokio::task::JoinHandle::abort);
    let span = first
        .zip(last)
        .map_or(0.0, |(f, l)| l.duration_since(f).as_secs_f64());
    Ok((latency.len(), span + 1.0 / spec.rate, latency))
}

fn python_peer(
    repo: &Path,
    mode: &str,
    spec: StreamSpec,
) -> Result<(Child, BufReader<ChildStdout>)> {
    let python = std::env::var("A2V_PYTHON")
        .context("A2V_PYTHON is unset: source the env file scripts/setup.sh prints")?;
    let mut child = Command::new(python)
        .arg(repo.join("tests/interop/zenoh_bench.py"))
        .args([mode, ENDPOINT])
        .args(["--streams", &spec.streams.to_string()])
        .args(["--count", &spec.count().to_string()])
        .args([
            "--size",
            &spec.size.to_string(),
            "--rate",
            &spec.rate.to_string(),
        ])
        .args(["--timeout", &(spec.seconds + 20.0).to_string()])
        .stdout(Stdio::piped())
        .spawn()?;
    let mut out = BufReader::new(child.stdout.take().unwrap());
    if mode == "sub" {
        let mut line = String::new();
        out.read_line(&mut line)?;
        if !line.contains("ready") {
            bail!("the eclipse-zenoh benchmark subscriber did not start");
        }
    }
    Ok((child, out))
}

/// One row per path and spec, printed as measured.
pub async fn zenoh(repo: &Path, specs: &[StreamSpec]) -> Result<()> {
    let _router = router()?;
    for &spec in specs {
        let limit = Duration::from_secs_f64(spec.seconds + 20.0);
        let outcome = |path, (received, seconds, latency_ns)| Outcome {
            path,
            spec,
            received,
            seconds,
            latency_ns,
            udp_drops: None,
        };
        let receiving = tokio::spawn(receive_ours(spec, limit));
        publish_ours(spec).await?;
        println!(
            "{}",
            outcome("ours → ours (Zenoh)", receiving.await??).row()
        );

        let (child, out) = python_peer(repo, "sub", spec)?;
        publish_ours(spec).await?;
        println!(
            "{}",
            outcome("ours → eclipse-zenoh", python_result(child, out, spec)?).row()
        );

        let (child, out) = python_peer(repo, "sub", spec)?;
        // (Its output held open: it prints a line at the end.)
        let (publisher, _said) = python_peer(repo, "pub", spec)?;
        let result = python_result(child, out, spec)?;
        wait(publisher)?;
        println!("{}", outcome("eclipse-zenoh → eclipse-zenoh", result).row());
    }
    Ok(())
}

fn wait(mut child: Child) -> Result<()> {
    let status = child.wait()?;
    if !status.success() {
        bail!("the eclipse-zenoh publisher failed: {status}");
    }
    Ok(())
}
