use a2v_motion_generator::data::{labels::LabelSet, synthetic};
use a2v_motion_generator::model::{Action2Motion, ModelConfig, Variant};
use a2v_motion_generator::train::{batch_loss, MotionSet, TrainOptions};
use tch::nn::{self, OptimizerConfig};
fn main() {
    tch::set_num_threads(1);
    let args: Vec<String> = std::env::args().collect();
    let variant = Variant::parse(&args[1]).unwrap();
    let lr: f64 = args[2].parse().unwrap();
    let tf: f64 = args[3].parse().unwrap();
    let clips = synthetic::generate(synthetic::DEFAULT_SEED);
    let data = MotionSet::new(&clips, LabelSet::Coarse, 60);
    let mut rng = synthetic::Rng::new(3);
    let vs = nn::VarStore::new(tch::Device::Cpu);
    let model = Action2Motion::new(&vs.root(), ModelConfig::paper(variant, 12));
    let mut opt = nn::Adam { wd: 1e-5, ..Default::default() }.build(&vs, lr).unwrap();
    let o = TrainOptions { teacher_forcing: tf, ..TrainOptions::paper(variant, 300, 32) };
    let t = std::time::Instant::now();
    for it in 0..300 {
        let (p, l, y) = data.batch(&mut rng, 32);
        let loss = batch_loss(&model, &p, &l, &y, &o, 0.001);
        opt.backward_step(&loss.total);
        if it % 25 == 0 { println!("{it} rec {:.4} kl {:.3} align {:.4} {:.0}s", loss.reconstruction, loss.kl, loss.align, t.elapsed().as_secs_f64()); }
    }
}
