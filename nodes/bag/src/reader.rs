//! Reads rosbag2 MCAP bags: a bag folder (metadata.yaml + files) or a bare .mcap. Files cut off
//! mid-write are read up to their last complete record. Nothing here holds more than one chunk
//! of a file in memory (chunks that overlap in time, when read in log-time order): a bag of any
//! size is read in bounded memory.

use std::collections::{BTreeMap, BTreeSet};
use std::fs::File;
use std::io::BufReader;
use std::os::unix::fs::FileExt as _;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _, Result};
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader, IndexedReaderOptions};
use mcap::sans_io::LinearReaderOptions;

use crate::metadata::{BagMetadata, TopicMetadata, METADATA_FILE};
use crate::qos::QosYaml;

/// mcap 0.26 panics on some malformed records (a record longer than what is left of its
/// chunk underflows a subtraction): the reader is stopped there, as at any other damage.
const MALFORMED: &str = "a malformed record (the MCAP reader gave up on it)";

/// One message as stored: topic, type, times (ns since the epoch) and CDR bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredMessage {
    pub topic: String,
    pub type_name: String,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// What one MCAP file holds, without its messages' data.
#[derive(Debug, Default)]
pub struct FileContents {
    pub topics: Vec<TopicMetadata>,
    /// Messages per topic.
    pub counts: BTreeMap<String, u64>,
    pub message_count: u64,
    /// Log times of the first and last message (0 and 0 for none).
    pub start: u64,
    pub end: u64,
    /// Why reading stopped early, for a file cut off or damaged mid-way.
    pub truncated: Option<String>,
    pub has_summary: bool,
}

/// The MCAP files of a bag, in order: from metadata.yaml where it lists them, otherwise every
/// .mcap in the folder sorted by name, or the path itself if it is a file.
pub fn bag_files(path: &Path) -> Result<Vec<PathBuf>> {
    if path.is_file() {
        return Ok(vec![path.to_owned()]);
    }
    if !path.is_dir() {
        bail!(
            "{} is neither a bag folder nor an .mcap file",
            path.display()
        );
    }
    if let Ok(meta) = BagMetadata::read(path) {
        let listed: Vec<PathBuf> = meta
            .relative_file_paths
            .iter()
            .map(|p| path.join(p))
            .collect();
        if !listed.is_empty() && listed.iter().all(|p| p.exists()) {
            return Ok(listed);
        }
    }
    let mut found: Vec<PathBuf> = std::fs::read_dir(path)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    found.sort();
    if found.is_empty() {
        bail!(
            "{} holds no .mcap files (and no usable {METADATA_FILE})",
            path.display()
        );
    }
    Ok(found)
}

/// The files metadata.yaml lists that are not in the bag's folder.
pub fn missing_files(bag: &Path) -> Vec<PathBuf> {
    let Ok(meta) = BagMetadata::read(bag) else {
        return Vec::new();
    };
    let listed = meta.relative_file_paths.iter().map(|p| bag.join(p));
    listed.filter(|p| !p.exists()).collect()
}

/// The file's summary section, if it has a complete one.
fn summary(file: &File, path: &Path) -> Result<Option<mcap::Summary>> {
    // SAFETY: the map is read-only and lives only for this function; a bag being appended to
    // concurrently only grows, which the reader tolerates as a file without a summary. Only
    // the footer and the summary section are touched, so the map costs no memory for the data.
    let map = unsafe { memmap2::Mmap::map(file) }
        .with_context(|| format!("cannot map {}", path.display()))?;
    let read = catch_unwind(|| mcap::Summary::read(&map).ok().flatten());
    Ok(read.ok().flatten())
}

/// What `path` holds: from its summary's statistics where it has them (without reading the
/// data), otherwise from one pass over its records.
pub fn contents(path: &Path) -> Result<FileContents> {
    let file = open(path)?;
    if let Some(summary) = summary(&file, path)? {
        if let Some(stats) = &summary.stats {
            let mut channels: Vec<_> = summary.channels.values().collect();
            channels.sort_by_key(|c| c.id);
            let counts = channels
                .iter()
                .map(|c| {
                    let n = stats.channel_message_counts.get(&c.id).copied();
                    (c.topic.clone(), n.unwrap_or(0))
                })
                .collect();
            return Ok(FileContents {
                topics: channels.iter().map(|c| topic_from_channel(c)).collect(),
                counts,
                message_count: stats.message_count,
                start: stats.message_start_time,
                end: stats.message_end_time,
                truncated: None,
                has_summary: true,
            });
        }
    }
    let mut contents = FileContents {
        has_summary: false,
        ..FileContents::default()
    };
    let mut messages = FileMessages::linear(file, None);
    contents.start = u64::MAX;
    for m in messages.by_ref() {
        contents.start = contents.start.min(m.log_time);
        contents.end = contents.end.max(m.log_time);
        contents.message_count += 1;
        *contents.counts.entry(m.topic).or_default() += 1;
    }
    if contents.message_count == 0 {
        contents.start = 0;
    }
    contents.topics = messages.topics;
    contents.truncated = messages.truncated;
    Ok(contents)
}

/// Streams the complete messages of one MCAP file: in log-time order from its index where it
/// has one, in file order otherwise (a file cut off mid-write). `topics`, where given, are the
/// only ones read; with an index, chunks that hold none of them are not read at all.
pub fn messages(path: &Path, topics: Option<&BTreeSet<String>>) -> Result<FileMessages> {
    let file = open(path)?;
    let indexed = summary(&file, path)?.filter(|s| !s.chunk_indexes.is_empty());
    let Some(summary) = indexed else {
        return Ok(FileMessages::linear(file, topics));
    };
    let mut summary = summary;
    // In file order, for the chunk of each read request to be found by halving.
    summary.chunk_indexes.sort_by_key(|c| c.chunk_start_offset);
    let topics = topics.cloned();
    let reader = indexed_reader(&summary, &topics, &file)
        .with_context(|| format!("cannot index {}", path.display()))?;
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|c| c.id);
    Ok(FileMessages {
        topics: channels.iter().map(|c| topic_from_channel(c)).collect(),
        source: Source::Indexed {
            file,
            reader: Box::new(reader),
            summary: Box::new(summary),
            topics,
            buffer: Vec::new(),
            given: (0, 0),
            pass_over: (0, 0),
        },
        wanted: None,
        truncated: None,
        damaged: Vec::new(),
    })
}

/// The longest record, or decompressed chunk, a reader of `file` takes: a length field that
/// lies must not have it allocate what no bag holds.
fn record_length_limit(file: &File) -> usize {
    let len = file.metadata().map_or(0, |m| m.len()) as usize;
    len.saturating_add(1 << 30)
}

fn indexed_reader(
    summary: &mcap::Summary,
    topics: &Option<BTreeSet<String>>,
    file: &File,
) -> mcap::McapResult<IndexedReader> {
    let mut options = IndexedReaderOptions::new();
    if let Some(topics) = topics {
        options = options.include_topics(topics.iter().cloned());
    }
    let mut reader = IndexedReader::new_with_options(summary, options)?;
    reader.record_length_limit = Some(record_length_limit(file));
    Ok(reader)
}

/// Why the chunk whose data `data` is fails its CRC, if it does. Only uncompressed chunks (the
/// recorder's default, as rosbag2's) are checked: the CRC is of the decompressed records.
fn bad_crc(
    file: &File,
    chunk: &mcap::records::ChunkIndex,
    data: &[u8],
) -> std::io::Result<Option<String>> {
    if !chunk.compression.is_empty() {
        return Ok(None);
    }
    // opcode, record length, start and end times, uncompressed size: then the CRC.
    let mut crc = [0; 4];
    file.read_exact_at(&mut crc, chunk.chunk_start_offset + 1 + 8 + 8 + 8 + 8)?;
    let saved = u32::from_le_bytes(crc);
    let computed = crc32fast::hash(data);
    Ok((saved != 0 && saved != computed).then(|| {
        format!(
            "the chunk at byte {} (log times {}..={} ns) fails its CRC ({computed:08x}, saved \
             {saved:08x}): its messages are skipped",
            chunk.chunk_start_offset, chunk.message_start_time, chunk.message_end_time
        )
    }))
}

/// Every complete message of one file, in memory: for tests and small files only.
pub fn read_all(path: &Path) -> Result<Vec<StoredMessage>> {
    Ok(messages(path, None)?.collect())
}

fn open(path: &Path) -> Result<File> {
    let file = File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let mut magic = [0; 8];
    if file.read_exact_at(&mut magic, 0).is_err() || magic != mcap::MAGIC {
        bail!(
            "{} is not an MCAP file: it does not begin with MCAP's magic bytes",
            path.display()
        );
    }
    Ok(file)
}

/// An iterator over one file's messages; once it ends, `truncated` says why if it ended early.
pub struct FileMessages {
    /// The file's topics: all of them from an index, those seen so far otherwise.
    pub topics: Vec<TopicMetadata>,
    /// The damaged chunks passed over, with why.
    pub damaged: Vec<String>,
    pub truncated: Option<String>,
    source: Source,
    /// Topics to keep, where the source cannot leave the others unread.
    wanted: Option<BTreeSet<String>>,
}

enum Source {
    Indexed {
        file: File,
        reader: Box<IndexedReader>,
        summary: Box<mcap::Summary>,
        topics: Option<BTreeSet<String>>,
        buffer: Vec<u8>,
        /// The log time of the last message given, and how many were given at that time.
        given: (u64, usize),
        /// After a damaged chunk the reader starts again without it: the messages it gives
        /// again, up to `given` as it was then, are passed over.
        pass_over: (u64, usize),
    },
    Linear(Box<mcap::io::MessageReader<BufReader<File>>>),
}

impl FileMessages {
    fn linear(file: File, topics: Option<&BTreeSet<String>>) -> FileMessages {
        // Ends at the data end record: the summary after it repeats what was read.
        let options = LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(record_length_limit(&file));
        let reader = mcap::io::MessageReader::new_with_options(BufReader::new(file), options);
        FileMessages {
            topics: Vec::new(),
            truncated: None,
            source: Source::Linear(Box::new(reader)),
            wanted: topics.cloned(),
            damaged: Vec::new(),
        }
    }

    fn next_message(&mut self) -> mcap::McapResult<Option<StoredMessage>> {
        match &mut self.source {
            Source::Linear(reader) => {
                for m in reader.by_ref() {
                    let m = m?;
                    if !self.topics.iter().any(|t| t.name == m.channel.topic) {
                        self.topics.push(topic_from_channel(&m.channel));
                    }
                    if self
                        .wanted
                        .as_ref()
                        .is_some_and(|w| !w.contains(&m.channel.topic))
                    {
                        continue;
                    }
                    return Ok(Some(StoredMessage {
                        topic: m.channel.topic.clone(),
                        type_name: schema_name(&m.channel),
                        log_time: m.log_time,
                        publish_time: m.publish_time,
                        data: m.data.into_owned(),
                    }));
                }
                Ok(None)
            }
            Source::Indexed {
                file,
                reader,
                summary,
                topics,
                buffer,
                given,
                pass_over,
            } => loop {
                match reader.next_event().transpose()? {
                    None => return Ok(None),
                    Some(IndexedReadEvent::ReadChunkRequest { offset, length }) => {
                        // A summary that lies must not have us allocate what the file lacks.
                        if offset.saturating_add(length as u64) > file.metadata()?.len() {
                            return Err(mcap::McapError::BadIndex);
                        }
                        buffer.resize(length, 0);
                        file.read_exact_at(buffer, offset)?;
                        let chunk = summary
                            .chunk_indexes
                            .binary_search_by_key(&offset, |c| {
                                c.compressed_data_offset().unwrap_or(0)
                            })
                            .map_err(|_| mcap::McapError::BadIndex)?;
                        match bad_crc(file, &summary.chunk_indexes[chunk], buffer)? {
                            None => reader.insert_chunk_record_data(offset, buffer)?,
                            Some(why) => {
                                self.damaged.push(why);
                                summary.chunk_indexes.remove(chunk);
                                **reader = indexed_reader(summary, topics, file)?;
                                *pass_over = *given;
                            }
                        }
                    }
                    Some(IndexedReadEvent::Message { header, data }) => {
                        let at = (
                            header.log_time,
                            if header.log_time == given.0 {
                                given.1 + 1
                            } else {
                                1
                            },
                        );
                        *given = at;
                        if at <= *pass_over {
                            continue;
                        }
                        let channel = summary.channels.get(&header.channel_id).ok_or(
                            mcap::McapError::UnknownChannel(header.sequence, header.channel_id),
                        )?;
                        return Ok(Some(StoredMessage {
                            topic: channel.topic.clone(),
                            type_name: schema_name(channel),
                            log_time: header.log_time,
                            publish_time: header.publish_time,
                            data: data.to_vec(),
                        }));
                    }
                }
            },
        }
    }
}

impl Iterator for FileMessages {
    type Item = StoredMessage;

    fn next(&mut self) -> Option<StoredMessage> {
        if self.truncated.is_some() {
            return None;
        }
        match catch_unwind(AssertUnwindSafe(|| self.next_message())) {
            Ok(Ok(m)) => m,
            Ok(Err(e)) => {
                self.truncated = Some(e.to_string());
                None
            }
            Err(_) => {
                self.truncated = Some(MALFORMED.into());
                None
            }
        }
    }
}

/// The messages of several files (a bag's), merged in log-time order, one message of each file
/// held at a time.
pub struct Merged {
    files: Vec<(PathBuf, FileMessages)>,
    heads: Vec<Option<StoredMessage>>,
}

impl Merged {
    pub fn open(paths: &[PathBuf], topics: Option<&BTreeSet<String>>) -> Result<Merged> {
        let mut files = Vec::new();
        for path in paths {
            files.push((path.clone(), messages(path, topics)?));
        }
        let heads = files.iter_mut().map(|(_, f)| f.next()).collect();
        Ok(Merged { files, heads })
    }

    /// Each file that ended early, with why.
    pub fn truncated(&self) -> impl Iterator<Item = (&Path, &str)> {
        self.files
            .iter()
            .filter_map(|(p, f)| Some((p.as_path(), f.truncated.as_deref()?)))
    }

    /// Each damaged chunk passed over, with its file.
    pub fn damaged(&self) -> impl Iterator<Item = (&Path, &str)> {
        self.files
            .iter()
            .flat_map(|(p, f)| f.damaged.iter().map(|why| (p.as_path(), why.as_str())))
    }
}

impl Iterator for Merged {
    type Item = StoredMessage;

    fn next(&mut self) -> Option<StoredMessage> {
        let (i, _) = self
            .heads
            .iter()
            .enumerate()
            .filter_map(|(i, h)| Some((i, h.as_ref()?.log_time)))
            .min_by_key(|&(i, t)| (t, i))?;
        let next = self.files[i].1.next();
        std::mem::replace(&mut self.heads[i], next)
    }
}

fn schema_name(channel: &mcap::Channel) -> String {
    channel
        .schema
        .as_ref()
        .map(|s| s.name.clone())
        .unwrap_or_default()
}

fn topic_from_channel(channel: &mcap::Channel) -> TopicMetadata {
    let qos: Vec<QosYaml> = channel
        .metadata
        .get("offered_qos_profiles")
        .and_then(|s| serde_yaml::from_str(s).ok())
        .unwrap_or_default();
    TopicMetadata {
        name: channel.topic.clone(),
        type_name: schema_name(channel),
        serialization_format: channel.message_encoding.clone(),
        offered_qos_profiles: qos,
        type_description_hash: channel
            .metadata
            .get("topic_type_hash")
            .cloned()
            .unwrap_or_default(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BagOptions, BagWriter};

    /// /a's messages, then /b's, each message a chunk of its own; returns the file.
    fn two_topics(dir: &Path) -> PathBuf {
        let _ = std::fs::remove_dir_all(dir);
        let options = BagOptions {
            chunk_size: 1024,
            ..BagOptions::default()
        };
        let mut bag = BagWriter::create(dir, options).unwrap();
        for topic in ["/a", "/b"] {
            bag.add_topic(topic, "std_msgs/msg/String", vec![]).unwrap();
        }
        let payload = a2v_msgs::to_cdr(&a2v_msgs::std_msgs::String {
            data: "x".repeat(2000),
        });
        for (k, topic) in ["/a", "/b"].into_iter().enumerate() {
            for i in 0..10 {
                let t = (k as u64 * 10 + i) * 1_000_000;
                bag.write(topic, t, t, &payload).unwrap();
            }
        }
        bag.close().unwrap();
        bag_files(dir).unwrap().remove(0)
    }

    #[test]
    fn a_topic_filter_leaves_the_other_topics_chunks_unread() {
        let dir = std::env::temp_dir().join(format!("a2v-reader-filter-{}", std::process::id()));
        let path = two_topics(&dir);
        // Overwrite every chunk that holds /b (the later half) with bytes no reader can parse.
        let summary = summary(&open(&path).unwrap(), &path).unwrap().unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        let b_chunks: Vec<_> = summary
            .chunk_indexes
            .iter()
            .filter(|c| c.message_start_time >= 10_000_000)
            .collect();
        assert!(
            b_chunks.len() >= 10,
            "each /b message is a chunk of its own"
        );
        for chunk in b_chunks {
            let start = chunk.compressed_data_offset().unwrap() as usize;
            bytes[start..start + chunk.compressed_size as usize].fill(0xff);
        }
        std::fs::write(&path, bytes).unwrap();

        let only_a = BTreeSet::from(["/a".to_owned()]);
        let mut a = messages(&path, Some(&only_a)).unwrap();
        let times: Vec<u64> = a.by_ref().map(|m| m.log_time / 1_000_000).collect();
        assert_eq!(times, (0..10).collect::<Vec<_>>());
        assert_eq!(a.truncated, None, "no chunk of /b was read");
        // The damage is there to be found by a reader of every topic, and passed over.
        let mut all = messages(&path, None).unwrap();
        assert_eq!(all.by_ref().count(), 10);
        assert_eq!(all.truncated, None);
        assert_eq!(all.damaged.len(), 10, "{:?}", all.damaged);
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_chunk_that_fails_its_crc_is_skipped_and_named_and_the_rest_read() {
        let dir = std::env::temp_dir().join(format!("a2v-reader-crc-{}", std::process::id()));
        let path = two_topics(&dir);
        let summary = summary(&open(&path).unwrap(), &path).unwrap().unwrap();
        let bad = summary
            .chunk_indexes
            .iter()
            .find(|c| c.message_start_time == 4_000_000)
            .unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        // One flipped bit in the message's payload: every record still parses.
        let at = (bad.compressed_data_offset().unwrap() + bad.compressed_size - 100) as usize;
        bytes[at] ^= 0x10;
        std::fs::write(&path, bytes).unwrap();

        let mut read = messages(&path, None).unwrap();
        let times: Vec<u64> = read.by_ref().map(|m| m.log_time / 1_000_000).collect();
        let expected: Vec<u64> = (0..20).filter(|&t| t != 4).collect();
        assert_eq!(times, expected);
        assert_eq!(read.truncated, None);
        assert_eq!(read.damaged.len(), 1, "{:?}", read.damaged);
        assert!(
            read.damaged[0].contains("fails its CRC") && read.damaged[0].contains("4000000"),
            "{}",
            read.damaged[0]
        );
        // Read in file order, without the index, the damage ends the file there, said so.
        let mut linear = FileMessages::linear(open(&path).unwrap(), None);
        assert_eq!(linear.by_ref().count(), 4);
        assert!(linear.truncated.unwrap().to_lowercase().contains("crc"));
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_bag_of_several_files_is_read_in_log_time_order_and_a_cut_off_one_up_to_its_cut() {
        let dir = std::env::temp_dir().join(format!("a2v-reader-merge-{}", std::process::id()));
        let path = two_topics(&dir);
        let whole = std::fs::read(&path).unwrap();
        // A second file whose messages fall between the first's, cut off mid-way (no summary).
        let second = dir.join("late.mcap");
        let small_chunks = BagOptions {
            chunk_size: 64,
            ..BagOptions::default()
        };
        let mut writer = crate::writer::write_options(&small_chunks)
            .create(std::io::BufWriter::new(File::create(&second).unwrap()))
            .unwrap();
        let topic = TopicMetadata {
            name: "/c".into(),
            type_name: "std_msgs/msg/String".into(),
            serialization_format: "cdr".into(),
            offered_qos_profiles: vec![],
            type_description_hash: String::new(),
        };
        let id = crate::writer::add_channel(&mut writer, &topic).unwrap();
        for i in 0..20u32 {
            let t = u64::from(i) * 1_000_000 + 500_000;
            let header = mcap::records::MessageHeader {
                channel_id: id,
                sequence: i,
                log_time: t,
                publish_time: t,
            };
            writer
                .write_to_known_channel(&header, &[0, 1, 0, 0])
                .unwrap();
        }
        writer.finish().unwrap();
        drop(writer);
        let full = std::fs::read(&second).unwrap();
        std::fs::write(&second, &full[..full.len() / 3]).unwrap();

        let cut = contents(&second).unwrap();
        assert!(!cut.has_summary && cut.truncated.is_some());
        assert!(cut.message_count > 0 && cut.message_count < 20);
        let mut merged = Merged::open(&[path.clone(), second.clone()], None).unwrap();
        let times: Vec<u64> = merged.by_ref().map(|m| m.log_time).collect();
        assert_eq!(times.len() as u64, 20 + cut.message_count);
        assert!(times.windows(2).all(|w| w[0] <= w[1]), "{times:?}");
        assert_eq!(merged.truncated().count(), 1);
        assert_eq!(
            std::fs::read(&path).unwrap(),
            whole,
            "reading changes nothing"
        );
        std::fs::remove_dir_all(dir).unwrap();
    }
}
