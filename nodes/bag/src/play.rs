//! `a2v bag play`: republishes a bag with its original timing (scaled by `rate`) and the QoS
//! each topic was recorded with, over DDS or Zenoh.

use std::collections::{BTreeSet, HashMap};
use std::path::PathBuf;
use std::time::Duration;

use a2v_graph::Context;
use a2v_graph::Shutdown;
use anyhow::{Context as _, Result};
use ros2_client::QosProfile;
use rustdds::{QosPolicies, TopicKind};

use crate::metadata::BagMetadata;
use crate::raw::{RawAdapter, RawCdr};
use crate::reader::{bag_files, contents, missing_files, Merged};

#[derive(Clone, Debug)]
pub struct PlayOptions {
    pub bag: PathBuf,
    pub rate: f64,
    pub looped: bool,
    /// Only these topics; empty plays all.
    pub topics: Vec<String>,
    /// Wait this long after creating the publishers, so subscribers can match first.
    pub delay: Duration,
    /// Before that, wait up to this long until every topic has a matched subscriber.
    pub wait_for_subscribers: Option<Duration>,
}

/// Plays the bag (once, or until shutdown with `looped`); returns the number of messages sent.
pub async fn play(
    context: &Context,
    options: PlayOptions,
    shutdown: Shutdown,
    log: impl Fn(String),
) -> Result<u64> {
    if !(options.rate > 0.0 && options.rate.is_finite()) {
        anyhow::bail!("--rate must be a positive number, got {}", options.rate);
    }
    let files = bag_files(&options.bag)?;
    let wanted: Option<BTreeSet<String>> =
        (!options.topics.is_empty()).then(|| options.topics.iter().cloned().collect());
    let is_wanted = |topic: &str| wanted.as_ref().is_none_or(|w| w.contains(topic));
    let mut topics = HashMap::new();
    let mut count = 0;
    let mut cut_off = BTreeSet::new();
    let mut reported_damage = false;
    let mut in_bag = BTreeSet::new();
    for path in missing_files(&options.bag) {
        log(format!(
            "{} is listed in metadata.yaml but missing; playing the other files",
            path.display()
        ));
    }
    for path in &files {
        let file = contents(path)?;
        if let Some(why) = &file.truncated {
            log(format!(
                "{} ends early ({why}); playing its {} complete messages",
                path.display(),
                file.message_count
            ));
            cut_off.insert(path.clone());
        }
        for t in file.topics {
            let n = file.counts.get(&t.name).copied().unwrap_or(0);
            in_bag.insert(t.name.clone());
            if is_wanted(&t.name) && n > 0 {
                count += n;
                topics.entry(t.name.clone()).or_insert(t);
            }
        }
    }
    if let Some(wanted) = &wanted {
        let absent: Vec<&str> = wanted.difference(&in_bag).map(String::as_str).collect();
        if !absent.is_empty() {
            let known: Vec<&str> = in_bag.iter().map(String::as_str).collect();
            anyhow::bail!(
                "the bag has no topic {} (it has {})",
                absent.join(", "),
                known.join(", ")
            );
        }
    }
    // metadata.yaml may carry the QoS where the MCAP channel metadata does not.
    if let Ok(meta) = BagMetadata::read(&options.bag) {
        for t in meta.topics_with_message_count {
            if let Some(known) = topics.get_mut(&t.topic_metadata.name) {
                if known.offered_qos_profiles.is_empty() {
                    known.offered_qos_profiles = t.topic_metadata.offered_qos_profiles;
                }
            }
        }
    }
    if count == 0 {
        log("the bag holds no messages to play".into());
        return Ok(0);
    }
    let mut writers = HashMap::new();
    let outlet = Outlet::new(context)?;
    for (name, t) in &topics {
        let qos: QosProfile = t
            .offered_qos_profiles
            .first()
            .map(|q| q.to_profile())
            .unwrap_or_else(a2v_graph::qos::reliable);
        let dds_type = a2v_msgs::dds_type_name(&t.type_name)
            .with_context(|| format!("{name} has type {:?}, not pkg/msg/Type", t.type_name))?;
        writers.insert(
            name.clone(),
            outlet.writer(name, &t.type_name, dds_type, &qos)?,
        );
    }
    if let Some(limit) = options.wait_for_subscribers {
        // A volatile subscriber only gets what is sent after it matched: wait for one per topic.
        let deadline = tokio::time::Instant::now() + limit;
        while writers.keys().any(|topic| !outlet.has_subscriber(topic)) {
            if tokio::time::Instant::now() > deadline {
                log(format!(
                    "not every topic has a subscriber after {limit:?}; playing anyway"
                ));
                break;
            }
            tokio::select! { _ = tokio::time::sleep(Duration::from_millis(20)) => {}, _ = shutdown.requested() => return Ok(0) }
        }
    }
    log(format!(
        "playing {count} messages on {} topics at rate {}",
        writers.len(),
        options.rate
    ));
    tokio::select! { _ = tokio::time::sleep(options.delay) => {}, _ = shutdown.requested() => return Ok(0) }

    let mut sent = 0u64;
    loop {
        // One message of each file in memory at a time, read just before it is due.
        let mut messages = Merged::open(&files, wanted.as_ref())?;
        let start = tokio::time::Instant::now();
        let mut first = None;
        for m in messages.by_ref() {
            let first = *first.get_or_insert(m.log_time);
            let since_first = m.log_time.saturating_sub(first);
            let offset = Duration::from_nanos((since_first as f64 / options.rate) as u64);
            tokio::select! {
                _ = tokio::time::sleep_until(start + offset) => {}
                _ = shutdown.requested() => return Ok(sent),
            }
            match writers[&m.topic].write(m.data).await {
                Ok(()) => sent += 1,
                Err(e) => log(format!("cannot publish a message on {}: {e:#}", m.topic)),
            }
        }
        for (path, why) in messages.truncated() {
            if cut_off.insert(path.to_owned()) {
                log(format!(
                    "{} is damaged ({why}); played what came before",
                    path.display()
                ));
            }
        }
        if !reported_damage {
            for (path, why) in messages.damaged() {
                log(format!("{}: {why}", path.display()));
            }
            reported_damage = true;
        }
        if !options.looped || shutdown.is_triggered() {
            break;
        }
    }
    // Reliable subscribers may still be repairing the last samples: dropping the writers now
    // would lose them.
    for writer in writers.values() {
        let ack = tokio::time::timeout(Duration::from_secs(5), writer.acknowledged());
        tokio::select! { _ = ack => {}, _ = shutdown.requested() => break }
    }
    // An acknowledged sample can still be lost if its writer vanishes before the subscriber's
    // application has taken it (seen with RustDDS peers): linger a moment before leaving.
    tokio::select! { _ = tokio::time::sleep(Duration::from_millis(500)) => {}, _ = shutdown.requested() => {} }
    Ok(sent)
}

/// Where the player's writers live: a DDS publisher, or a Zenoh node.
enum Outlet {
    Dds(rustdds::DomainParticipant, rustdds::Publisher),
    Zenoh(a2v_zenoh::Session, a2v_zenoh::Node),
}

impl Outlet {
    fn new(context: &Context) -> Result<Outlet> {
        Ok(match context {
            Context::Dds(dds) => {
                let participant = dds.domain_participant();
                let publisher = participant.create_publisher(&QosPolicies::builder().build())?;
                Outlet::Dds(participant, publisher)
            }
            Context::Zenoh(session) => {
                let node = session.node("/", "/", "_a2v_player")?;
                Outlet::Zenoh(session.clone(), node)
            }
        })
    }

    /// A raw writer of `topic` (`type_name` as ROS names it, `dds_type` as DDS does).
    fn writer(
        &self,
        topic: &str,
        type_name: &str,
        dds_type: String,
        qos: &QosProfile,
    ) -> Result<Writer> {
        Ok(match self {
            Outlet::Dds(participant, publisher) => {
                let dds_topic = participant.create_topic(
                    format!("rt{topic}"),
                    dds_type,
                    &QosPolicies::from(qos),
                    TopicKind::NoKey,
                )?;
                let writer = publisher.create_datawriter_no_key::<RawCdr, RawAdapter>(
                    &dds_topic,
                    Some(QosPolicies::from(qos)),
                )?;
                Writer::Dds(writer)
            }
            Outlet::Zenoh(_, node) => {
                let type_hash = a2v_msgs::type_hash(type_name)
                    .with_context(|| format!("{topic}: no type hash for {type_name}"))?;
                Writer::Zenoh(node.publisher(a2v_zenoh::TopicInfo {
                    name: topic.to_owned(),
                    dds_type,
                    type_hash,
                    qos: a2v_graph::qos::to_zenoh(qos),
                })?)
            }
        })
    }

    /// Whether a subscriber of another participant or session is on `topic`.
    fn has_subscriber(&self, topic: &str) -> bool {
        match self {
            Outlet::Dds(participant, _) => participant
                .discovered_readers()
                .iter()
                .any(|r| r.subscription_topic_data.topic_name().strip_prefix("rt") == Some(topic)),
            Outlet::Zenoh(session, _) => {
                let kind = a2v_zenoh::EntityKind::Subscription;
                session.graph().count(kind, topic, Some(session.zid())) > 0
            }
        }
    }
}

enum Writer {
    Dds(rustdds::no_key::DataWriter<RawCdr, RawAdapter>),
    Zenoh(a2v_zenoh::Publisher),
}

impl Writer {
    async fn write(&self, cdr: Vec<u8>) -> Result<()> {
        match self {
            Writer::Dds(writer) => writer
                .async_write(RawCdr(cdr), None)
                .await
                .map_err(|e| anyhow::anyhow!("{e:?}")),
            Writer::Zenoh(publisher) => publisher.put(cdr).await,
        }
    }

    /// Until reliable subscribers have acknowledged all (DDS; Zenoh's reliable links need no
    /// repair once sent).
    async fn acknowledged(&self) {
        if let Writer::Dds(writer) = self {
            let _ = writer.async_wait_for_acknowledgments().await;
        }
    }
}
