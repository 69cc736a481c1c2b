//! The motion-generator node: streams a [`MotionStream`] as /robot_description (latched URDF),
//! joint_states, /tf and /tf_static at the clip's frame rate, announces each clip on clip_info
//! (latched), and takes `action2video_msgs/ActionCommand` on a2v/command.

use std::collections::VecDeque;
use std::time::Duration;

use a2v_graph::{qos, Active, Config as _, Node, Publisher};
use a2v_kinematics::urdf;
use a2v_msgs::action2video_msgs::{ActionCommand, MotionClipInfo};
use a2v_msgs::builtin_interfaces::Time;
use a2v_msgs::sensor_msgs::{CameraInfo, JointState};
use a2v_msgs::std_msgs;
use a2v_msgs::tf2_msgs::TFMessage;
use anyhow::{Context as _, Result};
use futures::StreamExt;
use tokio::time::{interval, MissedTickBehavior};

use crate::ros::{self, Frames};
use crate::shipped::Catalogue;
use crate::stream::{Change, ClipSpec, Frame, MotionStream};

a2v_graph::node_config! {
    pub struct Config {
        /// Action to stream: one of the model's actions (`a2v generate --list` names the
        /// built-in ones; `model/action` picks a model's); a comma-separated list plays them in
        /// turn, each clip blending into the next.
        action: String = "walk",
        /// Random seed of the first clip; looping clips take the next seeds.
        seed: usize = 0,
        /// Frames per clip.
        length: usize = 60, range(1, 100_000),
        /// Start a new clip (next seed) when one ends, from where it ended; false: the node
        /// ends after the last clip.
        looped("loop"): bool = true,
        /// Frames per second (the training data's rate is 20).
        rate: f64 = 20.0, range(0.1, 1000.0),
        /// Multiplies every bone length (body scale).
        bone_scale: f64 = 1.0, range(0.1, 10.0),
        /// Checkpoint folder of `a2v train`; empty uses the GLMI-Ms built into this binary
        /// (motion capture first, then the procedural set).
        model: String = "",
        /// Prefix of every tf frame of the skeleton, as robot_state_publisher's frame_prefix.
        frame_prefix: String = "",
        /// Fixed frame the skeleton's root moves in.
        world_frame: String = "world",
        /// x (m) in world_frame where the motion starts, to stand several skeletons side by side.
        origin_x: f64 = 0.0, range(-1e6, 1e6),
        /// y (m) in world_frame where the motion starts.
        origin_y: f64 = 0.0, range(-1e6, 1e6),
        /// A sensor_msgs/CameraInfo topic stamped per frame downstream (a renderer's
        /// camera_info): each frame waits for the last one's, so that a slower graph loses
        /// none; stamps stay on the rate's grid. Empty: real time.
        pace: String = "",
        /// With pace: frames in flight downstream; 1 waits for each frame's message before
        /// sending the next, 2 sends the next as soon as the one before this one is back (the
        /// next is deformed while this one renders; the renderer must then draw every mesh).
        pace_window: usize = 1, range(1, 16),
        /// Subscribers of joint_states to wait for before the first frame, as `ros2 topic pub
        /// --wait-matching-subscriptions`: the nodes of other hosts, which no launcher here
        /// counts (0: start at once).
        wait_matching_subscriptions: usize = 0, range(0, 1000),
        /// Seconds to stay after the last clip (loop false), so that what is downstream
        /// finishes.
        linger: f64 = 1.0, range(0.0, 3600.0),
    }
}

struct Outputs {
    description: Publisher<std_msgs::String>,
    joints: Publisher<JointState>,
    tf: Publisher<TFMessage>,
    tf_static: Publisher<TFMessage>,
    clip_info: Publisher<MotionClipInfo>,
}

/// Loads the models, checks the actions, and makes the node's topics.
pub async fn configure(mut node: Node) -> Result<Active> {
    let config = Config::read(node.params());
    let catalogue = match config.model.as_str() {
        "" => Catalogue::shipped()?,
        path => Catalogue::folder(std::path::Path::new(path))?,
    };
    let mut plan: VecDeque<String> = config
        .action
        .split(',')
        .map(|a| a.trim().to_owned())
        .filter(|a| !a.is_empty())
        .collect();
    for action in &plan {
        catalogue
            .resolve(action)
            .with_context(|| format!("action list {:?}", config.action))?;
    }
    let first = plan
        .pop_front()
        .context("the action parameter names no action")?;
    let spec = ClipSpec {
        action: first,
        seed: config.seed as u64,
        length: config.length,
        bone_scale: config.bone_scale,
    };
    let stream = MotionStream::new(catalogue, spec, config.looped && plan.is_empty())?;
    let out = Outputs {
        description: node.publisher("robot_description", qos::latched())?,
        joints: node.publisher("joint_states", qos::reliable())?,
        tf: node.publisher("/tf", qos::reliable())?,
        tf_static: node.publisher("/tf_static", qos::latched())?,
        clip_info: node.publisher("clip_info", qos::latched())?,
    };
    let commands = node.subscription::<ActionCommand>("a2v/command", qos::reliable())?;
    let pace = match config.pace.as_str() {
        "" => None,
        topic => Some(Pace::new(&mut node, topic)?),
    };
    let frames = Frames {
        prefix: config.frame_prefix.clone(),
        world: config.world_frame.clone(),
        origin: nalgebra::Vector3::new(config.origin_x, config.origin_y, 0.0),
    };
    let generator = Generator {
        stream,
        plan,
        out,
        pace,
        frames,
        ground: ros::Ground::default(),
        body: None,
        in_flight: VecDeque::new(),
        config,
    };
    Ok(Box::pin(generator.run(node, commands)))
}

/// The node once configured: the stream and what it has sent.
struct Generator {
    config: Config,
    stream: MotionStream,
    /// The actions still to play, in turn.
    plan: VecDeque<String>,
    out: Outputs,
    pace: Option<Pace>,
    frames: Frames,
    ground: ros::Ground,
    /// The bone lengths last sent as robot_description.
    body: Option<Vec<f64>>,
    /// With pace: stamps sent and not yet heard back, oldest first.
    in_flight: VecDeque<Time>,
}

impl Generator {
    async fn run(
        mut self,
        node: Node,
        commands: a2v_graph::Subscription<ActionCommand>,
    ) -> Result<()> {
        let mut commands = std::pin::pin!(commands.async_stream());
        let want = self.config.wait_matching_subscriptions;
        if want > 0 {
            node.info(format!("waiting for {want} subscribers of joint_states"));
            if !node
                .wait_for_subscribers(&self.out.joints, want, Duration::MAX)
                .await
            {
                return Ok(());
            }
        }
        node.info(format!(
            "streaming '{}' at {} Hz; valid actions: {}",
            self.stream.clip().spec.action,
            self.config.rate,
            self.stream.catalogue().action_names().join(", ")
        ));
        let period = Duration::from_secs_f64(1.0 / self.config.rate);
        let mut ticks = interval(period);
        ticks.set_missed_tick_behavior(MissedTickBehavior::Skip);
        let (start, start_stamp) = (tokio::time::Instant::now(), node.now());
        let mut sent = 0i64;
        let shutdown = node.shutdown().clone();
        loop {
            tokio::select! {
                _ = shutdown.requested() => break,
                command = commands.next() => match command {
                    Some(Ok((command, _))) => self.obey(&node, &command),
                    Some(Err(e)) => node.warn_throttled(format!("dropped an unreadable command: {e:?}")),
                    None => {}
                },
                tick = ticks.tick() => {
                    // Stamps sit on the frame grid, so every message of a frame shares one stamp.
                    let n = if self.pace.is_some() {
                        sent
                    } else {
                        ((tick - start).as_secs_f64() / period.as_secs_f64()).round() as i64
                    };
                    sent += 1;
                    let stamp = Time::from_nanos(
                        start_stamp.as_nanos() + (n as f64 * period.as_secs_f64() * 1e9) as i64,
                    );
                    if !self.send_frame(&node, &stamp, period).await? {
                        break;
                    }
                    if self.pace.is_some() {
                        // The next frame right away: the grid's stamps, not the wall clock.
                        ticks.reset_immediately();
                    }
                }
            }
        }
        Ok(())
    }

    fn obey(&mut self, node: &Node, command: &ActionCommand) {
        match to_change(command).and_then(|change| self.stream.change(change).cloned()) {
            Ok(clip) => node.info(format!(
                "{} '{}' (clip {})",
                if clip.is_transition {
                    "switching to"
                } else {
                    "starting"
                },
                clip.spec.action,
                clip.id
            )),
            Err(refusal) => node.error(format!(
                "refused command: {refusal}; still streaming '{}'",
                self.stream.clip().spec.action
            )),
        }
    }

    /// Sends the next frame stamped `stamp` (with pace, once the frame `pace_window` before it
    /// is back); false once the clips have ended and the node is to stop.
    async fn send_frame(&mut self, node: &Node, stamp: &Time, period: Duration) -> Result<bool> {
        if self.stream.clip_finished() {
            if let Some(action) = self.plan.pop_front() {
                if self.plan.is_empty() && self.config.looped {
                    self.stream.set_looped(true);
                }
                let clip = self.stream.change(Change::Switch {
                    action,
                    length: None,
                })?;
                node.info(format!(
                    "switching to '{}' (clip {})",
                    clip.spec.action, clip.id
                ));
            }
        }
        let Some(frame) = self.stream.next_frame() else {
            if self.config.looped {
                return Ok(true);
            }
            let linger = self.config.linger;
            node.info(format!("the clips have ended; stopping in {linger} s"));
            tokio::select! {
                _ = tokio::time::sleep(Duration::from_secs_f64(linger)) => {},
                _ = node.shutdown().requested() => {},
            }
            return Ok(false);
        };
        // On the ground, so the skeleton walks on RViz's grid and bodies posed from it too.
        self.frames.origin.z =
            self.ground
                .place(self.stream.skeleton(), &frame, period.as_secs_f64());
        let (messages, new_body) = frame_messages(
            &self.stream,
            &frame,
            &self.frames,
            self.body.as_deref(),
            self.config.rate,
            stamp,
        );
        self.out.send(messages).await?;
        self.body = new_body.or(self.body.take());
        if let Some(pace) = self.pace.as_mut() {
            self.in_flight.push_back(stamp.clone());
            if self.in_flight.len() == self.config.pace_window {
                let oldest = self.in_flight.pop_front().expect("a frame in flight");
                if !pace.wait_for(&oldest, node.shutdown()).await {
                    node.warn(format!(
                        "no {} stamped {}.{:09} within {:?}; going on",
                        pace.topic, oldest.sec, oldest.nanosec, pace.timeout
                    ));
                }
            }
        }
        Ok(true)
    }
}

/// Offline pacing: frame by frame, as fast as the slowest node downstream.
struct Pace {
    topic: String,
    done: a2v_graph::Subscription<CameraInfo>,
    timeout: Duration,
    first: bool,
}

impl Pace {
    fn new(node: &mut Node, topic: &str) -> Result<Self> {
        let done = node.subscription::<CameraInfo>(topic, qos::reliable())?;
        Ok(Pace {
            topic: node.resolve(topic),
            done,
            timeout: Duration::from_secs(5),
            first: true,
        })
    }

    /// Waits for the message stamped `stamp` (or later); false on timeout. The first frame
    /// may wait longer: downstream nodes load their assets.
    async fn wait_for(&mut self, stamp: &Time, shutdown: &a2v_graph::Shutdown) -> bool {
        let limit = if std::mem::take(&mut self.first) {
            Duration::from_secs(60)
        } else {
            self.timeout
        };
        let wanted = stamp.as_nanos();
        let mut done = std::pin::pin!(self.done.async_stream());
        let heard = async {
            while let Some(info) = done.next().await {
                if info.is_ok_and(|(info, _)| info.header.stamp.as_nanos() >= wanted) {
                    return true;
                }
            }
            false
        };
        tokio::select! {
            heard = tokio::time::timeout(limit, heard) => heard.unwrap_or(false),
            _ = shutdown.requested() => true,
        }
    }
}

/// What one frame sends: on a clip's first frame its announcement, and the URDF and fixed
/// transforms if the body changed.
struct FrameMessages {
    body: Option<(std_msgs::String, TFMessage)>,
    clip_info: Option<MotionClipInfo>,
    joints: JointState,
    tf: TFMessage,
}

/// Built apart from the sending: the stream (libtorch) is not Sync, so it must not be borrowed
/// across an await. Returns the new bone lengths when the body changed.
fn frame_messages(
    stream: &MotionStream,
    frame: &Frame,
    frames: &Frames,
    body: Option<&[f64]>,
    rate: f64,
    stamp: &Time,
) -> (FrameMessages, Option<Vec<f64>>) {
    let skeleton = stream.skeleton();
    let (joints, tf) = ros::pose_messages(skeleton, frame, frames, stamp);
    let mut messages = FrameMessages {
        body: None,
        clip_info: None,
        joints,
        tf,
    };
    let mut new_body = None;
    if let Some(clip) = &frame.started {
        if body != Some(clip.bone_lengths.as_slice()) {
            let description = std_msgs::String {
                data: urdf::to_urdf(skeleton, &clip.bone_lengths),
            };
            messages.body = Some((
                description,
                ros::static_transforms(skeleton, &clip.bone_lengths, frames, stamp),
            ));
            new_body = Some(clip.bone_lengths.clone());
        }
        let (name, trained) = &stream.catalogue().models[clip.model];
        let model = format!("{} ({name})", trained.options().variant);
        messages.clip_info = Some(ros::clip_info(skeleton, clip, frames, rate, &model, stamp));
    }
    (messages, new_body)
}

fn failed<E: std::fmt::Debug>(topic: &'static str) -> impl Fn(E) -> anyhow::Error {
    move |e| anyhow::anyhow!("cannot publish {topic}: {e:?}")
}

impl Outputs {
    async fn send(&self, m: FrameMessages) -> Result<()> {
        if let Some((description, fixed)) = m.body {
            self.description
                .async_publish(description)
                .await
                .map_err(failed("robot_description"))?;
            self.tf_static
                .async_publish(fixed)
                .await
                .map_err(failed("/tf_static"))?;
        }
        if let Some(info) = m.clip_info {
            self.clip_info
                .async_publish(info)
                .await
                .map_err(failed("clip_info"))?;
        }
        // The root's transform first: a listener posing a body from the joint state then
        // already has the root of the same stamp.
        self.tf.async_publish(m.tf).await.map_err(failed("/tf"))?;
        self.joints
            .async_publish(m.joints)
            .await
            .map_err(failed("joint_states"))?;
        Ok(())
    }
}

/// An ActionCommand as a change of the stream; zero or negative fields keep what streams now.
pub fn to_change(command: &ActionCommand) -> Result<Change> {
    let length = (command.length > 0).then_some(command.length as usize);
    Ok(match command.mode {
        ActionCommand::SWITCH => Change::Switch {
            action: command.action.clone(),
            length,
        },
        ActionCommand::RESTART => Change::Restart {
            action: command.action.clone(),
            seed: (command.seed >= 0).then_some(command.seed as u64),
            length,
            bone_scale: (command.bone_scale != 0.0).then_some(command.bone_scale),
        },
        mode => anyhow::bail!("mode {mode} is neither SWITCH (0) nor RESTART (1)"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn command(mode: u8, action: &str, seed: i64, length: u32, bone_scale: f64) -> ActionCommand {
        ActionCommand {
            mode,
            action: action.into(),
            seed,
            length,
            bone_scale,
            ..Default::default()
        }
    }

    #[test]
    fn commands_keep_what_their_zero_fields_leave_out() {
        assert_eq!(
            to_change(&command(ActionCommand::SWITCH, "sit", 4, 0, 0.0)).unwrap(),
            (Change::Switch {
                action: "sit".into(),
                length: None
            })
        );
        assert_eq!(
            to_change(&command(ActionCommand::RESTART, "run", -1, 90, 1.2)).unwrap(),
            (Change::Restart {
                action: "run".into(),
                seed: None,
                length: Some(90),
                bone_scale: Some(1.2)
            })
        );
        assert!(to_change(&command(7, "run", 0, 0, 0.0))
            .unwrap_err()
            .to_string()
            .contains("mode 7"));
    }
}
