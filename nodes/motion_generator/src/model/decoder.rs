//! The pose decoding modules (the paper's Fig. pose_decoding): from the generator's hidden vector
//! to the 3D joints of one frame.
//!
//! - plain: joint coordinates directly;
//! - w/ Lie: root position and Lie parameters (tanh → Linear → tanh·π), joints by forward
//!   kinematics with the clip's bone lengths;
//! - GLMI-M / GLMI-R: Lie parameters give the local pose (root at the origin); the root's
//!   displacement is inferred from the previous pose (the one fed back as input: real under
//!   teacher forcing, generated otherwise), the current local pose and h_o, by an MLP (M) or a
//!   GRU (R), and added to the previous pose's root.

use a2v_kinematics::{torch as tfk, Skeleton};
use tch::nn::{self, Module, RNN};
use tch::Tensor;

use super::{ModelConfig, Variant};

pub struct Decoded {
    pub joints: Tensor,
    pub velocity: Option<Tensor>,
}

pub struct DecoderState {
    lengths: Tensor,
    velocity_rnn: Option<nn::GRUState>,
}

pub struct PoseDecoder {
    variant: Variant,
    skeleton: Skeleton,
    joints: i64,
    plain: Option<nn::Linear>,
    root: Option<nn::Linear>,
    lie: Option<nn::Linear>,
    h_o: Option<nn::Linear>,
    velocity_mlp: Option<nn::Sequential>,
    velocity_rnn: Option<(nn::GRU, nn::Linear)>,
}

impl PoseDecoder {
    pub fn new(vs: &nn::Path, cfg: &ModelConfig) -> Self {
        let j = cfg.joints as i64;
        let lin = |name: &str, o: i64| nn::linear(vs / name, cfg.hidden, o, Default::default());
        let glmi = matches!(cfg.variant, Variant::GlmiM | Variant::GlmiR);
        let uses_lie = matches!(cfg.variant, Variant::Lie) || glmi;
        let velocity_in = 2 * 3 * j + cfg.h_o;
        PoseDecoder {
            variant: cfg.variant,
            skeleton: Skeleton::humanact12(),
            joints: j,
            plain: (!uses_lie).then(|| lin("joints", 3 * j)),
            root: (cfg.variant == Variant::Lie).then(|| lin("root", 3)),
            lie: uses_lie.then(|| lin("lie", 3 * (j - 1))),
            h_o: glmi.then(|| lin("h_o", cfg.h_o)),
            velocity_mlp: (cfg.variant == Variant::GlmiM).then(|| {
                nn::seq()
                    .add(nn::linear(vs / "velocity_1", velocity_in, cfg.hidden, Default::default()))
                    .add_fn(|x| x.leaky_relu())
                    .add(nn::linear(vs / "velocity_2", cfg.hidden, 3, Default::default()))
            }),
            velocity_rnn: (cfg.variant == Variant::GlmiR).then(|| {
                (nn::gru(vs / "velocity_gru", velocity_in, 64, Default::default()), nn::linear(vs / "velocity_out", 64, 3, Default::default()))
            }),
        }
    }

    /// `lengths`: bone lengths `[B, J]` the Lie decoders place the bones with.
    pub fn initial_state(&self, batch: i64, lengths: &Tensor) -> DecoderState {
        DecoderState { lengths: lengths.shallow_clone(), velocity_rnn: self.velocity_rnn.as_ref().map(|(g, _)| g.zero_state(batch)) }
    }

    fn lie_params(&self, h: &Tensor) -> Tensor {
        let raw = self.lie.as_ref().unwrap().forward(&h.tanh()).tanh() * std::f64::consts::PI;
        let batch = h.size()[0];
        // The root's entry is unused by forward kinematics: zero.
        Tensor::cat(&[Tensor::zeros([batch, 1, 3], (raw.kind(), raw.device())), raw.reshape([batch, self.joints - 1, 3])], 1)
    }

    /// `previous`: the pose `[B, 72]` fed back as this step's input.
    pub fn decode(&self, h: &Tensor, previous: &Tensor, state: &mut DecoderState) -> Decoded {
        let batch = h.size()[0];
        match self.variant {
            Variant::Plain | Variant::CondGru => Decoded { joints: self.plain.as_ref().unwrap().forward(h), velocity: None },
            Variant::Lie => {
                let root = self.root.as_ref().unwrap().forward(h);
                let joints = tfk::forward(&self.skeleton, &self.lie_params(h), &state.lengths, &root);
                Decoded { joints: joints.reshape([batch, -1]), velocity: None }
            }
            Variant::GlmiM | Variant::GlmiR => {
                let zero_root = Tensor::zeros([batch, 3], (h.kind(), h.device()));
                let local = tfk::forward(&self.skeleton, &self.lie_params(h), &state.lengths, &zero_root);
                let h_o = self.h_o.as_ref().unwrap().forward(h);
                let previous = previous.reshape([batch, self.joints, 3]);
                let previous_root = previous.select(1, 0);
                let previous_local = &previous - previous_root.unsqueeze(1);
                let input = Tensor::cat(&[local.reshape([batch, -1]), previous_local.reshape([batch, -1]), h_o], 1);
                let velocity = match (&self.velocity_mlp, &self.velocity_rnn) {
                    (Some(mlp), _) => mlp.forward(&input),
                    (_, Some((gru, out))) => {
                        let s = gru.step(&input, state.velocity_rnn.as_ref().unwrap());
                        let v = out.forward(&super::top(&s));
                        state.velocity_rnn = Some(s);
                        v
                    }
                    _ => unreachable!(),
                };
                let joints = local + (previous_root + &velocity).unsqueeze(1);
                Decoded { joints: joints.reshape([batch, -1]), velocity: Some(velocity) }
            }
        }
    }
}
