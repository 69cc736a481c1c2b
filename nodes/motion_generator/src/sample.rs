//! Sampling motions from a trained model: latents from the learned prior, each generated pose fed
//! back as the next input. The paper's applications ride on the same loop: action transitions
//! (the label may change at any frame), outpainting (the first K poses are given), latent
//! interpolation (the first latent is set), and body scale (the bone lengths are chosen).

use nalgebra::Vector3;
use tch::{Device, Kind, Tensor};

use crate::model::Action2Motion;

/// What to generate.
#[derive(Debug)]
pub struct Request {
    /// The action class at every frame; its length is the motion's length.
    pub actions: Vec<usize>,
    /// Bone lengths `[24]` (metres) the Lie decoders build the body with.
    pub bone_lengths: Vec<f64>,
    /// Poses given for the first frames (outpainting), root-relative as in training.
    pub prefix: Vec<Vec<Vector3<f64>>>,
    /// Latent used at frame 0 instead of a sample from the prior, one per motion.
    pub first_latent: Option<Tensor>,
}

impl Request {
    pub fn action(action: usize, length: usize, bone_lengths: Vec<f64>) -> Self {
        Request { actions: vec![action; length], bone_lengths, prefix: vec![], first_latent: None }
    }
}

fn flat(pose: &[Vector3<f64>]) -> Vec<f32> {
    pose.iter().flat_map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect()
}

/// `count` motions for one request (sampled in one batch), each a list of frames of 24 joints.
pub fn generate(model: &Action2Motion, request: &Request, count: usize) -> Vec<Vec<Vec<Vector3<f64>>>> {
    let _guard = tch::no_grad_guard();
    let b = count as i64;
    let lengths = Tensor::from_slice(&request.bone_lengths.iter().map(|&l| l as f32).collect::<Vec<_>>()).reshape([1, 24]).repeat([b, 1]);
    let mut state = model.initial_state(b, &lengths);
    let mut previous = Tensor::zeros([b, 72], (Kind::Float, Device::Cpu));
    let mut frames: Vec<Tensor> = Vec::with_capacity(request.actions.len());
    for (t, &action) in request.actions.iter().enumerate() {
        let onehot = Tensor::from_slice(&[action as i64]).one_hot(model.cfg.classes as i64).to_kind(Kind::Float).repeat([b, 1]);
        let given = request.prefix.get(t).map(|p| Tensor::from_slice(&flat(p)).reshape([1, 72]).repeat([b, 1]));
        let z = if t == 0 { request.first_latent.as_ref() } else { None };
        let out = model.step(t, &previous, given.as_ref(), &onehot, &mut state, z);
        // Outpainting keeps the given poses; the next step starts from them.
        let pose = given.unwrap_or(out.joints);
        previous = pose.shallow_clone();
        frames.push(pose);
    }
    let all = Tensor::stack(&frames, 1); // [B, T, 72]
    let values: Vec<f32> = Vec::try_from(all.flatten(0, -1)).expect("f32 tensor");
    let t = request.actions.len();
    (0..count)
        .map(|m| {
            (0..t)
                .map(|f| (0..24).map(|j| {
                    let k = ((m * t + f) * 24 + j) * 3;
                    Vector3::new(values[k] as f64, values[k + 1] as f64, values[k + 2] as f64)
                }).collect())
                .collect()
        })
        .collect()
}

/// Draws a first latent for each of `count` motions, and interpolates between two of them.
pub fn interpolated_latents(model: &Action2Motion, steps: usize, seed: i64) -> Tensor {
    tch::manual_seed(seed);
    let a = Tensor::randn([1, model.cfg.z], (Kind::Float, Device::Cpu));
    let b = Tensor::randn([1, model.cfg.z], (Kind::Float, Device::Cpu));
    let w = Tensor::linspace(0.0, 1.0, steps as i64, (Kind::Float, Device::Cpu)).reshape([steps as i64, 1]);
    &a * (1.0 - &w) + &b * &w
}
