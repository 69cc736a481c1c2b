//! Pacing of fragmented samples, per participant.
//!
//! Without it a large sample leaves in one burst of datagrams, and a reader on a
//! stock socket receive buffer (Linux: 208 KiB) loses most of it and must have it
//! repaired, while the writer's history moves on. A fixed rate is either too slow
//! for a fast reader's load or too bursty for a slow reader: at 400 MB/s a stock
//! Fast DDS reader takes 1024x1024 images at 100 Hz (314 MB/s), but the Python
//! Cyclone reader's 30 Hz stream of them arrives later. So the rate starts at the
//! floor and grows only when the load needs it.

use std::time::{Duration, Instant};

use log::warn;

use crate::rtps::constant::{
  PACING_BURST_BYTES, PACING_BYTES_PER_SECOND, PACING_GROWTH, PACING_MAX_OVER_FLOOR,
};

/// A token bucket of `PACING_BURST_BYTES` refilled at `rate`, which never goes
/// under `floor` nor over `PACING_MAX_OVER_FLOOR` times it.
///
/// A writer whose next sample is already written when the pacer holds it back is
/// offered more than the rate: the rate grows by `PACING_GROWTH` bytes per second
/// for each second held back so, and stops growing once the writer keeps up. It
/// does not ease back when the load falls: what lies above the load is what repair
/// is sent with (a reader's history of 10 images at 100 Hz waits 100 ms for it).
/// Nor do readers' losses cut it: a stock Fast DDS reader loses a few percent of
/// the datagrams of a 314 MB/s stream (as from its own writer) and takes it all as
/// long as repair keeps up, and a slower rate only puts the writer behind its load.
/// A reader slower than the floor needs the floor set lower
/// (`RUSTDDS_PACING_BYTES_PER_SECOND`).
#[derive(Debug)]
pub(crate) struct Pacer {
  tokens: f64,
  last: Instant,
  rate: f64,
  floor: f64,
}

impl Pacer {
  /// A full bucket, at `floor` bytes per second.
  pub(crate) fn new(floor: f64) -> Self {
    Self {
      tokens: PACING_BURST_BYTES as f64,
      last: Instant::now(),
      rate: floor,
      floor,
    }
  }

  /// Bytes per second.
  pub(crate) fn rate(&self) -> f64 {
    self.rate
  }

  /// None when `bytes` may go now, else how long until they may.
  pub(crate) fn take(&mut self, bytes: usize) -> Option<Duration> {
    let capacity = PACING_BURST_BYTES as f64;
    let now = Instant::now();
    self.tokens =
      (self.tokens + now.duration_since(self.last).as_secs_f64() * self.rate).min(capacity);
    self.last = now;
    // A datagram larger than the bucket goes once the bucket is full.
    let needed = (bytes as f64).min(capacity);
    if self.tokens >= needed {
      self.tokens -= bytes as f64;
      None
    } else {
      Some(Duration::from_secs_f64((needed - self.tokens) / self.rate))
    }
  }

  /// The pacer held a writer's push back for `wait` while the writer's next sample
  /// was already written.
  pub(crate) fn held_back_behind(&mut self, wait: Duration) {
    self.rate =
      (self.rate + PACING_GROWTH * wait.as_secs_f64()).min(self.floor * PACING_MAX_OVER_FLOOR);
  }
}

thread_local! {
  // Every writer of a participant runs on its event-loop thread, so this paces
  // the participant's writers together.
  pub(crate) static PACER: std::cell::RefCell<Pacer> = std::cell::RefCell::new(Pacer::new(floor()));
}

/// The pacer's floor: `PACING_BYTES_PER_SECOND`, or `RUSTDDS_PACING_BYTES_PER_SECOND`
/// where that is a positive number of bytes per second. A link slower than the
/// loopback (1 GbE carries 125 MB/s) wants less, and a benchmark compares rates.
fn floor() -> f64 {
  const VAR: &str = "RUSTDDS_PACING_BYTES_PER_SECOND";
  static RATE: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
  *RATE.get_or_init(|| match std::env::var(VAR) {
    Err(_) => PACING_BYTES_PER_SECOND,
    Ok(text) => match text.trim().parse::<f64>() {
      Ok(rate) if rate.is_finite() && rate > 0.0 => rate,
      _ => {
        warn!(
          "{VAR}={text:?} is not a positive number of bytes per second: pacing from \
           {PACING_BYTES_PER_SECOND}"
        );
        PACING_BYTES_PER_SECOND
      }
    },
  })
}

#[cfg(test)]
mod tests {
  use super::*;

  // The pacer lets a full bucket go at once, then holds the next datagram back
  // for as long as the rate takes to earn it.
  #[test]
  fn pacer_lets_a_burst_go_then_holds_to_the_rate() {
    let mut pacer = Pacer::new(PACING_BYTES_PER_SECOND);
    let datagram = 64 * 1024;
    let mut sent = 0;
    while pacer.take(datagram).is_none() {
      sent += datagram;
    }
    assert_eq!(sent, PACING_BURST_BYTES);
    let wait = pacer.take(datagram).expect("the bucket is empty");
    let earn = datagram as f64 / PACING_BYTES_PER_SECOND;
    assert!(
      wait.as_secs_f64() <= earn && wait.as_secs_f64() > earn * 0.5,
      "{wait:?}"
    );
  }

  // Held back with a next sample waiting, the rate grows with the time held back,
  // up to its ceiling.
  #[test]
  fn the_rate_grows_with_the_time_held_back_behind() {
    let floor = 100e6;
    let mut pacer = Pacer::new(floor);
    pacer.held_back_behind(Duration::from_millis(10));
    let grown = floor + PACING_GROWTH * 0.010;
    assert!((pacer.rate() - grown).abs() < 1.0, "{}", pacer.rate());
    pacer.held_back_behind(Duration::from_secs(3600));
    assert_eq!(pacer.rate(), floor * PACING_MAX_OVER_FLOOR);
  }
}
