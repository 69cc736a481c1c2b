//! `a2v bag record`: discovers topics over DDS or Zenoh, subscribes to each with a QoS that
//! matches its publishers (or taps the writers of its own process, see `a2v_graph::in_process`),
//! and writes every sample to a bag from a dedicated writer thread (so disk latency never stalls
//! reception).

use std::collections::BTreeSet;
use std::path::PathBuf;
use std::sync::mpsc::SyncSender;
use std::sync::Arc;
use std::time::Duration;

use a2v_graph::in_process::{self, WriterInfo};
use a2v_graph::{Context, Shutdown};
use anyhow::Result;
use ros2_client::{
    qos::{Durability, History, Reliability, WhenFull},
    QosProfile,
};
use rustdds::{policy, QosPolicies};

use crate::metadata::BagMetadata;
use crate::qos::QosYaml;
use crate::raw::now_nanos;
use crate::writer::{BagOptions, BagWriter};

mod hearing;
use hearing::Hearing;

#[derive(Clone, Debug)]
pub struct RecordOptions {
    pub output: PathBuf,
    /// Topics to record; empty with `all` records every topic.
    pub topics: Vec<String>,
    pub all: bool,
    pub bag: BagOptions,
    /// Stop after this many messages in all (for tests and demos).
    pub max_messages: Option<u64>,
}

enum ToWriter {
    Topic {
        name: String,
        type_name: String,
        qos: QosYaml,
    },
    Message {
        topic: String,
        log_time: u64,
        publish_time: u64,
        data: Arc<Vec<u8>>,
    },
}

/// Records until `shutdown` (or `max_messages`), then closes the bag and returns its metadata.
pub async fn record(
    context: &Context,
    options: RecordOptions,
    shutdown: Shutdown,
    log: impl Fn(String),
) -> Result<BagMetadata> {
    Recording::start(context, options)?.run(shutdown, log).await
}

/// Where a recording's topics and messages go, on a thread of their own so that a slow sink
/// never stalls reception: a bag, or a live viewer's channels.
pub trait Sink: Send + 'static {
    /// What the sink leaves once finished (a bag's metadata).
    type Finished: Send + 'static;
    fn open_topic(&mut self, name: &str, type_name: &str, qos: QosYaml) -> Result<()>;
    /// One message as CDR, encapsulation header included; times in nanoseconds since the epoch.
    fn write_message(
        &mut self,
        topic: &str,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<()>;
    fn finish(self) -> Result<Self::Finished>;
}

impl Sink for BagWriter {
    type Finished = BagMetadata;
    fn open_topic(&mut self, name: &str, type_name: &str, qos: QosYaml) -> Result<()> {
        self.add_topic(name, type_name, vec![qos])
    }
    fn write_message(
        &mut self,
        topic: &str,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<()> {
        self.write(topic, log_time, publish_time, data)
    }
    fn finish(self) -> Result<BagMetadata> {
        self.close()
    }
}

/// A recording under way: its sink's thread, and the taps it has on this process's writers
/// from the start, so that none of their messages is missed however soon they come.
pub struct Recording<S: Sink = BagWriter> {
    context: Context,
    filter: TopicFilter,
    tx: SyncSender<ToWriter>,
    writer: std::thread::JoinHandle<Result<S::Finished>>,
    /// Triggered by the sink's thread once it has written `max_messages`.
    full: Shutdown,
    local: in_process::TapFeed,
}

impl Recording {
    /// Creates the bag and taps this process's writers of the topics to record.
    pub fn start(context: &Context, options: RecordOptions) -> Result<Self> {
        let bag = BagWriter::create(&options.output, options.bag.clone())?;
        let filter = TopicFilter::new(&options.topics, options.all);
        Recording::begin(context, filter, options.max_messages, bag)
    }
}

impl<S: Sink> Recording<S> {
    /// Hears `topics` (empty: all) into `sink` and taps this process's writers of them.
    pub fn with_sink(context: &Context, topics: &[String], sink: S) -> Result<Self> {
        Recording::begin(context, TopicFilter::new(topics, true), None, sink)
    }

    fn begin(
        context: &Context,
        filter: TopicFilter,
        max: Option<u64>,
        mut sink: S,
    ) -> Result<Self> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<ToWriter>(4096);
        let full = Shutdown::new();
        let stop = full.clone();
        let writer = std::thread::Builder::new()
            .name("recording-sink".into())
            .spawn(move || -> Result<S::Finished> {
                let mut written = 0u64;
                // Writes one item; Ok(false) once max_messages are written.
                let mut write = |item| -> Result<bool> {
                    match item {
                        ToWriter::Topic {
                            name,
                            type_name,
                            qos,
                        } => sink.open_topic(&name, &type_name, qos)?,
                        ToWriter::Message {
                            topic,
                            log_time,
                            publish_time,
                            data,
                        } => {
                            sink.write_message(&topic, log_time, publish_time, &data)?;
                            written += 1;
                        }
                    }
                    Ok(max.is_none_or(|m| written < m))
                };
                let stopped = rx.iter().map(&mut write).find(|r| !matches!(r, Ok(true)));
                // Whatever stopped it, the recording ends and what it has written is closed.
                stop.trigger();
                let finished = sink.finish();
                match stopped {
                    Some(Err(e)) => Err(match finished {
                        Ok(_) => e.context(format!(
                            "recording stopped; the {written} messages before are in the closed bag"
                        )),
                        Err(closing) => e.context(format!(
                            "recording stopped, and the bag could not be closed ({closing:#}): \
                             `a2v bag reindex` recovers its complete chunks"
                        )),
                    }),
                    _ => finished,
                }
            })?;
        let wanted = filter.clone();
        let local =
            in_process::tap_writers(context.domain_id(), move |w| wanted.wants(w).is_some());
        Ok(Recording {
            context: context.clone(),
            filter,
            tx,
            writer,
            full,
            local,
        })
    }

    /// Records until `shutdown` or `max_messages`: what this process's writers publish from
    /// their taps, and the other processes' topics over DDS or Zenoh as discovery finds them.
    pub async fn run(mut self, shutdown: Shutdown, log: impl Fn(String)) -> Result<S::Finished> {
        let hearing = Hearing::new(&self.context)?;
        let filter = self.filter.clone();
        let (mut recorded, mut heard) = (BTreeSet::new(), BTreeSet::new());
        let (mut remote_tasks, mut tap_tasks) = (Vec::new(), Vec::new());
        // The taps' forwarders end with the recording, whichever way it ends.
        let taps_end = Shutdown::new();
        let mut poll = tokio::time::interval(Duration::from_millis(50));
        loop {
            let (writer, tap) = tokio::select! {
                _ = shutdown.requested() => break,
                _ = self.full.requested() => break,
                tapped = self.local.next() => tapped,
                _ = poll.tick() => {
                    // This process's writers are tapped; only the others are heard.
                    for writer in hearing.remote_writers() {
                        let Some(topic) = filter.wants(&writer).map(str::to_owned) else {
                            continue;
                        };
                        if heard.contains(&topic) {
                            continue;
                        }
                        // A sink that has stopped is seen as the recording's end next round.
                        if !self.add_topic(&writer, &mut recorded, &log) {
                            break;
                        }
                        remote_tasks.push(hearing.hear(&writer, &topic, self.tx.clone())?);
                        heard.insert(topic);
                    }
                    continue;
                }
            };
            if !self.add_topic(&writer, &mut recorded, &log) {
                break;
            }
            let topic = filter.wants(&writer).expect("a tapped writer").to_owned();
            tap_tasks.push(tokio::spawn(forward_tap(
                tap,
                topic,
                self.tx.clone(),
                taps_end.clone(),
            )));
        }
        for task in &remote_tasks {
            task.abort();
        }
        taps_end.trigger();
        for task in tap_tasks {
            if let Ok((topic, dropped @ 1..)) = task.await {
                log(format!("{dropped} messages of {topic} were dropped in this process: the recording's sink fell behind"));
            }
        }
        drop(self.tx);
        for task in remote_tasks {
            let _ = task.await;
        }
        self.writer
            .join()
            .map_err(|_| anyhow::anyhow!("the recording's sink thread panicked"))?
    }

    /// Adds the writer's topic to the bag the first time one of its writers is heard; false
    /// once the sink has stopped.
    fn add_topic(
        &self,
        writer: &WriterInfo,
        recorded: &mut BTreeSet<String>,
        log: &impl Fn(String),
    ) -> bool {
        let (Some(topic), Some(type_name)) = (
            ros_topic(writer),
            a2v_msgs::ros_type_name(&writer.dds_type_name),
        ) else {
            return true;
        };
        if !recorded.insert(topic.to_owned()) {
            return true;
        }
        let offered = offered_profile(&writer.offered);
        if a2v_msgs::definition::full_definition(&type_name).is_none() {
            log(format!(
                "no message definition for {type_name}: {topic} is recorded with an empty schema"
            ));
        }
        log(format!(
            "recording {topic} ({type_name}, {})",
            describe(&offered)
        ));
        self.tx
            .send(ToWriter::Topic {
                name: topic.to_owned(),
                type_name,
                qos: QosYaml::from(&offered),
            })
            .is_ok()
    }
}

/// The ROS topic name of a writer's DDS topic (`rt/...`), if it is a ROS topic.
fn ros_topic(writer: &WriterInfo) -> Option<&str> {
    writer
        .topic
        .strip_prefix("rt")
        .filter(|t| t.starts_with('/'))
}

/// Which writers a recording wants: ROS topics of known types, those named or all.
#[derive(Clone)]
struct TopicFilter {
    /// None: every topic.
    named: Option<BTreeSet<String>>,
}

impl TopicFilter {
    /// `topics` by name, or with none named all of them if `all`.
    fn new(topics: &[String], all: bool) -> Self {
        let named = topics
            .iter()
            .map(|t| a2v_graph::args::resolve_name(t, "/", "recorder"))
            .collect::<BTreeSet<_>>();
        TopicFilter {
            named: (!topics.is_empty() || !all).then_some(named),
        }
    }

    /// The writer's ROS topic, if it is to be recorded.
    fn wants<'w>(&self, writer: &'w WriterInfo) -> Option<&'w str> {
        let topic = ros_topic(writer)?;
        a2v_msgs::ros_type_name(&writer.dds_type_name)?;
        match &self.named {
            Some(named) if !named.contains(topic) => None,
            _ => Some(topic),
        }
    }
}

/// Sends a tapped writer's samples to the sink until `end`, then those already published;
/// returns the topic and how many samples the tap dropped.
async fn forward_tap(
    tap: in_process::Tap,
    topic: String,
    tx: SyncSender<ToWriter>,
    end: Shutdown,
) -> (String, u64) {
    loop {
        let sample = tokio::select! {
            sample = tap.recv() => sample,
            _ = end.requested() => match tap.try_recv() {
                Some(sample) => sample,
                None => break,
            },
        };
        let message = ToWriter::Message {
            topic: topic.clone(),
            log_time: now_nanos(),
            publish_time: sample.publish_time,
            data: sample.cdr,
        };
        if tx.send(message).is_err() {
            break;
        }
    }
    (topic, tap.dropped())
}

/// The profile to subscribe with: what the publisher offers, reliable and latched included.
fn offered_profile(offered: &QosPolicies) -> QosProfile {
    let reliable = matches!(
        offered.reliability(),
        Some(policy::Reliability::Reliable { .. })
    );
    let latched = matches!(
        offered.durability(),
        Some(policy::Durability::TransientLocal)
    );
    let depth = match offered.history() {
        Some(policy::History::KeepLast { depth }) => depth.max(1) as usize,
        _ => 10,
    };
    QosProfile {
        reliability: if reliable {
            Reliability::Reliable {
                when_full: WhenFull::DEFAULT,
            }
        } else {
            Reliability::BestEffort
        },
        durability: if latched {
            Durability::TransientLocal
        } else {
            Durability::Volatile
        },
        history: History::KeepLast { depth },
        ..QosProfile::publisher_default()
    }
}

fn describe(q: &QosProfile) -> String {
    let r = if matches!(q.reliability, Reliability::BestEffort) {
        "best effort"
    } else {
        "reliable"
    };
    let d = if q.durability == Durability::TransientLocal {
        ", transient local"
    } else {
        ""
    };
    format!("{r}{d}")
}
