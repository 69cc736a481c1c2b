//! The avatar node: hears the skeleton (robot_description, latched), its joint states and its
//! root on /tf; publishes the deformed body on avatar/mesh (stamped like the joint state that
//! posed it), the latched avatar/topology, and an RViz marker at its own rate.

use std::collections::VecDeque;

use a2v_graph::{qos, Active, Config as _, Node, Publisher, Subscription};
use a2v_msgs::action2video_msgs::{AvatarTopology, DeformedMesh};
use a2v_msgs::builtin_interfaces::Time;
use a2v_msgs::sensor_msgs::JointState;
use a2v_msgs::std_msgs::{self, Header};
use a2v_msgs::tf2_msgs::TFMessage;
use a2v_msgs::visualization_msgs::Marker;
use anyhow::{Context as _, Result};
use futures::{FutureExt as _, StreamExt};
use nalgebra::Isometry3;

use crate::avatar::{Avatar, Stamps};
use crate::body::{assets_dir, Body, Resolution};
use crate::deform::{Deformer, Method, DEFAULT_TARGET_WEIGHT};
use crate::ros;

a2v_graph::node_config! {
    pub struct Config {
        /// bundled (the shipped avatar), template (the untextured MakeHuman body at
        /// `resolution`), a .glb from `a2v avatar build`, or a photo to build one from at
        /// start-up.
        avatar: String = "bundled",
        /// The template's mesh: full (13,380 vertices), notoes, 10pc, 5pc or 3pc.
        resolution: String = "full", choices("full", "notoes", "10pc", "5pc", "3pc"),
        /// arap (as rigid as possible towards the skinned body) or lbs (linear blend skinning).
        deformation: String = "arap", choices("arap", "lbs"),
        /// ARAP local/global iterations per frame, from the last frame's correction.
        arap_iterations: usize = 1, range(1, 100),
        /// ARAP's pull towards the skinned body, relative to its rigidity.
        target_weight: f64 = DEFAULT_TARGET_WEIGHT, range(1e-6, 1e6),
        /// The skeleton's tf frame prefix (its generator's frame_prefix), to find its root on
        /// /tf.
        frame_prefix: String = "",
        /// avatar/marker messages per second of the stream at most (0: none); each carries the
        /// whole mesh.
        marker_rate: f64 = 5.0, range(0.0, 1000.0),
    }
}

/// Root transforms heard on /tf, newest last: a joint state takes the one with its stamp.
struct Roots {
    child: String,
    recent: VecDeque<(Time, String, Isometry3<f64>)>,
}

impl Roots {
    fn hear(&mut self, tf: &TFMessage) {
        for t in tf
            .transforms
            .iter()
            .filter(|t| t.child_frame_id == self.child)
        {
            self.recent.push_back((
                t.header.stamp.clone(),
                t.header.frame_id.clone(),
                ros::isometry(&t.transform),
            ));
            if self.recent.len() > RECENT {
                self.recent.pop_front();
            }
        }
    }

    /// (world frame, root pose) at `stamp`, else the newest; the skeleton's own frame at the
    /// origin before any is heard.
    fn at(&self, stamp: &Time) -> (String, Isometry3<f64>) {
        let found = self
            .recent
            .iter()
            .rev()
            .find(|r| r.0 == *stamp)
            .or(self.recent.back());
        found
            .map(|r| (r.1.clone(), r.2))
            .unwrap_or_else(|| (self.child.clone(), Isometry3::identity()))
    }
}

/// The avatar shipped in the binary: built by `a2v avatar build` from the synthetic photo
/// (see assets/README.md for the command).
pub const BUNDLED: &[u8] = include_bytes!("../../../assets/avatar/default.glb");

/// The body and texture the `avatar` parameter names.
fn load(
    avatar: &str,
    resolution: Resolution,
    node: &Node,
) -> Result<(Body, Option<image::RgbImage>)> {
    let from_glb = |bytes: &[u8], what: &str| -> Result<(Body, Option<image::RgbImage>)> {
        let a = crate::formats::gltf::read(bytes)
            .with_context(|| format!("cannot read the avatar {what}"))?;
        Ok((a.body, a.texture))
    };
    match avatar {
        "bundled" => from_glb(BUNDLED, "bundled with a2v"),
        "template" => Ok((Body::load(&assets_dir()?, resolution)?, None)),
        path if path.ends_with(".glb") => from_glb(
            &std::fs::read(path).with_context(|| format!("cannot read {path}"))?,
            path,
        ),
        photo => {
            node.info(format!("building the avatar from the photo {photo}"));
            let template = crate::body::Template::load(&assets_dir()?, Resolution::Full)?;
            let photo = crate::photo::Photo::load(std::path::Path::new(photo), None)?;
            for note in &photo.notes {
                node.info(note.clone());
            }
            let keypoints = photo
                .person
                .as_ref()
                .map(|p| p.keypoints())
                .unwrap_or_default();
            let built = crate::photo::to_avatar::build(
                &template,
                &photo,
                &keypoints,
                None,
                &mut |_, _| {},
            )?;
            node.info(format!(
                "fitted the photo: silhouette IoU {:.3}",
                built.fit.iou
            ));
            Ok((built.avatar.body, built.avatar.texture))
        }
    }
}

/// Loads (or builds) the body and makes the node's topics.
pub async fn configure(mut node: Node) -> Result<Active> {
    let config = Config::read(node.params());
    let resolution = Resolution::parse(&config.resolution)?;
    let method = Method::parse(&config.deformation, config.arap_iterations)?;
    let (body, texture) = load(&config.avatar, resolution, &node)?;
    let deformer = Deformer::new(&body, method, config.target_weight)?;
    let avatar = Avatar::new(body, deformer);
    let colors = ros::colours(&avatar.body, texture.as_ref());
    let inputs = Inputs {
        descriptions: node.subscription("robot_description", qos::latched())?,
        tf: node.subscription("/tf", qos::reliable())?,
        joints: node.subscription("joint_states", qos::reliable())?,
    };
    let posing = Posing {
        out: Outputs {
            mesh: node.publisher("avatar/mesh", qos::reliable())?,
            topology: node.publisher("avatar/topology", qos::latched())?,
            marker: node.publisher("avatar/marker", qos::reliable())?,
        },
        roots: Roots {
            child: format!("{}base_link", config.frame_prefix),
            recent: VecDeque::new(),
        },
        // In stream time (the joint states' stamps), so that a node running behind, or a bag
        // replayed fast, sends no more markers per second of motion than asked.
        marker_period: (config.marker_rate > 0.0).then(|| (1e9 / config.marker_rate) as i64),
        last_marker: None,
        topology_sent: false,
        early: VecDeque::new(),
        stamps: Stamps::default(),
        avatar,
        texture,
        colors,
        method,
    };
    Ok(Box::pin(posing.run(node, inputs)))
}

struct Outputs {
    mesh: Publisher<DeformedMesh>,
    topology: Publisher<AvatarTopology>,
    marker: Publisher<Marker>,
}

struct Inputs {
    descriptions: Subscription<std_msgs::String>,
    tf: Subscription<TFMessage>,
    joints: Subscription<JointState>,
}

/// The node once configured: the body and what it has sent.
struct Posing {
    avatar: Avatar,
    texture: Option<image::RgbImage>,
    colors: Vec<std_msgs::ColorRGBA>,
    method: Method,
    out: Outputs,
    roots: Roots,
    marker_period: Option<i64>,
    last_marker: Option<i64>,
    topology_sent: bool,
    /// Joint states that came before any robot_description, posed once one comes: over a
    /// lossy network the latched URDF (many fragments) can arrive after the first frames.
    early: VecDeque<JointState>,
    stamps: Stamps,
}

const TOPOLOGY_ID: u32 = 1;
/// Root poses kept, and joint states held for a robot_description: 3.2 s at 20 Hz.
const RECENT: usize = 64;

impl Posing {
    async fn run(mut self, node: Node, inputs: Inputs) -> Result<()> {
        let (mut descriptions, mut joints, mut tf) = (
            std::pin::pin!(inputs.descriptions.async_stream()),
            std::pin::pin!(inputs.joints.async_stream()),
            std::pin::pin!(inputs.tf.async_stream()),
        );
        node.info(format!(
            "avatar of {} vertices, deformed by {:?}; waiting for robot_description",
            self.avatar.body.positions.len(),
            self.method
        ));
        let shutdown = node.shutdown().clone();
        loop {
            tokio::select! {
                // Joint states before /tf, which carries every skeleton's transforms and can keep a
                // branch ready all the time; a joint state first takes in the /tf that has arrived,
                // which holds its frame's root (the generator sends /tf first).
                biased;
                _ = shutdown.requested() => break,
                description = descriptions.next() => match description {
                    Some(Ok((d, _))) => match self.avatar.set_description(&d.data) {
                        Ok(name) => {
                            node.info(format!("retargeting from robot '{name}'"));
                            for state in std::mem::take(&mut self.early) {
                                self.pose(&node, &state).await?;
                            }
                        }
                        Err(e) => node.error(format!("cannot drive the avatar from this robot_description: {e:#}")),
                    },
                    Some(Err(e)) => node.warn_throttled(format!("dropped an unreadable robot_description: {e:?}")),
                    None => {}
                },
                state = joints.next() => match state {
                    Some(Ok((state, _))) if !self.avatar.has_skeleton() => {
                        if self.early.len() == RECENT {
                            self.early.pop_front();
                            node.warn_throttled(format!("no robot_description yet: keeping the last {RECENT} joint states only"));
                        }
                        self.early.push_back(state);
                    }
                    Some(Ok((state, _))) => {
                        // Bounded: under a flood of other skeletons' /tf it would never end.
                        for _ in 0..64 {
                            match tf.next().now_or_never() {
                                Some(Some(Ok((message, _)))) => self.roots.hear(&message),
                                _ => break,
                            }
                        }
                        self.pose(&node, &state).await?;
                    }
                    Some(Err(e)) => node.warn_throttled(format!("dropped an unreadable joint state: {e:?}")),
                    None => {}
                },
                message = tf.next() => if let Some(Ok((message, _))) = message { self.roots.hear(&message) },
            }
        }
        Ok(())
    }

    /// Poses the body by `state` and sends its mesh (after the topology, the first time) and,
    /// at the marker rate, its marker.
    async fn pose(&mut self, node: &Node, state: &JointState) -> Result<()> {
        let (world, root) = self.roots.at(&state.header.stamp);
        let header = Header {
            stamp: state.header.stamp.clone(),
            frame_id: world,
        };
        let stamp = state.header.stamp.as_nanos();
        let posed = self
            .stamps
            .check(stamp)
            .and_then(|()| self.avatar.pose(&state.name, &state.position, &root));
        let deformed = match posed {
            Ok(d) => d.to_vec(),
            Err(why) => {
                node.warn_throttled(format!("skipped a joint state: {why}"));
                return Ok(());
            }
        };
        self.stamps.posed(stamp);
        let body = &self.avatar.body;
        if !self.topology_sent {
            let topology = ros::topology(body, self.texture.as_ref(), TOPOLOGY_ID, header.clone());
            self.out
                .topology
                .async_publish(topology)
                .await
                .map_err(failed("avatar/topology"))?;
            self.topology_sent = true;
        }
        let mesh = ros::mesh(body, &deformed, TOPOLOGY_ID, header.clone());
        self.out
            .mesh
            .async_publish(mesh)
            .await
            .map_err(failed("avatar/mesh"))?;
        if let Some(period) = self.marker_period {
            let stamp = header.stamp.as_nanos();
            // A stamp before the last marker's: the stream started over.
            if self
                .last_marker
                .is_none_or(|t| !(0..period).contains(&(stamp - t)))
            {
                self.last_marker = Some(stamp);
                let marker = ros::marker(body, &deformed, &self.colors, header);
                self.out
                    .marker
                    .async_publish(marker)
                    .await
                    .map_err(failed("avatar/marker"))?;
            }
        }
        Ok(())
    }
}

fn failed<E: std::fmt::Debug>(topic: &'static str) -> impl Fn(E) -> anyhow::Error {
    move |e| anyhow::anyhow!("cannot publish {topic}: {e:?}")
}
