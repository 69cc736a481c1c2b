//! The recorder and player as graph nodes, configured by parameters (for launch files and
//! `a2v run`); `a2v bag record|play` build the same options from flags.

use std::path::PathBuf;
use std::time::Duration;

use a2v_graph::{Active, Config as _, Node};
use anyhow::{Context as _, Result};

use crate::play::{play, PlayOptions};
use crate::record::{RecordOptions, Recording};
use crate::writer::{BagOptions, ChunkCompression};

a2v_graph::node_config! {
    pub struct RecorderConfig {
        /// Bag folder to create; must not exist.
        output: String = "bag",
        /// Topics to record; empty records all.
        topics: Vec<String> = Vec::new(),
        /// Chunk compression: none (as ros2 bag record), zstd or lz4.
        compression: String = "none", choices("none", "zstd", "lz4"),
        /// zstd's level, -7 (fastest) to 22 (0: the library's default, 3), or lz4's, 0 to 12.
        compression_level: i64 = 1, range(-7, 22),
        /// Split into a new file after this many bytes; 0 never.
        max_bag_size: usize = 0,
        /// Split into a new file after this many seconds; 0 never.
        max_bag_duration: f64 = 0.0, range(0.0, f64::INFINITY),
        /// Stop after this many messages; 0 runs until shutdown.
        max_messages: usize = 0,
        /// Stop after this many seconds; 0 runs until shutdown.
        duration: f64 = 0.0, range(0.0, f64::INFINITY),
    }
}

a2v_graph::node_config! {
    pub struct PlayerConfig {
        /// Bag folder or .mcap file to play.
        bag: String = "bag",
        /// Playback speed factor.
        rate: f64 = 1.0, range(0.001, 1000.0),
        /// Start again at the end.
        looped("loop"): bool = false,
        /// Topics to play; empty plays all.
        topics: Vec<String> = Vec::new(),
        /// Seconds to wait before the first message.
        delay: f64 = 0.5, range(0.0, 3600.0),
        /// First wait up to this many seconds for a subscriber on every topic; 0 does not wait.
        wait_for_subscribers: f64 = 0.0, range(0.0, 3600.0),
    }
}

impl RecorderConfig {
    fn options(&self) -> Result<RecordOptions> {
        let compression: ChunkCompression = self.compression.parse()?;
        let positive = |v: usize| (v > 0).then_some(v as u64);
        Ok(RecordOptions {
            output: PathBuf::from(&self.output),
            topics: self.topics.clone(),
            all: self.topics.is_empty(),
            bag: BagOptions {
                compression,
                compression_level: compression
                    .check_level(self.compression_level)
                    .context("compression_level")?,
                max_file_size: positive(self.max_bag_size),
                max_file_duration: (self.max_bag_duration > 0.0)
                    .then(|| Duration::from_secs_f64(self.max_bag_duration)),
                ..BagOptions::default()
            },
            max_messages: positive(self.max_messages),
        })
    }
}

/// Creates the bag and taps this process's writers; records once activated.
pub async fn configure_recorder(node: Node) -> Result<Active> {
    let config = RecorderConfig::read(node.params());
    let options = config.options()?;
    // A participant of its own: RustDDS does not report the writers of the participant a reader
    // lives in, and in a launched graph the recorder shares the process with what it records.
    let discovery = node.discovery()?;
    let context = a2v_graph::context(&discovery)?;
    let recording = Recording::start(&context, options.clone())?;
    node.wiring().records(
        options
            .topics
            .iter()
            .map(|t| a2v_graph::args::resolve_name(t, "/", "recorder"))
            .collect(),
    );
    Ok(Box::pin(async move {
        let shutdown = node.shutdown().clone();
        if config.duration > 0.0 {
            let stop = shutdown.clone();
            tokio::spawn(async move {
                tokio::time::sleep(Duration::from_secs_f64(config.duration)).await;
                stop.trigger();
            });
        }
        node.info(format!("recording to {}", options.output.display()));
        let meta = recording.run(shutdown, |m| node.info(m)).await?;
        node.info(format!(
            "wrote {} messages on {} topics to {}",
            meta.message_count,
            meta.topics_with_message_count.len(),
            options.output.display()
        ));
        Ok(())
    }))
}

/// The player publishes what it reads once activated: its topics are the bag's.
pub async fn configure_player(node: Node) -> Result<Active> {
    let config = PlayerConfig::read(node.params());
    let options = PlayOptions {
        bag: PathBuf::from(config.bag),
        rate: config.rate,
        looped: config.looped,
        topics: config.topics,
        delay: Duration::from_secs_f64(config.delay),
        wait_for_subscribers: (config.wait_for_subscribers > 0.0)
            .then(|| Duration::from_secs_f64(config.wait_for_subscribers)),
    };
    Ok(Box::pin(async move {
        let sent = play(node.context(), options, node.shutdown().clone(), |m| {
            node.info(m);
        })
        .await?;
        node.info(format!("played {sent} messages"));
        Ok(())
    }))
}
