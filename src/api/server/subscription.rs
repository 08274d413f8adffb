//! One connection's push stream: telemetry decimated to the subscribed rate, and every
//! event, put on the connection's bounded outbound queue without ever waiting.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use tokio::sync::broadcast::{self, error::RecvError};
use tokio::sync::mpsc::{self, error::TrySendError};
use tokio::task::JoinHandle;

use crate::api::protocol::ServerMessage;
use crate::api::types::{Event, Telemetry};

/// Counters of what a connection lost because it read too slowly.
#[derive(Debug, Default)]
pub(super) struct Drops {
    /// Telemetry frames not queued.
    pub(super) frames: AtomicU64,
    /// Events not queued.
    pub(super) events: AtomicU64,
}

/// A running push stream; aborted when dropped.
pub(super) struct Subscription {
    rate_bits: Arc<AtomicU64>,
    task: JoinHandle<()>,
}

impl Drop for Subscription {
    fn drop(&mut self) {
        self.task.abort();
    }
}

impl Subscription {
    /// Starts pumping `telemetry` (decimated to `rate_hz`) and `events` into `out`.
    ///
    /// Telemetry is queued only while more than `reserve` slots are free, so events and
    /// request answers always find room; events take any free slot. Neither ever waits:
    /// what does not fit is counted in `drops`.
    pub(super) fn start(
        telemetry: broadcast::Receiver<Telemetry>,
        events: broadcast::Receiver<Event>,
        out: mpsc::Sender<String>,
        rate_hz: f64,
        reserve: usize,
        drops: Arc<Drops>,
    ) -> Self {
        let rate_bits = Arc::new(AtomicU64::new(rate_hz.to_bits()));
        let task = tokio::spawn(pump(
            Some(telemetry),
            Some(events),
            out,
            rate_bits.clone(),
            reserve,
            drops,
        ));
        Self { rate_bits, task }
    }

    /// Changes the telemetry rate of a running stream.
    pub(super) fn set_rate(&self, rate_hz: f64) {
        self.rate_bits.store(rate_hz.to_bits(), Ordering::Relaxed);
    }
}

async fn recv_or_never<T: Clone>(rx: &mut Option<broadcast::Receiver<T>>) -> Result<T, RecvError> {
    match rx {
        Some(r) => r.recv().await,
        None => std::future::pending().await,
    }
}

/// Chooses which samples to forward: one per period of daemon time (`t_s`), so a stepped
/// simulation is decimated the same way as a real-time run.
#[derive(Debug, Default)]
pub(super) struct Decimator {
    last_t_s: Option<f64>,
}

impl Decimator {
    /// True if a sample at `t_s` is due at `rate_hz`.
    pub(super) fn due(&mut self, t_s: f64, rate_hz: f64) -> bool {
        let period_s = 1.0 / rate_hz;
        let due = match self.last_t_s {
            None => true,
            // A clock that went back (daemon restarted its time base) starts afresh.
            Some(last) => t_s < last || t_s - last >= period_s * (1.0 - 1e-6),
        };
        if due {
            self.last_t_s = Some(t_s);
        }
        due
    }
}

async fn pump(
    mut telemetry: Option<broadcast::Receiver<Telemetry>>,
    mut events: Option<broadcast::Receiver<Event>>,
    out: mpsc::Sender<String>,
    rate_bits: Arc<AtomicU64>,
    reserve: usize,
    drops: Arc<Drops>,
) {
    let mut decimator = Decimator::default();
    while telemetry.is_some() || events.is_some() {
        tokio::select! {
            // Events first: they are rare and must not starve behind a telemetry burst.
            biased;
            ev = recv_or_never(&mut events) => match ev {
                Ok(event) => {
                    let line = ServerMessage::Event { event }.encode();
                    match out.try_send(line) {
                        Ok(()) => {}
                        Err(TrySendError::Full(_)) => {
                            drops.events.fetch_add(1, Ordering::Relaxed);
                        }
                        Err(TrySendError::Closed(_)) => return,
                    }
                }
                Err(RecvError::Lagged(n)) => {
                    drops.events.fetch_add(n, Ordering::Relaxed);
                }
                Err(RecvError::Closed) => events = None,
            },
            sample = recv_or_never(&mut telemetry) => match sample {
                Ok(sample) => {
                    let rate_hz = f64::from_bits(rate_bits.load(Ordering::Relaxed));
                    if !decimator.due(sample.t_s, rate_hz) {
                        continue;
                    }
                    if out.is_closed() {
                        return;
                    }
                    if out.capacity() <= reserve {
                        drops.frames.fetch_add(1, Ordering::Relaxed);
                        continue;
                    }
                    let line = ServerMessage::Telemetry {
                        dropped_frames: drops.frames.load(Ordering::Relaxed),
                        dropped_events: drops.events.load(Ordering::Relaxed),
                        sample,
                    }
                    .encode();
                    match out.try_send(line) {
                        Ok(()) => {}
                        Err(TrySendError::Full(_)) => {
                            drops.frames.fetch_add(1, Ordering::Relaxed);
                        }
                        Err(TrySendError::Closed(_)) => return,
                    }
                }
                // Samples the decimator would mostly have skipped anyway.
                Err(RecvError::Lagged(_)) => {}
                Err(RecvError::Closed) => telemetry = None,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimates_a_500_hz_stream_to_20_hz() {
        let mut d = Decimator::default();
        let sent = (0..5000).filter(|&k| d.due(k as f64 * 0.002, 20.0)).count();
        // 10 s of samples at 20 Hz: one every 25th sample.
        assert_eq!(sent, 200);
    }

    #[test]
    fn a_clock_that_goes_back_restarts_decimation() {
        let mut d = Decimator::default();
        assert!(d.due(10.0, 1.0));
        assert!(!d.due(10.5, 1.0));
        assert!(d.due(0.0, 1.0));
        assert!(!d.due(0.5, 1.0));
        assert!(d.due(1.0, 1.0));
    }
}
