//! Whole-capture decoding: a file of raw sbgECom bytes (as recorded from the serial port)
//! into time-stamped logs plus link-health counters.
//!
//! Uses the same streaming [`Decoder`] as the live reader, then [`Decoder::finish`], so a
//! capture decodes exactly as the live stream would have, plus the frames a false sync near
//! the end of the file would otherwise hide. Time stamps are unwrapped with one
//! [`TimeUnwrapper`] over all logs in stream order (one device clock). Offline use; it
//! allocates the log vector.

use std::path::Path;

use serde::Serialize;

use super::frame::{Counters, Decoder};
use super::logs::{EkfEuler, Log, LogError, LogKind, ShipMotion};
use super::time::TimeUnwrapper;

/// One decoded log with its unwrapped device time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedLog {
    /// Device time, µs since power-up, unwrapped across the 71.6-min wrap of the u32 stamp.
    pub time_us: u64,
    /// The log.
    pub log: Log,
}

/// Accepted and rejected counts of one log kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct LogCount {
    /// Logs decoded.
    pub accepted: u64,
    /// Valid frames of this kind whose payload was too short.
    pub rejected: u64,
}

/// Per-kind [`LogCount`]s.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LogCounts([LogCount; LogKind::ALL.len()]);

impl LogCounts {
    /// The counts of `kind`.
    pub fn get(&self, kind: LogKind) -> LogCount {
        self.0[kind.index()]
    }

    /// Every kind with its counts, in message-id order.
    pub fn iter(&self) -> impl Iterator<Item = (LogKind, LogCount)> + '_ {
        LogKind::ALL.into_iter().map(|k| (k, self.get(k)))
    }

    fn record(&mut self, result: &Result<Log, LogError>) {
        match result {
            Ok(log) => self.0[log.kind().index()].accepted += 1,
            Err(LogError::TooShort { kind, .. }) => self.0[kind.index()].rejected += 1,
        }
    }
}

impl Serialize for LogCounts {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.iter().map(|(k, c)| (k.sbg_name(), c)))
    }
}

/// A decoded capture.
#[derive(Debug, Clone, PartialEq)]
pub struct Capture {
    /// Every accepted log, in stream order.
    pub logs: Vec<TimedLog>,
    /// Frame- and log-layer counters over the whole file.
    pub counters: Counters,
    /// Accepted/rejected counts per log kind.
    pub log_counts: LogCounts,
}

impl Capture {
    /// The logs of one kind with their unwrapped times.
    pub fn logs_of(&self, kind: LogKind) -> impl Iterator<Item = &TimedLog> + '_ {
        self.logs.iter().filter(move |t| t.log.kind() == kind)
    }

    /// EKF_EULER logs with their unwrapped times, µs.
    pub fn ekf_euler(&self) -> impl Iterator<Item = (u64, &EkfEuler)> + '_ {
        self.logs.iter().filter_map(|t| match &t.log {
            Log::EkfEuler(e) => Some((t.time_us, e)),
            _ => None,
        })
    }

    /// SHIP_MOTION logs (real-time heave, not the delayed HP variant) with their unwrapped
    /// times, µs.
    pub fn ship_motion(&self) -> impl Iterator<Item = (u64, &ShipMotion)> + '_ {
        self.logs.iter().filter_map(|t| match &t.log {
            Log::ShipMotion(s) => Some((t.time_us, s)),
            _ => None,
        })
    }
}

/// Decodes a whole capture held in memory.
pub fn decode_capture(bytes: &[u8]) -> Capture {
    let mut decoder = Decoder::new();
    let mut unwrapper = TimeUnwrapper::new();
    let mut logs = Vec::new();
    let mut log_counts = LogCounts::default();
    let mut take = |r: Result<Log, LogError>| {
        log_counts.record(&r);
        if let Ok(log) = r {
            let time_us = unwrapper.unwrap_us(log.time_stamp_us());
            logs.push(TimedLog { time_us, log });
        }
    };
    decoder.feed_logs(bytes, &mut take);
    decoder.finish();
    while let Some(r) = decoder.next_log() {
        take(r);
    }
    Capture {
        logs,
        counters: decoder.counters(),
        log_counts,
    }
}

/// Why a capture file could not be decoded.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CaptureError {
    /// The file could not be read.
    #[error("{file}: cannot read: {reason}")]
    Io {
        /// File name as given.
        file: String,
        /// The operating system's reason.
        reason: String,
    },
}

/// Reads and decodes a capture file.
pub fn read_capture(path: &Path) -> Result<Capture, CaptureError> {
    let bytes = std::fs::read(path).map_err(|e| CaptureError::Io {
        file: path.display().to_string(),
        reason: e.to_string(),
    })?;
    Ok(decode_capture(&bytes))
}
