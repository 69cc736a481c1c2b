//! The model and its training loop on small data: every variant runs, the Lie decoders keep the
//! body's bone lengths (plain does not have to), training fits a batch it sees repeatedly,
//! checkpoints load as tch reads them, and the evaluation's classifier learns the actions.

use a2v_kinematics::Skeleton;
use a2v_motion_generator::data::{labels::LabelSet, synthetic};
use a2v_motion_generator::model::{Action2Motion, ModelConfig, Variant};
use a2v_motion_generator::sample::{self, Request};
use a2v_motion_generator::classifier::{self, Classifier};
use a2v_motion_generator::train::{self, batch_loss, MotionSet, TrainOptions};
use tch::nn::{self, OptimizerConfig};

fn small_set() -> MotionSet {
    // Two clips of each of three actions, short windows.
    let clips: Vec<_> = [(7, 0), (7, 1), (21, 0), (21, 1), (16, 0), (16, 1)].iter().map(|&(f, s)| synthetic::one(synthetic::DEFAULT_SEED, f, s)).collect();
    MotionSet::new(&clips, LabelSet::Coarse, 12)
}

#[test]
fn training_windows_start_at_the_origin_facing_forward() {
    let data = small_set();
    let (poses, _, _) = data.batch(&mut synthetic::Rng::new(1), 20);
    let first: Vec<f32> = Vec::try_from(poses.select(1, 0).flatten(0, -1)).unwrap();
    for pose in first.chunks(72) {
        assert!(pose[..3].iter().all(|v| v.abs() < 1e-5), "root at the origin");
        // Hips' left-right axis (left_hip − right_hip) along +X.
        let (x, z) = (pose[3] - pose[6], pose[5] - pose[8]);
        assert!(x > 0.0 && z.abs() < 1e-4 * x.abs().max(1.0), "lateral axis ({x}, {z})");
    }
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

#[test]
fn checkpoints_load_as_tch_reads_them() {
    tch::set_num_threads(1);
    let dir = std::env::temp_dir().join(format!("a2v-ckpt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let clips: Vec<_> = (0..4).map(|s| synthetic::one(synthetic::DEFAULT_SEED, 7, s)).collect();
    let opts = TrainOptions { checkpoint_every: 2, ..TrainOptions::paper(Variant::Lie, 2, 2) };
    train::train(&clips, opts, &dir, false, || false).unwrap();
    let (_model, ours, options) = train::load(&dir).unwrap();
    assert_eq!(options.variant, "lie");
    // tch's own safetensors reader on a model of the same shape.
    let mut reference = nn::VarStore::new(tch::Device::Cpu);
    let _m = Action2Motion::new(&reference.root(), ModelConfig::paper(Variant::Lie, 12));
    reference.load(dir.join("model.safetensors")).unwrap();
    let ours = ours.variables();
    for (name, tensor) in reference.variables() {
        assert!(ours[&name].equal(&tensor), "{name} differs");
    }
    // A second run into the same folder is refused rather than overwriting it.
    let again = train::train(&clips, TrainOptions::paper(Variant::Lie, 2, 2), &dir, false, || false);
    assert!(again.unwrap_err().to_string().contains("--resume"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_classifier_learns_to_tell_actions_apart() {
    tch::set_num_threads(1);
    tch::manual_seed(6);
    let data = small_set();
    let vs = nn::VarStore::new(tch::Device::Cpu);
    let net = Classifier::new(&vs.root(), 12);
    let mut opt = nn::Adam::default().build(&vs, 3e-3).unwrap();
    let mut rng = synthetic::Rng::new(2);
    // The initial weights come from libtorch's global generator, which the file's other tests
    // draw from at the same time: 40 steps left one start in twelve at 0.90, 80 none under 0.96.
    for _ in 0..80 {
        let (poses, _, labels) = data.batch(&mut rng, 24);
        let (_, logits) = net.forward(&poses);
        opt.backward_step(&logits.cross_entropy_for_logits(&labels));
    }
    let accuracy = classifier::accuracy(&net, &data, &mut rng, 60);
    assert!(accuracy > 0.9, "three actions, accuracy {accuracy}");
}
