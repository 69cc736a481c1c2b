//! Where logs go. The nodes' own lines and the `log` records of the libraries under them
//! (RustDDS, ros2-client: a clamped socket buffer, a lost participant) alike reach stderr as
//! `[LEVEL] [stamp] [name]: msg`, as rclcpp writes them, and /rosout, the libraries' through
//! the process's first live node under their own logger name (`rustdds.network`). A library
//! repeats itself (RustDDS warns of a clamped buffer per socket, of a reader without locators
//! per message): each kind of its messages is told once a process.

use std::cell::Cell;
use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::{Mutex, Once};
use std::time::{Duration, Instant};

use ros2_client::log::LogLevel as RosLevel;
use ros2_client::rosout::{NodeLoggingHandle, RosoutRaw};

use crate::args::LogLevel;

static NODE_LEVEL: AtomicU8 = AtomicU8::new(LogLevel::Info as u8);
/// The libraries are chatty below warnings; `--log-level debug` hears them too.
static LIBRARY_LEVEL: AtomicU8 = AtomicU8::new(LogLevel::Warn as u8);
static SINKS: Mutex<Vec<(String, NodeLoggingHandle)>> = Mutex::new(Vec::new());
/// The kinds of library messages told so far: the logger and the message up to its first
/// brace, at most 60 characters, digits aside.
static TOLD: Mutex<Option<HashSet<String>>> = Mutex::new(None);

/// Sets the level below which logs are dropped, for the whole process: the nodes' at `level`,
/// the libraries' at `level` too when it is debug or above warnings, else at warnings.
pub fn set_level(level: LogLevel) {
    NODE_LEVEL.store(level as u8, Ordering::Relaxed);
    let library = if level == LogLevel::Debug {
        level as u8
    } else {
        (level as u8).max(LogLevel::Warn as u8)
    };
    LIBRARY_LEVEL.store(library, Ordering::Relaxed);
    install();
    // The libraries' macros skip a record below this before building it.
    log::set_max_level(if level == LogLevel::Debug {
        log::LevelFilter::Trace
    } else {
        log::LevelFilter::Warn
    });
}

pub(crate) fn node_level_allows(level: LogLevel) -> bool {
    level as u8 >= NODE_LEVEL.load(Ordering::Relaxed)
}

/// Routes the `log` records of every library to stderr and /rosout (once a process).
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if log::set_logger(&LOGGER).is_ok() {
            log::set_max_level(log::LevelFilter::Warn);
        }
    });
}

/// `fqn`'s /rosout, for the libraries' records while the node lives.
pub(crate) fn add_sink(fqn: &str, handle: NodeLoggingHandle) {
    install();
    SINKS.lock().unwrap().push((fqn.to_owned(), handle));
}

pub(crate) fn remove_sink(fqn: &str) {
    SINKS.lock().unwrap().retain(|(name, _)| name != fqn);
}

/// One line on stderr, as rclcpp writes it.
pub(crate) fn to_stderr(level: LogLevel, name: &str, msg: &str) {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    let label = format!("{level:?}").to_uppercase();
    eprintln!(
        "[{label}] [{}.{:09}] [{name}]: {msg}",
        now.as_secs(),
        now.subsec_nanos()
    );
}

pub(crate) fn ros_level(level: LogLevel) -> RosLevel {
    match level {
        LogLevel::Debug => RosLevel::Debug,
        LogLevel::Info => RosLevel::Info,
        LogLevel::Warn => RosLevel::Warn,
        LogLevel::Error => RosLevel::Error,
        LogLevel::Fatal => RosLevel::Fatal,
    }
}

struct Logger;
static LOGGER: Logger = Logger;

thread_local! {
    /// Set while a record is being published: what DDS logs about publishing it is dropped,
    /// not published in turn.
    static PUBLISHING: Cell<bool> = const { Cell::new(false) };
}

/// Which warnings may be logged now: each kind from each call site once a period (as
/// rclcpp's RCLCPP_WARN_THROTTLE, but a kind apart, so that a NaN does not hide an unknown
/// joint name), with how many of that kind were held back since it last was.
#[derive(Default)]
pub struct Throttle(HashMap<(&'static std::panic::Location<'static>, String), (Instant, u64)>);

impl Throttle {
    /// Once a period for `msg`'s kind (the message with its digits masked) from `site`:
    /// Some(messages held back since the last), else None.
    pub fn allow(
        &mut self,
        site: &'static std::panic::Location<'static>,
        msg: &str,
        period: Duration,
        now: Instant,
    ) -> Option<u64> {
        let kind = msg.replace(|c: char| c.is_ascii_digit(), "#");
        match self.0.get_mut(&(site, kind.clone())) {
            Some((last, held)) if now.duration_since(*last) < period => {
                *held += 1;
                None
            }
            Some((last, held)) => {
                *last = now;
                Some(std::mem::take(held))
            }
            None => {
                // Bounded, however many kinds a stream of bad messages makes up.
                if self.0.len() >= 1024 {
                    self.0
                        .retain(|_, (last, _)| now.duration_since(*last) < period);
                }
                self.0.insert((site, kind), (now, 0));
                Some(0)
            }
        }
    }
}

fn level_of(record: log::Level) -> LogLevel {
    match record {
        log::Level::Error => LogLevel::Error,
        log::Level::Warn => LogLevel::Warn,
        log::Level::Info => LogLevel::Info,
        log::Level::Debug | log::Level::Trace => LogLevel::Debug,
    }
}

impl log::Log for Logger {
    fn enabled(&self, metadata: &log::Metadata) -> bool {
        level_of(metadata.level()) as u8 >= LIBRARY_LEVEL.load(Ordering::Relaxed)
    }

    fn log(&self, record: &log::Record) {
        // tracing's log records of spans (the foxglove crate turns them on) are no messages, and
        // ros2-client echoes each warning a node sends to /rosout, which the node has printed.
        if !self.enabled(record.metadata())
            || PUBLISHING.with(Cell::get)
            || record.target() == "tracing::span"
            || record.target() == "ros2_client::rosout"
        {
            return;
        }
        let level = level_of(record.level());
        let name = record.target().replace("::", ".");
        let msg = record.args().to_string();
        let detail = msg.split('{').next().unwrap_or("").chars().take(60);
        let kind: String = format!("{name}: ")
            .chars()
            .chain(detail.map(|c| if c.is_ascii_digit() { '#' } else { c }))
            .collect();
        if !TOLD
            .lock()
            .unwrap()
            .get_or_insert_with(HashSet::new)
            .insert(kind)
        {
            return;
        }
        to_stderr(level, &name, &msg);
        PUBLISHING.with(|p| p.set(true));
        if let Some((_, sink)) = SINKS.lock().ok().as_deref().and_then(|s| s.first()) {
            sink.rosout_raw(
                ros2_client::builtin_interfaces::Time::now(),
                ros_level(level),
                &name,
                &msg,
                record.file().unwrap_or(""),
                record.module_path().unwrap_or(""),
                record.line().unwrap_or(0),
            );
        }
        PUBLISHING.with(|p| p.set(false));
    }

    fn flush(&self) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_of_warning_is_logged_once_a_period_and_then_counts_what_it_held_back() {
        let (here, there) = (std::panic::Location::caller(), {
            #[track_caller]
            fn site() -> &'static std::panic::Location<'static> {
                std::panic::Location::caller()
            }
            site()
        });
        let mut throttle = Throttle::default();
        let (start, period) = (Instant::now(), Duration::from_secs(5));
        let mut allow =
            |site, msg, ms| throttle.allow(site, msg, period, start + Duration::from_millis(ms));
        assert_eq!(allow(here, "stamp 1.5 repeats", 0), Some(0));
        assert_eq!(allow(here, "stamp 2.5 repeats", 1000), None);
        assert_eq!(allow(here, "stamp 3.5 repeats", 4999), None);
        // Another kind, or another call site, has a period of its own.
        assert_eq!(allow(here, "joint x has position NaN", 4999), Some(0));
        assert_eq!(allow(there, "stamp 1.5 repeats", 4999), Some(0));
        assert_eq!(allow(here, "stamp 4.5 repeats", 5000), Some(2));
        assert_eq!(allow(here, "stamp 5.5 repeats", 6000), None);
        assert_eq!(allow(here, "stamp 6.5 repeats", 10000), Some(1));
    }
}
