//! A motion streamed frame by frame: the model runs one step per frame and keeps its recurrent
//! state, so an action switch mid-clip is the model's own transition (only the label changes),
//! and a looping stream starts each next clip where the last one stopped. Every random draw
//! comes from the clip's seed, so a seed names the same motion in any process.

use a2v_kinematics::Skeleton;
use nalgebra::Vector3;
use tch::{Device, Kind, Tensor};

use crate::data::labels::LabelSet;
use crate::data::synthetic::Rng;
use crate::model::{Action2Motion, State};

/// What a clip is: its action, seed, length and body.
#[derive(Clone, Debug, PartialEq)]
pub struct ClipSpec {
    pub action: String,
    pub seed: u64,
    pub length: usize,
    pub bone_scale: f64,
}

/// A clip as it starts streaming.
#[derive(Clone, Debug, PartialEq)]
pub struct ClipStart {
    pub id: u32,
    pub spec: ClipSpec,
    pub action_index: usize,
    pub bone_lengths: Vec<f64>,
    /// Began as a switch from the previous clip, not from rest.
    pub is_transition: bool,
}

/// One streamed pose: joint positions in the skeleton's frame (metres, +Y up).
#[derive(Clone, Debug)]
pub struct Frame {
    pub clip_id: u32,
    /// Frame index within its clip.
    pub index: usize,
    pub positions: Vec<Vector3<f64>>,
    /// Set on a clip's first frame.
    pub started: Option<ClipStart>,
}

/// A request to change what streams (the domain side of `action2video_msgs/ActionCommand`).
#[derive(Clone, Debug, PartialEq)]
pub enum Change {
    /// Blend into `action` with the model's transition; the clip runs `length` more frames.
    Switch { action: String, length: Option<usize> },
    /// A fresh clip from rest; `seed` None takes the next of the stream's own seeds.
    Restart { action: String, seed: Option<u64>, length: Option<usize>, bone_scale: Option<f64> },
}

pub struct MotionStream {
    model: Action2Motion,
    labels: LabelSet,
    skeleton: Skeleton,
    looped: bool,
    clip: ClipStart,
    next_seed: u64,
    next_id: u32,
    rng: Rng,
    state: State,
    previous: Tensor,
    /// Model step within the current run from rest (the time counter goes on across switches).
    step: usize,
    /// Frame within the current clip.
    index: usize,
    /// Horizontal root offset, so a looping stream goes on from where the last clip ended.
    offset: Vector3<f64>,
    last_root: Vector3<f64>,
    pending: Option<ClipStart>,
}

impl MotionStream {
    /// A stream of `spec`, looping into new clips (seeds spec.seed + 1, + 2, …) if `looped`.
    pub fn new(model: Action2Motion, labels: LabelSet, spec: ClipSpec, looped: bool) -> Result<Self, String> {
        let skeleton = Skeleton::humanact12();
        let action_index = labels.index_of(&spec.action)?;
        check_spec(&spec)?;
        let clip = ClipStart { id: 0, bone_lengths: scaled(&skeleton, spec.bone_scale), spec, action_index, is_transition: false };
        let state = model.initial_state(1, &lengths_tensor(&clip.bone_lengths));
        Ok(MotionStream {
            labels,
            looped,
            next_seed: clip.spec.seed.wrapping_add(1),
            next_id: 1,
            rng: Rng::new(clip.spec.seed),
            state,
            previous: Tensor::zeros([1, 72], (Kind::Float, Device::Cpu)),
            step: 0,
            index: 0,
            offset: Vector3::zeros(),
            last_root: Vector3::zeros(),
            pending: Some(clip.clone()),
            clip,
            skeleton,
            model,
        })
    }

    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    pub fn clip(&self) -> &ClipStart {
        &self.clip
    }

    pub fn labels(&self) -> LabelSet {
        self.labels
    }

    /// Applies a change from the next frame on; an unknown action or a bad length or scale is
    /// refused (with the reason) and the stream goes on unchanged.
    pub fn change(&mut self, change: Change) -> Result<&ClipStart, String> {
        match change {
            Change::Switch { action, length } => {
                let action_index = self.labels.index_of(&action)?;
                let spec = ClipSpec { action, length: length.unwrap_or(self.clip.spec.length), ..self.clip.spec.clone() };
                check_spec(&spec)?;
                self.begin(ClipStart { id: 0, spec, action_index, bone_lengths: self.clip.bone_lengths.clone(), is_transition: true });
            }
            Change::Restart { action, seed, length, bone_scale } => {
                let action_index = self.labels.index_of(&action)?;
                let seed = seed.unwrap_or(self.next_seed);
                let spec = ClipSpec { action, seed, length: length.unwrap_or(self.clip.spec.length), bone_scale: bone_scale.unwrap_or(self.clip.spec.bone_scale) };
                check_spec(&spec)?;
                self.next_seed = seed.wrapping_add(1);
                let bone_lengths = scaled(&self.skeleton, spec.bone_scale);
                self.begin(ClipStart { id: 0, spec, action_index, bone_lengths, is_transition: false });
                self.rng = Rng::new(seed);
                self.reset_model();
            }
        }
        Ok(&self.clip)
    }

    /// Whether a clip that ends starts the next (seed + 1) from where it ended.
    pub fn set_looped(&mut self, looped: bool) {
        self.looped = looped;
    }

    /// Whether the current clip has given all its frames.
    pub fn clip_finished(&self) -> bool {
        self.index >= self.clip.spec.length
    }

    /// The next pose, or None once a clip that does not loop has ended (a later change starts
    /// the stream again).
    pub fn next_frame(&mut self) -> Option<Frame> {
        if self.index >= self.clip.spec.length {
            if !self.looped {
                return None;
            }
            let spec = ClipSpec { seed: self.next_seed, ..self.clip.spec.clone() };
            let restart = Change::Restart { action: spec.action, seed: Some(spec.seed), length: None, bone_scale: None };
            self.change(restart).expect("the running clip's own spec is valid");
        }
        let _guard = tch::no_grad_guard();
        let action = Tensor::from_slice(&[self.clip.action_index as i64]).one_hot(self.model.cfg.classes as i64).to_kind(Kind::Float);
        let noise: Vec<f32> = (0..self.model.cfg.z).map(|_| self.rng.normal() as f32).collect();
        let noise = Tensor::from_slice(&noise).reshape([1, self.model.cfg.z]);
        let out = self.model.step(self.step, &self.previous, None, &action, &mut self.state, Some(&noise));
        self.previous = out.joints.shallow_clone();
        let values: Vec<f32> = Vec::try_from(out.joints.flatten(0, -1)).expect("f32 pose");
        let positions: Vec<Vector3<f64>> = values.chunks(3).map(|p| Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64) + self.offset).collect();
        self.last_root = positions[self.skeleton.root()];
        let frame = Frame { clip_id: self.clip.id, index: self.index, positions, started: self.pending.take() };
        self.step += 1;
        self.index += 1;
        Some(frame)
    }

    fn begin(&mut self, mut clip: ClipStart) {
        clip.id = self.next_id;
        self.next_id += 1;
        self.clip = clip;
        self.index = 0;
        self.pending = Some(self.clip.clone());
    }

    /// Back to rest: fresh recurrent state, the next clip placed under the last root.
    fn reset_model(&mut self) {
        self.state = self.model.initial_state(1, &lengths_tensor(&self.clip.bone_lengths));
        self.previous = Tensor::zeros([1, 72], (Kind::Float, Device::Cpu));
        self.step = 0;
        self.offset = Vector3::new(self.last_root.x, 0.0, self.last_root.z);
    }
}

fn check_spec(spec: &ClipSpec) -> Result<(), String> {
    if spec.length == 0 {
        return Err("length must be at least one frame".into());
    }
    if !(spec.bone_scale.is_finite() && (0.2..=5.0).contains(&spec.bone_scale)) {
        return Err(format!("bone_scale {} is outside 0.2..5", spec.bone_scale));
    }
    Ok(())
}

fn scaled(skeleton: &Skeleton, scale: f64) -> Vec<f64> {
    skeleton.rest_lengths.iter().map(|l| l * scale).collect()
}

fn lengths_tensor(lengths: &[f64]) -> Tensor {
    Tensor::from_slice(&lengths.iter().map(|&l| l as f32).collect::<Vec<_>>()).reshape([1, -1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ModelConfig, Variant};

    /// A stream over an untrained model whose weights are a copy of `weights` (if given), so
    /// that streams compare equal whatever other tests do to libtorch's global generator.
    fn stream_with(seed: u64, looped: bool, weights: Option<&tch::nn::VarStore>) -> (MotionStream, tch::nn::VarStore) {
        let mut vs = tch::nn::VarStore::new(Device::Cpu);
        let model = Action2Motion::new(&vs.root(), ModelConfig::paper(Variant::GlmiM, 12));
        if let Some(w) = weights {
            vs.copy(w).unwrap();
        }
        let spec = ClipSpec { action: "walk".into(), seed, length: 5, bone_scale: 1.0 };
        (MotionStream::new(model, LabelSet::Coarse, spec, looped).unwrap(), vs)
    }

    fn stream(seed: u64, looped: bool) -> (MotionStream, tch::nn::VarStore) {
        stream_with(seed, looped, None)
    }

    #[test]
    fn a_seed_names_the_same_motion() {
        let (mut a, va) = stream(3, false);
        let ((mut b, _vb), (mut c, _vc)) = (stream_with(3, false, Some(&va)), stream_with(4, false, Some(&va)));
        let (fa, fb, fc) = (a.next_frame().unwrap(), b.next_frame().unwrap(), c.next_frame().unwrap());
        assert_eq!(fa.positions, fb.positions);
        assert_ne!(fa.positions, fc.positions);
        assert_eq!(fa.started.as_ref().map(|s| s.id), Some(0));
    }

    #[test]
    fn clips_end_or_loop_into_new_clips() {
        let (mut once, _v) = stream(1, false);
        assert_eq!((0..8).filter_map(|_| once.next_frame()).count(), 5);
        let (mut looping, _w) = stream(1, true);
        let frames: Vec<Frame> = (0..11).map(|_| looping.next_frame().unwrap()).collect();
        let starts: Vec<(usize, u64)> = frames.iter().enumerate().filter_map(|(i, f)| f.started.as_ref().map(|s| (i, s.spec.seed))).collect();
        assert_eq!(starts, [(0, 1), (5, 2), (10, 3)]);
        assert_eq!(frames[7].index, 2);
    }

    #[test]
    fn switches_keep_the_clip_going_and_unknown_actions_change_nothing() {
        let (mut s, _v) = stream(1, false);
        s.next_frame();
        let refusal = s.change(Change::Switch { action: "fly".into(), length: None }).unwrap_err();
        assert!(refusal.contains("unknown action 'fly'") && refusal.contains("walk, run"), "{refusal}");
        assert_eq!(s.next_frame().unwrap().index, 1);
        let clip = s.change(Change::Switch { action: "sit".into(), length: Some(3) }).unwrap().clone();
        assert!(clip.is_transition && clip.id == 1 && clip.action_index == 6);
        let f = s.next_frame().unwrap();
        assert_eq!((f.clip_id, f.index, f.started.map(|c| c.spec.seed)), (1, 0, Some(1)));
        assert!(s.change(Change::Restart { action: "walk".into(), seed: None, length: None, bone_scale: Some(0.0) }).is_err());
    }
}
