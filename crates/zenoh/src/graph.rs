//! The ROS graph as a session sees it: the liveliness tokens on its domain, kept as they come
//! and go (a token's deletion is its entity's end, also when its process dies).

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

use anyhow::Result;
use tokio::sync::watch;
use zenoh::sample::SampleKind;
use zenoh::Wait as _;

use crate::keys::{Entity, EntityKind, ADMIN_SPACE};

#[derive(Clone)]
pub struct Graph {
    entities: Arc<Mutex<BTreeMap<String, Entity>>>,
    /// Bumped at each change, for those who wait for one.
    changes: watch::Sender<u64>,
    _subscriber: Arc<zenoh::pubsub::Subscriber<()>>,
}

impl Graph {
    pub(crate) fn watch(session: &zenoh::Session, domain: u16) -> Result<Graph> {
        let entities: Arc<Mutex<BTreeMap<String, Entity>>> = Arc::default();
        let changes = watch::Sender::new(0);
        let (into, told) = (entities.clone(), changes.clone());
        let subscriber = session
            .liveliness()
            .declare_subscriber(format!("{ADMIN_SPACE}/{domain}/**"))
            .history(true)
            .callback(move |sample| {
                let key = sample.key_expr().as_str();
                let mut entities = into.lock().expect("graph lock");
                match sample.kind() {
                    SampleKind::Put => {
                        if let Some(entity) = Entity::parse(key) {
                            entities.insert(key.to_owned(), entity);
                        }
                    }
                    SampleKind::Delete => {
                        entities.remove(key);
                    }
                }
                drop(entities);
                told.send_modify(|n| *n += 1);
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("cannot watch the ROS graph on Zenoh: {e}"))?;
        Ok(Graph {
            entities,
            changes,
            _subscriber: Arc::new(subscriber),
        })
    }

    /// Every entity now.
    pub fn entities(&self) -> Vec<Entity> {
        self.entities
            .lock()
            .expect("graph lock")
            .values()
            .cloned()
            .collect()
    }

    /// Publishers or subscriptions on `topic` (its full name), other than those of `not_zid`'s
    /// session when given.
    pub fn count(&self, kind: EntityKind, topic: &str, not_zid: Option<&str>) -> usize {
        self.entities
            .lock()
            .expect("graph lock")
            .values()
            .filter(|e| e.kind == kind && e.topic.as_ref().is_some_and(|t| t.name == topic))
            .filter(|e| not_zid != Some(e.ids.zid.as_str()))
            .count()
    }

    /// Waits until `done` holds of the graph (checked now and at each change).
    pub async fn wait_until(&self, done: impl Fn(&Graph) -> bool) {
        // Subscribed before the first check, so that no change slips between the two.
        let mut changes = self.changes.subscribe();
        while !done(self) {
            if changes.changed().await.is_err() {
                return;
            }
        }
    }
}
