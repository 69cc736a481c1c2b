//! rmw_zenoh's names for things: the key expression a topic's samples travel on, and the
//! liveliness tokens by which nodes, publishers and subscriptions announce themselves (the
//! ROS graph), with their QoS in rmw_zenoh's compact form. Pure strings, no session.

/// Where every liveliness token lives.
pub const ADMIN_SPACE: &str = "@ros2_lv";

/// The data key of a topic: `<domain>/<name without its outer slashes>/<DDS type>/<hash>`.
pub fn topic_key(domain: u16, topic: &str, dds_type: &str, type_hash: &str) -> String {
    format!(
        "{domain}/{}/{dds_type}/{type_hash}",
        topic.trim_matches('/')
    )
}

/// A name inside a liveliness token: slashes become `%` (a key expression has no empty
/// chunks), the empty name a lone `%`.
pub fn mangle(name: &str) -> String {
    if name.is_empty() {
        "%".into()
    } else {
        name.replace('/', "%")
    }
}

pub fn demangle(name: &str) -> String {
    name.replace('%', "/")
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EntityKind {
    Node,
    Publisher,
    Subscription,
    ServiceServer,
    ServiceClient,
}

impl EntityKind {
    pub fn code(self) -> &'static str {
        match self {
            EntityKind::Node => "NN",
            EntityKind::Publisher => "MP",
            EntityKind::Subscription => "MS",
            EntityKind::ServiceServer => "SS",
            EntityKind::ServiceClient => "SC",
        }
    }

    fn from_code(code: &str) -> Option<Self> {
        [
            EntityKind::Node,
            EntityKind::Publisher,
            EntityKind::Subscription,
            EntityKind::ServiceServer,
            EntityKind::ServiceClient,
        ]
        .into_iter()
        .find(|k| k.code() == code)
    }
}

/// The QoS that rmw_zenoh writes into a token (deadline, lifespan and liveliness are always
/// their defaults here).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Qos {
    pub reliable: bool,
    pub transient_local: bool,
    pub keep_all: bool,
    pub depth: usize,
}

impl Qos {
    /// rmw_zenoh's form, `<rel>:<dur>:<hist>,<depth>:<deadline>:<lifespan>:<liveliness>`, each
    /// policy empty where it is rmw's default (reliable, volatile, keep last) and its code
    /// (rmw's enum value) otherwise; the depth always written.
    pub fn encode(&self) -> String {
        format!(
            "{}:{}:{},{}:,:,:,,",
            if self.reliable { "" } else { "2" },
            if self.transient_local { "1" } else { "" },
            if self.keep_all { "2" } else { "" },
            self.depth
        )
    }

    /// How many samples a history of this QoS holds.
    pub fn kept(&self) -> usize {
        if self.keep_all {
            usize::MAX
        } else {
            self.depth.max(1)
        }
    }

    pub fn decode(text: &str) -> Option<Qos> {
        let groups: Vec<&str> = text.split(':').collect();
        let [reliability, durability, history, ..] = groups[..] else {
            return None;
        };
        if groups.len() != 6 {
            return None;
        }
        let (kind, depth) = history.split_once(',')?;
        Some(Qos {
            reliable: matches!(reliability, "" | "1"),
            transient_local: durability == "1",
            keep_all: kind == "2",
            depth: if depth.is_empty() {
                10
            } else {
                depth.parse().ok()?
            },
        })
    }
}

/// Who an entity is: its session (the Zenoh id), its node's and its own number there, and the
/// node's enclave, namespace and name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EntityIds {
    pub zid: String,
    pub node_id: u64,
    pub entity_id: u64,
    pub enclave: String,
    pub namespace: String,
    pub node: String,
}

/// What a publisher or subscription is on.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TopicInfo {
    pub name: String,
    pub dds_type: String,
    pub type_hash: String,
    pub qos: Qos,
}

/// The liveliness token of a node (no topic) or of an endpoint:
/// `@ros2_lv/<domain>/<zid>/<node id>/<entity id>/<kind>/<enclave>/<namespace>/<node>`, then for
/// an endpoint `/<topic>/<DDS type>/<hash>/<qos>`.
pub fn liveliness_key(
    domain: u16,
    ids: &EntityIds,
    kind: EntityKind,
    topic: Option<&TopicInfo>,
) -> String {
    let mut key = format!(
        "{ADMIN_SPACE}/{domain}/{}/{}/{}/{}/{}/{}/{}",
        ids.zid,
        ids.node_id,
        ids.entity_id,
        kind.code(),
        mangle(&ids.enclave),
        mangle(&ids.namespace),
        mangle(&ids.node)
    );
    if let Some(t) = topic {
        key += &format!(
            "/{}/{}/{}/{}",
            mangle(&t.name),
            mangle(&t.dds_type),
            t.type_hash,
            t.qos.encode()
        );
    }
    key
}

/// A liveliness token read back.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Entity {
    pub domain: u16,
    pub kind: EntityKind,
    pub ids: EntityIds,
    pub topic: Option<TopicInfo>,
}

impl Entity {
    /// The key of its token.
    pub fn key(&self) -> String {
        liveliness_key(self.domain, &self.ids, self.kind, self.topic.as_ref())
    }

    pub fn parse(key: &str) -> Option<Entity> {
        let parts: Vec<&str> = key.split('/').collect();
        if parts.first() != Some(&ADMIN_SPACE) || parts.len() < 9 {
            return None;
        }
        let kind = EntityKind::from_code(parts[5])?;
        let topic = match (kind, &parts[9..]) {
            (EntityKind::Node, []) => None,
            (EntityKind::Node, _) => return None,
            (_, [name, dds_type, type_hash, qos]) => Some(TopicInfo {
                name: demangle(name),
                dds_type: demangle(dds_type),
                type_hash: (*type_hash).to_owned(),
                qos: Qos::decode(qos)?,
            }),
            _ => return None,
        };
        let unmangled = |p: &str| if p == "%" { String::new() } else { demangle(p) };
        Some(Entity {
            domain: parts[1].parse().ok()?,
            kind,
            ids: EntityIds {
                zid: parts[2].to_owned(),
                node_id: parts[3].parse().ok()?,
                entity_id: parts[4].parse().ok()?,
                enclave: unmangled(parts[6]),
                namespace: demangle(parts[7]),
                node: unmangled(parts[8]),
            },
            topic,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const RELIABLE_10: Qos = Qos {
        reliable: true,
        transient_local: false,
        keep_all: false,
        depth: 10,
    };

    #[test]
    fn qos_is_written_as_rmw_zenoh_writes_it() {
        assert_eq!(RELIABLE_10.encode(), "::,10:,:,:,,");
        let latched = Qos {
            transient_local: true,
            depth: 1,
            ..RELIABLE_10
        };
        assert_eq!(latched.encode(), ":1:,1:,:,:,,");
        let sensor = Qos {
            reliable: false,
            depth: 5,
            ..RELIABLE_10
        };
        assert_eq!(sensor.encode(), "2::,5:,:,:,,");
        for qos in [RELIABLE_10, latched, sensor] {
            assert_eq!(Qos::decode(&qos.encode()), Some(qos));
        }
        assert_eq!(Qos::decode("::,:,:,:,,").map(|q| q.depth), Some(10));
        assert_eq!(Qos::decode("too:few"), None);
    }

    #[test]
    fn an_endpoint_token_names_its_node_topic_type_and_qos() {
        let ids = EntityIds {
            zid: "8b2f".into(),
            node_id: 3,
            entity_id: 7,
            enclave: String::new(),
            namespace: "/".into(),
            node: "motion_generator".into(),
        };
        let topic = TopicInfo {
            name: "/walk/joint_states".into(),
            dds_type: "sensor_msgs::msg::dds_::JointState_".into(),
            type_hash: "RIHS01_ab".into(),
            qos: RELIABLE_10,
        };
        let key = liveliness_key(42, &ids, EntityKind::Publisher, Some(&topic));
        assert_eq!(
            key,
            "@ros2_lv/42/8b2f/3/7/MP/%/%/motion_generator/%walk%joint_states/\
             sensor_msgs::msg::dds_::JointState_/RIHS01_ab/::,10:,:,:,,"
        );
        let parsed = Entity::parse(&key).unwrap();
        assert_eq!((parsed.domain, parsed.kind), (42, EntityKind::Publisher));
        assert_eq!(parsed.ids, ids);
        assert_eq!(parsed.topic, Some(topic));
        assert_eq!(parsed.key(), key, "a token read back names the same key");
        let node = liveliness_key(42, &ids, EntityKind::Node, None);
        assert_eq!(Entity::parse(&node).unwrap().topic, None);
        assert_eq!(Entity::parse("@ros2_lv/42/8b2f"), None);
    }

    #[test]
    fn a_topic_key_keeps_inner_slashes() {
        assert_eq!(
            topic_key(
                0,
                "/camera/front/image_raw",
                "sensor_msgs::msg::dds_::Image_",
                "RIHS01_x"
            ),
            "0/camera/front/image_raw/sensor_msgs::msg::dds_::Image_/RIHS01_x"
        );
    }
}
