//! The renderer node: hears the avatar's latched topology and its meshes; publishes, per
//! camera, camera/<name>/image_raw (rgb8), camera_info and optionally image_raw/compressed,
//! all stamped with the mesh's stamp, and the cameras' optical frames on /tf. When meshes come
//! faster than it renders, it catches up over a few (`max_lag`) and skips older ones. Asked to,
//! it writes a video per view and a contact sheet when it stops.

use std::collections::VecDeque;
use std::path::PathBuf;

use a2v_graph::{qos, Active, Config as _, Node, Publisher, Subscription};
use a2v_msgs::action2video_msgs::{AvatarTopology, DeformedMesh};
use a2v_msgs::sensor_msgs::{CameraInfo, CompressedImage, Image};
use a2v_msgs::std_msgs::Header;
use a2v_msgs::tf2_msgs::TFMessage;
use anyhow::{bail, Context as _, Result};
use futures::{FutureExt as _, StreamExt};

use crate::camera::{paper_views, read_cameras, Camera, CameraSpec, Subject};
use crate::render::{Frame, Renderer};
use crate::ros::{self, Compression};
use crate::scene::{Lights, Pose, Stage, Surface};
use crate::video::{ffmpeg_runs, into_image, ContactSheet, Video};

a2v_graph::node_config! {
    pub struct Config {
        /// A YAML cameras file (a list of name, width, height, fov_y or fx/fy/cx/cy,
        /// placement); empty: the paper's front, left, back and right views.
        cameras: String = "",
        /// Width and height of the paper's views, in pixels.
        size: usize = 512, range(16, 8192),
        /// Vertical field of view of the paper's views, in degrees.
        fov_y: f64 = 40.0, range(1.0, 179.0),
        /// Shadow maps for the directional and the spot light.
        shadows: bool = true,
        /// Texels across each shadow map.
        shadow_map_size: usize = 1024, range(64, 8192),
        /// Height of the ground plane in the world frame.
        ground_height: f64 = 0.0, range(-1e6, 1e6),
        /// Render threads (0: one per core).
        threads: usize = 0, range(0, 256),
        /// Also publish image_raw/compressed: png, jpeg or jpeg:QUALITY (empty: no).
        compression: String = "",
        /// Prefix of the cameras' optical frame names on /tf.
        frame_prefix: String = "",
        /// Folder for a video per view and contact_sheet.png, finished when the node stops
        /// (empty: none).
        output: String = "",
        /// Video format: mp4 (H.264 through ffmpeg), gif, or auto (mp4 where ffmpeg runs, else
        /// gif).
        video: String = "auto", choices("mp4", "gif", "auto"),
        /// The ffmpeg program for mp4.
        ffmpeg: String = "ffmpeg",
        /// Frame rate of the videos.
        video_fps: f64 = 20.0, range(0.1, 1000.0),
        /// The contact sheet shows every Nth frame.
        sheet_every: usize = 6, range(1, 100_000),
        /// Draw every mesh, in order (for a paced graph, which sends no more than it can take);
        /// false: keep up with the stream (max_lag).
        every_mesh: bool = false,
        /// Without every_mesh: how many meshes may wait behind the one being drawn; they are
        /// drawn in turn, so that the renderer catches up after a slow frame, and older ones
        /// are skipped (0: only the newest is drawn).
        max_lag: usize = 2, range(0, 1000),
    }
}

struct View {
    spec: CameraSpec,
    image: Publisher<Image>,
    info: Publisher<CameraInfo>,
    compressed: Option<Publisher<CompressedImage>>,
    video: Option<Video>,
}

/// The latched body, and its size (from its first mesh) that the cameras frame.
struct Body {
    topology_id: u32,
    surface: Surface,
    size: Option<(f64, f64)>,
}

/// Reads the cameras, opens the videos and makes the node's topics.
pub async fn configure(mut node: Node) -> Result<Active> {
    let config = Config::read(node.params());
    let specs = match config.cameras.as_str() {
        "" => paper_views(config.size, config.fov_y),
        path => read_cameras(std::path::Path::new(path))?,
    };
    let compression = Compression::parse(&config.compression)?;
    let output = Some(&config.output)
        .filter(|o| !o.is_empty())
        .map(PathBuf::from);
    if let Some(dir) = &output {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let threads = match config.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    let stage = Stage {
        ground_height: config.ground_height,
        ..Stage::default()
    };
    let lights = Lights {
        shadows: config.shadows,
        ..Lights::default()
    };
    let renderer = Renderer::new(lights, stage, config.shadow_map_size, threads);
    let program = config.ffmpeg.as_str();
    let ffmpeg = match config.video.as_str() {
        "mp4" | "auto" if output.is_some() && ffmpeg_runs(program) => Some(program.to_owned()),
        "mp4" if output.is_some() => bail!(
            "video mp4: {program:?} does not run (install ffmpeg, or set the ffmpeg parameter)"
        ),
        _ => None,
    };
    let mut views = Vec::new();
    for spec in specs {
        let base = format!("camera/{}", spec.name);
        let video = match &output {
            Some(dir) => Some(Video::create(
                &dir.join(&spec.name),
                config.video_fps,
                ffmpeg.as_deref(),
            )?),
            None => None,
        };
        views.push(View {
            image: node.publisher(&format!("{base}/image_raw"), qos::reliable())?,
            info: node.publisher(&format!("{base}/camera_info"), qos::reliable())?,
            compressed: compression
                .map(|_| node.publisher(&format!("{base}/image_raw/compressed"), qos::reliable()))
                .transpose()?,
            video,
            spec,
        });
    }
    let drawing = Drawing {
        sheet: output
            .as_ref()
            .map(|_| ContactSheet::new(config.sheet_every, 160)),
        tf: node.publisher("/tf", qos::reliable())?,
        renderer,
        views,
        compression,
        output,
        body: None,
        rendered: 0,
        config,
    };
    let inputs = Inputs {
        topologies: node.subscription("avatar/topology", qos::latched())?,
        meshes: node.subscription("avatar/mesh", qos::reliable())?,
    };
    node.info(format!(
        "{} cameras ({}), {threads} threads; waiting for avatar/topology",
        drawing.views.len(),
        drawing
            .views
            .iter()
            .map(|v| v.spec.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(Box::pin(drawing.run(node, inputs)))
}

struct Inputs {
    topologies: Subscription<AvatarTopology>,
    meshes: Subscription<DeformedMesh>,
}

/// The node once configured: the views and what it has drawn.
struct Drawing {
    config: Config,
    renderer: Renderer,
    views: Vec<View>,
    tf: Publisher<TFMessage>,
    compression: Option<Compression>,
    output: Option<PathBuf>,
    sheet: Option<ContactSheet>,
    body: Option<Body>,
    rendered: usize,
}

impl Drawing {
    async fn run(mut self, node: Node, inputs: Inputs) -> Result<()> {
        let (mut topologies, mut meshes) = (
            std::pin::pin!(inputs.topologies.async_stream()),
            std::pin::pin!(inputs.meshes.async_stream()),
        );
        let mut queued: VecDeque<(DeformedMesh, Pose)> = VecDeque::new();
        // Meshes and the topology are separate topics, in no order to each other: meshes that
        // come before the first topology wait for it.
        let mut early: VecDeque<DeformedMesh> = VecDeque::new();
        let mut late = 0usize;
        let shutdown = node.shutdown().clone();
        loop {
            let idle = queued.is_empty();
            tokio::select! {
                biased;
                _ = shutdown.requested() => break,
                topology = topologies.next() => {
                    match topology {
                        // Poses of the last body do not fit a new one.
                        Some(Ok((t, _))) if self.take_topology(&node, &t) => {
                            late += queued.len();
                            queued.clear();
                            for mesh in early.drain(..) {
                                enqueue(&node, self.body.as_ref(), mesh, &mut queued);
                            }
                        }
                        Some(Ok(_)) => {}
                        Some(Err(e)) => node.warn_throttled(format!("dropped an unreadable topology: {e:?}")),
                        None => {}
                    }
                    continue;
                }
                mesh = meshes.next(), if idle => match mesh {
                    Some(Ok((mesh, _))) if self.body.is_none() => {
                        if early.len() == EARLY_MESHES {
                            early.pop_front();
                            late += 1;
                        }
                        early.push_back(mesh);
                        continue;
                    }
                    Some(Ok((mesh, _))) => enqueue(&node, self.body.as_ref(), mesh, &mut queued),
                    Some(Err(e)) => node.warn_throttled(format!("dropped an unreadable mesh: {e:?}")),
                    None => {}
                },
                _ = std::future::ready(()), if !idle => {}
            }
            // Meshes that queued while the last frame rendered are late: up to max_lag of them
            // are drawn in turn, so that a slow frame (the first) costs latency, not frames;
            // older ones are skipped (unless every mesh is to be drawn).
            if !self.config.every_mesh {
                while let Some(Some(Ok((next, _)))) = meshes.next().now_or_never() {
                    enqueue(&node, self.body.as_ref(), next, &mut queued);
                }
                while queued.len() > self.config.max_lag + 1 {
                    queued.pop_front();
                    late += 1;
                }
            }
            if let Some((mesh, pose)) = queued.pop_front() {
                self.draw(&mesh, &pose).await?;
            }
        }
        // Those the subscription's history dropped before they were read were late too.
        let late = late + inputs.meshes.dropped() as usize;
        let rendered = self.rendered;
        self.finish(&node)?;
        node.info(format!("rendered {rendered} frames; {late} meshes arrived while a frame was rendering and were not drawn"));
        Ok(())
    }

    /// Takes a new body; false if the topology cannot be drawn.
    fn take_topology(&mut self, node: &Node, t: &AvatarTopology) -> bool {
        match ros::surface(t) {
            Ok(surface) => {
                node.info(format!(
                    "topology {}: {} vertices, {} triangles, {}",
                    t.topology_id,
                    surface.vertex_count,
                    surface.triangles.len(),
                    if surface.texture.is_some() {
                        "textured"
                    } else {
                        "vertex colours"
                    }
                ));
                self.body = Some(Body {
                    topology_id: t.topology_id,
                    surface,
                    size: None,
                });
                true
            }
            Err(e) => {
                node.error(format!("skipped a topology: {e:#}"));
                false
            }
        }
    }

    /// Renders the body in `pose` from every camera and publishes the views, stamped as
    /// `mesh`, and the cameras' frames on /tf.
    async fn draw(&mut self, mesh: &DeformedMesh, pose: &Pose) -> Result<()> {
        let Some(b) = self.body.as_mut() else {
            return Ok(());
        };
        let (renderer, stamp) = (&mut self.renderer, &mesh.header.stamp);
        let subject = Subject::follow(pose, renderer.stage.ground_height, &mut b.size);
        let cameras: Vec<_> = self.views.iter().map(|v| v.spec.camera(&subject)).collect();
        let frames: Vec<Frame> =
            tokio::task::block_in_place(|| renderer.render(&b.surface, pose, &cameras, &subject));
        if let Some(sheet) = self.sheet.as_mut() {
            sheet.add(&frames);
        }
        let mut transforms = Vec::new();
        // Each frame's pixels are copied into its message and then moved to its video.
        for ((view, camera), frame) in self.views.iter_mut().zip(&cameras).zip(frames) {
            let header = Header {
                stamp: stamp.clone(),
                frame_id: ros::optical_frame(&self.config.frame_prefix, camera),
            };
            view.publish(&frame, camera, &header, self.compression)
                .await?;
            if let Some(video) = &mut view.video {
                video.push(into_image(frame))?;
            }
            let parent = Header {
                stamp: stamp.clone(),
                frame_id: mesh.header.frame_id.clone(),
            };
            transforms.push(ros::camera_transform(camera, parent, header.frame_id));
        }
        self.tf
            .async_publish(TFMessage { transforms })
            .await
            .map_err(|e| anyhow::anyhow!("cannot publish /tf: {e:?}"))?;
        self.rendered += 1;
        Ok(())
    }

    /// Finishes the videos and writes the contact sheet.
    fn finish(self, node: &Node) -> Result<()> {
        let Some(dir) = &self.output else {
            return Ok(());
        };
        for video in self.views.into_iter().filter_map(|v| v.video) {
            let path = video.path().to_owned();
            let count = video.finish()?;
            node.info(format!("wrote {} ({count} frames)", path.display()));
        }
        if let Some(sheet) = self.sheet.filter(|s| !s.is_empty()) {
            let path = dir.join("contact_sheet.png");
            sheet
                .image()
                .save(&path)
                .with_context(|| format!("cannot write {}", path.display()))?;
            node.info(format!("wrote {}", path.display()));
        }
        Ok(())
    }
}

impl View {
    async fn publish(
        &self,
        frame: &Frame,
        camera: &Camera,
        header: &Header,
        compression: Option<Compression>,
    ) -> Result<()> {
        self.image
            .async_publish(ros::image(frame, header.clone()))
            .await
            .map_err(|e| anyhow::anyhow!("cannot publish an image: {e:?}"))?;
        self.info
            .async_publish(ros::camera_info(camera, header.clone()))
            .await
            .map_err(|e| anyhow::anyhow!("cannot publish camera_info: {e:?}"))?;
        if let (Some(out), Some(format)) = (&self.compressed, compression) {
            let message =
                tokio::task::block_in_place(|| ros::compressed(frame, header.clone(), format))?;
            out.async_publish(message)
                .await
                .map_err(|e| anyhow::anyhow!("cannot publish a compressed image: {e:?}"))?;
        }
        Ok(())
    }
}

/// How many meshes that came before any topology wait for it (the newest are kept).
const EARLY_MESHES: usize = 32;

/// Queues a mesh with its pose when it fits the body; says why not when it does not.
fn enqueue(
    node: &Node,
    body: Option<&Body>,
    mesh: DeformedMesh,
    queued: &mut VecDeque<(DeformedMesh, Pose)>,
) {
    let Some(b) = body else {
        return node.warn_throttled("a mesh before any topology; skipped");
    };
    match ros::pose(&mesh, b.topology_id, &b.surface) {
        Ok(pose) => queued.push_back((mesh, pose)),
        Err(e) => node.warn_throttled(format!("skipped a mesh: {e:#}")),
    }
}
