//! The action2video node runtime over ros2-client's DDS or rmw_zenoh's Zenoh: discovery as ROS 2 Jazzy users configure it,
//! nodes with checked parameters and remappings, QoS presets, logging, clean shutdown, and the
//! launcher that runs a graph of nodes from a ROS 2 YAML launch file.

pub mod args;
pub mod background;
pub mod config;
pub mod context;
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
pub use context::Context;
pub use discovery::{Discovery, DiscoveryRange, Rmw};
pub use in_process::{Publisher, Subscription};
pub use launcher::{Active, NodeKind};
pub use node::Node;
pub use params::{ParamSpec, ParameterValue, Params};
pub use ros2_client::QosProfile;
pub use shutdown::Shutdown;

/// A context as the environment says (see [`Context::from_env`]).
pub fn context_from_env() -> anyhow::Result<Context> {
    Context::from_env()
}

/// A context configured by `discovery` (see [`Context::new`]).
pub fn context(discovery: &Discovery) -> anyhow::Result<Context> {
    Context::new(discovery)
}
