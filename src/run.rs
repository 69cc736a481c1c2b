//! `a2v run NODE`: one node of the graph, with the ROS 2 node arguments; and the nodes this
//! binary runs, which `a2v launch` and `a2v nodes` take from here too.

use a2v_bag::node as recorder;
use a2v_graph::{launcher, NodeArgs, NodeKind, Shutdown};
use anyhow::Result;

#[derive(clap::Args)]
pub struct Args {
    /// The node to run (`a2v nodes` lists them).
    node: String,
    /// `--ros-args` and the ROS 2 node arguments after it.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    args: Vec<String>,
}

pub async fn run(Args { node, args }: Args, shutdown: Shutdown) -> Result<()> {
    let kinds = kinds();
    let kind = launcher::find_kind(&kinds, &node)?;
    let (node_args, rest) = NodeArgs::parse(&args)?;
    if !rest.is_empty() {
        anyhow::bail!("unexpected arguments {rest:?}; node settings go after --ros-args");
    }
    let discovery = a2v_graph::Discovery::from_env()?.for_enclave(node_args.enclave.as_deref());
    let context = a2v_graph::context(&discovery)?;
    launcher::run_one(kind, &context, &node_args, shutdown).await
}

pub fn kinds() -> Vec<NodeKind> {
    use a2v_graph::Config;
    vec![
        NodeKind {
            exec: "recorder",
            description: "records topics to a rosbag2 MCAP bag",
            params: recorder::RecorderConfig::declare,
            configure: |n| Box::pin(recorder::configure_recorder(n)),
        },
        NodeKind {
            exec: "motion_generator",
            description: "streams generated motions as joint states and tf",
            params: a2v_motion_generator::node::Config::declare,
            configure: |n| Box::pin(a2v_motion_generator::node::configure(n)),
        },
        NodeKind {
            exec: "avatar",
            description: "poses the body by the joint states and publishes its deformed mesh",
            params: a2v_avatar::node::Config::declare,
            configure: |n| Box::pin(a2v_avatar::node::configure(n)),
        },
        NodeKind {
            exec: "renderer",
            description: "renders the avatar's meshes from the cameras and publishes their images",
            params: a2v_renderer::node::Config::declare,
            configure: |n| Box::pin(a2v_renderer::node::configure(n)),
        },
        NodeKind {
            exec: "foxglove_bridge",
            description: "serves the graph's topics live to the Foxglove app over WebSocket",
            params: a2v_foxglove_bridge::Config::declare,
            configure: |n| Box::pin(a2v_foxglove_bridge::configure(n)),
        },
        NodeKind {
            exec: "player",
            description: "plays a rosbag2 MCAP bag",
            params: recorder::PlayerConfig::declare,
            configure: |n| Box::pin(recorder::configure_player(n)),
        },
    ]
}
