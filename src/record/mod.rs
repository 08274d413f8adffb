//! Recording: one MCAP file per run, written off the real-time thread.
//!
//! The control thread fills a fixed-size [`TickRecord`] every tick (and an [`Event`] when
//! something happens) and hands it to [`RecordSender::try_send`], which never blocks and never
//! allocates; a full queue drops the record and counts it ([`RecordSender::drops`]), and the
//! control thread copies that count into the next tick record. The [`Recorder`] runs on its
//! own named thread (`rigd-recorder`), drains the queue and writes MCAP: JSON messages with
//! `jsonschema` schemas, one channel per stream ([`message::topic`]), zstd chunks of at most
//! 1 MiB flushed at least every second of tick time, metadata records for the rig config,
//! signal spec, software and run summary. [`reader`] reads files back, including ones cut
//! short by a crash.
//!
//! Real-time safe: [`queue`] (once, at set-up) and [`RecordSender::try_send`]. Everything else
//! runs on the recorder thread or in report tools. Depends on nothing else in the crate.
//!
//! Channel rates: every per-tick channel carries one message per tick; `/metrics/live` every
//! [`RecorderOptions::metrics_every_ticks`] ticks and `/recorder/drops` every
//! [`RecorderOptions::drops_every_ticks`] ticks and whenever the drop count changes (both
//! recorded in the channel metadata as `every_ticks`); `/events` and `/log` once per event.

mod convert;
mod error;
mod event_msg;
pub mod message;
mod queue;
pub mod reader;
mod types;
pub(crate) mod utc;
mod writer;

pub use error::{Error, Result};
pub use queue::{
    Backlog, Record, RecordReceiver, RecordSender, SendError, queue, queue_with_backlog,
};
pub use types::{
    Event, EventKind, ImuSample, LEGS, LiveMetrics, LoopTiming, LvdtSample, NamedCode, POSE_FIELDS,
    Prediction, TickRecord,
};
pub use writer::{
    MAX_CHUNK_TARGET_BYTES, Recorder, RecorderHandle, RecorderOptions, RecorderStatus,
    RecordingInfo, RunMetadata, THREAD_NAME,
};
