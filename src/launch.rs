//! `a2v launch FILE`: the nodes of a ROS 2 YAML launch file, in this process or one each.

use std::collections::BTreeMap;
use std::path::PathBuf;

use a2v_graph::{launch, launcher, Shutdown};
use anyhow::{Context as _, Result};

#[derive(clap::Args)]
pub struct Args {
    /// A ROS 2 YAML launch file.
    file: PathBuf,
    /// Launch arguments, `name:=value`.
    args: Vec<String>,
    /// Run each node as its own process instead of all in this one.
    #[arg(long)]
    processes: bool,
}

pub async fn run(
    Args {
        file,
        args,
        processes,
    }: Args,
    shutdown: Shutdown,
) -> Result<()> {
    let kinds = crate::run::kinds();
    let mut vars = BTreeMap::new();
    for a in &args {
        let (k, v) = a
            .split_once(":=")
            .with_context(|| format!("launch argument {a:?} must be name:=value"))?;
        vars.insert(k.to_owned(), v.to_owned());
    }
    let nodes = launch::load(&file, &vars)?;
    launcher::check_params(&kinds, &nodes).with_context(|| format!("in {}", file.display()))?;
    if processes {
        let exe = std::env::current_exe()?;
        launcher::run_as_processes(&exe, &kinds, nodes, shutdown).await
    } else {
        launcher::run_in_process(&a2v_graph::Discovery::from_env()?, &kinds, nodes, shutdown).await
    }
}
