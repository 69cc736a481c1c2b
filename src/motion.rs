//! The action2motion commands: train the model and the evaluation classifier, sample motions
//! (with the paper's applications), and evaluate.

use std::path::{Path, PathBuf};

use a2v_kinematics::Skeleton;
use a2v_motion_generator::data::{self, bvh, humanact12, synthetic, Clip, Motion};
use a2v_motion_generator::model::{Action2Motion, Variant};
use a2v_motion_generator::{classifier, eval, render, sample, train};
use anyhow::Result;

/// Where the motions come from.
#[derive(clap::Args)]
pub struct DatasetArg {
    /// `synthetic` (the bundled procedural dataset), or a folder of HumanAct12 .npy clips.
    #[arg(long, default_value = "synthetic")]
    dataset: String,
    /// coarse (12 actions) or fine (34).
    #[arg(long, default_value = "coarse")]
    labels: String,
}

impl DatasetArg {
    /// The dataset's clips, split into (training, held-out): every fifth clip is held out.
    fn split(&self) -> Result<(Vec<Clip>, Vec<Clip>)> {
        let clips = match self.dataset.as_str() {
            "synthetic" => synthetic::generate(synthetic::DEFAULT_SEED),
            dir => humanact12::load_dir(Path::new(dir))?,
        };
        let (test, train): (Vec<_>, Vec<_>) = clips.into_iter().enumerate().partition(|(i, _)| synthetic::is_test(*i));
        Ok((train.into_iter().map(|(_, c)| c).collect(), test.into_iter().map(|(_, c)| c).collect()))
    }

    fn label_set(&self) -> Result<data::labels::LabelSet> {
        match self.labels.as_str() {
            "coarse" => Ok(data::labels::LabelSet::Coarse),
            "fine" => Ok(data::labels::LabelSet::Fine),
            other => anyhow::bail!("unknown label set '{other}'; valid: coarse, fine"),
        }
    }
}

#[derive(clap::Args)]
pub struct TrainArgs {
    /// Decoder variant: plain, lie, glmi_m, glmi_r, or the cond_gru baseline.
    #[arg(long, default_value = "glmi_m")]
    variant: String,
    #[arg(long, default_value_t = 3000)]
    iterations: usize,
    #[arg(long, default_value_t = 128)]
    batch: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Adam learning rate (the paper's is 2e-4).
    #[arg(long, default_value_t = 2e-4)]
    lr: f64,
    /// GLMI's trajectory alignment loss: `norm` (‖V − V̂‖₂, as the paper writes it) or
    /// `squared` (‖V − V̂‖₂²).
    #[arg(long, default_value = "norm")]
    align_loss: String,
    #[command(flatten)]
    data: DatasetArg,
    #[arg(long)]
    out: PathBuf,
    #[arg(long)]
    resume: bool,
}

pub fn train(args: TrainArgs, stop: impl Fn() -> bool) -> Result<()> {
    let variant = Variant::parse(&args.variant).map_err(anyhow::Error::msg)?;
    args.data.label_set()?;
    let (train_clips, _) = args.data.split()?;
    let mut options = train::TrainOptions::paper(variant, args.iterations, args.batch);
    options.seed = args.seed;
    options.lr = args.lr;
    options.align_loss = train::AlignLoss::parse(&args.align_loss)?;
    options.labels = args.data.labels.clone();
    options.dataset = args.data.dataset.clone();
    eprintln!("training {} on {} clips of the {} dataset", variant.name(), train_clips.len(), options.dataset);
    let weights = train::train(&train_clips, options, &args.out, args.resume, stop)?;
    eprintln!("weights in {}", weights.display());
    Ok(())
}

#[derive(clap::Args)]
pub struct TrainClassifierArgs {
    #[arg(long, default_value_t = 2000)]
    iterations: usize,
    #[arg(long, default_value_t = 128)]
    batch: usize,
    #[arg(long, default_value_t = 1e-3)]
    lr: f64,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    data: DatasetArg,
    #[arg(long, default_value = "models/classifier")]
    out: PathBuf,
}

pub fn train_classifier(args: TrainClassifierArgs) -> Result<()> {
    args.data.label_set()?;
    let (train_clips, test_clips) = args.data.split()?;
    let info = classifier::ClassifierInfo {
        labels: args.data.labels.clone(),
        dataset: args.data.dataset.clone(),
        iterations: args.iterations,
        batch: args.batch,
        lr: args.lr,
        seed: args.seed,
        test_accuracy: f64::NAN,
    };
    eprintln!("training the action classifier on {} clips of the {} dataset", train_clips.len(), info.dataset);
    classifier::train(&train_clips, &test_clips, info, &args.out)?;
    let (_, _, info) = classifier::load(&args.out)?;
    println!("held-out accuracy {:.3} on {} clips; weights in {}", info.test_accuracy, test_clips.len(), args.out.display());
    Ok(())
}

#[derive(clap::Args)]
pub struct GenerateArgs {
    #[arg(long, default_value = "models/glmi_m")]
    model: PathBuf,
    /// An action of the model's label set (coarse or fine names), or `all` for each in turn.
    #[arg(long, default_value = "walk")]
    action: String,
    /// Switch to this action mid-way (the paper's action transition).
    #[arg(long)]
    then: Option<String>,
    /// Frame at which `--then` takes over (default: half-way).
    #[arg(long)]
    switch_at: Option<usize>,
    /// Outpainting: keep the first `--keep` frames of this (T, 24, 3) .npy motion, generate the rest.
    #[arg(long)]
    outpaint: Option<PathBuf>,
    #[arg(long, default_value_t = 10)]
    keep: usize,
    /// Latent interpolation: this many motions kick-started from first-frame noises on the line
    /// between two random draws (instead of `--count` independent samples).
    #[arg(long)]
    interpolate: Option<usize>,
    #[arg(long, default_value_t = 60)]
    length: usize,
    #[arg(long, default_value_t = 0)]
    seed: i64,
    #[arg(long, default_value_t = 1)]
    count: usize,
    /// Multiplies every bone length (body scale).
    #[arg(long, default_value_t = 1.0)]
    bone_scale: f64,
    #[arg(long, default_value = "out/generated")]
    out: PathBuf,
}

pub fn generate(args: GenerateArgs) -> Result<()> {
    let (net, _vs, options) = train::load(&args.model)?;
    let labels = options.label_set();
    let actions: Vec<String> = match args.action.as_str() {
        "all" => labels.names().into_iter().map(String::from).collect(),
        one => vec![one.to_owned()],
    };
    let skeleton = Skeleton::humanact12();
    let mut strips = Vec::new();
    for action in &actions {
        let first = labels.index_of(action).map_err(anyhow::Error::msg)?;
        let mut request = sample::Request::action(first, args.length, skeleton.rest_lengths.iter().map(|l| l * args.bone_scale).collect());
        let mut stem = action.clone();
        if let Some(next) = &args.then {
            let second = labels.index_of(next).map_err(anyhow::Error::msg)?;
            request.actions.iter_mut().skip(args.switch_at.unwrap_or(args.length / 2)).for_each(|a| *a = second);
            stem += &format!("_to_{next}");
        }
        if let Some(clip) = &args.outpaint {
            let given = humanact12::read_frames(clip)?;
            anyhow::ensure!(args.keep <= given.len() && args.keep < args.length, "--keep {} must be below --length {} and at most the clip's {} frames", args.keep, args.length, given.len());
            // The Lie decoders rebuild every pose from bone lengths: take the clip's own. The
            // model learnt motions that start facing +Z: turn the clip so.
            request.bone_lengths = skeleton.bone_lengths(&given[0]);
            let turn = skeleton.facing_turn(&given[0]);
            request.prefix = given[..args.keep].iter().map(|f| f.iter().map(|p| turn * p).collect()).collect();
            stem += "_outpainted";
        }
        tch::manual_seed(args.seed);
        let count = match args.interpolate {
            Some(steps) => {
                request.first_noise = Some(sample::interpolated_noise(&net, steps, args.seed));
                stem += "_interpolated";
                steps
            }
            None => args.count,
        };
        let motions = sample::generate(&net, &request, count);
        strips.extend(write_motions(&args.out, &format!("{stem}_{}", args.seed), &skeleton, &motions)?);
    }
    if strips.len() > 1 {
        let path = args.out.join(format!("sheet_{}_{}.png", args.action, args.seed));
        render::sheet(&strips).save(&path)?;
        println!("{}", path.display());
    }
    Ok(())
}

/// Each motion as .npy (HumanAct12 layout), .bvh and a PNG strip of every 6th frame; returns the strips.
fn write_motions(out: &Path, stem: &str, skeleton: &Skeleton, motions: &[Motion]) -> Result<Vec<(String, render::RgbImage)>> {
    std::fs::create_dir_all(out)?;
    let mut strips = Vec::new();
    for (i, m) in motions.iter().enumerate() {
        let base = out.join(format!("{stem}_{i}"));
        humanact12::write_file(&base.with_extension("npy"), m)?;
        std::fs::write(base.with_extension("bvh"), bvh::write(skeleton, m, synthetic::FPS))?;
        let strip = render::strip(skeleton, m, 6);
        strip.save(base.with_extension("png"))?;
        strips.push((format!("{stem}_{i}"), strip));
        println!("{}", base.with_extension("npy").display());
    }
    Ok(strips)
}

#[derive(clap::Args)]
pub struct EvalArgs {
    /// Trained model folders, one table row each (default: the shipped GLMI-M).
    #[arg(long = "model", default_value = "models/glmi_m")]
    models: Vec<PathBuf>,
    #[arg(long, default_value = "models/classifier")]
    classifier: PathBuf,
    #[arg(long, default_value_t = 3000)]
    motions: usize,
    #[arg(long, default_value_t = 20)]
    repetitions: usize,
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Also write the table to this Markdown file.
    #[arg(long)]
    table: Option<PathBuf>,
}

pub fn eval(args: EvalArgs) -> Result<()> {
    let (net, _cvs, info) = classifier::load(&args.classifier)?;
    let labels = info.label_set();
    let data = DatasetArg { dataset: info.dataset.clone(), labels: info.labels.clone() };
    let (train_clips, test_clips) = data.split()?;
    let mut loaded: Vec<(String, Action2Motion, tch::nn::VarStore)> = Vec::new();
    for path in &args.models {
        let (model, vs, options) = train::load(path)?;
        anyhow::ensure!(options.labels == info.labels && options.dataset == info.dataset, "{} was trained on {} labels of {}, the classifier on {} labels of {}", path.display(), options.labels, options.dataset, info.labels, info.dataset);
        loaded.push((format!("{} ({})", options.variant, path.display()), model, vs));
    }
    let models: Vec<(String, &Action2Motion)> = loaded.iter().map(|(n, m, _)| (n.clone(), m)).collect();
    let locomotion: Vec<usize> = ["walk", "run", "jump"].iter().filter_map(|a| labels.index_of(a).ok()).collect();
    let protocol = eval::Protocol { motions: args.motions, repetitions: args.repetitions, seed: args.seed, ..eval::Protocol::paper() };
    let started = std::time::Instant::now();
    let reference = train::MotionSet::new(&train_clips, labels, protocol.length);
    let held_out = train::MotionSet::new(&test_clips, labels, protocol.length);
    let rows = eval::evaluate(&net, &reference, &held_out, &models, &locomotion, &protocol);
    let table = eval::table(&rows);
    print!("{table}");
    eprintln!(
        "{} repetitions of {} motions per row on the {} dataset ({} labels), in {:.0} s",
        protocol.repetitions, protocol.motions, info.dataset, info.labels, started.elapsed().as_secs_f64()
    );
    if let Some(path) = &args.table {
        std::fs::write(path, &table)?;
    }
    Ok(())
}
