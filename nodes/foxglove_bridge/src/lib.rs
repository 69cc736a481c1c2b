//! The foxglove_bridge node: the graph's topics, live, on a Foxglove WebSocket server, as ROS's
//! own foxglove_bridge serves them: each topic a channel of CDR messages with its `ros2msg`
//! schema, so that the Foxglove app shows the images, the TF tree, the avatar's marker and the
//! joint states without a ROS install (Open connection → `ws://localhost:8765`). It hears the
//! topics as the recorder does, with the QoS their writers offer (see `a2v_bag::record`).

use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex};

use a2v_bag::qos::QosYaml;
use a2v_bag::record::{Recording, Sink};
use a2v_graph::{Active, Config as _, Node};
use anyhow::{Context as _, Result};
use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{ChannelBuilder, PartialMetadata, RawChannel, Schema, WebSocketServer};

a2v_graph::node_config! {
    pub struct Config {
        /// Address to serve on: 127.0.0.1 for this machine only, 0.0.0.0 for every interface.
        address: String = "127.0.0.1",
        /// Port to serve on (Foxglove's default is 8765; 0 takes a free one, logged).
        port: usize = 8765, range(0, 65535),
        /// Topics to serve; empty serves every topic.
        topics: Vec<String> = Vec::new(),
    }
}

/// Starts the server and taps this process's writers; serves what it hears once activated.
pub async fn configure(node: Node) -> Result<Active> {
    let config = Config::read(node.params());
    let context = foxglove::Context::new();
    let latched = Arc::new(Latched::default());
    let port = u16::try_from(config.port).expect("the port's range");
    let server = WebSocketServer::new()
        .name(node.fully_qualified_name())
        .context(&context)
        .listener(latched.clone())
        .bind(&config.address, port)
        .start()
        .await
        .with_context(|| format!("cannot serve Foxglove on {}:{port}", config.address))?;
    // A participant of its own, as the recorder's: RustDDS does not report the writers of the
    // participant a reader lives in.
    let discovery = node.discovery()?;
    let dds = a2v_graph::context(&discovery)?;
    let channels = Channels {
        context,
        channels: HashMap::new(),
        latched,
    };
    let hearing = Recording::with_sink(&dds, &config.topics, channels)?;
    let resolved = config.topics.iter();
    node.wiring().records(
        resolved
            .map(|t| a2v_graph::args::resolve_name(t, "/", "foxglove_bridge"))
            .collect(),
    );
    node.info(format!(
        "serving Foxglove on ws://{}:{}",
        config.address,
        server.port()
    ));
    Ok(Box::pin(async move {
        hearing
            .run(node.shutdown().clone(), |m| node.debug(m))
            .await?;
        server.stop().wait().await;
        Ok(())
    }))
}

/// Each topic heard as a Foxglove channel of its CDR messages.
struct Channels {
    context: Arc<foxglove::Context>,
    channels: HashMap<String, Arc<RawChannel>>,
    latched: Arc<Latched>,
}

/// What latched (transient-local) topics last sent, for each client that subscribes later: a
/// Foxglove channel keeps no history, and robot_description or the avatar's topology is sent
/// once.
#[derive(Default)]
struct Latched(Mutex<HashMap<String, History>>);

struct History {
    depth: usize,
    messages: VecDeque<(u64, Vec<u8>)>,
    channel: Arc<RawChannel>,
}

impl ServerListener for Latched {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let latched = self.0.lock().expect("latched messages");
        if let Some(history) = latched.get(channel.topic()) {
            for (log_time, data) in &history.messages {
                let meta = PartialMetadata::with_log_time(*log_time);
                history
                    .channel
                    .log_with_meta_to_sink(data, meta, client.sink_id());
            }
        }
    }
}

impl Sink for Channels {
    type Finished = ();

    fn open_topic(&mut self, name: &str, type_name: &str, qos: QosYaml) -> Result<()> {
        // Foxglove refuses a CDR channel without a schema, which a type unknown here would be.
        let Some(definition) = a2v_msgs::definition::full_definition(type_name) else {
            log::warn!("{name} is not served: there is no definition of {type_name} here");
            return Ok(());
        };
        let channel = ChannelBuilder::new(name)
            .context(&self.context)
            .message_encoding("cdr")
            .schema(Schema::new(type_name, "ros2msg", definition.into_bytes()))
            .build_raw()
            .with_context(|| format!("cannot open a Foxglove channel for {name}"))?;
        if qos.durability == "transient_local" {
            let history = History {
                depth: usize::try_from(qos.depth).unwrap_or(1).clamp(1, 100),
                messages: VecDeque::new(),
                channel: channel.clone(),
            };
            let mut latched = self.latched.0.lock().expect("latched messages");
            latched.insert(name.to_owned(), history);
        }
        self.channels.insert(name.to_owned(), channel);
        Ok(())
    }

    fn write_message(&mut self, topic: &str, log_time: u64, _: u64, data: &[u8]) -> Result<()> {
        let Some(channel) = self.channels.get(topic) else {
            return Ok(());
        };
        channel.log_with_meta(data, PartialMetadata::with_log_time(log_time));
        if let Some(history) = self
            .latched
            .0
            .lock()
            .expect("latched messages")
            .get_mut(topic)
        {
            if history.messages.len() == history.depth {
                history.messages.pop_front();
            }
            history.messages.push_back((log_time, data.to_vec()));
        }
        Ok(())
    }

    fn finish(self) -> Result<()> {
        Ok(())
    }
}
