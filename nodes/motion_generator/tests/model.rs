//! The model and its training loop on small data: every variant runs, the Lie decoders keep the
//! body's bone lengths (plain does not have to), and training fits a batch it sees repeatedly.

use a2v_kinematics::Skeleton;
use a2v_motion_generator::data::{labels::LabelSet, synthetic};
use a2v_motion_generator::model::{Action2Motion, ModelConfig, Variant};
use a2v_motion_generator::sample::{self, Request};
use a2v_motion_generator::train::{batch_loss, MotionSet, TrainOptions};
use tch::nn::{self, OptimizerConfig};

fn small_set() -> MotionSet {
    // Two clips of each of three actions, short windows.
    let clips: Vec<_> = [(7, 0), (7, 1), (21, 0), (21, 1), (16, 0), (16, 1)].iter().map(|&(f, s)| synthetic::one(synthetic::DEFAULT_SEED, f, s)).collect();
    MotionSet::new(&clips, LabelSet::Coarse, 12)
}

#[test]
fn every_variant_generates_motions_of_the_requested_shape() {
    tch::set_num_threads(1);
    tch::manual_seed(1);
    for variant in Variant::ALL {
        let vs = nn::VarStore::new(tch::Device::Cpu);
        let model = Action2Motion::new(&vs.root(), ModelConfig::paper(variant, 12));
        let request = Request::action(1, 15, Skeleton::humanact12().rest_lengths.clone());
        let motions = sample::generate(&model, &request, 3);
        assert_eq!((motions.len(), motions[0].len(), motions[0][0].len()), (3, 15, 24), "{variant:?}");
        assert!(motions.iter().flatten().flatten().all(|p| p.iter().all(|v| v.is_finite())));
    }
}

#[test]
fn lie_decoders_keep_the_bone_lengths_they_are_given() {
    tch::set_num_threads(1);
    tch::manual_seed(2);
    let skeleton = Skeleton::humanact12();
    let bones: Vec<f64> = skeleton.rest_lengths.iter().map(|l| l * 1.3).collect();
    for variant in [Variant::Lie, Variant::GlmiM, Variant::GlmiR] {
        let vs = nn::VarStore::new(tch::Device::Cpu);
        let model = Action2Motion::new(&vs.root(), ModelConfig::paper(variant, 12));
        let motion = &sample::generate(&model, &Request::action(4, 10, bones.clone()), 1)[0];
        for frame in motion {
            for (measured, wanted) in skeleton.bone_lengths(frame).iter().zip(&bones) {
                assert!((measured - wanted).abs() < 1e-4, "{variant:?}: bone {measured} vs {wanted}");
            }
        }
    }
}

#[test]
fn outpainting_keeps_the_given_prefix() {
    tch::set_num_threads(1);
    tch::manual_seed(3);
    let vs = nn::VarStore::new(tch::Device::Cpu);
    let model = Action2Motion::new(&vs.root(), ModelConfig::paper(Variant::GlmiM, 12));
    let clip = &synthetic::one(synthetic::DEFAULT_SEED, 1, 4);
    let prefix: Vec<_> = clip.frames[..5].to_vec();
    let request = Request { prefix: prefix.clone(), ..Request::action(1, 12, Skeleton::humanact12().rest_lengths.clone()) };
    for motion in sample::generate(&model, &request, 2) {
        for (got, given) in motion.iter().zip(&prefix) {
            assert!(got.iter().zip(given).all(|(a, b)| (a - b).norm() < 1e-5));
        }
    }
}

#[test]
fn training_fits_a_repeated_batch() {
    tch::set_num_threads(1);
    tch::manual_seed(4);
    let data = small_set();
    let mut rng = synthetic::Rng::new(9);
    let (poses, lengths, labels) = data.batch(&mut rng, 6);
    let vs = nn::VarStore::new(tch::Device::Cpu);
    let model = Action2Motion::new(&vs.root(), ModelConfig::paper(Variant::GlmiM, 12));
    let opts = TrainOptions { teacher_forcing: 1.0, ..TrainOptions::paper(Variant::GlmiM, 60, 6) };
    let mut opt = nn::Adam::default().build(&vs, 2e-3).unwrap();
    let first = batch_loss(&model, &poses, &lengths, &labels, &opts, 0.001).reconstruction;
    let mut last = first;
    for _ in 0..60 {
        let losses = batch_loss(&model, &poses, &lengths, &labels, &opts, 0.001);
        opt.backward_step(&losses.total);
        last = losses.reconstruction;
    }
    assert!(last < first * 0.5, "reconstruction went from {first} to {last}");
}
