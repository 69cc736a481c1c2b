//! The avatar commands: `a2v avatar pose` poses the body by a motion (generated, or a
//! HumanAct12 .npy) exactly as the avatar node does from the generator's messages, and draws a
//! contact sheet of front and side views.

use std::collections::HashMap;
use std::path::PathBuf;

use a2v_avatar::body::{assets_dir, Body, Resolution};
use a2v_avatar::deform::{Deformer, Method, DEFAULT_TARGET_WEIGHT};
use a2v_avatar::retarget::{check_joint_state, Retarget};
use a2v_avatar::urdf::Urdf;
use a2v_avatar::{preview, ros as avatar_ros};
use a2v_kinematics::{urdf, Skeleton};
use a2v_motion_generator::data::humanact12;
use a2v_motion_generator::ros::{self as motion_ros, Frames};
use a2v_motion_generator::stream::Frame;
use a2v_motion_generator::{sample, train};
use anyhow::Result;
use nalgebra::{Isometry3, Translation3, Vector3};

#[derive(clap::Subcommand)]
pub enum AvatarCommand {
    /// Pose the body by a motion and draw every Nth frame from the front and the side.
    Pose(PoseArgs),
}

#[derive(clap::Args)]
pub struct PoseArgs {
    /// A motion in HumanAct12's .npy layout; without it, one is generated.
    #[arg(long)]
    motion: Option<PathBuf>,
    #[arg(long, default_value = "walk")]
    action: String,
    #[arg(long, default_value_t = 0)]
    seed: i64,
    #[arg(long, default_value_t = 60)]
    length: usize,
    /// Checkpoint folder of `a2v train`; empty uses the shipped GLMI-M.
    #[arg(long, default_value = "")]
    model: String,
    #[arg(long, default_value_t = 10)]
    every: usize,
    #[arg(long, default_value = "full")]
    resolution: String,
    #[arg(long, default_value = "arap")]
    deformation: String,
    #[arg(long, default_value_t = 2)]
    arap_iterations: usize,
    #[arg(long, default_value_t = 320)]
    height: u32,
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(command: AvatarCommand) -> Result<()> {
    match command {
        AvatarCommand::Pose(args) => pose(args),
    }
}

fn pose(args: PoseArgs) -> Result<()> {
    anyhow::ensure!(args.every > 0, "--every must be positive");
    let skeleton = Skeleton::humanact12();
    let (motion, stem) = match &args.motion {
        Some(file) => (humanact12::read_frames(file)?, file.file_stem().unwrap_or_default().to_string_lossy().into_owned()),
        None => {
            let (net, _vs, options) = if args.model.is_empty() { train::load_shipped()? } else { train::load(args.model.as_ref())? };
            let action = options.label_set().index_of(&args.action).map_err(anyhow::Error::msg)?;
            tch::manual_seed(args.seed);
            let motion = sample::generate(&net, &sample::Request::action(action, args.length, skeleton.rest_lengths.clone()), 1).remove(0);
            (motion, format!("{}_{}", args.action, args.seed))
        }
    };
    anyhow::ensure!(!motion.is_empty(), "the motion has no frames");
    // Face the front camera (+x in ROS) at the first frame, as generated motions do.
    let turn = skeleton.facing_turn(&motion[0]);
    let motion: Vec<Vec<Vector3<f64>>> = motion.iter().map(|f| f.iter().map(|p| turn * p).collect()).collect();
    let body = Body::load(&assets_dir()?, Resolution::parse(&args.resolution)?)?;
    let lengths = skeleton.bone_lengths(&motion[0]);
    let urdf = Urdf::parse(&urdf::to_urdf(&skeleton, &lengths))?;
    let retarget = Retarget::new(&body, urdf.clone())?;
    let mut deformer = Deformer::new(&body, Method::parse(&args.deformation, args.arap_iterations)?, DEFAULT_TARGET_WEIGHT)?;
    // The same messages the generator publishes, grounded as it grounds its stream.
    let first = Frame { clip_id: 0, index: 0, positions: motion[0].clone(), started: None };
    let frames = Frames { prefix: String::new(), world: "world".into(), origin: Vector3::new(0.0, 0.0, -motion_ros::lowest_joint_height(&skeleton, &first)) };
    let colors = vec![[avatar_ros::UNTEXTURED.r, avatar_ros::UNTEXTURED.g, avatar_ros::UNTEXTURED.b]; body.positions.len()];
    let mut panels = Vec::new();
    for (index, positions) in motion.iter().enumerate().step_by(args.every) {
        let frame = Frame { clip_id: 0, index, positions: positions.clone(), started: None };
        let (joints, tf) = motion_ros::pose_messages(&skeleton, &frame, &frames, &Default::default());
        let t = &tf.transforms[0].transform.translation;
        let joint_positions: HashMap<&str, f64> = check_joint_state(&urdf, &joints.name, &joints.position).map_err(anyhow::Error::msg)?;
        let posed = deformer.deform(&body, &retarget.pose(&body, &joint_positions, &Isometry3::from_parts(Translation3::new(t.x, t.y, t.z), Default::default())));
        panels.push(preview::views(posed, &body.triangles, &colors, &preview::FRONT_SIDE, args.height));
    }
    let width: u32 = panels.iter().map(|p| p.width()).sum();
    let mut sheet = image::RgbImage::new(width, args.height);
    let mut x = 0;
    for p in &panels {
        image::imageops::replace(&mut sheet, p, x as i64, 0);
        x += p.width();
    }
    let out = args.out.unwrap_or_else(|| PathBuf::from(format!("out/avatar/pose_{stem}.png")));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir)?;
    }
    sheet.save(&out)?;
    println!("{}", out.display());
    Ok(())
}
