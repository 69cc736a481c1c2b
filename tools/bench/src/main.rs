//! `a2v-bench`: the figures in docs/BENCHMARKS.md, measured on the machine it runs on, each
//! beside its peer in the same run where there is one. Developer tooling, out of the product:
//! the runs that need whole nodes start the `a2v` binary built beside this one.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use clap::{Parser, Subcommand};

mod bag;
mod bag_read;
mod dds;
mod deform;
mod graph;
mod model;
mod render;
mod soak;
mod stream;
mod tflite;
mod zenoh;

#[derive(Parser)]
#[command(
    name = "a2v-bench",
    version,
    about = "the figures of docs/BENCHMARKS.md, measured here"
)]
struct Cli {
    /// CPU threads for libtorch in this process (the benchmarks that time threads say so).
    #[arg(long, global = true, default_value_t = 2)]
    threads: i32,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Image streams over DDS on loopback: ours, Cyclone DDS and Fast DDS, each way.
    Dds {
        /// Seconds per run.
        #[arg(long, default_value_t = 5.0)]
        seconds: f64,
        /// Spread our streams evenly over each period instead of publishing them together.
        #[arg(long)]
        stagger: bool,
        /// Only the paths whose name contains this (e.g. "ours → Fast DDS"); repeatable.
        #[arg(long = "path")]
        paths: Vec<String>,
        /// Only these streams, SIZExSTREAMSxHZ (e.g. 1024x1x30); repeatable.
        #[arg(long = "streams", value_parser = dds::StreamSpec::parse_shape)]
        shapes: Vec<(u32, usize, f64)>,
    },
    /// The same image streams over Zenoh (rmw_zenoh's format): ours and eclipse-zenoh, each way.
    Zenoh {
        /// Seconds per run.
        #[arg(long, default_value_t = 5.0)]
        seconds: f64,
    },
    /// Bag writing speed against a raw sequential write to the same disk.
    Bag {
        /// Folder for the bags (removed after).
        #[arg(long, default_value = "out/bench")]
        dir: PathBuf,
        /// 512² rgb8 images per run.
        #[arg(long, default_value_t = 600)]
        frames: usize,
    },
    /// `a2v bag info` and `a2v bag play` on a bag of gigabytes: time and peak memory, beside
    /// rosbags reading the same bag.
    BagRead {
        /// Folder for the bag (removed after).
        #[arg(long, default_value = "out/bench")]
        dir: PathBuf,
        /// The bag's size.
        #[arg(long, default_value_t = 2.0)]
        gigabytes: f64,
        /// Skip the rosbags comparison.
        #[arg(long)]
        no_rosbags: bool,
    },
    /// Sampling speed: one 60-frame motion (batch 1) and 3000 motions in one batch.
    Generate {
        /// A checkpoint folder of `a2v train`.
        #[arg(long, default_value = "models/bandai_namco/glmi_m")]
        model: PathBuf,
        /// Motions in the large batch.
        #[arg(long, default_value_t = 3000)]
        batch: usize,
    },
    /// Training speed: windows per second for each variant, thread count and batch size.
    Train {
        /// Decoder variants to time.
        #[arg(long, value_delimiter = ',', default_value = "glmi_m")]
        variants: Vec<String>,
        /// libtorch thread counts to time.
        #[arg(long = "thread-counts", value_delimiter = ',', default_value = "1,2")]
        threads: Vec<i32>,
        /// Batch sizes to time.
        #[arg(long, value_delimiter = ',', default_value = "32,128,256,512,1024")]
        batches: Vec<usize>,
        /// Timed iterations per setting.
        #[arg(long, default_value_t = 10)]
        iterations: usize,
    },
    /// The demo graph streaming in real time: its CPU use while frames stream and the frames it
    /// draws, beside the time a shadowed set of four 512² views takes (the machine's speed).
    Graph {
        /// The launch file to run.
        #[arg(long, default_value = "launch_configs/demo.launch.yaml")]
        launch: PathBuf,
        /// The generator's frame rate (Hz).
        #[arg(long, default_value_t = 30.0)]
        rate: f64,
        /// Runs, one after another.
        #[arg(long, default_value_t = 3)]
        runs: usize,
        /// Folder for each run's bag and videos.
        #[arg(long, default_value = "out/bench/graph")]
        out: PathBuf,
        /// More launch arguments (name:=value), e.g. bag_compression:=zstd.
        args: Vec<String>,
    },
    /// The demo graph for minutes in real time, each node a process: every node's RSS and CPU
    /// over the run, and the frames streamed, drawn and recorded (samples in OUT/soak.csv).
    Soak {
        /// The launch file to run.
        #[arg(long, default_value = "launch_configs/demo.launch.yaml")]
        launch: PathBuf,
        /// Minutes of streaming.
        #[arg(long, default_value_t = 10.0)]
        minutes: f64,
        /// The generator's frame rate (Hz).
        #[arg(long, default_value_t = 20.0)]
        rate: f64,
        /// Width and height of each view: 256² keeps the bag of 10 minutes to some 10 GB.
        #[arg(long, default_value_t = 256)]
        size: u32,
        /// Seconds between samples.
        #[arg(long, default_value_t = 5.0)]
        interval: f64,
        /// Folder for the run's bag, videos, log and samples.
        #[arg(long, default_value = "out/bench/soak")]
        out: PathBuf,
    },
    /// CPU use of a motion generator node streaming to a recorder.
    Stream {
        /// The generator's frame rate (Hz).
        #[arg(long, default_value_t = 20.0)]
        rate: f64,
        /// Seconds measured, after a warm-up.
        #[arg(long, default_value_t = 20.0)]
        seconds: f64,
        /// Folder for the recorder's bag.
        #[arg(long, default_value = "out/bench")]
        dir: PathBuf,
    },
    /// MediaPipe's person models (set-up's A2V_MEDIAPIPE) on libtorch beside LiteRT (set-up's
    /// venv), one thread each.
    Tflite {
        /// Timed runs per model.
        #[arg(long, default_value_t = 20)]
        runs: usize,
    },
    /// CDR encode/decode of a 1024×1024 rgb8 image.
    Cdr {
        /// Timed encodes and decodes.
        #[arg(long, default_value_t = 50)]
        iterations: usize,
    },
    /// Per-frame LBS and ARAP on each body mesh, and ARAP beside libigl's (needs the bench
    /// venv: `bash scripts/setup.sh bench`).
    Avatar {
        /// Poses of the walk timed.
        #[arg(long, default_value_t = 200)]
        frames: usize,
        /// Skip the libigl comparison.
        #[arg(long)]
        no_igl: bool,
    },
    /// Rendering the bundled avatar from the paper's four views, with and without shadows, and
    /// beside pyrender (needs the bench venvs: `bash scripts/setup.sh bench`).
    Render {
        /// Poses of the walk rendered.
        #[arg(long, default_value_t = 60)]
        frames: usize,
        /// Where to save the four views of one frame.
        #[arg(long, default_value = "out/bench/render_views.png")]
        picture: PathBuf,
        /// Skip the pyrender comparison.
        #[arg(long)]
        no_pyrender: bool,
    },
}

/// The `a2v` binary built beside this one (`cargo build --release` builds both).
fn a2v() -> Result<PathBuf> {
    let exe = std::env::current_exe()?.with_file_name("a2v");
    anyhow::ensure!(
        exe.exists(),
        "{} is not built: run `cargo build --release`",
        exe.display()
    );
    Ok(exe)
}

/// The repository's root, where the assets and the peers' scripts are.
fn repo() -> &'static std::path::Path {
    std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The procedural dataset's walk, the motion the avatar and render benches pose the body by.
fn synthetic_walk() -> Vec<Vec<nalgebra::Vector3<f64>>> {
    use a2v_motion_generator::data::synthetic;
    synthetic::generate(synthetic::DEFAULT_SEED)
        .into_iter()
        .find(|c| c.name.contains("walk"))
        .expect("a synthetic walk")
        .frames
}

/// The body posed by `motion` as the graph poses it: the generator's messages, then the avatar's
/// retargeting of them.
fn rig_poses(
    skeleton: &a2v_kinematics::Skeleton,
    body: &a2v_avatar::body::Body,
    motion: &[Vec<nalgebra::Vector3<f64>>],
) -> Result<Vec<a2v_avatar::deform::skin::Pose>> {
    use a2v_kinematics::urdf;
    let urdf = a2v_avatar::formats::urdf::Urdf::parse(&urdf::to_urdf(
        skeleton,
        &skeleton.bone_lengths(&motion[0]),
    ))?;
    a2v_avatar::ros::poses_from_messages(
        body,
        &urdf,
        &a2v_motion_generator::ros::motion_messages(skeleton, motion),
    )
}

fn main() {
    let cli = Cli::parse();
    tch::set_num_threads(cli.threads);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .expect("tokio runtime");
    if let Err(e) = runtime.block_on(run(cli)) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

async fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Dds {
            seconds,
            stagger,
            paths,
            mut shapes,
        } => {
            let repo = std::env::current_dir()?;
            if shapes.is_empty() {
                shapes = vec![(512, 4, 30.0), (512, 1, 120.0), (1024, 1, 30.0)];
            }
            let specs: Vec<_> = shapes
                .into_iter()
                .map(|(size, streams, rate)| dds::StreamSpec {
                    size,
                    streams,
                    rate,
                    seconds,
                    stagger,
                })
                .collect();
            let keys = dds::Keys::make(&std::env::temp_dir().join("a2v-bench-keystore"))?;
            println!("{}", dds::DDS_HEADER);
            dds::dds(&repo, &specs, &paths, &keys).await?;
            Ok(())
        }
        Command::Zenoh { seconds } => {
            let spec = |size, streams, rate| dds::StreamSpec {
                size,
                streams,
                rate,
                seconds,
                stagger: false,
            };
            println!("{}", dds::HEADER);
            let specs = [spec(512, 4, 30.0), spec(512, 1, 120.0), spec(1024, 1, 30.0)];
            zenoh::zenoh(&std::env::current_dir()?, &specs).await
        }
        Command::Bag { dir, frames } => {
            std::fs::create_dir_all(&dir)?;
            print!("{}", bag::bag(&dir, frames)?);
            Ok(())
        }
        Command::BagRead {
            dir,
            gigabytes,
            no_rosbags,
        } => {
            std::fs::create_dir_all(&dir)?;
            let python = (!no_rosbags).then(|| std::env::var("A2V_PYTHON").context("A2V_PYTHON is unset: run `source ~/.cache/action2video/env.sh`, or pass --no-rosbags")).transpose()?;
            print!("{}", bag_read::bench(&dir, gigabytes, python.as_deref())?);
            Ok(())
        }
        Command::Generate { model, batch } => {
            print!("{}", model::generate(&model, batch)?);
            Ok(())
        }
        Command::Train {
            variants,
            threads,
            batches,
            iterations,
        } => {
            print!(
                "{}",
                tokio::task::spawn_blocking(move || model::train(
                    &variants, &threads, &batches, iterations
                ))
                .await??
            );
            Ok(())
        }
        Command::Graph {
            launch,
            rate,
            runs,
            out,
            args,
        } => {
            print!(
                "{}",
                tokio::task::spawn_blocking(move || graph::graph(&launch, rate, runs, &out, &args))
                    .await??
            );
            Ok(())
        }
        Command::Soak {
            launch,
            minutes,
            rate,
            size,
            interval,
            out,
        } => {
            let soak = soak::Soak {
                launch,
                minutes,
                rate,
                size,
                interval: std::time::Duration::from_secs_f64(interval),
                out,
            };
            print!(
                "{}",
                tokio::task::spawn_blocking(move || soak::soak(&soak)).await??
            );
            Ok(())
        }
        Command::Stream { rate, seconds, dir } => {
            std::fs::create_dir_all(&dir)?;
            print!(
                "{}",
                tokio::task::spawn_blocking(move || stream::stream_cpu(&dir, rate, seconds))
                    .await??
            );
            Ok(())
        }
        Command::Avatar { frames, no_igl } => {
            let python = (!no_igl).then(|| std::env::var("A2V_BENCH_PYTHON").context("A2V_BENCH_PYTHON is unset: run `source \"$(bash scripts/setup.sh bench)\"`, or pass --no-igl")).transpose()?;
            println!(
                "{}",
                tokio::task::spawn_blocking(move || deform::bench(frames, python.as_deref()))
                    .await??
            );
            Ok(())
        }
        Command::Render {
            frames,
            picture,
            no_pyrender,
        } => {
            let python = (!no_pyrender).then(|| std::env::var("A2V_RENDER_BENCH_PYTHON").context("A2V_RENDER_BENCH_PYTHON is unset: run `source \"$(bash scripts/setup.sh bench)\"`, or pass --no-pyrender")).transpose()?;
            print!(
                "{}",
                tokio::task::spawn_blocking(move || render::bench(
                    frames,
                    &picture,
                    python.as_deref()
                ))
                .await??
            );
            Ok(())
        }
        Command::Tflite { runs } => {
            let dir = std::env::var_os("A2V_MEDIAPIPE")
                .context("A2V_MEDIAPIPE is unset: run `source \"$(bash scripts/setup.sh)\"`")?;
            let python = std::env::var("A2V_PYTHON")
                .context("A2V_PYTHON is unset: run `source \"$(bash scripts/setup.sh)\"`")?;
            print!(
                "{}",
                tflite::bench(std::path::Path::new(&dir), runs, &python)?
            );
            Ok(())
        }
        Command::Cdr { iterations } => {
            print!("{}", bag::cdr(iterations)?);
            Ok(())
        }
    }
}
