//! `a2v-bench dds`: image streams on loopback, reliable: ours→ours, ours→Cyclone and
//! Cyclone→Cyclone, ours→Fast DDS, Fast DDS→ours and Fast DDS→Fast DDS (the peers' own pairs
//! are the baselines, in the same run; Fast DDS→Fast DDS also over UDPv4 only, the transport
//! ours→Fast DDS has, since on one host Fast DDS prefers shared memory), and with DDS Security
//! (SROS2's governance: everything encrypted) ours→ours, ours→Fast DDS and Fast DDS→Fast DDS;
//! with delivery, delivery within 100 ms, throughput, latency, and the datagrams the kernel
//! dropped for full socket receive buffers meanwhile.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use a2v_graph::{qos, Discovery, Node, NodeArgs, Shutdown};
use a2v_msgs::builtin_interfaces::Time;
use a2v_msgs::sensor_msgs::Image;
use a2v_msgs::std_msgs::Header;
use a2v_msgs::Message as _;
use anyhow::{bail, Context as _, Result};
use futures::StreamExt;

#[derive(Clone, Copy, Debug)]
pub struct StreamSpec {
    pub size: u32,
    pub streams: usize,
    pub rate: f64,
    pub seconds: f64,
    /// Our publishers spread the streams evenly over each period.
    pub stagger: bool,
}

impl StreamSpec {
    pub fn count(&self) -> usize {
        (self.rate * self.seconds).round() as usize
    }
    /// `SIZExSTREAMSxHZ`, as `--streams` takes it: `1024x1x30`.
    pub fn parse_shape(text: &str) -> Result<(u32, usize, f64), String> {
        let parts: Vec<&str> = text.split('x').collect();
        let bad = || format!("{text:?} is not SIZExSTREAMSxHZ (e.g. 1024x1x30)");
        let [size, streams, rate] = parts[..] else {
            return Err(bad());
        };
        match (size.parse(), streams.parse(), rate.parse::<f64>()) {
            (Ok(size), Ok(streams), Ok(rate)) if streams > 0 && rate > 0.0 => {
                Ok((size, streams, rate))
            }
            _ => Err(bad()),
        }
    }
    fn bytes(&self) -> usize {
        (self.size * self.size * 3) as usize
    }
}

pub struct Outcome {
    pub path: &'static str,
    pub spec: StreamSpec,
    pub received: usize,
    /// From the first message received to the last, plus one period.
    pub seconds: f64,
    pub latency_ns: Vec<u64>,
    /// UDP datagrams the kernel dropped for a full socket receive buffer meanwhile (DDS only).
    pub udp_drops: Option<u64>,
}

impl Outcome {
    pub fn row(&self) -> String {
        let sent = self.spec.streams * self.spec.count();
        let mut lat = self.latency_ns.clone();
        lat.sort_unstable();
        let pct = |p: f64| {
            lat.get(((lat.len() as f64 - 1.0) * p).round() as usize)
                .map(|&ns| format!("{:.1}", ns as f64 / 1e6))
                .unwrap_or("–".into())
        };
        let mbps = self.received as f64 * self.spec.bytes() as f64 / self.seconds.max(1e-9) / 1e6;
        let in_time = lat.iter().filter(|&&ns| ns <= 100_000_000).count();
        format!(
            "| {} | {}×{} | {} × {} Hz | {}/{} | {}/{} | {:.1} | {:.1} | {} | {} |",
            self.path,
            self.spec.size,
            self.spec.size,
            self.spec.streams,
            self.spec.rate,
            self.received,
            sent,
            in_time,
            sent,
            self.received as f64 / self.seconds.max(1e-9),
            mbps,
            pct(0.5),
            pct(0.99)
        ) + &self.udp_drops.map_or(String::new(), |n| format!(" {n} |"))
    }
}

/// The kernel's count of UDP datagrams dropped for a full receive buffer (`RcvbufErrors` in
/// /proc/net/snmp), for every socket of this network namespace.
fn udp_receive_buffer_errors() -> u64 {
    let snmp = std::fs::read_to_string("/proc/net/snmp").unwrap_or_default();
    let mut udp = snmp.lines().filter(|l| l.starts_with("Udp: "));
    let (Some(names), Some(values)) = (udp.next(), udp.next()) else {
        return 0;
    };
    names
        .split_whitespace()
        .zip(values.split_whitespace())
        .find(|(name, _)| *name == "RcvbufErrors")
        .and_then(|(_, value)| value.parse().ok())
        .unwrap_or(0)
}

pub const HEADER: &str = "| path | image | streams | delivered | within 100 ms | msg/s | MB/s | p50 ms | p99 ms |\n|---|---|---|---|---|---|---|---|---|";
pub const DDS_HEADER: &str = "| path | image | streams | delivered | within 100 ms | msg/s | MB/s | p50 ms | p99 ms | UDP drops |\n|---|---|---|---|---|---|---|---|---|---|";

fn python() -> Result<String> {
    std::env::var("A2V_PYTHON")
        .context("A2V_PYTHON is unset: source the env file scripts/setup.sh prints")
}

fn script(repo: &Path) -> PathBuf {
    repo.join("tests/interop/dds_bench.py")
}

fn now_time() -> Time {
    Time::from_nanos(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as i64,
    )
}

fn age_ns(stamp: &Time) -> u64 {
    (now_time().as_nanos() - stamp.as_nanos()).max(0) as u64
}

pub fn image(size: u32) -> Image {
    Image {
        header: Header {
            stamp: Time::default(),
            frame_id: "bench".into(),
        },
        height: size,
        width: size,
        encoding: "rgb8".into(),
        is_bigendian: 0,
        step: size * 3,
        data: (0..size * size * 3).map(|i| (i % 251) as u8).collect(),
    }
}

/// An SROS2 keystore for the secured paths, made by the `a2v` beside this program, with an
/// enclave for the publishers and one for the subscribers.
#[derive(Clone)]
pub struct Keys(PathBuf);

const PUB_ENCLAVE: &str = "/bench/publisher";
const SUB_ENCLAVE: &str = "/bench/subscriber";

impl Keys {
    pub fn make(dir: &Path) -> Result<Keys> {
        let a2v = std::env::current_exe()?.with_file_name("a2v");
        let _ = std::fs::remove_dir_all(dir);
        let dir_str = dir.to_str().context("a keystore path in UTF-8")?;
        for args in [
            vec!["create-keystore", dir_str],
            vec!["create-enclave", dir_str, PUB_ENCLAVE],
            vec!["create-enclave", dir_str, SUB_ENCLAVE],
        ] {
            let out = Command::new(&a2v).arg("security").args(&args).output()?;
            if !out.status.success() {
                bail!(
                    "a2v security {args:?}: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
            }
        }
        Ok(Keys(dir.to_owned()))
    }

    /// The variables that give a Fast DDS peer (as rmw_fastrtps) `enclave`'s keys.
    fn vars(&self, enclave: &str) -> [(&'static str, String); 4] {
        [
            ("ROS_SECURITY_ENABLE", "true".into()),
            ("ROS_SECURITY_STRATEGY", "Enforce".into()),
            ("ROS_SECURITY_KEYSTORE", self.0.display().to_string()),
            ("ROS_SECURITY_ENCLAVE_OVERRIDE", enclave.into()),
        ]
    }
}

/// The variables of `keys`' `enclave`, or none (unsecured).
fn security_vars(keys: Option<&Keys>, enclave: &str) -> Vec<(&'static str, String)> {
    keys.map(|k| k.vars(enclave).to_vec()).unwrap_or_default()
}

fn context(domain: u16, keys: Option<&Keys>, enclave: &str) -> Result<a2v_graph::Context> {
    let mut discovery = Discovery::localhost(domain);
    if let Some(keys) = keys {
        discovery.security = a2v_graph::security::Security::enforced(&keys.0, enclave);
    }
    a2v_graph::context(&discovery)
}

/// Publishes the streams from our runtime once `matched` readers exist on every stream.
async fn publish_ours(domain: u16, spec: StreamSpec, keys: Option<&Keys>) -> Result<()> {
    let context = context(domain, keys, PUB_ENCLAVE)?;
    let mut node = Node::new(
        &context,
        "bench_pub",
        &[],
        &NodeArgs::default(),
        Shutdown::new(),
    )?;
    let pubs = (0..spec.streams)
        .map(|k| node.publisher::<Image>(&format!("/bench/image_{k}"), qos::reliable()))
        .collect::<Result<Vec<_>>>()?;
    for p in &pubs {
        anyhow::ensure!(
            node.wait_for_subscribers(p, 1, Duration::from_secs(20))
                .await,
            "no subscriber matched the benchmark publisher"
        );
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    let template = image(spec.size);
    let start = tokio::time::Instant::now();
    for i in 0..spec.count() {
        for (k, p) in pubs.iter().enumerate() {
            // Staggered streams spread their bursts over the period instead of sending all at once.
            let offset = if spec.stagger {
                k as f64 / (spec.rate * spec.streams as f64)
            } else {
                0.0
            };
            tokio::time::sleep_until(
                start + Duration::from_secs_f64(i as f64 / spec.rate + offset),
            )
            .await;
            let mut m = template.clone();
            m.header.stamp = now_time();
            if let Err(e) = p.async_publish(m).await {
                eprintln!("publish failed: {e:?}");
            }
        }
    }
    // Keep the writers alive while reliable repairs drain.
    tokio::time::sleep(Duration::from_secs(2)).await;
    Ok(())
}

async fn receive_ours(
    domain: u16,
    spec: StreamSpec,
    limit: Duration,
    keys: Option<Keys>,
) -> Result<(usize, f64, Vec<u64>)> {
    let context = context(domain, keys.as_ref(), SUB_ENCLAVE)?;
    let mut node = Node::new(
        &context,
        "bench_sub",
        &[],
        &NodeArgs::default(),
        Shutdown::new(),
    )?;
    // Plain DDS readers, not the node's subscriptions: those would take the publisher's samples
    // in process, and this measures DDS.
    let mut subs = Vec::new();
    for k in 0..spec.streams {
        let topic = node.topic(
            &format!("/bench/image_{k}"),
            Image::TYPE_NAME,
            &qos::reliable(),
        )?;
        subs.push(
            node.ros()?
                .create_subscription::<Image>(&topic, Some(qos::reliable()))
                .map_err(|e| anyhow::anyhow!("cannot subscribe: {e:?}"))?,
        );
    }
    let total = spec.streams * spec.count();
    let mut streams = futures::stream::select_all(subs.iter().map(|s| Box::pin(s.async_stream())));
    let mut latency = Vec::with_capacity(total);
    let (mut first, mut last) = (None, None);
    let deadline = tokio::time::Instant::now() + limit;
    while latency.len() < total {
        match tokio::time::timeout_at(deadline, streams.next()).await {
            Ok(Some(Ok((msg, _)))) => {
                latency.push(age_ns(&msg.header.stamp));
                first.get_or_insert_with(Instant::now);
                last = Some(Instant::now());
            }
            Ok(Some(Err(_))) => {}
            Ok(None) | Err(_) => break,
        }
    }
    let span = first
        .zip(last)
        .map(|(f, l)| l.duration_since(f).as_secs_f64())
        .unwrap_or(0.0);
    Ok((latency.len(), span + 1.0 / spec.rate, latency))
}

fn cyclone_sub(
    repo: &Path,
    domain: u16,
    spec: StreamSpec,
) -> Result<(std::process::Child, BufReader<std::process::ChildStdout>)> {
    let mut child = Command::new(python()?)
        .arg(script(repo))
        .args([
            "sub",
            "--streams",
            &spec.streams.to_string(),
            "--count",
            &spec.count().to_string(),
            "--timeout",
            &(spec.seconds + 20.0).to_string(),
        ])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdout(Stdio::piped())
        .spawn()?;
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line)?;
    if !line.contains("ready") {
        bail!("the Cyclone benchmark subscriber did not start");
    }
    Ok((child, out))
}

/// The result line a Python benchmark subscriber (Cyclone's or eclipse-zenoh's) prints.
pub fn python_result(
    mut child: std::process::Child,
    mut out: BufReader<std::process::ChildStdout>,
    spec: StreamSpec,
) -> Result<(usize, f64, Vec<u64>)> {
    let mut line = String::new();
    out.read_line(&mut line)?;
    child.wait()?;
    let v: serde_json::Value =
        serde_json::from_str(&line).context("no result from the Python subscriber")?;
    let received: usize = v["received"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_u64().unwrap() as usize)
        .sum();
    let latency: Vec<u64> = v["latency_ns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_i64().unwrap().max(0) as u64)
        .collect();
    // Messages per second over the span in which they arrived, plus the last period.
    let span = v["span_s"].as_f64().unwrap_or(0.0) + 1.0 / spec.rate;
    Ok((received, span, latency))
}

fn fastdds_peer() -> Result<String> {
    std::env::var("A2V_FASTDDS_PEER")
        .context("A2V_FASTDDS_PEER is unset: source the env file scripts/setup.sh prints")
}

/// The variable that holds a Fast DDS peer to UDP (no shared memory), as between hosts.
fn udp_only(on: bool) -> Option<(&'static str, &'static str)> {
    on.then_some(("FASTDDS_BUILTIN_TRANSPORTS", "UDPv4"))
}

/// The native Fast DDS subscriber (tests/interop/fastdds_peer.cpp) on the benchmark streams,
/// printing each sample's receive time and stamp.
fn fastdds_sub(
    domain: u16,
    spec: StreamSpec,
    keys: Option<&Keys>,
    udp: bool,
) -> Result<(std::process::Child, BufReader<std::process::ChildStdout>)> {
    let mut child = Command::new(fastdds_peer()?)
        .arg("sub")
        .args((0..spec.streams).map(|k| format!("/bench/image_{k}={}", Image::dds_type_name())))
        .args(["--count", &spec.count().to_string()])
        .args(["--timeout", &(spec.seconds + 20.0).to_string(), "--stamps"])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .envs(security_vars(keys, SUB_ENCLAVE))
        .envs(udp_only(udp))
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()?;
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line)?;
    if line.trim() != "ready" {
        bail!("the Fast DDS benchmark subscriber did not start");
    }
    Ok((child, out))
}

fn fastdds_result(
    mut child: std::process::Child,
    out: BufReader<std::process::ChildStdout>,
    spec: StreamSpec,
) -> Result<(usize, f64, Vec<u64>)> {
    let mut latency = Vec::new();
    let (mut first, mut last) = (u64::MAX, 0u64);
    for line in out.lines() {
        let line = line?;
        let mut fields = line.split(' ').skip(1).map(str::parse::<u64>);
        let (Some(Ok(received)), Some(Ok(stamp))) = (fields.next(), fields.next()) else {
            bail!("the Fast DDS subscriber printed {line:?}");
        };
        latency.push(received.saturating_sub(stamp));
        first = first.min(received);
        last = last.max(received);
    }
    child.wait()?; // it exits 3 when samples are missing: the count says so
    let span = last.saturating_sub(first) as f64 / 1e9 + 1.0 / spec.rate;
    Ok((latency.len(), span, latency))
}

/// The native Fast DDS publisher of the benchmark streams, to the end of its acknowledgements.
fn fastdds_publish(domain: u16, spec: StreamSpec, keys: Option<&Keys>, udp: bool) -> Result<()> {
    let status = Command::new(fastdds_peer()?)
        .arg("images")
        .args(["--streams", &spec.streams.to_string()])
        .args(["--size", &spec.size.to_string()])
        .args(["--rate", &spec.rate.to_string()])
        .args(["--count", &spec.count().to_string()])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .envs(security_vars(keys, PUB_ENCLAVE))
        .envs(udp_only(udp))
        .status()?;
    if !status.success() {
        bail!("the Fast DDS benchmark publisher failed");
    }
    Ok(())
}

fn cyclone_publish(repo: &Path, domain: u16, spec: StreamSpec) -> Result<()> {
    let status = Command::new(python()?)
        .arg(script(repo))
        .args([
            "pub",
            "--streams",
            &spec.streams.to_string(),
            "--size",
            &spec.size.to_string(),
            "--rate",
            &spec.rate.to_string(),
            "--count",
            &spec.count().to_string(),
        ])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdout(Stdio::null())
        .status()?;
    if !status.success() {
        bail!("the Cyclone benchmark publisher failed");
    }
    Ok(())
}

/// Runs each of `specs` over every path whose name contains one of `paths` (every path if
/// none), printing a row as each ends.
pub async fn dds(
    repo: &Path,
    specs: &[StreamSpec],
    paths: &[String],
    keys: &Keys,
) -> Result<Vec<Outcome>> {
    const PATHS: usize = 11;
    let wanted = |path: &str| paths.is_empty() || paths.iter().any(|p| path.contains(p.as_str()));
    let mut outcomes = Vec::new();
    for (n, spec) in specs.iter().enumerate() {
        let spec = *spec;
        let domain = 100 + (n * PATHS) as u16;
        let ours_limit = Duration::from_secs_f64(spec.seconds + 20.0);
        let mut drops_before = udp_receive_buffer_errors();
        let mut measured = |path, (received, seconds, latency_ns)| {
            let drops = udp_receive_buffer_errors();
            let outcome = Outcome {
                path,
                spec,
                received,
                seconds,
                latency_ns,
                udp_drops: Some(drops - std::mem::replace(&mut drops_before, drops)),
            };
            println!("{}", outcome.row());
            std::io::stdout().flush().ok();
            outcomes.push(outcome);
        };
        let secured = |on: bool| on.then_some(keys);

        for (d, path, on) in [(0, "ours → ours", false), (6, "ours → ours, SROS2", true)] {
            if wanted(path) {
                let sub = tokio::spawn(receive_ours(
                    domain + d,
                    spec,
                    ours_limit,
                    secured(on).cloned(),
                ));
                publish_ours(domain + d, spec, secured(on)).await?;
                measured(path, sub.await??);
            }
        }

        if wanted("ours → Cyclone") {
            let (child, out) = cyclone_sub(repo, domain + 1, spec)?;
            publish_ours(domain + 1, spec, None).await?;
            let got =
                tokio::task::spawn_blocking(move || python_result(child, out, spec)).await??;
            measured("ours → Cyclone", got);
        }

        if wanted("Cyclone → Cyclone") {
            let (child, out) = cyclone_sub(repo, domain + 2, spec)?;
            cyclone_publish(repo, domain + 2, spec)?;
            measured("Cyclone → Cyclone", python_result(child, out, spec)?);
        }

        for (d, path, on) in [
            (3, "ours → Fast DDS", false),
            (7, "ours → Fast DDS, SROS2", true),
        ] {
            if wanted(path) {
                let (child, out) = fastdds_sub(domain + d, spec, secured(on), false)?;
                publish_ours(domain + d, spec, secured(on)).await?;
                let got =
                    tokio::task::spawn_blocking(move || fastdds_result(child, out, spec)).await??;
                measured(path, got);
            }
        }

        if wanted("Fast DDS → ours") {
            let sub = tokio::spawn(receive_ours(domain + 4, spec, ours_limit, None));
            tokio::task::spawn_blocking(move || fastdds_publish(domain + 4, spec, None, false))
                .await??;
            measured("Fast DDS → ours", sub.await??);
        }

        // Over UDP alone too: the baseline for ours → Fast DDS, which cannot share memory.
        for (d, path, on, udp) in [
            (5, "Fast DDS → Fast DDS", false, false),
            (9, "Fast DDS → Fast DDS, UDPv4 only", false, true),
            (8, "Fast DDS → Fast DDS, SROS2", true, false),
            (10, "Fast DDS → Fast DDS, SROS2, UDPv4 only", true, true),
        ] {
            if wanted(path) {
                let (child, out) = fastdds_sub(domain + d, spec, secured(on), udp)?;
                fastdds_publish(domain + d, spec, secured(on), udp)?;
                measured(path, fastdds_result(child, out, spec)?);
            }
        }
    }
    Ok(outcomes)
}
