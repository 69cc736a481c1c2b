//! What a configured node publishes, subscribes to and records. A launcher of one process per
//! node collects it from every node before it activates any, and tells each how many readers
//! its publishers will have, so that a node waits for its readers to match (a volatile reader
//! only gets what is sent after it matched) without a count written into the launch file.

use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use ros2_client::qos::{Durability, Reliability};
use ros2_client::QosProfile;
use serde::{Deserialize, Serialize};

/// One publisher or subscription, as DDS matches them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Endpoint {
    /// The absolute ROS topic name, remappings applied.
    pub topic: String,
    pub type_name: String,
    pub reliable: bool,
    pub transient_local: bool,
}

impl Endpoint {
    pub(crate) fn new(topic: &str, type_name: &str, qos: &QosProfile) -> Self {
        Endpoint {
            topic: topic.to_owned(),
            type_name: type_name.to_owned(),
            reliable: !matches!(qos.reliability, Reliability::BestEffort),
            transient_local: qos.durability == Durability::TransientLocal,
        }
    }

    /// Whether this subscription hears `writer`: the same topic and type, and a request the
    /// writer's offer satisfies.
    fn hears(&self, writer: &Endpoint) -> bool {
        self.topic == writer.topic
            && self.type_name == writer.type_name
            && (writer.reliable || !self.reliable)
            && (writer.transient_local || !self.transient_local)
    }
}

/// A node's endpoints.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Endpoints {
    pub publishes: Vec<Endpoint>,
    pub subscribes: Vec<Endpoint>,
    /// A recorder's topics (empty: every topic), each heard with the QoS its writers offer.
    pub records: Option<Vec<String>>,
}

impl Endpoints {
    fn readers_of(&self, writer: &Endpoint) -> usize {
        let subscribed = self.subscribes.iter().filter(|s| s.hears(writer)).count();
        let recorded = self
            .records
            .as_ref()
            .is_some_and(|topics| topics.is_empty() || topics.contains(&writer.topic));
        subscribed + usize::from(recorded)
    }

    /// For each topic this node publishes, the readers `others` have on it.
    pub fn expected_readers<'a>(
        &self,
        others: impl Iterator<Item = &'a Endpoints> + Clone,
    ) -> BTreeMap<String, usize> {
        self.publishes
            .iter()
            .map(|w| {
                let readers = others.clone().map(|o| o.readers_of(w)).sum();
                (w.topic.clone(), readers)
            })
            .collect()
    }
}

type ReaderCount = Box<dyn Fn() -> usize + Send + Sync>;

/// A node's endpoints as it creates them, and its publishers' reader counts; shared, so that
/// whoever runs the node still has it once the node has moved into its main loop.
#[derive(Clone, Default)]
pub struct Wiring(Arc<Mutex<WiringState>>);

#[derive(Default)]
struct WiringState {
    endpoints: Endpoints,
    readers: Vec<(String, ReaderCount)>,
}

impl Wiring {
    fn state(&self) -> std::sync::MutexGuard<'_, WiringState> {
        self.0.lock().expect("a node's wiring")
    }

    pub fn endpoints(&self) -> Endpoints {
        self.state().endpoints.clone()
    }

    pub(crate) fn publishes(&self, endpoint: Endpoint, readers: ReaderCount) {
        let mut state = self.state();
        state.readers.push((endpoint.topic.clone(), readers));
        state.endpoints.publishes.push(endpoint);
    }

    pub(crate) fn subscribes(&self, endpoint: Endpoint) {
        self.state().endpoints.subscribes.push(endpoint);
    }

    /// Declares the node a recorder of `topics` (empty: every topic).
    pub fn records(&self, topics: Vec<String>) {
        self.state().endpoints.records = Some(topics);
    }

    /// Waits until each publisher has the readers `expected` gives its topic, or `limit`
    /// passes. Returns those still short: (topic, readers matched, readers expected).
    pub async fn wait_for_readers(
        &self,
        expected: &BTreeMap<String, usize>,
        limit: Duration,
    ) -> Vec<(String, usize, usize)> {
        let deadline = tokio::time::Instant::now() + limit;
        loop {
            let short: Vec<_> = self
                .state()
                .readers
                .iter()
                .filter_map(|(topic, count)| {
                    let want = expected.get(topic).copied().unwrap_or(0);
                    let have = count();
                    (have < want).then(|| (topic.clone(), have, want))
                })
                .collect();
            if short.is_empty() || tokio::time::Instant::now() >= deadline {
                return short;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn endpoint(topic: &str, reliable: bool, transient_local: bool) -> Endpoint {
        Endpoint {
            topic: topic.into(),
            type_name: "sensor_msgs/msg/Image".into(),
            reliable,
            transient_local,
        }
    }

    #[test]
    fn readers_are_counted_as_dds_would_match_them() {
        let writer = Endpoints {
            publishes: vec![endpoint("/a", true, false), endpoint("/b", false, false)],
            ..Endpoints::default()
        };
        let listener = Endpoints {
            subscribes: vec![
                endpoint("/a", true, false),
                // Asks more than /a's writer offers: never matched, so never waited for.
                endpoint("/a", true, true),
                endpoint("/b", true, false),
            ],
            ..Endpoints::default()
        };
        let recorder = Endpoints {
            records: Some(vec!["/b".into()]),
            ..Endpoints::default()
        };
        let all = Endpoints {
            records: Some(vec![]),
            ..Endpoints::default()
        };
        let expected = writer.expected_readers([&listener, &recorder, &all].into_iter());
        assert_eq!(
            expected["/a"], 2,
            "the listener's first and the recorder of all"
        );
        assert_eq!(
            expected["/b"], 2,
            "both recorders; not the reliable listener"
        );
    }
}
