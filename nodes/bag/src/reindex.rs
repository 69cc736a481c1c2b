//! `a2v bag reindex`: makes a bag whole again after a cut-off recording. Each MCAP file without
//! a summary is rewritten from its complete messages (with indexes, statistics and footer), and
//! metadata.yaml is rebuilt from the files.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context as _, Result};

use crate::metadata::TopicMetadata;
use crate::metadata::{BagMetadata, FileInfo, Nanoseconds, StartingTime, TopicWithCount};
use crate::reader::{bag_files, contents, messages};
use crate::writer::{add_channel, summarize, write_options, BagOptions};

#[derive(Debug)]
pub struct ReindexReport {
    pub metadata: BagMetadata,
    /// Files that were rewritten, with what stopped the read of their damaged tail.
    pub repaired: Vec<(String, Option<String>)>,
}

pub fn reindex(bag_dir: &Path, options: &BagOptions) -> Result<ReindexReport> {
    let mut files = Vec::new();
    let mut topics: BTreeMap<String, TopicWithCount> = BTreeMap::new();
    let mut repaired = Vec::new();
    for path in bag_files(bag_dir)? {
        let file = contents(&path)?;
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if !file.has_summary || file.truncated.is_some() {
            rewrite(&path, &file.topics, options)?;
            repaired.push((name.clone(), file.truncated.clone()));
        }
        for t in &file.topics {
            topics
                .entry(t.name.clone())
                .or_insert_with(|| TopicWithCount {
                    topic_metadata: t.clone(),
                    message_count: 0,
                })
                .message_count += file.counts.get(&t.name).copied().unwrap_or(0);
        }
        files.push(FileInfo {
            path: name,
            starting_time: StartingTime {
                nanoseconds_since_epoch: file.start,
            },
            duration: Nanoseconds {
                nanoseconds: file.end - file.start,
            },
            message_count: file.message_count,
        });
    }
    let metadata = summarize(&files, topics.into_values().collect());
    if bag_dir.is_dir() {
        metadata.write(bag_dir)?;
    }
    Ok(ReindexReport { metadata, repaired })
}

/// Rewrites `path` from its complete messages, one at a time.
fn rewrite(path: &Path, topics: &[TopicMetadata], options: &BagOptions) -> Result<()> {
    let tmp = path.with_extension("mcap.reindex");
    {
        let file = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut writer = write_options(options).create(std::io::BufWriter::new(file))?;
        let mut channels = BTreeMap::new();
        for t in topics {
            channels.insert(t.name.clone(), (add_channel(&mut writer, t)?, 0u32));
        }
        for m in messages(path, None)? {
            let (id, seq) = channels.get_mut(&m.topic).unwrap();
            *seq += 1;
            let header = mcap::records::MessageHeader {
                channel_id: *id,
                sequence: *seq,
                log_time: m.log_time,
                publish_time: m.publish_time,
            };
            writer.write_to_known_channel(&header, &m.data)?;
        }
        writer.finish()?;
    }
    std::fs::rename(&tmp, path)?;
    Ok(())
}
