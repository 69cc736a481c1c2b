//! Running nodes: one (`a2v run`), or a launch file's, in this process or one process each.
//!
//! A node starts in two phases, as ROS 2 lifecycle nodes do: it is configured (its publishers
//! and subscriptions made, what it needs loaded), then activated (its main loop runs). A launcher
//! configures every node before it activates any, so that every reader of the graph exists
//! before the first message is sent. In one process that is all it takes: a subscription there
//! is attached to its writers as it is made. Between processes a reader must also be matched
//! over DDS or Zenoh, so the launcher counts, from every node's endpoints, the readers each
//! publisher will have, and a node once activated first waits for them to match.

use std::collections::BTreeMap;
use std::io::{BufRead as _, Write as _};
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use crate::context::Context;
use anyhow::{bail, Context as _, Result};
use futures::future::BoxFuture;

use crate::args::NodeArgs;
use crate::launch::LaunchNode;
use crate::params::ParamSpec;
use crate::wiring::Endpoints;
use crate::{LogLevel, Node, Shutdown};

/// A configured node's main loop: awaiting it activates the node.
pub type Active = BoxFuture<'static, Result<()>>;

/// A kind of node the `a2v` binary can run: its executable name, declarations, and its
/// configure phase, which returns the node's main loop.
#[derive(Clone, Copy)]
pub struct NodeKind {
    pub exec: &'static str,
    pub description: &'static str,
    pub params: fn() -> Vec<ParamSpec>,
    pub configure: fn(Node) -> BoxFuture<'static, Result<Active>>,
}

/// In the environment of a node that a launcher of processes starts: the node reports its
/// endpoints on stdout once configured, and is activated by a line on stdin.
const HANDSHAKE: &str = "A2V_LAUNCH_HANDSHAKE";
const CONFIGURED: &str = "a2v-configured ";
const ACTIVATE: &str = "a2v-activate ";
/// How long an activated node waits for the readers its launcher counted.
const READERS_LIMIT: Duration = Duration::from_secs(30);

/// Runs one node: configures it, then activates it (at its launcher's word when a launcher of
/// processes started it, once the readers the launcher counted have matched).
pub async fn run_one(
    kind: &NodeKind,
    context: &Context,
    args: &NodeArgs,
    shutdown: Shutdown,
) -> Result<()> {
    let node = Node::new(context, kind.exec, &(kind.params)(), args, shutdown.clone())?;
    let (name, wiring) = (
        node.fully_qualified_name().to_owned(),
        node.wiring().clone(),
    );
    let active = (kind.configure)(node).await?;
    if std::env::var_os(HANDSHAKE).is_some() {
        let Some(expected) = handshake(&wiring.endpoints(), &shutdown).await? else {
            return Ok(());
        };
        let short = tokio::select! {
            short = wiring.wait_for_readers(&expected, READERS_LIMIT) => short,
            _ = shutdown.requested() => return Ok(()),
        };
        let logger = name.trim_start_matches('/').replace('/', ".");
        for (topic, have, want) in short {
            let msg = format!("{topic}: {have} of its {want} readers matched within {READERS_LIMIT:?}; the rest may miss its first messages");
            crate::logging::to_stderr(LogLevel::Warn, &logger, &msg);
        }
    }
    active.await
}

/// Tells the launcher this node's endpoints, and waits for its word to activate: the readers
/// each topic it publishes will have. None if shutdown came first.
async fn handshake(
    endpoints: &Endpoints,
    shutdown: &Shutdown,
) -> Result<Option<BTreeMap<String, usize>>> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{CONFIGURED}{}", serde_json::to_string(endpoints)?)?;
    out.flush()?;
    drop(out);
    // A thread of its own, not a blocking task: the runtime would wait for it at exit.
    let (tx, rx) = tokio::sync::oneshot::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = tx.send(std::io::stdin().lock().read_line(&mut line).map(|_| line));
    });
    let line = tokio::select! {
        line = rx => line.context("the stdin reader stopped")??,
        _ = shutdown.requested() => return Ok(None),
    };
    if line.is_empty() {
        bail!("the launcher went away before it activated this node");
    }
    let word = line
        .trim_end()
        .strip_prefix(ACTIVATE)
        .with_context(|| format!("the launcher sent {line:?} where {ACTIVATE:?} was expected"))?;
    Ok(Some(serde_json::from_str(word)?))
}

/// Resolves every launched node's parameters, so that a bad one stops the launch before any
/// node starts (rather than leaving the others waiting for a node that never came up).
pub fn check_params(kinds: &[NodeKind], nodes: &[LaunchNode]) -> Result<()> {
    for launched in nodes {
        let kind = find_kind(kinds, &launched.exec)?;
        crate::node::resolve_params(kind.exec, &(kind.params)(), &launched.args)?;
    }
    Ok(())
}

/// Runs launched nodes in this process, restarting those marked respawn, until all have ended
/// or shutdown is requested. Each node gets a DDS participant of its own, as a node of its own
/// process would have (RustDDS neither delivers to nor reports the readers of a writer's own
/// participant); between themselves they pass messages in process (see [`crate::in_process`]).
pub async fn run_in_process(
    discovery: &crate::Discovery,
    kinds: &[NodeKind],
    nodes: Vec<LaunchNode>,
    shutdown: Shutdown,
) -> Result<()> {
    // Every node is configured (or has failed to be) before any is activated.
    let all_configured = Arc::new(tokio::sync::Barrier::new(nodes.len()));
    let mut tasks = Vec::new();
    for launched in nodes {
        let kind = *find_kind(kinds, &launched.exec)?;
        let context = crate::context(&discovery.for_enclave(launched.args.enclave.as_deref()))?;
        let (shutdown, all_configured) = (shutdown.clone(), all_configured.clone());
        tasks.push(tokio::spawn(async move {
            let name = crate::node::resolve_params(kind.exec, &(kind.params)(), &launched.args)
                .map_or_else(|_| kind.exec.to_owned(), |(fqn, _)| fqn);
            let mut first = true;
            loop {
                let configured = match Node::new(
                    &context,
                    kind.exec,
                    &(kind.params)(),
                    &launched.args,
                    shutdown.clone(),
                ) {
                    Ok(node) => (kind.configure)(node).await,
                    Err(e) => Err(e),
                };
                if std::mem::take(&mut first) {
                    all_configured.wait().await;
                }
                let result = match configured {
                    Ok(active) => active.await,
                    Err(e) => Err(e),
                };
                if let Err(e) = &result {
                    eprintln!("[ERROR] [launch]: node {name} failed: {e:#}");
                }
                if !launched.respawn || shutdown.is_triggered() {
                    if launched.shutdown_on_exit && !shutdown.is_triggered() {
                        eprintln!("[INFO] [launch]: {name} ended; shutting the launch down (on_exit: shutdown)");
                        shutdown.trigger();
                    }
                    return result.with_context(|| format!("node {name}"));
                }
                eprintln!(
                    "[INFO] [launch]: respawning {name} in {:?}",
                    launched.respawn_delay
                );
                tokio::time::sleep(launched.respawn_delay).await;
            }
        }));
    }
    let mut first_error = None;
    for task in tasks {
        if let Err(e) = task.await.map_err(anyhow::Error::from).and_then(|r| r) {
            first_error.get_or_insert(e);
        }
    }
    first_error.map_or(Ok(()), Err)
}

/// A node of a launch of processes, as the launcher follows it.
struct Process {
    child: Option<std::process::Child>,
    /// What its stdout reader heard it report once configured.
    reports: std::sync::mpsc::Receiver<Endpoints>,
    endpoints: Option<Endpoints>,
    activated: bool,
}

impl Process {
    fn configuring(&self) -> bool {
        self.child.is_some() && self.endpoints.is_none()
    }

    /// Sends the word to activate, with the readers to wait for; a node that has just died
    /// cannot hear it, and its exit is seen next round.
    fn activate(&mut self, expected: &BTreeMap<String, usize>) {
        self.activated = true;
        if let Some(stdin) = self.child.as_mut().and_then(|c| c.stdin.as_mut()) {
            let word = serde_json::to_string(expected).unwrap_or_default();
            let _ = writeln!(stdin, "{ACTIVATE}{word}").and_then(|()| stdin.flush());
        }
    }
}

/// Runs each launched node as its own `exe run EXEC --ros-args ...` process, configured all
/// before any is activated; on shutdown they get SIGINT and are waited for.
pub async fn run_as_processes(
    exe: &Path,
    kinds: &[NodeKind],
    nodes: Vec<LaunchNode>,
    shutdown: Shutdown,
) -> Result<()> {
    let mut processes = Vec::new();
    for launched in &nodes {
        find_kind(kinds, &launched.exec)?;
        processes.push(spawn_process(exe, launched)?);
    }
    let mut failed = Vec::new();
    loop {
        let mut running = false;
        for (process, launched) in processes.iter_mut().zip(&nodes) {
            let Some(c) = &mut process.child else {
                continue;
            };
            match c.try_wait()? {
                None => running = true,
                Some(status) if launched.respawn && !shutdown.is_triggered() => {
                    eprintln!(
                        "[INFO] [launch]: {} exited ({status}); respawning",
                        launched.exec
                    );
                    tokio::time::sleep(launched.respawn_delay).await;
                    *process = spawn_process(exe, launched)?;
                    running = true;
                }
                Some(status) => {
                    if !status.success() {
                        failed.push(format!("{} ({status})", launched.exec));
                    }
                    if launched.shutdown_on_exit && !shutdown.is_triggered() {
                        eprintln!("[INFO] [launch]: {} ended; shutting the launch down (on_exit: shutdown)", launched.exec);
                        shutdown.trigger();
                    }
                    process.child = None;
                    process.endpoints = None;
                }
            }
            while let Ok(endpoints) = process.reports.try_recv() {
                process.endpoints = Some(endpoints);
            }
        }
        if !running {
            break;
        }
        // Once no node is being configured, each configured one is activated.
        if !processes.iter().any(Process::configuring) {
            for i in 0..processes.len() {
                let Some(own) = processes[i]
                    .endpoints
                    .as_ref()
                    .filter(|_| !processes[i].activated)
                else {
                    continue;
                };
                let others = processes
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .filter_map(|(_, p)| p.endpoints.as_ref());
                let expected = own.expected_readers(others);
                processes[i].activate(&expected);
            }
        }
        tokio::select! {
            _ = shutdown.requested() => {
                for c in processes.iter_mut().filter_map(|p| p.child.as_mut()) {
                    // SIGINT lets each node flush and close, as `ros2 launch` does.
                    if let Some(pid) = rustix::process::Pid::from_raw(c.id() as i32) {
                        let _ = rustix::process::kill_process(pid, rustix::process::Signal::INT);
                    }
                }
                for c in processes.iter_mut().filter_map(|p| p.child.as_mut()) {
                    let _ = c.wait();
                }
                break;
            }
            _ = tokio::time::sleep(Duration::from_millis(100)) => {}
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        bail!("nodes failed: {}", failed.join(", "))
    }
}

/// The node processes a `--processes` launcher has running: (EXEC, pid) of each child
/// `a2v run EXEC` of the launcher `pid`, as /proc shows them (for tests and benchmarks that
/// kill or watch one).
pub fn launched_processes(launcher: u32) -> Vec<(String, u32)> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    let mut found = Vec::new();
    for entry in entries.flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let stat = std::fs::read_to_string(entry.path().join("stat")).unwrap_or_default();
        // The parent's pid is the second field after the command's name in parentheses.
        let parent = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|p| p.parse::<u32>().ok());
        let cmdline = std::fs::read(entry.path().join("cmdline")).unwrap_or_default();
        let args: Vec<String> = cmdline
            .split(|&b| b == 0)
            .map(|a| String::from_utf8_lossy(a).into_owned())
            .collect();
        if parent == Some(launcher) && args.get(1).is_some_and(|a| a == "run") {
            if let Some(exec) = args.get(2) {
                found.push((exec.clone(), pid));
            }
        }
    }
    found
}

/// Starts a node's process, with a thread that passes on what it prints and picks out its
/// report of being configured.
fn spawn_process(exe: &Path, launched: &LaunchNode) -> Result<Process> {
    use std::os::unix::process::CommandExt;
    use std::process::Stdio;
    let mut cmd = std::process::Command::new(exe);
    cmd.args(["run", &launched.exec])
        .args(to_ros_args(&launched.args))
        .env(HANDSHAKE, "1")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped());
    // A group of its own: a terminal's Ctrl-C reaches the launcher alone, which forwards one
    // SIGINT (a second one would make a node exit without closing what it has open).
    cmd.process_group(0);
    let mut child = cmd
        .spawn()
        .with_context(|| format!("cannot start {} for node {}", exe.display(), launched.exec))?;
    let stdout = child.stdout.take().context("a piped stdout")?;
    let (tx, reports) = std::sync::mpsc::channel();
    let exec = launched.exec.clone();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stdout)
            .lines()
            .map_while(Result::ok)
        {
            match line.strip_prefix(CONFIGURED) {
                Some(report) => match serde_json::from_str(report) {
                    Ok(endpoints) => {
                        let _ = tx.send(endpoints);
                    }
                    Err(e) => eprintln!("[ERROR] [launch]: {exec} reported {report:?}: {e}"),
                },
                None => println!("{line}"),
            }
        }
    });
    Ok(Process {
        child: Some(child),
        reports,
        endpoints: None,
        activated: false,
    })
}

/// The `--ros-args` command line that reproduces these node arguments.
pub fn to_ros_args(args: &NodeArgs) -> Vec<String> {
    let mut out = vec!["--ros-args".to_owned()];
    if let Some(name) = &args.name {
        out.extend(["-r".into(), format!("__node:={name}")]);
    }
    out.extend(["-r".into(), format!("__ns:={}", args.namespace)]);
    for f in &args.params_files {
        out.extend(["--params-file".into(), f.display().to_string()]);
    }
    for (name, value) in &args.params {
        out.extend(["-p".into(), format!("{name}:={}", value_to_arg(value))]);
    }
    for (from, to) in &args.remaps {
        out.extend(["-r".into(), format!("{from}:={to}")]);
    }
    if let Some(enclave) = &args.enclave {
        out.extend(["--enclave".into(), enclave.clone()]);
    }
    out
}

fn value_to_arg(v: &crate::ParameterValue) -> String {
    use crate::ParameterValue as P;
    let quote = |s: &str| {
        serde_yaml::to_string(s)
            .unwrap_or_default()
            .trim()
            .to_owned()
    };
    match v {
        P::Boolean(b) => b.to_string(),
        P::Integer(i) => i.to_string(),
        P::Double(d) => format!("{d:?}"),
        P::String(s) => quote(s),
        P::StringArray(a) => format!(
            "[{}]",
            a.iter().map(|s| quote(s)).collect::<Vec<_>>().join(", ")
        ),
        P::IntegerArray(a) => format!("{a:?}"),
        P::DoubleArray(a) => format!("{a:?}"),
        P::BooleanArray(a) => format!("{a:?}"),
        P::ByteArray(a) => format!("{a:?}"),
        P::NotSet => String::new(),
    }
}

pub fn find_kind<'a>(kinds: &'a [NodeKind], exec: &str) -> Result<&'a NodeKind> {
    kinds.iter().find(|k| k.exec == exec).with_context(|| {
        format!(
            "no node named '{exec}' (available: {})",
            kinds.iter().map(|k| k.exec).collect::<Vec<_>>().join(", ")
        )
    })
}
