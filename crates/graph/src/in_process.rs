//! Delivery inside one process, beside DDS. Every publisher a node makes also offers its
//! messages, as the CDR payload DDS would carry, to readers in the same process that tap it
//! (the recorder of a launched graph). A tapped sample skips the loopback round trip, RTPS
//! fragmentation and reassembly: in the demo graph that was about a quarter of all CPU time.
//!
//! A tap is per writer, named by its GUID, so a reader can tell the writers it may tap (this
//! process's) from those it must hear over DDS (and drop from a DDS reader the samples of the
//! writers it taps). A tapped writer of a latched topic hands a new tap its history first, as
//! DDS does for a late-joining transient-local reader.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex, Weak};

use a2v_msgs::Message;
use ros2_client::qos::{Durability, History};
use ros2_client::{Node, QosProfile, WriteError};
use rustdds::GUID;
use tokio::sync::mpsc;

/// One message as published: its CDR payload (encapsulation header included) and when.
#[derive(Clone, Debug)]
pub struct Sample {
    /// Nanoseconds since the epoch, as DDS's source timestamp.
    pub publish_time: u64,
    pub cdr: Arc<Vec<u8>>,
}

/// Samples a tap holds before it drops the newest: as deep as the recorder's DDS readers.
const TAP_DEPTH: usize = 1000;

/// The writers of this process, for taps.
static WRITERS: Mutex<Vec<Weak<Writer>>> = Mutex::new(Vec::new());

struct Writer {
    guid: GUID,
    /// How many samples a latched writer keeps for new taps (0: volatile).
    latched_depth: usize,
    state: Mutex<State>,
}

#[derive(Default)]
struct State {
    taps: Vec<mpsc::Sender<Sample>>,
    history: VecDeque<Sample>,
    dropped: u64,
}

/// A tapped writer's samples, in the order published.
pub struct Tap {
    receiver: mpsc::Receiver<Sample>,
    writer: Arc<Writer>,
}

impl Tap {
    /// The next sample; None once the writer is gone.
    pub async fn recv(&mut self) -> Option<Sample> {
        self.receiver.recv().await
    }

    /// The next sample if one is waiting.
    pub fn try_recv(&mut self) -> Option<Sample> {
        self.receiver.try_recv().ok()
    }

    /// Samples dropped so far because a tap was full.
    pub fn dropped(&self) -> u64 {
        self.writer.state.lock().expect("tap state").dropped
    }
}

/// Whether `guid` names a live writer of this process.
pub fn is_local(guid: GUID) -> bool {
    find(guid).is_some()
}

/// Taps the writer `guid` of this process: every sample it publishes from now on, after the
/// history of a latched writer. None if no writer of this process has that GUID.
pub fn tap(guid: GUID) -> Option<Tap> {
    let writer = find(guid)?;
    let (sender, receiver) = mpsc::channel(TAP_DEPTH);
    {
        let mut state = writer.state.lock().expect("tap state");
        for sample in &state.history {
            // A new channel holds the whole history: it is never deeper than TAP_DEPTH.
            let _ = sender.try_send(sample.clone());
        }
        state.taps.push(sender);
    }
    Some(Tap { receiver, writer })
}

fn find(guid: GUID) -> Option<Arc<Writer>> {
    let mut writers = WRITERS.lock().expect("in-process writers");
    writers.retain(|w| w.strong_count() > 0);
    writers.iter().filter_map(Weak::upgrade).find(|w| w.guid == guid)
}

/// A node's publisher: DDS for the world, and this process's taps.
pub struct Publisher<M: Message> {
    dds: ros2_client::Publisher<M>,
    writer: Arc<Writer>,
}

impl<M: Message> Publisher<M> {
    pub(crate) fn new(dds: ros2_client::Publisher<M>, qos: &QosProfile) -> Self {
        let latched_depth = match (qos.durability, qos.history) {
            (Durability::TransientLocal, History::KeepLast { depth }) => depth.clamp(1, TAP_DEPTH),
            (Durability::TransientLocal, History::KeepAll) => TAP_DEPTH,
            _ => 0,
        };
        let writer = Arc::new(Writer { guid: dds.guid(), latched_depth, state: Mutex::default() });
        WRITERS.lock().expect("in-process writers").push(Arc::downgrade(&writer));
        Publisher { dds, writer }
    }

    pub fn guid(&self) -> GUID {
        self.dds.guid()
    }

    /// Matched DDS readers and this process's taps.
    pub fn subscription_count(&self, node: &Node) -> usize {
        let mut state = self.writer.state.lock().expect("tap state");
        state.taps.retain(|t| !t.is_closed());
        self.dds.get_subscription_count(node) + state.taps.len()
    }

    /// Publishes `message` on DDS and to every tap.
    pub async fn async_publish(&self, message: M) -> Result<(), WriteError<M>> {
        let sample = self.wants_samples().then(|| Sample { publish_time: now_nanos(), cdr: Arc::new(a2v_msgs::to_cdr(&message)) });
        self.dds.async_publish(message).await?;
        if let Some(sample) = sample {
            self.deliver(sample);
        }
        Ok(())
    }

    fn wants_samples(&self) -> bool {
        self.writer.latched_depth > 0 || !self.writer.state.lock().expect("tap state").taps.is_empty()
    }

    fn deliver(&self, sample: Sample) {
        let mut state = self.writer.state.lock().expect("tap state");
        if self.writer.latched_depth > 0 {
            if state.history.len() == self.writer.latched_depth {
                state.history.pop_front();
            }
            state.history.push_back(sample.clone());
        }
        let mut dropped = 0;
        state.taps.retain(|tap| match tap.try_send(sample.clone()) {
            Ok(()) => true,
            Err(mpsc::error::TrySendError::Full(_)) => {
                dropped += 1;
                true
            }
            Err(mpsc::error::TrySendError::Closed(_)) => false,
        });
        state.dropped += dropped;
    }
}

fn now_nanos() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{qos, Discovery, DiscoveryRange, Node, NodeArgs, Shutdown};
    use a2v_msgs::std_msgs;

    fn node(name: &str) -> Node {
        let discovery = Discovery { domain_id: 120, range: DiscoveryRange::Localhost, static_peers: vec![], receive_buffer: 1 << 20 };
        Node::new(&crate::context(&discovery).unwrap(), name, &[], &NodeArgs::default(), Shutdown::new()).unwrap()
    }

    fn text(data: impl ToString) -> std_msgs::String {
        std_msgs::String { data: data.to_string() }
    }

    fn read(sample: Sample) -> String {
        a2v_msgs::from_cdr::<std_msgs::String>(&sample.cdr).unwrap().data
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_tap_gets_what_is_published_after_it_in_order_and_counts_as_a_subscriber() {
        let mut node = node("volatile_talker");
        let publisher = node.publisher::<std_msgs::String>("/in_process/volatile", qos::reliable()).unwrap();
        let guid = publisher.guid();
        assert!(is_local(guid));
        assert_eq!(publisher.subscription_count(node.ros()), 0);
        publisher.async_publish(text("before the tap")).await.unwrap();

        let mut tap = tap(guid).unwrap();
        assert_eq!(publisher.subscription_count(node.ros()), 1);
        for i in 0..TAP_DEPTH + 3 {
            publisher.async_publish(text(i)).await.unwrap();
        }
        assert_eq!(tap.dropped(), 3, "a full tap drops the newest");
        let got: Vec<String> = std::iter::from_fn(|| tap.try_recv()).map(read).collect();
        assert_eq!(got, (0..TAP_DEPTH).map(|i| i.to_string()).collect::<Vec<_>>());

        drop(tap);
        assert_eq!(publisher.subscription_count(node.ros()), 0, "a dropped tap no longer counts");
        drop(publisher);
        assert!(!is_local(guid) && super::tap(guid).is_none(), "a dropped writer is no longer this process's");
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_latched_writer_hands_a_new_tap_its_history_first() {
        let mut node = node("latched_talker");
        let depth_2 = qos::latched().history(ros2_client::qos::History::KeepLast { depth: 2 });
        let publisher = node.publisher::<std_msgs::String>("/in_process/latched", depth_2).unwrap();
        for word in ["a", "b", "c"] {
            publisher.async_publish(text(word)).await.unwrap();
        }
        let mut tap = tap(publisher.guid()).unwrap();
        publisher.async_publish(text("d")).await.unwrap();
        let got: Vec<String> = std::iter::from_fn(|| tap.try_recv()).map(read).collect();
        assert_eq!(got, ["b", "c", "d"]);
    }
}
