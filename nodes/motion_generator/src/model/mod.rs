//! action2motion (the paper's Step One) in tch: a conditional temporal VAE whose posterior and
//! learned prior are one-layer GRUs and whose generator is a two-layer GRU (hidden 128, z of 30),
//! with the four pose decoders of the paper — plain (joints), w/ Lie, GLMI-M and GLMI-R — and the
//! CondGRU baseline. Input per step: pose ⊕ one-hot action ⊕ time counter t/T.

mod decoder;

use tch::nn::{self, Module, RNN};
use tch::{Kind, Tensor};

pub use decoder::{Decoded, PoseDecoder};

/// Which model: a VAE with one of the four pose decoders, or the CondGRU baseline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    Plain,
    Lie,
    GlmiM,
    GlmiR,
    CondGru,
}

impl Variant {
    pub const ALL: [Variant; 5] = [Variant::Plain, Variant::Lie, Variant::GlmiM, Variant::GlmiR, Variant::CondGru];

    pub fn name(self) -> &'static str {
        match self {
            Variant::Plain => "plain",
            Variant::Lie => "lie",
            Variant::GlmiM => "glmi_m",
            Variant::GlmiR => "glmi_r",
            Variant::CondGru => "cond_gru",
        }
    }

    pub fn parse(name: &str) -> Result<Self, String> {
        Self::ALL.into_iter().find(|v| v.name() == name).ok_or_else(|| {
            format!("unknown variant '{name}'; valid: {}", Self::ALL.map(|v| v.name()).join(", "))
        })
    }

    pub fn is_vae(self) -> bool {
        self != Variant::CondGru
    }
}

#[derive(Clone, Debug)]
pub struct ModelConfig {
    pub variant: Variant,
    pub joints: usize,
    pub classes: usize,
    pub hidden: i64,
    pub z: i64,
    /// GLMI's hidden vector h_o passed from the generator to the velocity network.
    pub h_o: i64,
    /// T of the time counter t/T.
    pub motion_length: usize,
}

impl ModelConfig {
    /// The paper's sizes for a HumanAct12-shaped skeleton.
    pub fn paper(variant: Variant, classes: usize) -> Self {
        ModelConfig { variant, joints: 24, classes, hidden: 128, z: 30, h_o: 20, motion_length: 60 }
    }

    fn pose_dim(&self) -> i64 {
        3 * self.joints as i64
    }
}

/// A diagonal Gaussian over z from a one-layer GRU: the posterior q(z_t | p_t, a, c_t) or the
/// learned prior p(z_t | p_{t-1}, a, c_t).
struct GaussianGru {
    embed: nn::Linear,
    gru: nn::GRU,
    mu: nn::Linear,
    logvar: nn::Linear,
}

impl GaussianGru {
    fn new(vs: nn::Path, input: i64, cfg: &ModelConfig) -> Self {
        GaussianGru {
            embed: nn::linear(&vs / "embed", input, cfg.hidden, Default::default()),
            gru: nn::gru(&vs / "gru", cfg.hidden, cfg.hidden, nn::RNNConfig { num_layers: 1, ..Default::default() }),
            mu: nn::linear(&vs / "mu", cfg.hidden, cfg.z, Default::default()),
            logvar: nn::linear(&vs / "logvar", cfg.hidden, cfg.z, Default::default()),
        }
    }

    fn step(&self, x: &Tensor, state: &nn::GRUState) -> (Tensor, Tensor, nn::GRUState) {
        let state = self.gru.step(&self.embed.forward(x), state);
        let h = top(&state);
        (self.mu.forward(&h), self.logvar.forward(&h), state)
    }
}

/// The last layer's hidden vector of a GRU state.
fn top(state: &nn::GRUState) -> Tensor {
    let s = state.value();
    s.get(s.size()[0] - 1)
}

/// One step's outputs.
pub struct Step {
    pub joints: Tensor,
    /// Root displacement predicted this step (GLMI), for the alignment loss.
    pub velocity: Option<Tensor>,
    pub kl: Option<Tensor>,
}

/// The recurrent state carried between steps.
pub struct State {
    prior: nn::GRUState,
    posterior: nn::GRUState,
    generator: nn::GRUState,
    pub decoder: decoder::DecoderState,
}

pub struct Action2Motion {
    pub cfg: ModelConfig,
    prior: Option<GaussianGru>,
    posterior: Option<GaussianGru>,
    gen_embed: nn::Linear,
    generator: nn::GRU,
    pub decoder: PoseDecoder,
}

impl Action2Motion {
    pub fn new(vs: &nn::Path, cfg: ModelConfig) -> Self {
        let cond = cfg.pose_dim() + cfg.classes as i64 + 1;
        let (prior, posterior) = if cfg.variant.is_vae() {
            (Some(GaussianGru::new(vs / "prior", cond, &cfg)), Some(GaussianGru::new(vs / "posterior", cond, &cfg)))
        } else {
            (None, None)
        };
        let gen_in = cond + cfg.z;
        Action2Motion {
            prior,
            posterior,
            gen_embed: nn::linear(vs / "generator_embed", gen_in, cfg.hidden, Default::default()),
            generator: nn::gru(vs / "generator", cfg.hidden, cfg.hidden, nn::RNNConfig { num_layers: 2, ..Default::default() }),
            decoder: PoseDecoder::new(&(vs / "decoder"), &cfg),
            cfg,
        }
    }

    pub fn initial_state(&self, batch: i64, lengths: &Tensor) -> State {
        let zero = |gru: &nn::GRU| gru.zero_state(batch);
        State {
            prior: self.prior.as_ref().map(|g| zero(&g.gru)).unwrap_or_else(|| zero(&self.generator)),
            posterior: self.posterior.as_ref().map(|g| zero(&g.gru)).unwrap_or_else(|| zero(&self.generator)),
            generator: zero(&self.generator),
            decoder: self.decoder.initial_state(batch, lengths),
        }
    }

    /// One step. `previous` is the pose fed back (real under teacher forcing, else generated),
    /// `current` the real pose when training (the posterior's input), None when sampling from
    /// the prior. `noise` replaces the standard normal ε of the prior's sample z = μ + σ·ε
    /// (latent interpolation kick-starts a motion from a chosen ε).
    pub fn step(&self, t: usize, previous: &Tensor, current: Option<&Tensor>, action: &Tensor, state: &mut State, noise: Option<&Tensor>) -> Step {
        let batch = previous.size()[0];
        let counter = Tensor::full([batch, 1], t as f64 / self.cfg.motion_length as f64, (Kind::Float, previous.device()));
        let prior_in = Tensor::cat(&[previous, action, &counter], 1);
        let (z, kl) = match (&self.prior, &self.posterior) {
            (Some(prior), Some(posterior)) => {
                let (mu_p, logvar_p, s) = prior.step(&prior_in, &state.prior);
                state.prior = s;
                match current {
                    Some(real) => {
                        let (mu_q, logvar_q, s) = posterior.step(&Tensor::cat(&[real, action, &counter], 1), &state.posterior);
                        state.posterior = s;
                        let z = &mu_q + (&logvar_q * 0.5).exp() * mu_q.randn_like();
                        (z, Some(gaussian_kl(&mu_q, &logvar_q, &mu_p, &logvar_p)))
                    }
                    None => {
                        let eps = noise.map(Tensor::shallow_clone).unwrap_or_else(|| mu_p.randn_like());
                        (&mu_p + (&logvar_p * 0.5).exp() * eps, None)
                    }
                }
            }
            // CondGRU: noise the model does not learn to shape.
            _ => (noise.map(Tensor::shallow_clone).unwrap_or_else(|| Tensor::randn([batch, self.cfg.z], (Kind::Float, previous.device()))), None),
        };
        state.generator = self.generator.step(&self.gen_embed.forward(&Tensor::cat(&[&prior_in, &z], 1)), &state.generator);
        let Decoded { joints, velocity } = self.decoder.decode(&top(&state.generator), previous, &mut state.decoder);
        Step { joints, velocity, kl }
    }
}

/// KL(N(mu_q, σ_q²) ‖ N(mu_p, σ_p²)), summed over z, per batch element.
pub fn gaussian_kl(mu_q: &Tensor, logvar_q: &Tensor, mu_p: &Tensor, logvar_p: &Tensor) -> Tensor {
    let kl = logvar_p - logvar_q + (logvar_q.exp() + (mu_q - mu_p).pow_tensor_scalar(2)) / logvar_p.exp() - 1.0;
    kl.sum_dim_intlist(1, false, Kind::Float) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kl_is_zero_for_equal_gaussians_and_positive_otherwise() {
        let mu = Tensor::from_slice(&[0.3f32, -1.0]).reshape([1, 2]);
        let lv = Tensor::from_slice(&[0.1f32, -0.5]).reshape([1, 2]);
        assert!(gaussian_kl(&mu, &lv, &mu, &lv).double_value(&[0]).abs() < 1e-7);
        // KL(N(0,1) ‖ N(1,1)) = 0.5 per dimension.
        let zero = Tensor::zeros([1, 1], (Kind::Float, tch::Device::Cpu));
        let kl = gaussian_kl(&zero, &zero, &zero.ones_like(), &zero);
        assert!((kl.double_value(&[0]) - 0.5).abs() < 1e-6);
    }
}
