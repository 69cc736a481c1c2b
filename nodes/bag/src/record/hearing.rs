//! How a recording hears the writers of other processes: raw DDS readers, or Zenoh
//! subscribers, each subscribed with the QoS its writer offers, each sample passed on as the
//! CDR it came as.

use std::sync::mpsc::SyncSender;
use std::sync::Arc;

use a2v_graph::in_process::{self, WriterInfo};
use a2v_graph::Context;
use anyhow::{Context as _, Result};
use futures::StreamExt;
use ros2_client::qos::History;
use rustdds::{QosPolicies, TopicKind, GUID};
use tokio::task::JoinHandle;

use super::{offered_profile, ToWriter};
use crate::raw::{now_nanos, timestamp_nanos, RawAdapter, RawCdr};

pub(super) enum Hearing {
    Dds(rustdds::DomainParticipant, rustdds::Subscriber),
    Zenoh(a2v_zenoh::Session, a2v_zenoh::Node),
}

type DdsReader = rustdds::no_key::SimpleDataReader<RawCdr, RawAdapter>;

impl Hearing {
    pub(super) fn new(context: &Context) -> Result<Hearing> {
        Ok(match context {
            Context::Dds(dds) => {
                let participant = dds.domain_participant();
                let subscriber = participant.create_subscriber(&QosPolicies::builder().build())?;
                Hearing::Dds(participant, subscriber)
            }
            // Its subscriptions need a node to be seen in the graph (a hidden one, as
            // rosbag2's is not).
            Context::Zenoh(session) => {
                let node = session.node("/", "/", "_a2v_recording")?;
                Hearing::Zenoh(session.clone(), node)
            }
        })
    }

    /// The writers the graph has now, but for this process's (which are tapped).
    pub(super) fn remote_writers(&self) -> Vec<WriterInfo> {
        let writers: Vec<WriterInfo> = match self {
            Hearing::Dds(participant, _) => participant
                .discovered_writers()
                .into_iter()
                .map(|w| {
                    let data = w.publication_topic_data;
                    WriterInfo {
                        guid: w.writer_proxy.remote_writer_guid,
                        offered: data.qos(),
                        topic: data.topic_name,
                        dds_type_name: data.type_name,
                    }
                })
                .collect(),
            Hearing::Zenoh(session, _) => session
                .graph()
                .entities()
                .into_iter()
                .filter(|e| e.kind == a2v_zenoh::EntityKind::Publisher)
                .filter_map(|e| {
                    let topic = e.topic.as_ref()?;
                    Some(WriterInfo {
                        guid: GUID::from_bytes(a2v_zenoh::gid_of(&e.key())),
                        offered: QosPolicies::from(&a2v_graph::qos::from_zenoh(&topic.qos)),
                        topic: format!("rt{}", topic.name),
                        dds_type_name: topic.dds_type.clone(),
                    })
                })
                .collect(),
        };
        writers
            .into_iter()
            .filter(|w| !in_process::is_local(w.guid))
            .collect()
    }

    /// Subscribes to `writer`'s topic, named `topic` in the bag, and sends what other
    /// processes publish on it to `tx` until it closes.
    pub(super) fn hear(
        &self,
        writer: &WriterInfo,
        topic: &str,
        tx: SyncSender<ToWriter>,
    ) -> Result<JoinHandle<()>> {
        let mut qos = offered_profile(&writer.offered);
        qos.history = History::KeepLast { depth: 1000 };
        let topic = topic.to_owned();
        match self {
            Hearing::Dds(participant, subscriber) => {
                let dds_topic = participant.create_topic(
                    writer.topic.clone(),
                    writer.dds_type_name.clone(),
                    &QosPolicies::from(&qos),
                    TopicKind::NoKey,
                )?;
                let reader = subscriber
                    .create_simple_datareader_no_key::<RawCdr, RawAdapter>(
                        &dds_topic,
                        Some(QosPolicies::from(&qos)),
                    )
                    .with_context(|| format!("cannot subscribe to {topic}"))?;
                Ok(tokio::spawn(forward_dds(reader, topic, tx)))
            }
            Hearing::Zenoh(_, node) => {
                // The subscriber hears every hash of its type; its token names ours, or for a
                // type this build has no definition of, none (REP 2011's hash of nothing).
                let type_hash = a2v_msgs::ros_type_name(&writer.dds_type_name)
                    .and_then(|t| a2v_msgs::type_hash(&t))
                    .unwrap_or_else(|| format!("RIHS01_{}", "0".repeat(64)));
                let subscriber = node.subscriber(a2v_zenoh::TopicInfo {
                    name: topic.clone(),
                    dds_type: writer.dds_type_name.clone(),
                    type_hash,
                    qos: a2v_graph::qos::to_zenoh(&qos),
                })?;
                Ok(tokio::spawn(forward_zenoh(subscriber, topic, tx)))
            }
        }
    }
}

async fn forward_dds(reader: DdsReader, topic: String, tx: SyncSender<ToWriter>) {
    let mut stream = std::pin::pin!(reader.as_async_stream());
    while let Some(sample) = stream.next().await {
        let Ok(change) = sample else { continue };
        // What this process's writers send is taken from their taps.
        if in_process::is_local(change.writer_guid()) {
            continue;
        }
        let log_time = now_nanos();
        let publish_time = change
            .source_timestamp()
            .map(timestamp_nanos)
            .unwrap_or(log_time);
        let data = Arc::new(change.into_value().0);
        if !send(&tx, &topic, log_time, publish_time, data) {
            break;
        }
    }
}

async fn forward_zenoh(subscriber: a2v_zenoh::Subscriber, topic: String, tx: SyncSender<ToWriter>) {
    while let Some(sample) = subscriber.recv().await {
        // A sample that is not rmw_zenoh's (no attachment) is not one a ROS peer sent.
        let Ok(sample) = sample else { continue };
        if in_process::is_local(GUID::from_bytes(sample.attachment.gid)) {
            continue;
        }
        let log_time = now_nanos();
        let publish_time = u64::try_from(sample.attachment.source_time).unwrap_or(log_time);
        if !send(&tx, &topic, log_time, publish_time, Arc::new(sample.cdr)) {
            break;
        }
    }
}

/// False once the sink has gone.
fn send(
    tx: &SyncSender<ToWriter>,
    topic: &str,
    log_time: u64,
    publish_time: u64,
    data: Arc<Vec<u8>>,
) -> bool {
    let message = ToWriter::Message {
        topic: topic.to_owned(),
        log_time,
        publish_time,
        data,
    };
    tx.send(message).is_ok()
}
