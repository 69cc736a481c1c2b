//! `a2v`: the action2video command line. Every node of the graph runs from here, alone
//! (`a2v run NODE`) or together (`a2v launch FILE`), and the bag tools work on rosbag2 MCAP bags.

use std::time::Duration;

use a2v_graph::Shutdown;
use anyhow::Result;
use clap::{Parser, Subcommand};

// One module per verb.
mod avatar;
mod bag;
mod dataset;
mod doctor;
mod eval;
mod generate;
mod launch;
mod nodes;
mod run;
mod security;
mod train;
mod train_classifier;

#[derive(Parser)]
#[command(name = "a2v", version, about = "action2video as a ROS 2 node graph")]
struct Cli {
    /// libtorch's CPU threads in this process (training, sampling, evaluation, the generator's
    /// model; not DDS's or the renderer's own). Use 1 per job when running two torch jobs at
    /// once: libtorch's OpenMP workers spin, and two jobs of 2 threads on 2 cores run many times
    /// slower than one.
    #[arg(long, global = true, default_value_t = 2)]
    threads: i32,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run one node: `a2v run recorder --ros-args -p output:=my_bag`.
    Run(run::Args),
    /// Run the nodes of a ROS 2 YAML launch file, with `name:=value` launch arguments.
    Launch(launch::Args),
    /// List the nodes this binary can run, with their parameters.
    Nodes,
    /// rosbag2 MCAP bags.
    Bag {
        #[command(subcommand)]
        command: bag::BagCommand,
    },
    /// Show what this build links and how it discovers peers.
    Doctor,
    /// DDS Security (SROS2) keystores and enclaves.
    Security {
        #[command(subcommand)]
        command: security::SecurityCommand,
    },
    /// A Zenoh router, as rmw_zenoh's `rmw_zenohd`: nodes with RMW_IMPLEMENTATION=rmw_zenoh_cpp
    /// find each other through it (tcp/localhost:7447; ZENOH_ROUTER_CONFIG_URI and
    /// ZENOH_CONFIG_OVERRIDE as rmw_zenohd reads them).
    Zenohd,
    /// Train action2motion on the motion capture (default), the procedural set or a folder.
    Train(train::TrainArgs),
    /// Datasets: convert motion capture into the project's skeleton and frame rate.
    Dataset {
        #[command(subcommand)]
        command: DatasetCommand,
    },
    /// Train the GRU action classifier that `a2v eval` extracts its features with.
    TrainClassifier(train_classifier::TrainClassifierArgs),
    /// Sample motions from a trained model: .npy (HumanAct12 layout), .bvh and a PNG strip each;
    /// with action transition, outpainting, latent interpolation and body scale.
    Generate(generate::GenerateArgs),
    /// The paper's evaluation: FID, accuracy, diversity, multimodality (and foot skating), as a table.
    Eval(eval::EvalArgs),
    /// The avatar: pose the body by a motion and look at it.
    #[command(subcommand)]
    Avatar(avatar::AvatarCommand),
}

#[derive(Subcommand)]
enum DatasetCommand {
    /// The Bandai Namco Research Motion Dataset's BVH clips → datasets/bandai_namco (clips.json
    /// and joints.npy.zst: HumanAct12's 24 joints at 20 fps, int16 millimetres).
    Import(dataset::ImportArgs),
}

fn main() {
    let cli = Cli::parse();
    a2v_graph::logging::install();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("tokio runtime");
    if let Err(e) = runtime.block_on(run(cli)) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
    // Leave at once: DDS background threads need not be joined once everything is flushed.
    runtime.shutdown_timeout(Duration::from_millis(200));
}

async fn zenohd(shutdown: Shutdown) -> Result<()> {
    let config = a2v_zenoh::config::router_from_env()?;
    let listening = config.get_json("listen/endpoints").unwrap_or_default();
    let router = a2v_zenoh::router(config).await?;
    eprintln!(
        "[INFO] [zenohd]: Zenoh router {} listening on {listening}",
        router.zid()
    );
    shutdown.requested().await;
    router
        .close()
        .await
        .map_err(|e| anyhow::anyhow!("closing the router: {e}"))
}

async fn run(cli: Cli) -> Result<()> {
    let shutdown = Shutdown::new();
    shutdown.on_signals()?;
    tch::set_num_threads(cli.threads);
    match cli.command {
        Command::Run(args) => run::run(args, shutdown).await,
        Command::Launch(args) => launch::run(args, shutdown).await,
        Command::Nodes => nodes::run(),
        Command::Doctor => doctor::run(),
        Command::Security { command } => security::run(command),
        Command::Bag { command } => bag::run(command, shutdown).await,
        Command::Zenohd => zenohd(shutdown).await,
        Command::Train(args) => {
            let stop = shutdown.clone();
            let threads = cli.threads;
            tokio::task::spawn_blocking(move || {
                train::train(args, threads, move || stop.is_triggered())
            })
            .await?
        }
        Command::Dataset {
            command: DatasetCommand::Import(args),
        } => tokio::task::spawn_blocking(move || dataset::import(args)).await?,
        Command::TrainClassifier(args) => {
            tokio::task::spawn_blocking(move || train_classifier::train_classifier(args)).await?
        }
        Command::Generate(args) => generate::generate(args),
        Command::Eval(args) => tokio::task::spawn_blocking(move || eval::eval(args)).await?,
        Command::Avatar(command) => {
            tokio::task::spawn_blocking(move || avatar::run(command)).await?
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory as _;

    #[test]
    fn every_command_and_argument_says_what_it_is() {
        fn walk(command: &clap::Command, path: &str, silent: &mut Vec<String>) {
            let builtin = ["help", "version"];
            for arg in command.get_arguments() {
                if arg.get_help().is_none() && !builtin.contains(&arg.get_id().as_str()) {
                    silent.push(format!("{path} {}", arg.get_id()));
                }
            }
            for sub in command.get_subcommands().filter(|s| s.get_name() != "help") {
                let path = format!("{path} {}", sub.get_name());
                if sub.get_about().is_none() {
                    silent.push(path.clone());
                }
                walk(sub, &path, silent);
            }
        }
        let mut silent = vec![];
        walk(&super::Cli::command(), "a2v", &mut silent);
        assert!(silent.is_empty(), "no help text: {silent:?}");
    }
}
