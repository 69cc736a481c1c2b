//! Writes a rosbag2 bag: a folder with metadata.yaml and one or more MCAP files (profile ros2,
//! ros2msg schemas, cdr messages, compressed chunks with message indexes, a summary with
//! statistics), split by size or duration on request.
//!
//! Cut-off safety: the open chunk is closed and flushed to disk every `flush_interval`, and
//! metadata.yaml is rewritten at every split, so a SIGKILL loses at most that interval; what
//! is on disk reads as complete chunks (and `a2v bag reindex` restores the summary).
//!
//! Full-disk safety: a message is refused once writing it would leave the file system too
//! little room to close the bag (the open chunk, the summary, metadata.yaml), so that a
//! recording that fills the disk ends in a bag that every reader opens.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{bail, Context as _, Result};

use crate::metadata::{
    BagMetadata, FileInfo, Nanoseconds, StartingTime, TopicMetadata, TopicWithCount,
};
use crate::qos::{to_channel_metadata, QosYaml};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChunkCompression {
    None,
    Lz4,
    Zstd,
}

impl ChunkCompression {
    /// zstd takes -7 (fastest) to 22, lz4 0 to 12. For the demo's bag zstd at 1 took about
    /// 40 % less CPU than at 3 for a bag 4 % larger; at -1, a fifth less again for 7 % larger
    /// (measured 2026-12-17).
    pub fn check_level(self, level: i64) -> Result<i32> {
        let range = match self {
            ChunkCompression::Zstd => -7..=22,
            ChunkCompression::Lz4 => 0..=12,
            ChunkCompression::None => i64::from(i32::MIN)..=i64::from(i32::MAX),
        };
        anyhow::ensure!(
            range.contains(&level),
            "compression level {level} is not one of {self:?}'s ({} to {})",
            range.start(),
            range.end()
        );
        Ok(level as i32)
    }
}

impl std::str::FromStr for ChunkCompression {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> Result<Self> {
        Ok(match s {
            "none" | "" => ChunkCompression::None,
            "lz4" => ChunkCompression::Lz4,
            "zstd" => ChunkCompression::Zstd,
            _ => bail!("unknown chunk compression {s:?}: expected none, lz4 or zstd"),
        })
    }
}

#[derive(Clone, Debug)]
pub struct BagOptions {
    pub compression: ChunkCompression,
    /// zstd's level (negative: its fast levels) or lz4's; 0 is the library's default (zstd
    /// 3). See [`ChunkCompression::check_level`].
    pub compression_level: i32,
    pub chunk_size: u64,
    /// Start a new file once the current one holds this many bytes.
    pub max_file_size: Option<u64>,
    /// Start a new file once the current one spans this long in message time.
    pub max_file_duration: Option<Duration>,
    pub flush_interval: Duration,
}

impl Default for BagOptions {
    /// Chunks uncompressed, as `ros2 bag record` writes MCAP (rosbag2's storage plugin sets
    /// `Compression::None`): at 30 Hz, zstd over four 512² image streams took a tenth of the
    /// demo graph's CPU (measured 2026-12-18). zstd and lz4 are a parameter away.
    fn default() -> Self {
        BagOptions {
            compression: ChunkCompression::None,
            compression_level: 1,
            chunk_size: 4 << 20,
            max_file_size: None,
            max_file_duration: None,
            flush_interval: Duration::from_secs(1),
        }
    }
}

const WRITE_BUFFER: usize = 1 << 20;
const MIB: f64 = (1 << 20) as f64;

/// What an unprivileged writer may still put on the file system holding `dir`; None where
/// the system does not say.
fn free_bytes(dir: &Path) -> Option<u64> {
    let stat = rustix::fs::statvfs(dir).ok()?;
    Some(stat.f_bavail.saturating_mul(stat.f_frsize))
}

pub struct BagWriter {
    dir: PathBuf,
    options: BagOptions,
    topics: BTreeMap<String, TopicWithCount>,
    files: Vec<FileInfo>,
    current: Option<OpenFile>,
}

struct OpenFile {
    writer: mcap::Writer<BufWriter<File>>,
    info: FileInfo,
    channels: HashMap<String, (u16, u32)>,
    bytes: u64,
    last_flush: Instant,
}

impl BagWriter {
    /// Creates the bag folder; it must not exist yet (as `ros2 bag record` refuses to overwrite).
    pub fn create(dir: &Path, options: BagOptions) -> Result<Self> {
        if dir.exists() {
            bail!(
                "bag folder {} already exists; choose another -o",
                dir.display()
            );
        }
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create bag folder {}", dir.display()))?;
        let mut writer = BagWriter {
            dir: dir.to_owned(),
            options,
            topics: BTreeMap::new(),
            files: vec![],
            current: None,
        };
        writer.open_file()?;
        Ok(writer)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Declares a topic (its schema and channel go into the file at once, as rosbag2 does);
    /// messages can be written to it from then on.
    pub fn add_topic(&mut self, name: &str, type_name: &str, qos: Vec<QosYaml>) -> Result<()> {
        if self.topics.contains_key(name) {
            return Ok(());
        }
        let topic_metadata = TopicMetadata {
            name: name.to_owned(),
            type_name: type_name.to_owned(),
            serialization_format: "cdr".into(),
            offered_qos_profiles: qos,
            // (Empty for a type we have no definition of, as for a type rosbag2 cannot find.)
            type_description_hash: a2v_msgs::type_hash(type_name).unwrap_or_default(),
        };
        if let Some(file) = self.current.as_mut() {
            file.add_topic(&topic_metadata)?;
        }
        self.topics.insert(
            name.to_owned(),
            TopicWithCount {
                topic_metadata,
                message_count: 0,
            },
        );
        Ok(())
    }

    /// Writes one serialised message (CDR with its encapsulation header), stamped with the time
    /// it was received (`log_time`) and sent (`publish_time`), in nanoseconds since the epoch.
    pub fn write(
        &mut self,
        topic: &str,
        log_time: u64,
        publish_time: u64,
        cdr: &[u8],
    ) -> Result<()> {
        if !self.topics.contains_key(topic) {
            bail!("topic {topic} was not added to the bag");
        }
        if self.needs_split(log_time) {
            self.close_file()?;
            self.open_file()?;
        }
        let Some(file) = self.current.as_ref() else {
            bail!("the bag is closed")
        };
        let needed = self.bytes_to_close(file, cdr.len());
        if let Some(free) = free_bytes(&self.dir).filter(|&free| free < needed) {
            bail!(
                "the file system of {} has {:.2} MiB free, less than the {:.2} MiB that this \
                 message and closing the bag take",
                self.dir.display(),
                free as f64 / MIB,
                needed as f64 / MIB
            );
        }
        let file = self.current.as_mut().expect("checked above");
        let (channel_id, sequence) = file
            .channels
            .get_mut(topic)
            .map(|(id, seq)| {
                *seq += 1;
                (*id, *seq)
            })
            .expect("every added topic has a channel in the open file");
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time,
            publish_time,
        };
        file.writer
            .write_to_known_channel(&header, cdr)
            .context("cannot write to the MCAP file")?;
        file.bytes += cdr.len() as u64 + 31;
        let info = &mut file.info;
        if info.message_count == 0 || log_time < info.starting_time.nanoseconds_since_epoch {
            let end = info.starting_time.nanoseconds_since_epoch + info.duration.nanoseconds;
            info.starting_time.nanoseconds_since_epoch = log_time;
            info.duration.nanoseconds = end.max(log_time) - log_time;
        }
        let start = info.starting_time.nanoseconds_since_epoch;
        info.duration.nanoseconds = info.duration.nanoseconds.max(log_time - start);
        info.message_count += 1;
        self.topics.get_mut(topic).unwrap().message_count += 1;
        if file.last_flush.elapsed() >= self.options.flush_interval {
            file.writer.flush().context("cannot flush the MCAP file")?;
            file.last_flush = Instant::now();
        }
        Ok(())
    }

    /// Finishes the open file (summary, footer) and writes the final metadata.yaml.
    pub fn close(mut self) -> Result<BagMetadata> {
        self.close_file()?;
        let meta = self.metadata();
        meta.write(&self.dir)?;
        Ok(meta)
    }

    pub fn metadata(&self) -> BagMetadata {
        let mut files = self.files.clone();
        files.extend(self.current.as_ref().map(|f| f.info.clone()));
        summarize(&files, self.topics.values().cloned().collect())
    }

    /// Bytes the open file may yet put on disk if `message` is written and the bag closed: the
    /// open chunk, the buffer ahead of the file, the message, the summary (an index per chunk)
    /// and metadata.yaml.
    fn bytes_to_close(&self, file: &OpenFile, message: usize) -> u64 {
        let chunks = file.bytes / self.options.chunk_size + 1;
        let summary = chunks * 512 + (self.topics.len() as u64) * 16 * 1024;
        self.options.chunk_size + WRITE_BUFFER as u64 + message as u64 + summary + 256 * 1024
    }

    fn needs_split(&self, log_time: u64) -> bool {
        let Some(file) = &self.current else {
            return false;
        };
        let too_big = self
            .options
            .max_file_size
            .is_some_and(|max| file.bytes >= max);
        let too_long = self.options.max_file_duration.is_some_and(|max| {
            file.info.message_count > 0
                && log_time.saturating_sub(file.info.starting_time.nanoseconds_since_epoch)
                    >= max.as_nanos() as u64
        });
        too_big || too_long
    }

    fn open_file(&mut self) -> Result<()> {
        let name = self
            .dir
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("bag")
            .to_owned();
        let file_name = format!("{name}_{}.mcap", self.files.len());
        let path = self.dir.join(&file_name);
        let file =
            File::create(&path).with_context(|| format!("cannot create {}", path.display()))?;
        let writer =
            write_options(&self.options).create(BufWriter::with_capacity(WRITE_BUFFER, file))?;
        let mut open = OpenFile {
            writer,
            info: FileInfo {
                path: file_name,
                starting_time: StartingTime::default(),
                duration: Nanoseconds::default(),
                message_count: 0,
            },
            channels: HashMap::new(),
            bytes: 0,
            last_flush: Instant::now(),
        };
        for t in self.topics.values() {
            open.add_topic(&t.topic_metadata)?;
        }
        self.current = Some(open);
        self.metadata().write(&self.dir)
    }

    fn close_file(&mut self) -> Result<()> {
        if let Some(mut file) = self.current.take() {
            file.writer
                .finish()
                .with_context(|| format!("cannot finish {}", file.info.path))?;
            self.files.push(file.info);
            self.metadata().write(&self.dir)?;
        }
        Ok(())
    }
}

impl OpenFile {
    fn add_topic(&mut self, topic: &TopicMetadata) -> Result<()> {
        let id = add_channel(&mut self.writer, topic)?;
        self.channels.insert(topic.name.clone(), (id, 0));
        Ok(())
    }
}

pub(crate) fn write_options(options: &BagOptions) -> mcap::WriteOptions {
    let compression = match options.compression {
        ChunkCompression::None => None,
        ChunkCompression::Lz4 => Some(mcap::Compression::Lz4),
        ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
    };
    mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("action2video a2v-bag ", env!("CARGO_PKG_VERSION")))
        .compression(compression)
        .chunk_size(Some(options.chunk_size))
        // mcap takes a u32 and hands zstd `level as i32`: a negative level passes through.
        .compression_level(options.compression_level as u32)
}

/// Adds the schema (full ros2msg definition) and channel (cdr, with rosbag2's metadata) of a topic.
pub(crate) fn add_channel<W: std::io::Write + std::io::Seek>(
    writer: &mut mcap::Writer<W>,
    topic: &TopicMetadata,
) -> Result<u16> {
    let definition = a2v_msgs::definition::full_definition(&topic.type_name).unwrap_or_default();
    let schema = writer.add_schema(&topic.type_name, "ros2msg", definition.as_bytes())?;
    let metadata = BTreeMap::from([
        (
            "offered_qos_profiles".to_owned(),
            to_channel_metadata(&topic.offered_qos_profiles),
        ),
        (
            "topic_type_hash".to_owned(),
            topic.type_description_hash.clone(),
        ),
    ]);
    Ok(writer.add_channel(schema, &topic.name, "cdr", &metadata)?)
}

/// Bag-level metadata from its files and topics.
pub(crate) fn summarize(files: &[FileInfo], topics: Vec<TopicWithCount>) -> BagMetadata {
    let start = files
        .iter()
        .filter(|f| f.message_count > 0)
        .map(|f| f.starting_time.nanoseconds_since_epoch)
        .min()
        .unwrap_or(0);
    let end = files
        .iter()
        .filter(|f| f.message_count > 0)
        .map(|f| f.starting_time.nanoseconds_since_epoch + f.duration.nanoseconds)
        .max()
        .unwrap_or(start);
    BagMetadata {
        version: 9,
        storage_identifier: "mcap".into(),
        duration: Nanoseconds {
            nanoseconds: end - start,
        },
        starting_time: StartingTime {
            nanoseconds_since_epoch: start,
        },
        message_count: files.iter().map(|f| f.message_count).sum(),
        topics_with_message_count: topics,
        compression_format: String::new(),
        compression_mode: String::new(),
        relative_file_paths: files.iter().map(|f| f.path.clone()).collect(),
        files: files.to_vec(),
        custom_data: Default::default(),
        ros_distro: "jazzy".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reader::{bag_files, contents, read_all};

    #[test]
    fn splits_by_duration_and_lists_every_file_in_metadata() {
        let dir = std::env::temp_dir()
            .join(format!("a2v-writer-{}", std::process::id()))
            .join("bag");
        let _ = std::fs::remove_dir_all(&dir);
        let options = BagOptions {
            max_file_duration: Some(Duration::from_secs(1)),
            compression: ChunkCompression::Lz4,
            ..BagOptions::default()
        };
        let mut bag = BagWriter::create(&dir, options).unwrap();
        bag.add_topic("/chatter", "std_msgs/msg/String", vec![])
            .unwrap();
        let payload = a2v_msgs::to_cdr(&a2v_msgs::std_msgs::String {
            data: "hello".into(),
        });
        for i in 0..25u64 {
            bag.write("/chatter", 1_000_000_000 + i * 100_000_000, 0, &payload)
                .unwrap();
        }
        assert!(bag
            .write("/other", 0, 0, &payload)
            .unwrap_err()
            .to_string()
            .contains("/other"));
        let meta = bag.close().unwrap();
        assert_eq!(meta.message_count, 25);
        assert_eq!(
            meta.relative_file_paths,
            ["bag_0.mcap", "bag_1.mcap", "bag_2.mcap"]
        );
        assert_eq!(
            meta.files
                .iter()
                .map(|f| f.message_count)
                .collect::<Vec<_>>(),
            [10, 10, 5]
        );
        assert_eq!(meta.duration.nanoseconds, 2_400_000_000);
        assert_eq!(BagMetadata::read(&dir).unwrap(), meta);
        let files = bag_files(&dir).unwrap();
        let scans: Vec<_> = files.iter().map(|f| contents(f).unwrap()).collect();
        assert!(scans.iter().all(|s| s.has_summary && s.truncated.is_none()));
        assert_eq!(scans.iter().map(|s| s.message_count).sum::<u64>(), 25);
        assert!(BagWriter::create(&dir, BagOptions::default())
            .err()
            .unwrap()
            .to_string()
            .contains("already exists"));
        std::fs::remove_dir_all(dir.parent().unwrap()).unwrap();
    }

    #[test]
    fn the_compression_level_reaches_the_chunks() {
        let root = std::env::temp_dir().join(format!("a2v-writer-level-{}", std::process::id()));
        // Text that compresses, and better with effort: words drawn from a few hundred.
        let mut state = 7u32;
        let text: Vec<String> = (0..20_000)
            .map(|_| {
                state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
                format!("word{} ", (state >> 16) % 300)
            })
            .collect();
        let payload = a2v_msgs::to_cdr(&a2v_msgs::std_msgs::String {
            data: text.concat(),
        });
        let size = |level: i32| {
            let dir = root.join(format!("level{level}"));
            let mut bag = BagWriter::create(
                &dir,
                BagOptions {
                    compression: ChunkCompression::Zstd,
                    compression_level: level,
                    ..BagOptions::default()
                },
            )
            .unwrap();
            bag.add_topic("/text", "std_msgs/msg/String", vec![])
                .unwrap();
            for i in 0..4 {
                bag.write("/text", i, 0, &payload).unwrap();
            }
            bag.close().unwrap();
            let file = dir.join(format!("level{level}_0.mcap"));
            assert_eq!(read_all(&file).unwrap().len(), 4);
            std::fs::metadata(file).unwrap().len()
        };
        let (fastest, fast, thorough) = (size(-7), size(1), size(15));
        std::fs::remove_dir_all(&root).unwrap();
        assert!(
            thorough * 10 < fast * 9,
            "level 15 gives {thorough} bytes, level 1 {fast}"
        );
        // (A negative level read as a large one would compress better, not worse.)
        assert!(
            fast < fastest,
            "level 1 gives {fast} bytes, level -7 {fastest}"
        );
    }

    #[test]
    fn a_level_outside_the_compressions_range_is_refused_naming_it() {
        assert_eq!(ChunkCompression::Zstd.check_level(-7).unwrap(), -7);
        let err = ChunkCompression::Zstd
            .check_level(23)
            .unwrap_err()
            .to_string();
        assert!(err.contains("23") && err.contains("-7 to 22"), "{err}");
        let err = ChunkCompression::Lz4
            .check_level(-1)
            .unwrap_err()
            .to_string();
        assert!(err.contains("-1") && err.contains("0 to 12"), "{err}");
    }
}
