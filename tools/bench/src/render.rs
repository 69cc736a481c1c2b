//! `a2v-bench render`: the renderer on the bundled avatar posed by a synthetic walk, through
//! the same messages the avatar node publishes, at the views and settings docs/BENCHMARKS.md
//! reports; it also saves the four views of one frame as a PNG.

use std::time::Instant;

use a2v_avatar::deform::{Deformer, Method, DEFAULT_TARGET_WEIGHT};
use a2v_avatar::{formats::gltf, node::BUNDLED, ros as avatar_ros};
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
    let walk = crate::synthetic_walk();
    // Facing the front camera (+x) at the first frame, as generated motions do.
    let turn = skeleton.facing_turn(&walk[0]);
    let frames: Vec<Vec<_>> = walk
        .iter()
        .cycle()
        .take(count.max(1))
        .map(|f| f.iter().map(|p| turn * p).collect())
        .collect();
    let mut deformer = Deformer::new(&avatar.body, Method::Lbs, DEFAULT_TARGET_WEIGHT)?;
    let header = Header {
        frame_id: "world".into(),
        ..Default::default()
    };
    let topology = avatar_ros::topology(&avatar.body, avatar.texture.as_ref(), 1, header.clone());
    let surface = ros::surface(&topology)?;
    let poses = crate::rig_poses(&skeleton, &avatar.body, &frames)?
        .iter()
        .map(|rig| {
            ros::pose(
                &avatar_ros::mesh(
                    &avatar.body,
                    deformer.deform(&avatar.body, rig),
                    1,
                    header.clone(),
                ),
                1,
                &surface,
            )
        })
        .collect::<Result<_>>()?;
    Ok((surface, poses))
}

fn subject(pose: &Pose) -> Subject {
    let (lo, hi) = pose.bounds().expect("a body");
    Subject {
        centre: [(lo.x + hi.x) as f64 / 2.0, (lo.y + hi.y) as f64 / 2.0],
        ground: 0.0,
        height: 1.75,
        reach: 0.45,
    }
}

/// Milliseconds a set of `count` of the paper's views of `size`² takes to render, over `poses`.
pub fn ms_per_set(
    surface: &Surface,
    poses: &[Pose],
    size: usize,
    count: usize,
    shadows: bool,
    threads: usize,
    avx2: bool,
) -> f64 {
    let mut renderer = Renderer::new(
        Lights {
            shadows,
            ..Lights::default()
        },
        Stage::default(),
        1024,
        threads,
    );
    renderer.avx2 = avx2;
    let specs = &paper_views(size, 40.0)[..count];
    let mut render = |pose: &Pose| {
        let s = subject(pose);
        let cameras: Vec<_> = specs.iter().map(|c| c.camera(&s)).collect();
        renderer.render(surface, pose, &cameras, &s)
    };
    render(&poses[0]);
    let clock = Instant::now();
    for pose in poses {
        std::hint::black_box(render(pose));
    }
    clock.elapsed().as_secs_f64() * 1e3 / poses.len() as f64
}

pub fn bench(frames: usize, picture: &std::path::Path, pyrender: Option<&str>) -> Result<String> {
    let (surface, poses) = walking_avatar(frames)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut out = format!(
        "Bundled avatar ({} vertices, {} triangles, 512² texture), {} walk frames, the paper's views:\n\n| views | shadows | threads | ms per frame-set | frame-sets/s |\n|---|---|---|---|---|\n",
        surface.vertex_count,
        surface.triangles.len(),
        poses.len()
    );
    let time = |size, count, shadows, threads, avx2| {
        ms_per_set(&surface, &poses, size, count, shadows, threads, avx2)
    };
    let row = |label: String, ms: f64| format!("| {label} | {ms:.1} | {:.1} |\n", 1e3 / ms);
    for (size, count, shadows) in [
        (512, 4, true),
        (512, 4, false),
        (512, 1, true),
        (256, 4, true),
    ] {
        for threads in [1, cores]
            .into_iter()
            .collect::<std::collections::BTreeSet<_>>()
        {
            out += &row(
                format!(
                    "{count} × {size}² | {} | {threads}",
                    if shadows { "yes" } else { "no" }
                ),
                time(size, count, shadows, threads, true),
            );
        }
    }
    if a2v_renderer::cpu::has_avx2() {
        out += &row(
            format!("4 × 512² | yes | {cores}, without AVX2"),
            time(512, 4, true, cores, false),
        );
    }
    let mut renderer = Renderer::new(Lights::default(), Stage::default(), 1024, cores);
    let pose = &poses[poses.len() / 2];
    let s = subject(pose);
    let cameras: Vec<_> = paper_views(512, 40.0)
        .iter()
        .map(|c| c.camera(&s))
        .collect();
    let mut sheet = video::ContactSheet::new(1, 512);
    sheet.add(&renderer.render(&surface, pose, &cameras, &s));
    if let Some(dir) = picture.parent() {
        std::fs::create_dir_all(dir)?;
    }
    sheet.image().save(picture)?;
    out += &format!("\nThe four views of one frame: {}\n", picture.display());
    out += &gif_videos(
        &surface,
        &poses,
        &picture.with_file_name("render_front.gif"),
    )?;
    if let Some(python) = pyrender {
        out += &beside_pyrender(
            python,
            &surface,
            pose,
            &picture.with_file_name("render_views_pyrender.png"),
        )?;
    }
    Ok(out)
}

/// The front view's GIF: the whole encoder (palette, changed rectangle, LZW) a frame, and its
/// LZW beside the gif crate's (weezl) on the same stored frames.
fn gif_videos(surface: &Surface, poses: &[Pose], path: &std::path::Path) -> Result<String> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut renderer = Renderer::new(Lights::default(), Stage::default(), 1024, cores);
    let front = &paper_views(512, 40.0)[..1];
    let images: Vec<_> = poses
        .iter()
        .map(|pose| {
            let s = subject(pose);
            let cameras: Vec<_> = front.iter().map(|c| c.camera(&s)).collect();
            video::into_image(renderer.render(surface, pose, &cameras, &s).swap_remove(0))
        })
        .collect();
    let clock = Instant::now();
    let mut gif = video::Gif::create(path, 20.0)?;
    for image in images {
        gif.push(image)?;
    }
    let frames = gif.finish()?;
    let whole = clock.elapsed().as_secs_f64() * 1e3 / frames as f64;
    // The palette indices of each stored frame (its changed rectangle), as read back.
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::Indexed);
    let mut decoder = options.read_info(std::io::BufReader::new(std::fs::File::open(path)?))?;
    let mut stored = Vec::new();
    while let Some(frame) = decoder.read_next_frame()? {
        stored.push(frame.buffer.to_vec());
    }
    let pixels = stored.iter().map(Vec::len).sum::<usize>() as f64 / stored.len() as f64;
    let (mut lzw, mut ours_bytes, mut weezl_bytes) = (video::lzw::Lzw::default(), 0, 0);
    let clock = Instant::now();
    for indices in &stored {
        let mut data = Vec::new();
        lzw.encode(indices, &mut data);
        ours_bytes += data.len();
    }
    let ours = clock.elapsed().as_secs_f64() * 1e3 / stored.len() as f64;
    let clock = Instant::now();
    for indices in &stored {
        let mut frame = gif::Frame {
            buffer: std::borrow::Cow::Borrowed(indices),
            ..Default::default()
        };
        frame.make_lzw_pre_encoded();
        weezl_bytes += frame.buffer.len();
    }
    let weezl = clock.elapsed().as_secs_f64() * 1e3 / stored.len() as f64;
    let kb = |bytes: usize| bytes as f64 / 1e3 / stored.len() as f64;
    Ok(format!(
        "\nThe front view's GIF ({frames} frames of 512², {:.0} kB a frame, on average {:.0}% of the pixels stored): {whole:.2} ms a frame in all.\n\n| LZW of the stored frames | ms a frame | kB a frame |\n|---|---|---|\n| ours (video::lzw) | {ours:.2} | {:.1} |\n| gif crate (weezl) | {weezl:.2} | {:.1} |\n\nThe GIF: {}\n",
        std::fs::metadata(path)?.len() as f64 / 1e3 / frames as f64,
        100.0 * pixels / (512.0 * 512.0),
        kb(ours_bytes),
        kb(weezl_bytes),
        path.display()
    ))
}

/// Ours and pyrender's on the same frame, views and lights, with vertex colours (pyrender's
/// textured path needs its own material set-up), in one run.
fn beside_pyrender(
    python: &str,
    surface: &Surface,
    pose: &Pose,
    picture: &std::path::Path,
) -> Result<String> {
    let repeats = 10;
    let surface = Surface {
        texture: None,
        ..surface.clone()
    };
    let s = subject(pose);
    let cameras: Vec<_> = paper_views(512, 40.0)
        .iter()
        .map(|c| c.camera(&s))
        .collect();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut out = format!("\nBeside pyrender, same run: one walk frame, vertex colours, {cores} threads, mean of {repeats}:\n\n| renderer | views | shadows | ms per frame-set | frame-sets/s |\n|---|---|---|---|---|\n");
    for (views, shadows) in [(1, false), (1, true), (4, false), (4, true)] {
        let mut renderer = Renderer::new(
            Lights {
                shadows,
                ..Lights::default()
            },
            Stage::default(),
            1024,
            cores,
        );
        renderer.render(&surface, pose, &cameras[..views], &s);
        let clock = Instant::now();
        for _ in 0..repeats {
            std::hint::black_box(renderer.render(&surface, pose, &cameras[..views], &s));
        }
        let ms = clock.elapsed().as_secs_f64() * 1e3 / repeats as f64;
        out += &format!(
            "| a2v (Rust), 4× MSAA | {views} × 512² | {} | {ms:.1} | {:.1} |\n",
            if shadows { "yes" } else { "no" },
            1e3 / ms
        );
    }
    let dir = std::env::temp_dir().join(format!("a2v-bench-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let f32s = |v: &mut dyn Iterator<Item = f32>| v.flat_map(f32::to_le_bytes).collect::<Vec<u8>>();
    std::fs::write(
        dir.join("positions.f32"),
        f32s(&mut pose.positions.iter().flat_map(|p| [p.x, p.y, p.z])),
    )?;
    std::fs::write(
        dir.join("normals.f32"),
        f32s(&mut pose.normals.iter().flat_map(|n| [n.x, n.y, n.z])),
    )?;
    std::fs::write(
        dir.join("colours.f32"),
        f32s(&mut surface.colours.iter().flatten().copied()),
    )?;
    std::fs::write(
        dir.join("triangles.u32"),
        surface
            .triangles
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect::<Vec<u8>>(),
    )?;
    let lights = Lights::default();
    let gl_cameras: Vec<serde_json::Value> = cameras
        .iter()
        .map(|c| {
            // OpenGL's camera looks down -z with y up: the optical frame turned about x.
            let pose = c.world_to_camera.inverse().to_homogeneous() * nalgebra::Matrix4::from_diagonal(&nalgebra::Vector4::new(1.0, -1.0, -1.0, 1.0));
            let k = &c.intrinsics;
            serde_json::json!({"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy, "width": k.width, "pose": (0..4).map(|r| (0..4).map(|col| pose[(r, col)]).collect::<Vec<_>>()).collect::<Vec<_>>()})
        })
        .collect();
    let scene = serde_json::json!({
        "cameras": gl_cameras,
        "sun_direction": [lights.sun_direction.x, lights.sun_direction.y, lights.sun_direction.z],
        "spot_position": [s.centre[0], s.centre[1], s.ground + lights.spot_height],
        "spot": {"inner": lights.spot_inner_degrees, "outer": lights.spot_outer_degrees},
    });
    std::fs::write(dir.join("scene.json"), scene.to_string())?;
    let script = crate::repo().join("scripts/bench/pyrender_views.py");
    let cores_text = cores.to_string();
    let run = std::process::Command::new(python)
        .arg(&script)
        .arg(&dir)
        .arg(repeats.to_string())
        .arg(picture)
        .env("LP_NUM_THREADS", &cores_text)
        .output()?;
    anyhow::ensure!(
        run.status.success(),
        "{} failed: {}",
        script.display(),
        String::from_utf8_lossy(&run.stderr)
    );
    // Its table rows; PyOpenGL prints other things on the way out.
    String::from_utf8_lossy(&run.stdout)
        .lines()
        .filter(|l| l.starts_with('|'))
        .for_each(|l| out += &format!("{l}\n"));
    let _ = std::fs::remove_dir_all(&dir);
    out += &format!("\npyrender's shadowed front view: {}\n", picture.display());
    Ok(out)
}
