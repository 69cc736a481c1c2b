//! A named node on the shared context, with its checked parameters, its remappings, typed
//! publish/subscribe helpers and logging to stderr and /rosout, over DDS or Zenoh.

use std::sync::Arc;

use a2v_msgs::builtin_interfaces::Time;
use a2v_msgs::rcl_interfaces::Log;
use a2v_msgs::Message;
use anyhow::{Context as _, Result};
use ros2_client::qos::{Durability, History};
use ros2_client::{rosout::RosoutRaw, MessageTypeName, Name, NodeName, NodeOptions, QosProfile};
use rustdds::TopicDescription as _;

use crate::args::{absolute_namespace, resolve_name, LogLevel, NodeArgs};
use crate::context::Context;
use crate::in_process::{Inlet, Outlet, Publisher, Subscription};
use crate::param_services::{self, Host};
use crate::params::{from_params_file, ParamSpec, Params};
use crate::shutdown::Shutdown;
use crate::wiring::{Endpoint, Wiring};

/// A node's fully qualified name and its parameters as [`Node::new`] resolves them (defaults,
/// then params files, then single parameters), checked against `specs`.
pub fn resolve_params(
    default_name: &str,
    specs: &[ParamSpec],
    args: &NodeArgs,
) -> Result<(String, Params)> {
    let base_name = args.name.as_deref().unwrap_or(default_name);
    let fqn = resolve_name(base_name, &absolute_namespace(&args.namespace), base_name);
    let mut overrides = Vec::new();
    for file in &args.params_files {
        overrides.extend(from_params_file(file, &fqn)?);
    }
    overrides.extend(args.params.iter().cloned());
    let params = Params::resolve(&fqn, specs, &overrides)?;
    Ok((fqn, params))
}

/// A node as its middleware has it.
enum Middleware {
    /// With its participant (boxed: ros2-client's node is large).
    Dds(Box<ros2_client::Node>, rustdds::DomainParticipant),
    /// With its /rosout publisher.
    Zenoh(a2v_zenoh::Node, Arc<Publisher<Log>>),
}

pub struct Node {
    middleware: Middleware,
    /// The task that answers `ros2 param`.
    param_services: tokio::task::JoinHandle<()>,
    context: Context,
    fqn: String,
    base_name: String,
    namespace: String,
    remaps: Vec<(String, String)>,
    params: Params,
    shutdown: Shutdown,
    wiring: Wiring,
    enclave: Option<String>,
    throttle: std::sync::Mutex<crate::logging::Throttle>,
}

/// How often [`Node::warn_throttled`] lets each kind of warning from one call site through.
pub const WARN_PERIOD: std::time::Duration = std::time::Duration::from_secs(5);

impl Node {
    /// Creates a node: resolves its name, namespace and parameters (defaults, then params files,
    /// then single parameters), declares them for `ros2 param`, and starts its spinner.
    pub fn new(
        context: &Context,
        default_name: &str,
        specs: &[ParamSpec],
        args: &NodeArgs,
        shutdown: Shutdown,
    ) -> Result<Self> {
        let base_name = args.name.clone().unwrap_or_else(|| default_name.to_owned());
        let namespace = absolute_namespace(&args.namespace);
        let (fqn, params) = resolve_params(default_name, specs, args)?;
        if let Some(level) = args.log_level {
            crate::logging::set_level(level);
        }

        let serve = |host| param_services::serve(host, &fqn, specs.to_vec(), params.clone());
        let (middleware, param_services) = match context {
            Context::Dds(dds) => {
                let mut node = dds_node(dds, &namespace, &base_name, &fqn, &params)?;
                let services = serve(Host::Dds(&mut node))?;
                start_spinner(&mut node, &fqn)?;
                let participant = dds.domain_participant();
                (Middleware::Dds(Box::new(node), participant), services)
            }
            Context::Zenoh(session) => {
                let enclave = args.enclave.as_deref().unwrap_or("/");
                let node = session.node(enclave, &namespace, &base_name)?;
                let services = serve(Host::Zenoh(&node))?;
                let rosout = zenoh_publisher(&node, "/rosout", &rosout_qos())?;
                (Middleware::Zenoh(node, Arc::new(rosout)), services)
            }
        };
        let resolve = |n: &str| resolve_name(n, &namespace, &base_name);
        let remaps = args
            .remaps
            .iter()
            .map(|(from, to)| (resolve(from), resolve(to)))
            .collect();
        Ok(Node {
            middleware,
            param_services,
            context: context.clone(),
            fqn,
            base_name,
            namespace,
            remaps,
            params,
            shutdown,
            wiring: Wiring::default(),
            enclave: args.enclave.clone(),
            throttle: Default::default(),
        })
    }

    /// The node's settings of discovery and security: the environment's, for its enclave; for
    /// the participants a node makes of its own.
    pub fn discovery(&self) -> Result<crate::Discovery> {
        let env = crate::Discovery::from_env()?.for_enclave(self.enclave.as_deref());
        Ok(crate::Discovery {
            domain_id: self.context.domain_id(),
            ..env
        })
    }

    pub fn fully_qualified_name(&self) -> &str {
        &self.fqn
    }

    pub fn context(&self) -> &Context {
        &self.context
    }

    pub fn params(&self) -> &Params {
        &self.params
    }

    pub fn shutdown(&self) -> &Shutdown {
        &self.shutdown
    }

    /// What the node publishes, subscribes to and records, so far.
    pub fn wiring(&self) -> &Wiring {
        &self.wiring
    }

    /// The ros2-client node, for what needs DDS itself (benchmarks of it).
    pub fn ros(&mut self) -> Result<&mut ros2_client::Node> {
        match &mut self.middleware {
            Middleware::Dds(node, ..) => Ok(node),
            Middleware::Zenoh(..) => {
                anyhow::bail!("{} runs over Zenoh, not DDS", self.fqn)
            }
        }
    }

    /// The absolute topic name `name` resolves to, remappings applied.
    pub fn resolve(&self, name: &str) -> String {
        let resolved = resolve_name(name, &self.namespace, &self.base_name);
        self.remaps
            .iter()
            .find(|(from, _)| *from == resolved)
            .map(|(_, to)| to.clone())
            .unwrap_or(resolved)
    }

    /// The DDS topic `name` resolves to (a DDS node's).
    pub fn topic(
        &mut self,
        name: &str,
        type_name: &str,
        qos: &QosProfile,
    ) -> Result<rustdds::Topic> {
        let resolved = self.resolve(name);
        dds_topic(self.ros()?, &resolved, type_name, qos)
    }

    pub fn publisher<M: Message>(&mut self, name: &str, qos: QosProfile) -> Result<Publisher<M>> {
        let resolved = self.resolve(name);
        let publisher = match &mut self.middleware {
            Middleware::Dds(node, participant) => {
                let topic = dds_topic(node, &resolved, M::TYPE_NAME, &qos)?;
                let writer = node
                    .create_publisher(&topic, Some(qos.clone()))
                    .map_err(|e| anyhow::anyhow!("cannot publish {name}: {e:?}"))?;
                let outlet = Outlet::Dds(writer, participant.clone());
                Publisher::new(outlet, &qos, &topic.name())
            }
            Middleware::Zenoh(node, _) => zenoh_publisher(node, &resolved, &qos)?,
        };
        let endpoint = Endpoint::new(&resolved, M::TYPE_NAME, &qos);
        self.wiring
            .publishes(endpoint, Box::new(publisher.reader_counter()));
        Ok(publisher)
    }

    pub fn subscription<M: Message>(
        &mut self,
        name: &str,
        qos: QosProfile,
    ) -> Result<Subscription<M>> {
        let resolved = self.resolve(name);
        let subscription = match &mut self.middleware {
            Middleware::Dds(node, participant) => {
                let topic = dds_topic(node, &resolved, M::TYPE_NAME, &qos)?;
                let reader = node
                    .create_subscription(&topic, Some(qos.clone()))
                    .map_err(|e| anyhow::anyhow!("cannot subscribe {name}: {e:?}"))?;
                let inlet = Inlet::Dds(reader, participant.clone());
                Subscription::new(inlet, &qos, &topic.name())
            }
            Middleware::Zenoh(node, _) => {
                let reader = node.subscriber(zenoh_topic::<M>(&resolved, &qos)?)?;
                let inlet = Inlet::Zenoh(reader, node.session().clone());
                Subscription::new(inlet, &qos, &format!("rt{resolved}"))
            }
        };
        self.wiring
            .subscribes(Endpoint::new(&resolved, M::TYPE_NAME, &qos));
        Ok(subscription)
    }

    /// Waits until `publisher` has `count` subscribers (this process's, and the readers of
    /// others), or `limit` passes (`Duration::MAX`: never) or shutdown is requested (false): a
    /// volatile reader only gets what is sent after it matched.
    pub async fn wait_for_subscribers<M: Message>(
        &self,
        publisher: &Publisher<M>,
        count: usize,
        limit: std::time::Duration,
    ) -> bool {
        let deadline = tokio::time::Instant::now().checked_add(limit);
        while publisher.subscription_count() < count {
            let late = deadline.is_some_and(|d| tokio::time::Instant::now() >= d);
            if late || self.shutdown.is_triggered() {
                return false;
            }
            tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        }
        true
    }

    pub fn now(&self) -> Time {
        let since_epoch = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Time::from_nanos(since_epoch.as_nanos() as i64)
    }

    #[track_caller]
    pub fn debug(&self, msg: impl AsRef<str>) {
        self.log(LogLevel::Debug, msg.as_ref());
    }
    #[track_caller]
    pub fn info(&self, msg: impl AsRef<str>) {
        self.log(LogLevel::Info, msg.as_ref());
    }
    #[track_caller]
    pub fn warn(&self, msg: impl AsRef<str>) {
        self.log(LogLevel::Warn, msg.as_ref());
    }
    /// Warns of each kind from this call site at most once every [`WARN_PERIOD`], as
    /// RCLCPP_WARN_THROTTLE does: a node fed a bad message every frame says so once, and its
    /// next warning of the kind counts those it held back.
    #[track_caller]
    pub fn warn_throttled(&self, msg: impl AsRef<str>) {
        let site = std::panic::Location::caller();
        let now = std::time::Instant::now();
        let allowed = self
            .throttle
            .lock()
            .unwrap()
            .allow(site, msg.as_ref(), WARN_PERIOD, now);
        match allowed {
            Some(0) => self.warn(msg),
            Some(held) => self.warn(format!(
                "{} ({held} more like it in the last {} s)",
                msg.as_ref(),
                WARN_PERIOD.as_secs()
            )),
            None => {}
        }
    }
    #[track_caller]
    pub fn error(&self, msg: impl AsRef<str>) {
        self.log(LogLevel::Error, msg.as_ref());
    }

    /// Logs as rclcpp does: `[LEVEL] [stamp] [name]: msg` on stderr, and the same on /rosout
    /// with the caller's file and line.
    #[track_caller]
    pub fn log(&self, level: LogLevel, msg: &str) {
        if !crate::logging::node_level_allows(level) {
            return;
        }
        crate::logging::to_stderr(
            level,
            &self.fqn.trim_start_matches('/').replace('/', "."),
            msg,
        );
        let caller = std::panic::Location::caller();
        match &self.middleware {
            Middleware::Dds(node, ..) => node.rosout_raw(
                ros2_client::builtin_interfaces::Time::now(),
                crate::logging::ros_level(level),
                &self.base_name,
                msg,
                caller.file(),
                "",
                caller.line(),
            ),
            Middleware::Zenoh(_, rosout) => {
                let log = Log {
                    stamp: self.now(),
                    level: log_level(level),
                    name: self.base_name.clone(),
                    msg: msg.to_owned(),
                    file: caller.file().to_owned(),
                    function: String::new(),
                    line: caller.line(),
                };
                // Logging must not wait on the network; outside a runtime, stderr has it.
                if let Ok(runtime) = tokio::runtime::Handle::try_current() {
                    let rosout = rosout.clone();
                    runtime.spawn(async move { rosout.async_publish(log).await });
                }
            }
        }
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        self.param_services.abort();
        crate::logging::remove_sink(&self.fqn);
    }
}

/// A ros2-client node with its parameters declared (for discovery; crate::param_services
/// answers `ros2 param`) and its log going to /rosout.
fn dds_node(
    context: &ros2_client::Context,
    namespace: &str,
    base_name: &str,
    fqn: &str,
    params: &Params,
) -> Result<ros2_client::Node> {
    let options = params.iter().fold(
        NodeOptions::new()
            .enable_rosout(true)
            .start_parameter_services(false),
        |o, (name, value)| o.declare_parameter(name, value.clone()),
    );
    let node_name = NodeName::new(namespace, base_name)
        .map_err(|e| anyhow::anyhow!("invalid node name {fqn}: {e:?}"))?;
    let node = context
        .new_node(node_name, options)
        .map_err(|e| anyhow::anyhow!("cannot create node {fqn}: {e:?}"))?;
    crate::logging::add_sink(fqn, node.logging_handle());
    Ok(node)
}

fn start_spinner(node: &mut ros2_client::Node, fqn: &str) -> Result<()> {
    let spinner = node
        .spinner()
        .map_err(|e| anyhow::anyhow!("cannot start the spinner of {fqn}: {e:?}"))?;
    tokio::spawn(async move {
        if let Err(e) = spinner.spin().await {
            eprintln!("spinner stopped: {e:?}");
        }
    });
    Ok(())
}

/// The DDS topic of a node's resolved topic name.
fn dds_topic(
    node: &mut ros2_client::Node,
    resolved: &str,
    type_name: &str,
    qos: &QosProfile,
) -> Result<rustdds::Topic> {
    let (package, ty) = type_name
        .split_once("/msg/")
        .with_context(|| format!("type {type_name} is not pkg/msg/Type"))?;
    let ros_name = Name::parse(resolved)
        .map_err(|e| anyhow::anyhow!("invalid topic name {resolved}: {e:?}"))?;
    node.create_topic(&ros_name, MessageTypeName::new(package, ty), qos)
        .map_err(|e| anyhow::anyhow!("cannot create topic {resolved}: {e:?}"))
}

fn zenoh_publisher<M: Message>(
    node: &a2v_zenoh::Node,
    resolved: &str,
    qos: &QosProfile,
) -> Result<Publisher<M>> {
    let writer = node.publisher(zenoh_topic::<M>(resolved, qos)?)?;
    let outlet = Outlet::Zenoh(writer, node.session().clone());
    Ok(Publisher::new(outlet, qos, &format!("rt{resolved}")))
}

/// A topic as rmw_zenoh names it: name, DDS type, type hash and QoS.
fn zenoh_topic<M: Message>(resolved: &str, qos: &QosProfile) -> Result<a2v_zenoh::TopicInfo> {
    let type_hash = a2v_msgs::type_hash(M::TYPE_NAME)
        .with_context(|| format!("no type hash for {}", M::TYPE_NAME))?;
    Ok(a2v_zenoh::TopicInfo {
        name: resolved.to_owned(),
        dds_type: M::dds_type_name(),
        type_hash,
        qos: crate::qos::to_zenoh(qos),
    })
}

fn log_level(level: LogLevel) -> u8 {
    match level {
        LogLevel::Debug => Log::DEBUG,
        LogLevel::Info => Log::INFO,
        LogLevel::Warn => Log::WARN,
        LogLevel::Error => Log::ERROR,
        LogLevel::Fatal => Log::FATAL,
    }
}

/// /rosout's QoS, as rcl's: reliable, transient local, the newest 1000.
fn rosout_qos() -> QosProfile {
    QosProfile {
        durability: Durability::TransientLocal,
        history: History::KeepLast { depth: 1000 },
        ..crate::qos::reliable()
    }
}
