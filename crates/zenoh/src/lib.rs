//! ROS 2 over Zenoh, as rmw_zenoh (ROS 2 Jazzy's Zenoh RMW) maps it: each topic's samples on
//! one key expression (`<domain>/<topic>/<type>/<type hash>`), the CDR payload as DDS carries
//! it, an attachment with sequence number, time stamp and GID, and the ROS graph as liveliness
//! tokens under `@ros2_lv`. Transient local is Zenoh's advanced publisher (a cache late
//! subscribers query) and subscriber (which queries it), as in rmw_zenoh.
//!
//! Services are queryables that answer each call (see [`service`]).
//!
//! Raw CDR in and out: the user serializes (a recorder need not decode at all).

pub mod attachment;
pub mod config;
pub mod graph;
pub mod keys;
pub mod service;

use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use std::sync::Arc;

use anyhow::{anyhow, Context as _, Result};
use sha2::{Digest, Sha256};
use zenoh::handlers::FifoChannelHandler;
use zenoh::liveliness::LivelinessToken;
use zenoh::qos::{CongestionControl, Reliability};
use zenoh::sample::Sample;
use zenoh::Wait as _;
use zenoh_ext::{
    AdvancedPublisher, AdvancedPublisherBuilderExt as _, AdvancedSubscriber,
    AdvancedSubscriberBuilderExt as _, CacheConfig, HistoryConfig,
};

pub use attachment::Attachment;
pub use graph::Graph;
pub use keys::{EntityKind, Qos, TopicInfo};
pub use service::{Request, Server};

/// Zenoh's errors (boxed) as anyhow's, with what was being done.
fn z<T>(result: zenoh::Result<T>, doing: impl FnOnce() -> String) -> Result<T> {
    result.map_err(|e| anyhow!("{}: {e}", doing()))
}

/// A Zenoh router, as `rmw_zenohd` is: the sessions of a host find each other through it.
/// Runs until closed or dropped; [`config::router_from_env`] configures it as rmw_zenohd is.
pub async fn router(config: zenoh::Config) -> Result<zenoh::Session> {
    z(zenoh::open(config).await, || {
        "cannot start the Zenoh router".into()
    })
}

/// One Zenoh session, as an rmw_zenoh context: the nodes of a process share it.
#[derive(Clone)]
pub struct Session {
    inner: Arc<SessionInner>,
}

struct SessionInner {
    session: zenoh::Session,
    domain: u16,
    zid: String,
    next_node: AtomicU64,
    graph: Graph,
}

impl Session {
    /// A peer session on `domain`, configured from the environment (see [`config`]).
    ///
    /// Declarations here and on nodes block until Zenoh has made them (briefly: no network
    /// round trip), so that nodes can be built outside async code; inside it, they need Tokio's
    /// multi-threaded runtime, as Zenoh does.
    pub fn open(domain: u16) -> Result<Session> {
        Session::with_config(domain, config::session_from_env()?)
    }

    pub fn with_config(domain: u16, config: zenoh::Config) -> Result<Session> {
        let session = z(zenoh::open(config).wait(), || {
            "cannot open a Zenoh session".into()
        })?;
        let zid = session.zid().to_string();
        let graph = Graph::watch(&session, domain)?;
        Ok(Session {
            inner: Arc::new(SessionInner {
                session,
                domain,
                zid,
                next_node: AtomicU64::new(0),
                graph,
            }),
        })
    }

    pub fn domain(&self) -> u16 {
        self.inner.domain
    }

    /// The ROS graph this session sees: every node and endpoint's token on its domain.
    pub fn graph(&self) -> &Graph {
        &self.inner.graph
    }

    /// The Zenoh routers this session is connected to.
    pub fn routers(&self) -> usize {
        self.inner.session.info().routers_zid().wait().count()
    }

    /// Whether a router is connected, checked as rmw_zenoh checks (`ZENOH_ROUTER_CHECK_ATTEMPTS`):
    /// `attempts` times a second apart; 0, until one is; below 0, not at all (true).
    pub fn router_check(&self, attempts: i64) -> bool {
        let mut tried = 0;
        loop {
            if attempts < 0 || self.routers() > 0 {
                return true;
            }
            tried += 1;
            if attempts > 0 && tried >= attempts {
                return false;
            }
            std::thread::sleep(std::time::Duration::from_secs(1));
        }
    }

    /// This session's Zenoh id, as its tokens name it.
    pub fn zid(&self) -> &str {
        &self.inner.zid
    }

    /// Declares a node: its token makes it seen by `ros2 node list`.
    pub fn node(&self, enclave: &str, namespace: &str, name: &str) -> Result<Node> {
        let node_id = self.inner.next_node.fetch_add(1, Ordering::Relaxed);
        let ids = keys::EntityIds {
            zid: self.inner.zid.clone(),
            node_id,
            entity_id: node_id,
            enclave: enclave.to_owned(),
            namespace: namespace.to_owned(),
            node: name.to_owned(),
        };
        let token = self.token(keys::liveliness_key(
            self.domain(),
            &ids,
            EntityKind::Node,
            None,
        ))?;
        Ok(Node {
            session: self.clone(),
            ids,
            // Entity ids follow the node's own, which the node token takes.
            next_entity: AtomicU64::new(node_id + 1),
            _token: token,
        })
    }

    fn token(&self, key: String) -> Result<LivelinessToken> {
        let declared = self.inner.session.liveliness().declare_token(&key).wait();
        z(declared, || {
            format!("cannot declare the liveliness token {key}")
        })
    }
}

/// The GID this crate gives the endpoint of a liveliness token: a GID need only be unique and
/// stable for the endpoint, and the token's digest is (rmw_zenoh's own endpoints hash theirs
/// otherwise, and say it in their attachments).
pub fn gid_of(token_key: &str) -> [u8; 16] {
    let digest = Sha256::digest(token_key.as_bytes());
    digest[..16].try_into().expect("16 of 32 bytes")
}

/// A node of a session: it numbers its endpoints and names them in their tokens.
pub struct Node {
    session: Session,
    ids: keys::EntityIds,
    next_entity: AtomicU64,
    _token: LivelinessToken,
}

impl Node {
    /// The session the node is of.
    pub fn session(&self) -> &Session {
        &self.session
    }

    fn endpoint(&self, kind: EntityKind, topic: &TopicInfo) -> (String, [u8; 16]) {
        let ids = keys::EntityIds {
            entity_id: self.next_entity.fetch_add(1, Ordering::Relaxed),
            ..self.ids.clone()
        };
        let key = keys::liveliness_key(self.session.domain(), &ids, kind, Some(topic));
        let gid = gid_of(&key);
        (key, gid)
    }

    fn data_key(&self, topic: &TopicInfo) -> String {
        keys::topic_key(
            self.session.domain(),
            &topic.name,
            &topic.dds_type,
            &topic.type_hash,
        )
    }

    /// A publisher: reliable QoS blocks while the network is congested rather than dropping;
    /// transient local keeps the newest `depth` samples for late subscribers.
    pub fn publisher(&self, topic: TopicInfo) -> Result<Publisher> {
        let (token_key, gid) = self.endpoint(EntityKind::Publisher, &topic);
        let key = self.data_key(&topic);
        let (congestion, reliability) = if topic.qos.reliable {
            (CongestionControl::Block, Reliability::Reliable)
        } else {
            (CongestionControl::Drop, Reliability::BestEffort)
        };
        let builder = self
            .session
            .inner
            .session
            .declare_publisher(key.clone())
            .congestion_control(congestion)
            .reliability(reliability)
            .advanced();
        let builder = if topic.qos.transient_local {
            builder
                .cache(CacheConfig::default().max_samples(topic.qos.kept()))
                .publisher_detection()
        } else {
            builder
        };
        let publisher = z(builder.wait(), || {
            format!("cannot declare a publisher on {key}")
        })?;
        let token = self.session.token(token_key)?;
        Ok(Publisher {
            publisher,
            gid,
            sequence: AtomicI64::new(0),
            topic,
            _token: token,
        })
    }

    /// A subscription; transient local asks the publishers it finds for what they keep.
    pub fn subscriber(&self, topic: TopicInfo) -> Result<Subscriber> {
        let (token_key, gid) = self.endpoint(EntityKind::Subscription, &topic);
        // Any hash: a peer built from other message sources still names the type.
        let key = keys::topic_key(self.session.domain(), &topic.name, &topic.dds_type, "*");
        let builder = self
            .session
            .inner
            .session
            .declare_subscriber(key.clone())
            .advanced();
        let builder = if topic.qos.transient_local {
            builder.history(
                HistoryConfig::default()
                    .detect_late_publishers()
                    .max_samples(topic.qos.kept()),
            )
        } else {
            builder
        };
        let subscriber = z(builder.wait(), || {
            format!("cannot declare a subscriber on {key}")
        })?;
        let token = self.session.token(token_key)?;
        Ok(Subscriber {
            subscriber,
            gid,
            topic,
            _token: token,
        })
    }
}

pub struct Publisher {
    publisher: AdvancedPublisher<'static>,
    gid: [u8; 16],
    sequence: AtomicI64,
    topic: TopicInfo,
    _token: LivelinessToken,
}

impl Publisher {
    pub fn gid(&self) -> [u8; 16] {
        self.gid
    }

    pub fn topic(&self) -> &TopicInfo {
        &self.topic
    }

    /// Puts one CDR payload (encapsulation header included), stamped now.
    pub async fn put(&self, cdr: Vec<u8>) -> Result<()> {
        let attachment = Attachment {
            sequence: self.sequence.fetch_add(1, Ordering::Relaxed) + 1,
            source_time: now_ns(),
            gid: self.gid,
        };
        let put = self
            .publisher
            .put(cdr)
            .attachment(attachment.to_bytes())
            .await;
        z(put, || {
            format!("cannot put on {}", self.publisher.key_expr())
        })
    }
}

/// Nanoseconds since the epoch, as attachments stamp.
fn now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

/// A sample as received: its CDR payload and what its attachment says.
#[derive(Clone, Debug)]
pub struct Received {
    pub cdr: Vec<u8>,
    pub attachment: Attachment,
}

pub struct Subscriber {
    subscriber: AdvancedSubscriber<FifoChannelHandler<Sample>>,
    gid: [u8; 16],
    topic: TopicInfo,
    _token: LivelinessToken,
}

impl Subscriber {
    pub fn gid(&self) -> [u8; 16] {
        self.gid
    }

    pub fn topic(&self) -> &TopicInfo {
        &self.topic
    }

    /// The next sample (None once the subscriber is closed); an error names what was wrong
    /// with one that was not rmw_zenoh's (no attachment, or a malformed one), and the next
    /// call goes on.
    pub async fn recv(&self) -> Option<Result<Received>> {
        let sample = self.subscriber.recv_async().await.ok()?;
        Some(received(&sample))
    }
}

fn received(sample: &Sample) -> Result<Received> {
    let attachment = sample
        .attachment()
        .with_context(|| format!("a sample on {} has no attachment", sample.key_expr()))?;
    let attachment = Attachment::from_bytes(attachment)
        .with_context(|| format!("a sample on {}", sample.key_expr()))?;
    Ok(Received {
        cdr: sample.payload().to_bytes().into_owned(),
        attachment,
    })
}
