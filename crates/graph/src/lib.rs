//! The action2video node runtime over ros2-client: discovery as ROS 2 Jazzy users configure it,
//! nodes with checked parameters and remappings, QoS presets, logging, clean shutdown, and the
//! launcher that runs a graph of nodes from a ROS 2 YAML launch file.

pub mod args;
pub mod background;
pub mod config;
pub mod discovery;
pub mod in_process;
pub mod launch;
pub mod launcher;
pub mod logging;
pub mod node;
mod param_services;
pub mod params;
pub mod qos;
pub mod security;
pub mod shutdown;
pub mod wiring;

pub use args::{LogLevel, NodeArgs};
pub use config::Config;
pub use discovery::{Discovery, DiscoveryRange};
pub use in_process::{Publisher, Subscription};
pub use launcher::{Active, NodeKind};
pub use node::Node;
pub use params::{ParamSpec, ParameterValue, Params};
pub use ros2_client::{Context, QosProfile};
pub use shutdown::Shutdown;

/// A ROS 2 context whose participant follows the ROS_* discovery environment variables.
pub fn context_from_env() -> anyhow::Result<Context> {
    context(&Discovery::from_env()?)
}

/// A ROS 2 context on a participant configured by `discovery`.
pub fn context(discovery: &Discovery) -> anyhow::Result<Context> {
    Context::from_domain_participant(discovery.participant()?)
        .map_err(|e| anyhow::anyhow!("cannot create the ROS 2 context: {e:?}"))
}
