//! A named node on the shared context, with its checked parameters, its remappings, typed
//! publish/subscribe helpers and logging to stderr and /rosout.

use a2v_msgs::builtin_interfaces::Time;
use a2v_msgs::Message;
use anyhow::{Context as _, Result};
use ros2_client::{
    rosout::RosoutRaw, Context, MessageTypeName, Name, NodeName, NodeOptions, QosProfile,
};
use rustdds::TopicDescription as _;

use crate::args::{absolute_namespace, resolve_name, LogLevel, NodeArgs};
use crate::in_process::{Publisher, Subscription};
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

pub struct Node {
    inner: ros2_client::Node,
    context: Context,
    fqn: String,
    base_name: String,
    namespace: String,
    remaps: Vec<(String, String)>,
    params: Params,
    shutdown: Shutdown,
    wiring: Wiring,
    services: tokio::task::JoinHandle<()>,
    enclave: Option<String>,
}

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

        let options = params.iter().fold(
            // Served by crate::param_services instead, with descriptions and ranges.
            NodeOptions::new()
                .enable_rosout(true)
                .start_parameter_services(false),
            |o, (name, value)| o.declare_parameter(name, value.clone()),
        );
        let node_name = NodeName::new(&namespace, &base_name)
            .map_err(|e| anyhow::anyhow!("invalid node name {fqn}: {e:?}"))?;
        let mut inner = context
            .new_node(node_name, options)
            .map_err(|e| anyhow::anyhow!("cannot create node {fqn}: {e:?}"))?;
        let services =
            crate::param_services::serve(&mut inner, &fqn, specs.to_vec(), params.clone())?;
        let spinner = inner
            .spinner()
            .map_err(|e| anyhow::anyhow!("cannot start the spinner of {fqn}: {e:?}"))?;
        tokio::spawn(async move {
            if let Err(e) = spinner.spin().await {
                eprintln!("spinner stopped: {e:?}");
            }
        });
        crate::logging::add_sink(&fqn, inner.logging_handle());
        let resolve = |n: &str| resolve_name(n, &namespace, &base_name);
        let remaps = args
            .remaps
            .iter()
            .map(|(from, to)| (resolve(from), resolve(to)))
            .collect();
        Ok(Node {
            inner,
            context: context.clone(),
            fqn,
            base_name,
            namespace,
            remaps,
            params,
            shutdown,
            wiring: Wiring::default(),
            services,
            enclave: args.enclave.clone(),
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

    pub fn ros(&mut self) -> &mut ros2_client::Node {
        &mut self.inner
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

    pub fn topic(
        &mut self,
        name: &str,
        type_name: &str,
        qos: &QosProfile,
    ) -> Result<rustdds::Topic> {
        let resolved = self.resolve(name);
        let (package, ty) = type_name
            .split_once("/msg/")
            .with_context(|| format!("type {type_name} is not pkg/msg/Type"))?;
        let ros_name = Name::parse(&resolved)
            .map_err(|e| anyhow::anyhow!("invalid topic name {resolved}: {e:?}"))?;
        self.inner
            .create_topic(&ros_name, MessageTypeName::new(package, ty), qos)
            .map_err(|e| anyhow::anyhow!("cannot create topic {resolved}: {e:?}"))
    }

    pub fn publisher<M: Message>(&mut self, name: &str, qos: QosProfile) -> Result<Publisher<M>> {
        let topic = self.topic(name, M::TYPE_NAME, &qos)?;
        let dds = self
            .inner
            .create_publisher(&topic, Some(qos.clone()))
            .map_err(|e| anyhow::anyhow!("cannot publish {name}: {e:?}"))?;
        let publisher = Publisher::new(dds, &qos, &topic.name(), self.context.domain_participant());
        let endpoint = Endpoint::new(&self.resolve(name), M::TYPE_NAME, &qos);
        self.wiring
            .publishes(endpoint, Box::new(publisher.reader_counter()));
        Ok(publisher)
    }

    pub fn subscription<M: Message>(
        &mut self,
        name: &str,
        qos: QosProfile,
    ) -> Result<Subscription<M>> {
        let topic = self.topic(name, M::TYPE_NAME, &qos)?;
        let dds = self
            .inner
            .create_subscription(&topic, Some(qos.clone()))
            .map_err(|e| anyhow::anyhow!("cannot subscribe {name}: {e:?}"))?;
        self.wiring
            .subscribes(Endpoint::new(&self.resolve(name), M::TYPE_NAME, &qos));
        Ok(Subscription::new(
            dds,
            &qos,
            &topic.name(),
            &self.context.domain_participant(),
        ))
    }

    /// Waits until `publisher` has `count` subscribers (this process's, and DDS readers of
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
        let t = self.inner.time_now();
        Time::from_nanos(t.to_nanos())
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
        let ros_level = crate::logging::ros_level(level);
        let stamp = ros2_client::builtin_interfaces::Time::now();
        let caller = std::panic::Location::caller();
        self.inner.rosout_raw(
            stamp,
            ros_level,
            &self.base_name,
            msg,
            caller.file(),
            "",
            caller.line(),
        );
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        self.services.abort();
        crate::logging::remove_sink(&self.fqn);
    }
}
