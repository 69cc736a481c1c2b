//! Training action2motion: random 60-frame windows of the training clips, teacher forcing chosen
//! per sequence, per-joint L2 reconstruction + λ_kl·KL(q‖p) (annealed linearly) + λ_align·‖V − V̂‖
//! for GLMI, Adam; a progress bar with the loss terms and ETA, periodic safetensors checkpoints
//! with resume, a CSV log and a PNG plot of the loss curves.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context as _, Result};
use serde::{Deserialize, Serialize};
use tch::nn::{self, OptimizerConfig};
use tch::{Device, Kind, Tensor};

use crate::data::labels::LabelSet;
use crate::data::synthetic::Rng;
use crate::data::Clip;
use crate::model::{Action2Motion, ModelConfig, Variant};
use a2v_kinematics::Skeleton;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainOptions {
    pub variant: String,
    pub labels: String,
    pub iterations: usize,
    pub batch: usize,
    pub seed: u64,
    pub lr: f64,
    pub weight_decay: f64,
    pub teacher_forcing: f64,
    pub kl_start: f64,
    pub kl_end: f64,
    pub align: f64,
    #[serde(default)]
    pub align_loss: AlignLoss,
    pub checkpoint_every: usize,
    pub dataset: String,
}

impl TrainOptions {
    /// The paper's settings, with iterations and batch chosen by the caller.
    pub fn paper(variant: Variant, iterations: usize, batch: usize) -> Self {
        TrainOptions {
            variant: variant.name().into(),
            labels: "coarse".into(),
            iterations,
            batch,
            seed: 0,
            lr: 2e-4,
            weight_decay: 1e-5,
            teacher_forcing: 0.6,
            kl_start: 0.001,
            kl_end: 0.01,
            align: 10.0,
            align_loss: AlignLoss::Norm,
            checkpoint_every: 250,
            dataset: "synthetic".into(),
        }
    }

    pub fn label_set(&self) -> LabelSet {
        if self.labels == "fine" { LabelSet::Fine } else { LabelSet::Coarse }
    }
}

/// GLMI's trajectory alignment loss per step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AlignLoss {
    /// ‖V − V̂‖₂, as the paper writes it.
    #[default]
    Norm,
    /// ‖V − V̂‖₂², whose gradient fades as the velocity fits.
    Squared,
}

impl AlignLoss {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "norm" => Ok(AlignLoss::Norm),
            "squared" => Ok(AlignLoss::Squared),
            other => anyhow::bail!("unknown align loss '{other}'; valid: norm, squared"),
        }
    }
}

/// Training windows, ready to batch: positions relative to each clip's first root.
pub struct MotionSet {
    clips: Vec<(Vec<f32>, usize, Vec<f32>, usize)>,
    pub length: usize,
}

impl MotionSet {
    pub fn new(clips: &[Clip], labels: LabelSet, length: usize) -> Self {
        let skeleton = Skeleton::humanact12();
        let clips = clips
            .iter()
            .map(|c| {
                let flat: Vec<f32> = c.frames.iter().flatten().flat_map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect();
                let lengths = skeleton.bone_lengths(&c.frames[0]).into_iter().map(|l| l as f32).collect();
                let label = if labels == LabelSet::Fine { c.fine } else { c.coarse };
                (flat, c.frames.len(), lengths, label)
            })
            .collect();
        MotionSet { clips, length }
    }

    pub fn len(&self) -> usize {
        self.clips.len()
    }

    pub fn is_empty(&self) -> bool {
        self.clips.is_empty()
    }

    /// A batch of random windows: (poses [B, T, 72], bone lengths [B, 24], labels [B]). Each
    /// window starts with its root at the origin and the body facing +Z (turned about the
    /// vertical), so that a heading is not something the model must learn per action; shorter
    /// clips repeat their last pose.
    pub fn batch(&self, rng: &mut Rng, size: usize) -> (Tensor, Tensor, Tensor) {
        let t = self.length;
        let skeleton = Skeleton::humanact12();
        let mut poses = Vec::with_capacity(size * t * 72);
        let mut lengths = Vec::with_capacity(size * 24);
        let mut labels = Vec::with_capacity(size);
        let joint = |flat: &[f32], f: usize, j: usize| nalgebra::Vector3::new(flat[(f * 24 + j) * 3] as f64, flat[(f * 24 + j) * 3 + 1] as f64, flat[(f * 24 + j) * 3 + 2] as f64);
        for _ in 0..size {
            let (flat, frames, bones, label) = &self.clips[(rng.next_u64() % self.clips.len() as u64) as usize];
            let start = if *frames > t { (rng.next_u64() % (*frames - t + 1) as u64) as usize } else { 0 };
            let origin = joint(flat, start, 0);
            let turn = skeleton.facing_turn(&(0..24).map(|j| joint(flat, start, j)).collect::<Vec<_>>());
            for k in 0..t {
                let f = (start + k).min(frames - 1);
                poses.extend((0..24).flat_map(|j| {
                    let p = turn * (joint(flat, f, j) - origin);
                    [p.x as f32, p.y as f32, p.z as f32]
                }));
            }
            lengths.extend_from_slice(bones);
            labels.push(*label as i64);
        }
        (
            Tensor::from_slice(&poses).reshape([size as i64, t as i64, 72]),
            Tensor::from_slice(&lengths).reshape([size as i64, 24]),
            Tensor::from_slice(&labels),
        )
    }
}

/// The loss terms of one batch.
pub struct Losses {
    pub total: Tensor,
    pub reconstruction: f64,
    pub kl: f64,
    pub align: f64,
}

/// Runs the model over a batch with teacher forcing, as in training.
// The sums stay out-of-place additions: tch's `+=` is an in-place `add_`.
#[allow(clippy::assign_op_pattern)]
pub fn batch_loss(model: &Action2Motion, poses: &Tensor, lengths: &Tensor, labels: &Tensor, opts: &TrainOptions, kl_weight: f64) -> Losses {
    let (b, t) = (poses.size()[0], poses.size()[1]);
    let action = labels.one_hot(model.cfg.classes as i64).to_kind(Kind::Float);
    let forced = Tensor::rand([b, 1], (Kind::Float, Device::Cpu)).lt(opts.teacher_forcing).to_kind(Kind::Float);
    let mut state = model.initial_state(b, lengths);
    let mut previous = Tensor::zeros([b, 72], (Kind::Float, Device::Cpu));
    let (mut rec, mut kl, mut align) = (Tensor::from(0f32), Tensor::from(0f32), Tensor::from(0f32));
    let mut previous_root = Tensor::zeros([b, 3], (Kind::Float, Device::Cpu));
    for step in 0..t {
        let real = poses.select(1, step);
        let out = model.step(step as usize, &previous, Some(&real), &action, &mut state, None);
        let diff = (&out.joints - &real).reshape([b, 24, 3]);
        rec = rec + diff.pow_tensor_scalar(2).sum_dim_intlist(2, false, Kind::Float).mean(Kind::Float);
        if let Some(k) = &out.kl {
            kl = kl + k.mean(Kind::Float);
        }
        if let Some(v) = &out.velocity {
            let root = real.narrow(1, 0, 3);
            let squared = (v - (&root - &previous_root)).pow_tensor_scalar(2).sum_dim_intlist(1, false, Kind::Float);
            align = align + if opts.align_loss == AlignLoss::Squared { squared.mean(Kind::Float) } else { squared.sqrt().mean(Kind::Float) };
            previous_root = root;
        }
        previous = &forced * &real + (1.0 - &forced) * out.joints.detach();
    }
    let steps = t as f64;
    let (rec, kl, align) = (rec / steps, kl / steps, align / steps);
    let total = &rec + &kl * kl_weight + &align * opts.align;
    Losses { reconstruction: rec.double_value(&[]), kl: kl.double_value(&[]), align: align.double_value(&[]), total }
}

#[derive(Serialize, Deserialize)]
struct CheckpointMeta {
    iteration: usize,
    options: TrainOptions,
}

/// Trains into `out` (checkpoint `model.safetensors`, `train.json`, `losses.csv`, `losses.png`),
/// resuming from a checkpoint there if `resume`. When `stop()` turns true (Ctrl-C), saves a
/// checkpoint of the iterations done so far and returns.
pub fn train(clips: &[Clip], opts: TrainOptions, out: &Path, resume: bool, stop: impl Fn() -> bool) -> Result<PathBuf> {
    let variant = Variant::parse(&opts.variant).map_err(anyhow::Error::msg)?;
    std::fs::create_dir_all(out)?;
    tch::manual_seed(opts.seed as i64);
    let data = MotionSet::new(clips, opts.label_set(), 60);
    let mut vs = nn::VarStore::new(Device::Cpu);
    let model = Action2Motion::new(&vs.root(), ModelConfig::paper(variant, opts.label_set().count()));
    let weights = out.join("model.safetensors");
    let meta_path = out.join("train.json");
    let mut start = 0;
    if resume && weights.exists() {
        vs.load(&weights).with_context(|| format!("cannot resume from {}", weights.display()))?;
        let meta: CheckpointMeta = serde_json::from_str(&std::fs::read_to_string(&meta_path)?)?;
        start = meta.iteration;
    } else if weights.exists() {
        anyhow::bail!("{} already holds a checkpoint; pass --resume to continue it, or choose another --out", out.display());
    }
    let mut opt = nn::Adam { wd: opts.weight_decay, ..Default::default() }.build(&vs, opts.lr)?;
    let mut rng = Rng::new(opts.seed.wrapping_add(start as u64));
    let log_path = out.join("losses.csv");
    let mut log = std::fs::OpenOptions::new().create(true).append(true).open(&log_path)?;
    if start == 0 {
        use std::io::Write;
        writeln!(log, "iteration,total,reconstruction,kl,align,kl_weight,seconds")?;
    }
    let bar = crate::progress::bar(opts.iterations as u64);
    bar.set_position(start as u64);
    let clock = Instant::now();
    for it in start..opts.iterations {
        let kl_weight = opts.kl_start + (opts.kl_end - opts.kl_start) * it as f64 / opts.iterations.max(1) as f64;
        let (poses, lengths, labels) = data.batch(&mut rng, opts.batch);
        let losses = batch_loss(&model, &poses, &lengths, &labels, &opts, kl_weight);
        opt.backward_step(&losses.total);
        {
            use std::io::Write;
            writeln!(log, "{},{:.6},{:.6},{:.6},{:.6},{:.5},{:.1}", it + 1, losses.total.double_value(&[]), losses.reconstruction, losses.kl, losses.align, kl_weight, clock.elapsed().as_secs_f64())?;
        }
        bar.set_message(format!("rec {:.4} kl {:.3} align {:.4}", losses.reconstruction, losses.kl, losses.align));
        bar.inc(1);
        crate::progress::log_line(&bar, 100);
        let stopping = stop();
        if (it + 1) % opts.checkpoint_every == 0 || it + 1 == opts.iterations || stopping {
            save(&vs, &weights, &meta_path, it + 1, &opts)?;
            crate::plot::loss_curves(&log_path, &out.join("losses.png"))?;
        }
        if stopping {
            bar.abandon_with_message(format!("stopped; checkpoint of iteration {} saved", it + 1));
            return Ok(weights);
        }
    }
    bar.finish();
    Ok(weights)
}

fn save(vs: &nn::VarStore, weights: &Path, meta: &Path, iteration: usize, opts: &TrainOptions) -> Result<()> {
    // Write then rename, so a run killed mid-save keeps its previous checkpoint.
    let tmp = weights.with_extension("tmp.safetensors");
    vs.save(&tmp)?;
    std::fs::rename(&tmp, weights)?;
    std::fs::write(meta, serde_json::to_string_pretty(&CheckpointMeta { iteration, options: opts.clone() })?)?;
    Ok(())
}

/// Loads a trained model from a checkpoint folder (or its model.safetensors).
pub fn load(path: &Path) -> Result<(Action2Motion, nn::VarStore, TrainOptions)> {
    let dir = if path.is_dir() { path.to_owned() } else { path.parent().unwrap_or(Path::new(".")).to_owned() };
    let meta = std::fs::read_to_string(dir.join("train.json")).with_context(|| format!("no train.json in {}", dir.display()))?;
    let weights = std::fs::read(dir.join("model.safetensors")).with_context(|| format!("cannot read {}", dir.join("model.safetensors").display()))?;
    from_bytes(&meta, &weights).with_context(|| format!("cannot load the model in {}", dir.display()))
}

/// The shipped GLMI-M (models/glmi_m), built into the binary so that nodes need no files.
pub fn load_shipped() -> Result<(Action2Motion, nn::VarStore, TrainOptions)> {
    from_bytes(include_str!("../../../models/glmi_m/train.json"), include_bytes!("../../../models/glmi_m/model.safetensors"))
}

fn from_bytes(meta: &str, weights: &[u8]) -> Result<(Action2Motion, nn::VarStore, TrainOptions)> {
    let meta: CheckpointMeta = serde_json::from_str(meta)?;
    let variant = Variant::parse(&meta.options.variant).map_err(anyhow::Error::msg)?;
    let vs = nn::VarStore::new(Device::Cpu);
    let model = Action2Motion::new(&vs.root(), ModelConfig::paper(variant, meta.options.label_set().count()));
    fill_from_safetensors(&vs, weights)?;
    Ok((model, vs, meta.options))
}

/// Copies every variable of `vs` from a safetensors buffer of f32 tensors (tch reads safetensors
/// only from files).
fn fill_from_safetensors(vs: &nn::VarStore, bytes: &[u8]) -> Result<()> {
    #[derive(Deserialize)]
    struct Entry {
        dtype: String,
        shape: Vec<i64>,
        data_offsets: [usize; 2],
    }
    let header_len = u64::from_le_bytes(bytes.get(..8).context("safetensors file too short")?.try_into()?) as usize;
    let header = bytes.get(8..8 + header_len).context("safetensors header cut off")?;
    let mut entries: std::collections::HashMap<String, serde_json::Value> = serde_json::from_slice(header)?;
    entries.remove("__metadata__");
    let data = &bytes[8 + header_len..];
    let _guard = tch::no_grad_guard();
    for (name, mut var) in vs.variables() {
        let entry: Entry = serde_json::from_value(entries.remove(&name).with_context(|| format!("weights lack tensor {name}"))?)?;
        anyhow::ensure!(entry.dtype == "F32", "tensor {name} is {}, not F32", entry.dtype);
        anyhow::ensure!(entry.shape == var.size(), "tensor {name} has shape {:?}, the model wants {:?}", entry.shape, var.size());
        let raw = data.get(entry.data_offsets[0]..entry.data_offsets[1]).with_context(|| format!("tensor {name} lies outside the file"))?;
        var.copy_(&Tensor::from_data_size(raw, &entry.shape, Kind::Float));
    }
    Ok(())
}
