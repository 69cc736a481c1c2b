//! Delivery inside one process, beside DDS or Zenoh (what rclcpp calls intra-process
//! communication).
//!
//! Nodes launched in one process each have a participant (or Zenoh session) of their own, so
//! a message between them crossed the loopback: RTPS fragments, the kernel, reassembly and
//! copies. Here a node's publisher hands each message, as the CDR payload DDS would carry,
//! straight to this process's subscriptions on its topic and to taps (the recorder's), and
//! writes it to the middleware only when a reader outside this process is on the topic, or when
//! the topic is latched (DDS, or Zenoh's publisher cache, then keeps its history for late
//! joiners).
//!
//! Subscriptions keep their middleware readers, so ROS tools see them and writers in other
//! processes reach them; what they hear from this process's writers they drop, having had it
//! here. A tap is per writer, named by its GUID, so that a recorder can tell the writers it may
//! tap from those it must hear. A latched writer hands a new subscription or tap its
//! history first, as DDS does a late-joining transient-local reader.
//!
//! A writer reaches a subscription here as DDS would reach its reader: the same domain, topic
//! and type, and an offered QoS that satisfies the requested one (a reliable subscription hears
//! no best-effort writer, a transient-local one no volatile writer).

use std::collections::VecDeque;
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, Weak};

use a2v_msgs::Message;
use futures::{Stream, StreamExt};
use ros2_client::qos::{Durability, History};
use ros2_client::{Gid, MessageInfo, QosProfile, ROSTime, ReadError, ReadResult, WriteError};
use rustdds::{discovery::SubscriptionBuiltinTopicData, DomainParticipant, QosPolicies, GUID};

/// The middleware beyond this process: whose readers a writer must serve there.
#[derive(Clone)]
pub(crate) enum World {
    Dds(DomainParticipant),
    Zenoh(a2v_zenoh::Session),
}

impl World {
    fn domain(&self) -> u16 {
        match self {
            World::Dds(participant) => participant.domain_id(),
            World::Zenoh(session) => session.domain(),
        }
    }
}

/// A node's way out of the process for one topic's messages.
pub(crate) enum Outlet<M: Message> {
    Dds(ros2_client::Publisher<M>, DomainParticipant),
    Zenoh(a2v_zenoh::Publisher, a2v_zenoh::Session),
}

/// And the way in.
pub(crate) enum Inlet<M: Message> {
    Dds(ros2_client::Subscription<M>, DomainParticipant),
    Zenoh(a2v_zenoh::Subscriber, a2v_zenoh::Session),
}

/// The GUID an endpoint is known by here: DDS's, or for Zenoh its GID's 16 bytes.
fn zenoh_guid(gid: [u8; 16]) -> GUID {
    GUID::from_bytes(gid)
}
use tokio::sync::Notify;

/// One message as published: its CDR payload (encapsulation header included), who sent it, when.
#[derive(Clone, Debug)]
pub struct Sample {
    pub writer: GUID,
    pub sequence: i64,
    /// Nanoseconds since the epoch, as DDS's source timestamp.
    pub publish_time: u64,
    pub cdr: Arc<Vec<u8>>,
}

/// The most samples a subscription or tap holds (a tap always as many): as deep as the
/// recorder's DDS readers.
const DEPTH: usize = 1000;

/// Where writers leave samples for one subscription or tap: the newest `depth`, as a DDS
/// reader's keep-last history holds them.
struct Inbox {
    depth: usize,
    queue: Mutex<VecDeque<Sample>>,
    ready: Notify,
    dropped: AtomicU64,
}

impl Inbox {
    fn new(depth: usize) -> Arc<Inbox> {
        Arc::new(Inbox {
            depth: depth.clamp(1, DEPTH),
            queue: Mutex::default(),
            ready: Notify::new(),
            dropped: AtomicU64::new(0),
        })
    }

    fn push(&self, sample: Sample) {
        let mut queue = self.queue.lock().expect("in-process inbox");
        if queue.len() == self.depth {
            queue.pop_front();
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
        queue.push_back(sample);
        drop(queue);
        self.ready.notify_one();
    }

    fn try_pop(&self) -> Option<Sample> {
        self.queue.lock().expect("in-process inbox").pop_front()
    }

    async fn pop(&self) -> Sample {
        loop {
            if let Some(sample) = self.try_pop() {
                return sample;
            }
            // notify_one leaves a permit when nobody waits, so a push between the two is not missed.
            self.ready.notified().await;
        }
    }
}

/// This process's writers and subscriptions.
static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    writers: Vec::new(),
    readers: Vec::new(),
    watchers: Vec::new(),
});

struct Registry {
    writers: Vec<Weak<Writer>>,
    readers: Vec<Weak<Reader>>,
    watchers: Vec<Weak<Watcher>>,
}

impl Registry {
    fn lock() -> std::sync::MutexGuard<'static, Registry> {
        let mut registry = REGISTRY.lock().expect("in-process registry");
        registry.writers.retain(|w| w.strong_count() > 0);
        registry.readers.retain(|r| r.strong_count() > 0);
        registry.watchers.retain(|w| w.strong_count() > 0);
        registry
    }

    fn writers(&self) -> impl Iterator<Item = Arc<Writer>> + '_ {
        self.writers.iter().filter_map(Weak::upgrade)
    }

    fn readers(&self) -> impl Iterator<Item = Arc<Reader>> + '_ {
        self.readers.iter().filter_map(Weak::upgrade)
    }
}

struct Writer {
    guid: GUID,
    /// The DDS topic name, `rt/...`, and the ROS type name: DDS matches both.
    topic: String,
    type_name: &'static str,
    /// How many samples a latched writer keeps for late joiners (0: volatile).
    latched_depth: usize,
    /// The QoS its writer offers, which a reader's request must be satisfied by.
    offered: QosPolicies,
    world: World,
    state: Mutex<State>,
}

#[derive(Default)]
struct State {
    inboxes: Vec<Weak<Inbox>>,
    history: VecDeque<Sample>,
}

impl Writer {
    fn state(&self) -> std::sync::MutexGuard<'_, State> {
        let mut state = self.state.lock().expect("in-process writer");
        state.inboxes.retain(|i| i.strong_count() > 0);
        state
    }

    /// This process's subscriptions and taps, and the readers of other processes.
    fn readers(&self, dds_type: &str) -> usize {
        self.state().inboxes.len() + self.remote_readers(dds_type)
    }

    /// Readers that the middleware must serve: those not of this process that match this
    /// writer.
    fn remote_readers(&self, dds_type: &str) -> usize {
        match &self.world {
            World::Dds(participant) => self.dds_readers(participant, dds_type),
            // rmw_zenoh matches by topic and type alone; a session's own subscriptions are
            // this process's.
            World::Zenoh(session) => {
                let ros_topic = self.topic.strip_prefix("rt").unwrap_or(&self.topic);
                session.graph().count(
                    a2v_zenoh::EntityKind::Subscription,
                    ros_topic,
                    Some(session.zid()),
                )
            }
        }
    }

    /// The DDS readers of other processes that DDS matches with this writer: the topic, the
    /// type, and a QoS request the writer's offer satisfies (a reader that asks a volatile
    /// writer for transient-local durability hears nothing of it, so it must not count as one
    /// waited for).
    fn dds_readers(&self, participant: &DomainParticipant, dds_type: &str) -> usize {
        let matches = |r: &SubscriptionBuiltinTopicData| {
            *r.topic_name() == self.topic
                && r.type_name() == dds_type
                && self.offered.compliance_failure_wrt(&r.qos()).is_none()
        };
        let on_topic: Vec<GUID> = participant
            .discovered_readers()
            .iter()
            .filter(|r| matches(&r.subscription_topic_data))
            .map(|r| r.reader_proxy.remote_reader_guid)
            .collect();
        if on_topic.is_empty() {
            return 0;
        }
        let registry = Registry::lock();
        on_topic
            .iter()
            .filter(|&&guid| !registry.readers().any(|r| r.guid == guid))
            .count()
    }

    /// From now on `inbox` gets what this writer publishes, after its history if asked.
    fn attach(&self, inbox: &Arc<Inbox>, with_history: bool) {
        let mut state = self.state();
        if with_history {
            state.history.iter().for_each(|s| inbox.push(s.clone()));
        }
        state.inboxes.push(Arc::downgrade(inbox));
    }
}

/// A subscription of this process, for writers to find.
struct Reader {
    /// Its DDS reader's, so that writers do not count it among the readers DDS must serve.
    guid: GUID,
    domain: u16,
    topic: String,
    type_name: &'static str,
    with_history: bool,
    /// The QoS its DDS reader requests.
    requested: QosPolicies,
    inbox: Arc<Inbox>,
}

impl Reader {
    fn hears(&self, writer: &Writer) -> bool {
        self.domain == writer.world.domain()
            && self.topic == writer.topic
            && self.type_name == writer.type_name
            && writer
                .offered
                .compliance_failure_wrt(&self.requested)
                .is_none()
    }
}

/// A writer as discovery describes it (this module's own are described the same way).
pub struct WriterInfo {
    pub guid: GUID,
    /// The DDS topic name, `rt/...`.
    pub topic: String,
    /// The DDS type name, `pkg::msg::dds_::Name_`.
    pub dds_type_name: String,
    pub offered: QosPolicies,
}

impl Writer {
    fn info(&self) -> Option<WriterInfo> {
        Some(WriterInfo {
            guid: self.guid,
            topic: self.topic.clone(),
            dds_type_name: a2v_msgs::dds_type_name(self.type_name)?,
            offered: self.offered.clone(),
        })
    }
}

/// A recorder's standing order: every writer of this process on its domain that it wants.
struct Watcher {
    domain: u16,
    wants: Box<dyn Fn(&WriterInfo) -> bool + Send + Sync>,
    feed: tokio::sync::mpsc::UnboundedSender<(WriterInfo, Tap)>,
}

impl Watcher {
    /// Taps `writer` for this watcher if it wants it.
    fn offer(&self, writer: &Writer) {
        let Some(info) = writer.info() else { return };
        if self.domain == writer.world.domain() && (self.wants)(&info) {
            let inbox = Inbox::new(DEPTH);
            writer.attach(&inbox, true);
            // A closed feed is a recording that ended: nothing to tap for.
            let _ = self.feed.send((info, Tap { inbox }));
        }
    }
}

/// Taps, for a recorder, each writer of this process on `domain` that `wants` accepts: those
/// live now, and each one created later as it is created, so that none of their samples is
/// missed whichever node of a launch is configured first. Taps end when the feed is dropped.
pub fn tap_writers(
    domain: u16,
    wants: impl Fn(&WriterInfo) -> bool + Send + Sync + 'static,
) -> TapFeed {
    let (feed, taps) = tokio::sync::mpsc::unbounded_channel();
    let watcher = Arc::new(Watcher {
        domain,
        wants: Box::new(wants),
        feed,
    });
    let mut registry = Registry::lock();
    registry.writers().for_each(|w| watcher.offer(&w));
    registry.watchers.push(Arc::downgrade(&watcher));
    TapFeed {
        _watcher: watcher,
        taps,
    }
}

/// The writers [`tap_writers`] taps, each with its tap, as they come.
pub struct TapFeed {
    _watcher: Arc<Watcher>,
    taps: tokio::sync::mpsc::UnboundedReceiver<(WriterInfo, Tap)>,
}

impl TapFeed {
    /// The next writer tapped (waits for one to be created).
    pub async fn next(&mut self) -> (WriterInfo, Tap) {
        // The feed's sender lives in the watcher this holds, so it never closes.
        match self.taps.recv().await {
            Some(tapped) => tapped,
            None => std::future::pending().await,
        }
    }
}

/// Whether `guid` names a live writer of this process.
pub fn is_local(guid: GUID) -> bool {
    Registry::lock().writers().any(|w| w.guid == guid)
}

fn is_local_gid(gid: Gid) -> bool {
    Registry::lock().writers().any(|w| Gid::from(w.guid) == gid)
}

/// A tapped writer's samples, in the order published.
pub struct Tap {
    inbox: Arc<Inbox>,
}

impl Tap {
    /// The next sample, when there is one.
    pub async fn recv(&self) -> Sample {
        self.inbox.pop().await
    }

    /// The next sample if one is waiting.
    pub fn try_recv(&self) -> Option<Sample> {
        self.inbox.try_pop()
    }

    /// The oldest samples dropped so far because the tap was full.
    pub fn dropped(&self) -> u64 {
        self.inbox.dropped.load(Ordering::Relaxed)
    }
}

/// A node's publisher: this process's subscriptions and taps, and DDS or Zenoh for the world.
pub struct Publisher<M: Message> {
    outlet: Outlet<M>,
    writer: Arc<Writer>,
    sequence: AtomicI64,
}

impl<M: Message> Publisher<M> {
    /// `topic` is the DDS topic name, `rt/...`, also over Zenoh (where it names the writer).
    pub(crate) fn new(outlet: Outlet<M>, qos: &QosProfile, topic: &str) -> Self {
        let latched_depth = match (qos.durability, qos.history) {
            (Durability::TransientLocal, History::KeepLast { depth }) => depth.clamp(1, DEPTH),
            (Durability::TransientLocal, History::KeepAll) => DEPTH,
            _ => 0,
        };
        let (guid, world) = match &outlet {
            Outlet::Dds(dds, participant) => (dds.guid(), World::Dds(participant.clone())),
            Outlet::Zenoh(zenoh, session) => {
                (zenoh_guid(zenoh.gid()), World::Zenoh(session.clone()))
            }
        };
        let writer = Arc::new(Writer {
            guid,
            topic: topic.to_owned(),
            type_name: M::TYPE_NAME,
            latched_depth,
            offered: QosPolicies::from(qos),
            world,
            state: Mutex::default(),
        });
        let mut registry = Registry::lock();
        for reader in registry.readers().filter(|r| r.hears(&writer)) {
            writer.attach(&reader.inbox, reader.with_history);
        }
        for watcher in registry.watchers.iter().filter_map(Weak::upgrade) {
            watcher.offer(&writer);
        }
        registry.writers.push(Arc::downgrade(&writer));
        Publisher {
            outlet,
            writer,
            sequence: AtomicI64::new(0),
        }
    }

    pub fn guid(&self) -> GUID {
        self.writer.guid
    }

    /// This process's subscriptions and taps, and the readers of other processes that match
    /// this writer.
    pub fn subscription_count(&self) -> usize {
        self.writer.readers(&M::dds_type_name())
    }

    /// [`Publisher::subscription_count`] as a function that outlives this borrow (a node's
    /// wiring counts its publishers' readers with it).
    pub(crate) fn reader_counter(&self) -> impl Fn() -> usize + Send + Sync + 'static {
        // Weak: the count must not keep a dropped publisher's writer in the registry.
        let (writer, dds_type) = (Arc::downgrade(&self.writer), M::dds_type_name());
        move || writer.upgrade().map_or(0, |w| w.readers(&dds_type))
    }

    /// Publishes `message` to this process's subscriptions and taps, and to the middleware
    /// where a reader of another process is on the topic or the topic is latched.
    pub async fn async_publish(&self, message: M) -> Result<(), WriteError<M>> {
        let latched = self.writer.latched_depth > 0;
        let local = latched || !self.writer.state().inboxes.is_empty();
        let remote = latched || self.writer.remote_readers(&M::dds_type_name()) > 0;
        // Serialized once for both, where either takes CDR (DDS serializes its own).
        let takes_cdr = local || (remote && matches!(self.outlet, Outlet::Zenoh(..)));
        let cdr = takes_cdr.then(|| Arc::new(a2v_msgs::to_cdr(&message)));
        if let (true, Some(cdr)) = (local, &cdr) {
            let sequence = self.sequence.fetch_add(1, Ordering::Relaxed) + 1;
            self.deliver(Sample {
                writer: self.writer.guid,
                sequence,
                publish_time: now_nanos(),
                cdr: cdr.clone(),
            });
        }
        if !remote {
            return Ok(());
        }
        match &self.outlet {
            Outlet::Dds(dds, _) => dds.async_publish(message).await,
            Outlet::Zenoh(zenoh, _) => {
                let cdr = cdr.map_or_else(|| a2v_msgs::to_cdr(&message), Arc::unwrap_or_clone);
                zenoh.put(cdr).await.map_err(|e| WriteError::Middleware {
                    reason: format!("{e:#}"),
                    data: message,
                })
            }
        }
    }

    fn deliver(&self, sample: Sample) {
        let depth = self.writer.latched_depth;
        let mut state = self.writer.state();
        for inbox in state.inboxes.iter().filter_map(Weak::upgrade) {
            inbox.push(sample.clone());
        }
        if depth > 0 {
            if state.history.len() == depth {
                state.history.pop_front();
            }
            state.history.push_back(sample);
        }
    }
}

/// A node's subscription: this process's writers directly, the others' over DDS or Zenoh.
pub struct Subscription<M: Message> {
    inlet: Inlet<M>,
    reader: Arc<Reader>,
}

impl<M: Message> Subscription<M> {
    /// `topic` is the DDS topic name, `rt/...`, as for [`Publisher::new`].
    pub(crate) fn new(inlet: Inlet<M>, qos: &QosProfile, topic: &str) -> Self {
        let depth = match qos.history {
            History::KeepLast { depth } => depth,
            History::KeepAll => DEPTH,
        };
        let with_history = qos.durability == Durability::TransientLocal;
        let (guid, domain) = match &inlet {
            Inlet::Dds(dds, participant) => (dds.guid(), participant.domain_id()),
            Inlet::Zenoh(zenoh, session) => (zenoh_guid(zenoh.gid()), session.domain()),
        };
        let reader = Arc::new(Reader {
            guid,
            domain,
            topic: topic.to_owned(),
            type_name: M::TYPE_NAME,
            with_history,
            requested: QosPolicies::from(qos),
            inbox: Inbox::new(depth),
        });
        let mut registry = Registry::lock();
        for writer in registry.writers().filter(|w| reader.hears(w)) {
            writer.attach(&reader.inbox, with_history);
        }
        registry.readers.push(Arc::downgrade(&reader));
        Subscription { inlet, reader }
    }

    /// Messages of this process's writers dropped so far, the oldest first, because more
    /// arrived than the QoS depth keeps before they were read.
    pub fn dropped(&self) -> u64 {
        self.reader.inbox.dropped.load(Ordering::Relaxed)
    }

    /// Messages as they arrive, from this process and over the middleware.
    pub fn async_stream(&self) -> impl Stream<Item = ReadResult<(M, MessageInfo)>> + '_ {
        let remote = match &self.inlet {
            Inlet::Dds(dds, _) => dds.async_stream().left_stream(),
            Inlet::Zenoh(zenoh, _) => futures::stream::unfold(zenoh, |zenoh| async move {
                let received = zenoh.recv().await?;
                Some((received.map_err(|e| format!("{e:#}")), zenoh))
            })
            .map(|received| match received {
                Ok(r) => decode::<M>(Sample {
                    writer: zenoh_guid(r.attachment.gid),
                    sequence: r.attachment.sequence,
                    publish_time: r.attachment.source_time.max(0) as u64,
                    cdr: Arc::new(r.cdr),
                }),
                Err(reason) => Err(ReadError::Middleware { reason }),
            })
            .right_stream(),
        };
        // What this process's writers send is had from them directly.
        let remote = remote.filter(|r| {
            std::future::ready(!matches!(r, Ok((_, info)) if is_local_gid(info.publisher_gid())))
        });
        let inbox = &self.reader.inbox;
        let in_process = futures::stream::unfold((), move |()| async move {
            Some((decode::<M>(inbox.pop().await), ()))
        });
        futures::stream::select(remote, in_process)
    }
}

fn decode<M: Message>(sample: Sample) -> ReadResult<(M, MessageInfo)> {
    let message = a2v_msgs::from_cdr::<M>(&sample.cdr).map_err(|e| ReadError::Deserialization {
        reason: e.to_string(),
    })?;
    let time = |nanos: u64| Some(ROSTime::from_nanos(nanos as i64));
    Ok((
        message,
        MessageInfo::new(
            time(now_nanos()),
            time(sample.publish_time),
            sample.sequence,
            Gid::from(sample.writer),
            None,
        ),
    ))
}

fn now_nanos() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

#[cfg(test)]
mod tests;
