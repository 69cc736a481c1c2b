//! Diagnostic: a checkpoint's reconstruction of one synthetic clip through the posterior (teacher
//! forcing), next to its sample from the prior, as stick-figure strips.
//! `cargo run --release -p a2v-motion-generator --example reconstruct -- MODEL_DIR OUT_DIR [FINE] [SAMPLE]`
use a2v_motion_generator::data::synthetic;
use a2v_motion_generator::{render, sample, train};
use tch::{Kind, Tensor};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (model_dir, out) = (std::path::PathBuf::from(&args[1]), std::path::PathBuf::from(&args[2]));
    let fine: usize = args.get(3).map(|a| a.parse().unwrap()).unwrap_or(7);
    let which: usize = args.get(4).map(|a| a.parse().unwrap()).unwrap_or(0);
    std::fs::create_dir_all(&out)?;
    let (model, _vs, opts) = train::load(&model_dir)?;
    let clip = synthetic::one(synthetic::DEFAULT_SEED, fine, which);
    let skeleton = a2v_kinematics::Skeleton::humanact12();
    let t = clip.frames.len().min(60);
    let bones: Vec<f32> = skeleton.bone_lengths(&clip.frames[0]).iter().map(|&l| l as f32).collect();
    let lengths = Tensor::from_slice(&bones).reshape([1, 24]);
    let label = if opts.label_set() == a2v_motion_generator::data::labels::LabelSet::Fine { clip.fine } else { clip.coarse };
    let action = Tensor::from_slice(&[label as i64]).one_hot(model.cfg.classes as i64).to_kind(Kind::Float);
    let _guard = tch::no_grad_guard();
    let mut state = model.initial_state(1, &lengths);
    let mut previous = Tensor::zeros([1, 72], (Kind::Float, tch::Device::Cpu));
    let mut frames = Vec::new();
    for (k, f) in clip.frames[..t].iter().enumerate() {
        let real = Tensor::from_slice(&f.iter().flat_map(|p| [p.x as f32, p.y as f32, p.z as f32]).collect::<Vec<_>>()).reshape([1, 72]);
        let step = model.step(k, &previous, Some(&real), &action, &mut state, None);
        let v: Vec<f32> = Vec::try_from(step.joints.flatten(0, -1))?;
        frames.push(v.chunks(3).map(|p| nalgebra::Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64)).collect::<Vec<_>>());
        previous = real;
    }
    render::write_strip(&out.join("real.png"), &skeleton, &clip.frames[..t], 6)?;
    render::write_strip(&out.join("reconstructed.png"), &skeleton, &frames, 6)?;
    let sampled = sample::generate(&model, &sample::Request::action(label, t, bones.iter().map(|&b| b as f64).collect()), 1);
    render::write_strip(&out.join("sampled.png"), &skeleton, &sampled[0], 6)?;
    Ok(())
}
