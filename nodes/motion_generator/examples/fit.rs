//! Diagnostic: how well a checkpoint fits under teacher forcing, split into the root's error and
//! the root-relative (local) pose's error per joint, next to the error of simply copying the
//! previous frame's local pose. `cargo run --release -p a2v-motion-generator --example fit -- MODEL_DIR`
use a2v_motion_generator::data::{labels::LabelSet, synthetic};
use a2v_motion_generator::train::{self, MotionSet};
use tch::{Kind, Tensor};
fn main() -> anyhow::Result<()> {
    tch::set_num_threads(1);
    let args: Vec<String> = std::env::args().collect();
    let (model, _vs, _opts) = train::load(std::path::Path::new(&args[1]))?;
    let clips = synthetic::generate(synthetic::DEFAULT_SEED);
    let data = MotionSet::new(&clips, LabelSet::Coarse, 60);
    let mut rng = synthetic::Rng::new(3);
    let (poses, lengths, labels) = data.batch(&mut rng, 64);
    let _g = tch::no_grad_guard();
    let action = labels.one_hot(12).to_kind(Kind::Float);
    let mut state = model.initial_state(64, &lengths);
    let mut previous = Tensor::zeros([64, 72], (Kind::Float, tch::Device::Cpu));
    let (mut root_e, mut local_e, mut copy_local) = (0.0, 0.0, 0.0);
    let mut per_joint = Tensor::zeros([24], (Kind::Float, tch::Device::Cpu));
    for t in 0..60 {
        let real = poses.select(1, t);
        let out = model.step(t as usize, &previous, Some(&real), &action, &mut state, None);
        let (p, r) = (out.joints.reshape([64, 24, 3]), real.reshape([64, 24, 3]));
        let (pr, rr) = (p.select(1, 0), r.select(1, 0));
        root_e += (&pr - &rr).pow_tensor_scalar(2).sum_dim_intlist(1, false, Kind::Float).mean(Kind::Float).double_value(&[]);
        let (pl, rl) = (&p - pr.unsqueeze(1), &r - rr.unsqueeze(1));
        per_joint += (&pl - &rl).pow_tensor_scalar(2).sum_dim_intlist(2, false, Kind::Float).mean_dim(0, false, Kind::Float);
        local_e += (&pl - &rl).pow_tensor_scalar(2).sum_dim_intlist(2, false, Kind::Float).mean(Kind::Float).double_value(&[]);
        if t > 0 {
            let q = previous.reshape([64, 24, 3]);
            let ql = &q - q.select(1, 0).unsqueeze(1);
            copy_local += (&ql - &rl).pow_tensor_scalar(2).sum_dim_intlist(2, false, Kind::Float).mean(Kind::Float).double_value(&[]);
        }
        previous = real;
    }
    let pj: Vec<f32> = Vec::try_from(per_joint / 60.0)?;
    println!("{:?}", pj.iter().map(|v| format!("{v:.3}")).collect::<Vec<_>>());
    println!("teacher forced: root {:.4} m², local {:.4} m²/joint; copying the previous local pose: {:.5}", root_e / 60.0, local_e / 60.0, copy_local / 59.0);
    Ok(())
}
