//! A trained model on disk: `model.safetensors` and `train.json` (the options it was trained
//! with, where the run is, every sitting, the sampling temperature); saved by training, loaded
//! by everything that samples.

use std::path::Path;

use anyhow::{Context as _, Result};
use serde::{Deserialize, Serialize};
use tch::nn;
use tch::{Device, Kind, Tensor};

use crate::model::{Action2Motion, ModelConfig, Variant};
use crate::train::TrainOptions;

/// Work done by one `a2v train` invocation, so a run made in several sittings says what it took.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Sitting {
    pub command: String,
    pub threads: i32,
    pub from_iteration: usize,
    pub to_iteration: usize,
    pub seconds: f64,
}

/// What `train.json` holds: the options, where the run is, and how it got there.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CheckpointMeta {
    pub iteration: usize,
    pub options: TrainOptions,
    /// Training windows seen so far (iterations × batch).
    #[serde(default)]
    pub samples: usize,
    /// Training wall time so far, over every sitting.
    #[serde(default)]
    pub seconds: f64,
    #[serde(default)]
    pub sittings: Vec<Sitting>,
    /// The temperature the model's motions are sampled at ([`Action2Motion::temperature`]):
    /// chosen after training by measuring it (docs/RESULTS.md), 1 for a fresh run.
    #[serde(default = "paper_temperature")]
    pub temperature: f64,
}

fn paper_temperature() -> f64 {
    1.0
}

pub(crate) fn save(
    vs: &nn::VarStore,
    weights: &Path,
    meta_path: &Path,
    meta: &CheckpointMeta,
) -> Result<()> {
    // Write then rename, so a run killed mid-save keeps its previous checkpoint.
    let tmp = weights.with_extension("tmp.safetensors");
    vs.save(&tmp)?;
    std::fs::rename(&tmp, weights)?;
    std::fs::write(meta_path, serde_json::to_string_pretty(meta)? + "\n")?;
    Ok(())
}

/// A trained model as it is used: the network, its variables, and what `train.json` says.
pub struct Trained {
    pub model: Action2Motion,
    pub vs: nn::VarStore,
    pub meta: CheckpointMeta,
}

impl Trained {
    pub fn options(&self) -> &TrainOptions {
        &self.meta.options
    }
}

/// Loads a trained model from a checkpoint folder (or its model.safetensors).
pub fn load(path: &Path) -> Result<Trained> {
    let dir = if path.is_dir() {
        path.to_owned()
    } else if path.is_file() {
        path.parent().unwrap_or(Path::new(".")).to_owned()
    } else {
        anyhow::bail!(
            "{} is neither a checkpoint folder of `a2v train` nor its model.safetensors",
            path.display()
        );
    };
    let meta = std::fs::read_to_string(dir.join("train.json"))
        .with_context(|| format!("no train.json in {}", dir.display()))?;
    let weights = std::fs::read(dir.join("model.safetensors"))
        .with_context(|| format!("cannot read {}", dir.join("model.safetensors").display()))?;
    from_bytes(&meta, &weights)
        .with_context(|| format!("cannot load the model in {}", dir.display()))
}

pub(crate) fn from_bytes(meta: &str, weights: &[u8]) -> Result<Trained> {
    let meta: CheckpointMeta =
        serde_json::from_str(meta).context("train.json is not a checkpoint's")?;
    let variant = Variant::parse(&meta.options.variant)?;
    let vs = nn::VarStore::new(Device::Cpu);
    let mut model = Action2Motion::new(
        &vs.root(),
        ModelConfig::paper(variant, meta.options.actions().count()),
    );
    anyhow::ensure!(
        meta.temperature.is_finite() && meta.temperature >= 0.0,
        "temperature {} is not a noise scale of 0 or more",
        meta.temperature
    );
    model.temperature = meta.temperature;
    fill_from_safetensors(&vs, weights).with_context(|| {
        format!(
            "model.safetensors is not train.json's {} model of {} actions",
            meta.options.variant,
            meta.options.actions().count()
        )
    })?;
    Ok(Trained { model, vs, meta })
}

/// Copies every variable of `vs` from a safetensors buffer of f32 tensors (tch reads safetensors
/// only from files).
pub fn fill_from_safetensors(vs: &nn::VarStore, bytes: &[u8]) -> Result<()> {
    #[derive(Deserialize)]
    struct Entry {
        dtype: String,
        shape: Vec<i64>,
        data_offsets: [usize; 2],
    }
    let header_len = u64::from_le_bytes(
        bytes
            .get(..8)
            .context("safetensors file too short")?
            .try_into()?,
    ) as usize;
    let data_start = header_len
        .checked_add(8)
        .filter(|&end| end <= bytes.len())
        .context("safetensors header cut off")?;
    let header = &bytes[8..data_start];
    let mut entries: std::collections::HashMap<String, serde_json::Value> =
        serde_json::from_slice(header)?;
    entries.remove("__metadata__");
    let data = &bytes[data_start..];
    let _guard = tch::no_grad_guard();
    for (name, mut var) in vs.variables() {
        let entry: Entry = serde_json::from_value(
            entries
                .remove(&name)
                .with_context(|| format!("weights lack tensor {name}"))?,
        )?;
        anyhow::ensure!(
            entry.dtype == "F32",
            "tensor {name} is {}, not F32",
            entry.dtype
        );
        anyhow::ensure!(
            entry.shape == var.size(),
            "tensor {name} has shape {:?}, the model wants {:?}",
            entry.shape,
            var.size()
        );
        let raw = data
            .get(entry.data_offsets[0]..entry.data_offsets[1])
            .with_context(|| format!("tensor {name} lies outside the file"))?;
        let values: i64 = entry.shape.iter().product();
        anyhow::ensure!(
            raw.len() as i64 == values * 4,
            "tensor {name} holds {} bytes, its shape {:?} {}",
            raw.len(),
            entry.shape,
            values * 4
        );
        var.copy_(&Tensor::from_data_size(raw, &entry.shape, Kind::Float));
    }
    Ok(())
}
