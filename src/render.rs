//! `a2v bench render`: the renderer on the bundled avatar posed by a synthetic walk, through
//! the same messages the avatar node publishes, at the views and settings docs/BENCHMARKS.md
//! reports; it also saves the four views of one frame as a PNG.

use std::time::Instant;

use a2v_avatar::deform::{Deformer, Method, DEFAULT_TARGET_WEIGHT};
use a2v_avatar::{gltf, node::BUNDLED, ros as avatar_ros};
use a2v_kinematics::Skeleton;
use a2v_msgs::std_msgs::Header;
use a2v_renderer::camera::{paper_views, Subject};
use a2v_renderer::render::Renderer;
use a2v_renderer::scene::{Lights, Pose, Stage, Surface};
use a2v_renderer::{ros, video};
use anyhow::Result;

/// The bundled avatar through its topology message, and `count` frames of a synthetic walk
/// through mesh messages.
pub fn walking_avatar(count: usize) -> Result<(Surface, Vec<Pose>)> {
    let avatar = gltf::read(BUNDLED)?;
    let skeleton = Skeleton::humanact12();
    let clips = a2v_motion_generator::data::synthetic::generate(a2v_motion_generator::data::synthetic::DEFAULT_SEED);
    let walk = clips.iter().find(|c| c.name.contains("walk")).expect("a synthetic walk").frames.clone();
    // Facing the front camera (+x) at the first frame, as generated motions do.
    let turn = skeleton.facing_turn(&walk[0]);
    let frames: Vec<Vec<_>> = walk.iter().cycle().take(count.max(1)).map(|f| f.iter().map(|p| turn * p).collect()).collect();
    let mut deformer = Deformer::new(&avatar.body, Method::Lbs, DEFAULT_TARGET_WEIGHT)?;
    let header = Header { frame_id: "world".into(), ..Default::default() };
    let topology = avatar_ros::topology(&avatar.body, avatar.texture.as_ref(), 1, header.clone());
    let surface = ros::surface(&topology)?;
    let poses = crate::avatar::rig_poses(&skeleton, &avatar.body, &frames)?
        .iter()
        .map(|rig| ros::pose(&avatar_ros::mesh(&avatar.body, deformer.deform(&avatar.body, rig), 1, header.clone()), 1, &surface))
        .collect::<Result<_>>()?;
    Ok((surface, poses))
}

fn subject(pose: &Pose) -> Subject {
    let (lo, hi) = pose.bounds().expect("a body");
    Subject { centre: [(lo.x + hi.x) as f64 / 2.0, (lo.y + hi.y) as f64 / 2.0], ground: 0.0, height: 1.75, reach: 0.45 }
}

pub fn bench(frames: usize, picture: &std::path::Path) -> Result<String> {
    let (surface, poses) = walking_avatar(frames)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut out = format!(
        "Bundled avatar ({} vertices, {} triangles, 512² texture), {} walk frames, the paper's views:\n\n| views | shadows | threads | ms per frame-set | frame-sets/s |\n|---|---|---|---|---|\n",
        surface.vertex_count,
        surface.triangles.len(),
        poses.len()
    );
    for (size, count, shadows) in [(512, 4, true), (512, 4, false), (512, 1, true), (256, 4, true)] {
        for threads in [1, cores].into_iter().collect::<std::collections::BTreeSet<_>>() {
            let mut renderer = Renderer::new(Lights { shadows, ..Lights::default() }, Stage::default(), 1024, threads);
            let specs = &paper_views(size, 40.0)[..count];
            let mut render = |pose: &Pose| {
                let s = subject(pose);
                let cameras: Vec<_> = specs.iter().map(|c| c.camera(&s)).collect();
                renderer.render(&surface, pose, &cameras, &s)
            };
            render(&poses[0]);
            let clock = Instant::now();
            for pose in &poses {
                std::hint::black_box(render(pose));
            }
            let ms = clock.elapsed().as_secs_f64() * 1e3 / poses.len() as f64;
            out += &format!("| {count} × {size}² | {} | {threads} | {ms:.1} | {:.1} |\n", if shadows { "yes" } else { "no" }, 1e3 / ms);
        }
    }
    let mut renderer = Renderer::new(Lights::default(), Stage::default(), 1024, cores);
    let pose = &poses[poses.len() / 2];
    let s = subject(pose);
    let cameras: Vec<_> = paper_views(512, 40.0).iter().map(|c| c.camera(&s)).collect();
    let mut sheet = video::ContactSheet::new(1, 512);
    sheet.add(&renderer.render(&surface, pose, &cameras, &s));
    if let Some(dir) = picture.parent() {
        std::fs::create_dir_all(dir)?;
    }
    sheet.image().save(picture)?;
    out += &format!("\nThe four views of one frame: {}\n", picture.display());
    Ok(out)
}
