//! The MCAP recorder: its own named thread drains the record queue and writes one file per run.
//!
//! Crash safety: the file is created under its final name, schemas, channels and the start
//! metadata are flushed before the thread starts, and chunks are closed only between records,
//! at most [`RecorderOptions::flush_interval_ns`] of tick time after their first record (and
//! after a fault event, and when idle that long). Chunks are buffered in memory and written
//! whole, so the file on disk is always a prefix of the finished file: a killed daemon leaves
//! every chunk up to the last flush readable (see [`reader`](super::reader)).

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender};
use std::thread::JoinHandle;
use std::time::Duration;

use mcap::records::MessageHeader;
use mcap::write::{Metadata, NoSeek};
use mcap::{Compression, WriteOptions, Writer};
use serde::Serialize;

use super::error::{Error, Result};
use super::message::{
    DrivesMsg, DropsMsg, EventMsg, ImuMsg, LegsMsg, LogMsg, LvdtMsg, MeasuredPoseMsg, Message,
    MetricsMsg, PoseMsg, PredictionMsg, StateMsg, TimingMsg, metadata, topic,
};
use super::queue::{Backlog, Envelope, Record, RecordReceiver};
use super::types::{Event, EventKind, TickRecord};
use super::utc::Utc;

/// Largest chunk target: 64 KiB below 1 MiB, so a chunk closed after the record that crossed
/// the target still stays ≤ 1 MiB uncompressed (one tick writes < 8 KiB).
pub const MAX_CHUNK_TARGET_BYTES: usize = 1024 * 1024 - 64 * 1024;

/// MCAP message record overhead: opcode, length, channel, sequence, two time stamps.
const MESSAGE_RECORD_OVERHEAD: usize = 1 + 8 + 2 + 4 + 8 + 8;

/// Name of the recorder thread.
pub const THREAD_NAME: &str = "rigd-recorder";

/// What a run is, written as MCAP metadata at the start of the file.
#[derive(Debug, Clone, Default)]
pub struct RunMetadata {
    /// Wall-clock UTC time at the start, ns since the Unix epoch (from `hw::clock`). Names the
    /// file and anchors message log times.
    pub started_utc_ns: u64,
    /// The injected clock's reading (ns since daemon start) at that same instant. A record
    /// with tick time `t` gets log time `started_utc_ns + (t − clock_at_start_ns)`.
    pub clock_at_start_ns: u64,
    /// The rig config TOML text (metadata `rig_config`, key `toml`).
    pub rig_config_toml: String,
    /// The drive-signal spec text (metadata `signal_spec`, key `text`).
    pub signal_spec: String,
    /// Further key/value pairs for the `run` metadata record (e.g. operator, rig name).
    pub extra: Vec<(String, String)>,
}

/// Recorder settings. The defaults suit a 500 Hz loop.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    /// Longest tick time a record may wait in an open chunk before the chunk is flushed, ns;
    /// also the wall-clock idle time after which an open chunk is flushed. Clamped to
    /// 1 ms…1 s. Default 1 s.
    pub flush_interval_ns: u64,
    /// Uncompressed bytes after which a chunk is closed (at the next record boundary).
    /// Clamped to 4 KiB…[`MAX_CHUNK_TARGET_BYTES`]. Default 896 KiB.
    pub chunk_target_bytes: usize,
    /// `/metrics/live` is written every this many ticks (≥ 1). Default 10 (50 Hz at 500 Hz).
    pub metrics_every_ticks: u32,
    /// `/recorder/drops` is written every this many ticks (≥ 1) and whenever the count
    /// changes. Default 50 (10 Hz at 500 Hz).
    pub drops_every_ticks: u32,
    /// zstd-compress chunks (default true).
    pub compress: bool,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            flush_interval_ns: 1_000_000_000,
            chunk_target_bytes: 896 * 1024,
            metrics_every_ticks: 10,
            drops_every_ticks: 50,
            compress: true,
        }
    }
}

impl RecorderOptions {
    fn clamped(mut self) -> Self {
        self.flush_interval_ns = self.flush_interval_ns.clamp(1_000_000, 1_000_000_000);
        self.chunk_target_bytes = self.chunk_target_bytes.clamp(4096, MAX_CHUNK_TARGET_BYTES);
        self.metrics_every_ticks = self.metrics_every_ticks.max(1);
        self.drops_every_ticks = self.drops_every_ticks.max(1);
        self
    }
}

/// Progress of a running recorder, after everything queued before the request was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecorderStatus {
    /// MCAP messages written (flushed or not).
    pub messages: u64,
    /// Tick records written.
    pub ticks: u64,
    /// Event records written.
    pub events: u64,
    /// Chunks closed and handed to the operating system so far.
    pub chunks_flushed: u64,
    /// File size on disk now (what a crash would leave).
    pub bytes_on_disk: u64,
    /// Records the queue has dropped so far.
    pub queue_drops: u64,
}

/// A finished recording.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingInfo {
    /// The MCAP file.
    pub path: PathBuf,
    /// MCAP messages written.
    pub messages: u64,
    /// Records the queue dropped during the run.
    pub drops: u64,
    /// File size, bytes.
    pub bytes: u64,
}

/// Controls a recorder thread. Dropping it without [`RecorderHandle::finish`] finishes the file
/// anyway, with a `run_summary` saying so.
#[derive(Debug)]
pub struct RecorderHandle {
    path: PathBuf,
    control_tx: SyncSender<Envelope>,
    thread: Option<JoinHandle<Result<RecordingInfo>>>,
}

impl RecorderHandle {
    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Waits until the recorder has written everything queued so far, then reports progress.
    /// Blocks; not for the control thread.
    pub fn status(&self) -> Result<RecorderStatus> {
        let (tx, rx) = std::sync::mpsc::sync_channel(1);
        let ended = || Error::RecorderEnded {
            path: self.path.clone(),
        };
        self.control_tx
            .send(Envelope::Barrier(tx))
            .map_err(|_| ended())?;
        rx.recv().map_err(|_| ended())
    }

    /// Writes every record queued so far, then the `run_summary` metadata (`summary` plus
    /// `recorder.*` counters), the MCAP summary and footer; syncs the file and ends the thread.
    /// Blocks until done.
    pub fn finish(mut self, summary: Vec<(String, String)>) -> Result<RecordingInfo> {
        self.finish_inner(summary)
    }

    fn finish_inner(&mut self, summary: Vec<(String, String)>) -> Result<RecordingInfo> {
        let Some(thread) = self.thread.take() else {
            return Err(Error::RecorderEnded {
                path: self.path.clone(),
            });
        };
        // If the thread has already ended (write error), joining it reports why.
        let _ = self.control_tx.send(Envelope::Finish(summary));
        match thread.join() {
            Ok(result) => result,
            Err(_) => Err(Error::RecorderLost {
                path: self.path.clone(),
            }),
        }
    }
}

impl Drop for RecorderHandle {
    fn drop(&mut self) {
        if self.thread.is_some() {
            let note = vec![(
                "recorder.ended".to_string(),
                "handle dropped without finish".to_string(),
            )];
            let _ = self.finish_inner(note);
        }
    }
}

#[derive(Debug, Clone, Copy)]
enum Chan {
    State,
    PoseCommanded,
    PoseMeasured,
    LegsSetpoint,
    LegsFeedback,
    LegsFollowingError,
    Drives,
    Imu,
    Lvdt,
    Prediction,
    Metrics,
    Timing,
    Drops,
    Events,
    Log,
}

const CHANNEL_COUNT: usize = Chan::Log as usize + 1;

struct ChannelSlot {
    id: u16,
    topic: &'static str,
    sequence: u32,
}

type McapWriter = Writer<NoSeek<BufWriter<File>>>;

/// The recorder thread's state: the MCAP writer and its bookkeeping. Start one with
/// [`Recorder::start`]; it then lives on its own thread until [`RecorderHandle::finish`].
pub struct Recorder {
    path: PathBuf,
    writer: McapWriter,
    channels: Vec<ChannelSlot>,
    options: RecorderOptions,
    started_utc_ns: u64,
    clock_at_start_ns: u64,
    drops: Arc<AtomicU64>,
    buf: Vec<u8>,
    log_text: String,
    messages: u64,
    ticks: u64,
    events: u64,
    chunks_flushed: u64,
    unflushed_bytes: usize,
    first_unflushed_ns: Option<u64>,
    last_drops_written: Option<u64>,
}

impl Recorder {
    /// Creates `<folder>/<UTC start>_<run_name>.mcap` (e.g. `20261213T041500Z_hongze-synthetic.mcap`;
    /// `-2`, `-3`, … appended if taken), writes schemas, channels and the start metadata, and
    /// starts the recorder thread draining `records`. Default [`RecorderOptions`].
    pub fn start(
        folder: impl AsRef<Path>,
        run_name: &str,
        metadata: RunMetadata,
        records: RecordReceiver,
    ) -> Result<RecorderHandle> {
        Self::start_with_options(
            folder,
            run_name,
            metadata,
            records,
            RecorderOptions::default(),
        )
    }

    /// [`Recorder::start`] with explicit options.
    pub fn start_with_options(
        folder: impl AsRef<Path>,
        run_name: &str,
        metadata: RunMetadata,
        records: RecordReceiver,
        options: RecorderOptions,
    ) -> Result<RecorderHandle> {
        let options = options.clamped();
        let folder = folder.as_ref();
        std::fs::create_dir_all(folder).map_err(|source| Error::CreateFolder {
            path: folder.to_path_buf(),
            source,
        })?;
        let stem = format!(
            "{}_{}",
            Utc::from_unix_ns(metadata.started_utc_ns).compact(),
            sanitize(run_name)
        );
        let (path, file) = create_new(folder, &stem)?;
        let write_err = |source| Error::Write {
            path: path.clone(),
            source,
        };
        let compression = options.compress.then_some(Compression::Zstd);
        let writer = WriteOptions::new()
            .compression(compression)
            // Chunks are closed by the recorder at record boundaries, never mid-tick.
            .chunk_size(None)
            // Buffer each chunk and write it whole: the file only ever grows by whole records.
            .disable_seeking(true)
            // Single-threaded zstd: the machine's cores belong to the control loop.
            .compression_threads(0)
            .create(NoSeek::new(BufWriter::with_capacity(64 * 1024, file)))
            .map_err(write_err)?;
        let RecordReceiver {
            rx,
            control_tx,
            drops,
            capacity,
            backlog,
        } = records;
        let mut recorder = Recorder {
            path: path.clone(),
            writer,
            channels: Vec::with_capacity(CHANNEL_COUNT),
            options,
            started_utc_ns: metadata.started_utc_ns,
            clock_at_start_ns: metadata.clock_at_start_ns,
            drops,
            buf: Vec::with_capacity(1024),
            log_text: String::new(),
            messages: 0,
            ticks: 0,
            events: 0,
            chunks_flushed: 0,
            unflushed_bytes: 0,
            first_unflushed_ns: None,
            last_drops_written: None,
        };
        recorder.add_channels().map_err(write_err)?;
        recorder
            .write_start_metadata(run_name, &metadata, capacity)
            .map_err(write_err)?;
        recorder.flush()?;
        let thread = std::thread::Builder::new()
            .name(THREAD_NAME.to_string())
            .spawn(move || recorder.run(rx, backlog))
            .map_err(|source| Error::Spawn {
                path: path.clone(),
                source,
            })?;
        Ok(RecorderHandle {
            path,
            control_tx,
            thread: Some(thread),
        })
    }

    fn add_channels(&mut self) -> mcap::McapResult<()> {
        fn spec<M: Message>(
            chan: Chan,
            topic: &'static str,
        ) -> (Chan, &'static str, &'static str, serde_json::Value) {
            (chan, topic, M::SCHEMA_NAME, M::json_schema())
        }
        let table = [
            spec::<StateMsg>(Chan::State, topic::RIG_STATE),
            spec::<PoseMsg>(Chan::PoseCommanded, topic::POSE_COMMANDED),
            spec::<MeasuredPoseMsg>(Chan::PoseMeasured, topic::POSE_MEASURED),
            spec::<LegsMsg>(Chan::LegsSetpoint, topic::LEGS_SETPOINT),
            spec::<LegsMsg>(Chan::LegsFeedback, topic::LEGS_FEEDBACK),
            spec::<LegsMsg>(Chan::LegsFollowingError, topic::LEGS_FOLLOWING_ERROR),
            spec::<DrivesMsg>(Chan::Drives, topic::DRIVES_STATE),
            spec::<ImuMsg>(Chan::Imu, topic::IMU),
            spec::<LvdtMsg>(Chan::Lvdt, topic::LVDT),
            spec::<PredictionMsg>(Chan::Prediction, topic::MODEL_PREDICTION),
            spec::<MetricsMsg>(Chan::Metrics, topic::METRICS_LIVE),
            spec::<TimingMsg>(Chan::Timing, topic::TIMING_LOOP),
            spec::<DropsMsg>(Chan::Drops, topic::RECORDER_DROPS),
            spec::<EventMsg>(Chan::Events, topic::EVENTS),
            (
                Chan::Log,
                topic::LOG,
                LogMsg::SCHEMA_NAME,
                LogMsg::json_schema(),
            ),
        ];
        for (k, (chan, topic, schema_name, schema)) in table.into_iter().enumerate() {
            debug_assert_eq!(chan as usize, k);
            // Decimated channels say so in their channel metadata.
            let every = match chan {
                Chan::Metrics => Some(self.options.metrics_every_ticks),
                Chan::Drops => Some(self.options.drops_every_ticks),
                _ => None,
            };
            let meta: BTreeMap<String, String> = every
                .map(|n| ("every_ticks".to_string(), n.to_string()))
                .into_iter()
                .collect();
            let schema_id =
                self.writer
                    .add_schema(schema_name, "jsonschema", schema.to_string().as_bytes())?;
            let id = self.writer.add_channel(schema_id, topic, "json", &meta)?;
            self.channels.push(ChannelSlot {
                id,
                topic,
                sequence: 0,
            });
        }
        Ok(())
    }

    fn write_start_metadata(
        &mut self,
        run_name: &str,
        m: &RunMetadata,
        queue_capacity: usize,
    ) -> mcap::McapResult<()> {
        let kv = |pairs: &[(&str, String)]| -> BTreeMap<String, String> {
            pairs
                .iter()
                .map(|(k, v)| ((*k).to_string(), v.clone()))
                .collect()
        };
        self.writer.write_metadata(&Metadata {
            name: metadata::RIG_CONFIG.to_string(),
            metadata: kv(&[("toml", m.rig_config_toml.clone())]),
        })?;
        self.writer.write_metadata(&Metadata {
            name: metadata::SIGNAL_SPEC.to_string(),
            metadata: kv(&[("text", m.signal_spec.clone())]),
        })?;
        let mut software = kv(&[
            ("name", env!("CARGO_PKG_NAME").to_string()),
            ("version", env!("CARGO_PKG_VERSION").to_string()),
            ("mcap_writer", "mcap-rs 0.26".to_string()),
        ]);
        if let Some(describe) = option_env!("RIGD_GIT_DESCRIBE") {
            software.insert("git_describe".to_string(), describe.to_string());
        }
        self.writer.write_metadata(&Metadata {
            name: metadata::SOFTWARE.to_string(),
            metadata: software,
        })?;
        let o = &self.options;
        let file_name = self
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut run = kv(&[
            ("run_name", run_name.to_string()),
            ("file", file_name),
            ("started_utc", Utc::from_unix_ns(m.started_utc_ns).rfc3339()),
            ("started_utc_ns", m.started_utc_ns.to_string()),
            ("clock_at_start_ns", m.clock_at_start_ns.to_string()),
            ("queue_capacity", queue_capacity.to_string()),
            ("flush_interval_ns", o.flush_interval_ns.to_string()),
            ("chunk_target_bytes", o.chunk_target_bytes.to_string()),
            ("metrics_every_ticks", o.metrics_every_ticks.to_string()),
            ("drops_every_ticks", o.drops_every_ticks.to_string()),
            (
                "compression",
                if o.compress { "zstd" } else { "none" }.to_string(),
            ),
        ]);
        for (k, v) in &m.extra {
            run.insert(k.clone(), v.clone());
        }
        self.writer.write_metadata(&Metadata {
            name: metadata::RUN.to_string(),
            metadata: run,
        })
    }

    /// The thread body: write records until asked to finish.
    fn run(self, rx: Receiver<Envelope>, backlog: Backlog) -> Result<RecordingInfo> {
        let result = self.write_until_finished(&rx, &backlog);
        // Whatever ended it (the finish, a write error), the records still queued are not
        // written: uncount them, so a simulated clock waiting on the backlog goes on.
        while let Ok(late) = rx.try_recv() {
            if matches!(late, Envelope::Record(_)) {
                backlog.taken();
            }
        }
        result
    }

    fn write_until_finished(
        mut self,
        rx: &Receiver<Envelope>,
        backlog: &Backlog,
    ) -> Result<RecordingInfo> {
        let idle = Duration::from_nanos(self.options.flush_interval_ns);
        loop {
            let next = rx.recv_timeout(idle);
            if matches!(next, Ok(Envelope::Record(_))) {
                backlog.taken();
            }
            match next {
                Ok(Envelope::Record(Record::Tick(t))) => self.tick(&t)?,
                Ok(Envelope::Record(Record::Event(e))) => self.event(&e)?,
                Ok(Envelope::Barrier(reply)) => {
                    let _ = reply.send(self.status());
                }
                Ok(Envelope::Finish(summary)) => return self.finish(summary),
                Err(RecvTimeoutError::Timeout) => {
                    if self.unflushed_bytes > 0 {
                        self.flush()?;
                    }
                }
                // Unreachable while the handle lives (it holds a sender); finish regardless.
                Err(RecvTimeoutError::Disconnected) => {
                    let note = ("recorder.ended".to_string(), "queue closed".to_string());
                    return self.finish(vec![note]);
                }
            }
        }
    }

    fn log_time(&self, tick_time_ns: u64) -> u64 {
        self.started_utc_ns
            .saturating_add(tick_time_ns.saturating_sub(self.clock_at_start_ns))
    }

    fn put<M: Serialize>(&mut self, chan: Chan, log_time: u64, msg: &M) -> Result<()> {
        let slot = &mut self.channels[chan as usize];
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg).map_err(|source| Error::Encode {
            path: self.path.clone(),
            topic: slot.topic,
            source,
        })?;
        let header = MessageHeader {
            channel_id: slot.id,
            sequence: slot.sequence,
            log_time,
            publish_time: log_time,
        };
        slot.sequence = slot.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, &self.buf)
            .map_err(|source| Error::Write {
                path: self.path.clone(),
                source,
            })?;
        self.messages += 1;
        self.unflushed_bytes += MESSAGE_RECORD_OVERHEAD + self.buf.len();
        Ok(())
    }

    fn tick(&mut self, t: &TickRecord) -> Result<()> {
        let lt = self.log_time(t.tick_time_ns);
        self.put(Chan::State, lt, &StateMsg::from_tick(t))?;
        self.put(Chan::PoseCommanded, lt, &PoseMsg::from_tick(t))?;
        self.put(Chan::PoseMeasured, lt, &MeasuredPoseMsg::from_tick(t))?;
        let legs = |l| LegsMsg::from_array(t.cycle, t.tick_time_ns, l);
        self.put(Chan::LegsSetpoint, lt, &legs(t.leg_setpoint_m))?;
        self.put(Chan::LegsFeedback, lt, &legs(t.leg_feedback_m))?;
        self.put(Chan::LegsFollowingError, lt, &legs(t.following_error_m))?;
        self.put(Chan::Drives, lt, &DrivesMsg::from_tick(t))?;
        self.put(Chan::Imu, lt, &ImuMsg::from_tick(t))?;
        self.put(Chan::Lvdt, lt, &LvdtMsg::from_tick(t))?;
        self.put(Chan::Prediction, lt, &PredictionMsg::from_tick(t))?;
        if self
            .ticks
            .is_multiple_of(u64::from(self.options.metrics_every_ticks))
        {
            self.put(Chan::Metrics, lt, &MetricsMsg::from_tick(t))?;
        }
        self.put(Chan::Timing, lt, &TimingMsg::from_tick(t))?;
        let drops_due = self
            .ticks
            .is_multiple_of(u64::from(self.options.drops_every_ticks));
        if drops_due || self.last_drops_written != Some(t.queue_drops) {
            self.put(Chan::Drops, lt, &DropsMsg::from_tick(t))?;
            self.last_drops_written = Some(t.queue_drops);
        }
        self.ticks += 1;
        self.after_record(t.tick_time_ns, false)
    }

    fn event(&mut self, e: &Event) -> Result<()> {
        let lt = self.log_time(e.tick_time_ns);
        self.put(Chan::Events, lt, &EventMsg::from_event(e))?;
        let log = LogMsg::from_event(e, lt, std::mem::take(&mut self.log_text));
        self.put(Chan::Log, lt, &log)?;
        self.log_text = log.message;
        self.events += 1;
        // A fault is what a post-mortem needs most: get it to disk now.
        let fault = matches!(e.kind, EventKind::Fault { .. });
        self.after_record(e.tick_time_ns, fault)
    }

    /// Closes the chunk when it is big enough, old enough in tick time, or `now` is asked.
    fn after_record(&mut self, tick_time_ns: u64, now: bool) -> Result<()> {
        let first = *self.first_unflushed_ns.get_or_insert(tick_time_ns);
        let old = tick_time_ns.saturating_sub(first) >= self.options.flush_interval_ns;
        if now || old || self.unflushed_bytes >= self.options.chunk_target_bytes {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<()> {
        self.writer.flush().map_err(|source| Error::Write {
            path: self.path.clone(),
            source,
        })?;
        self.chunks_flushed += 1;
        self.unflushed_bytes = 0;
        self.first_unflushed_ns = None;
        Ok(())
    }

    fn status(&self) -> RecorderStatus {
        RecorderStatus {
            messages: self.messages,
            ticks: self.ticks,
            events: self.events,
            chunks_flushed: self.chunks_flushed,
            bytes_on_disk: std::fs::metadata(&self.path).map_or(0, |m| m.len()),
            queue_drops: self.drops.load(Ordering::Relaxed),
        }
    }

    fn finish(mut self, summary: Vec<(String, String)>) -> Result<RecordingInfo> {
        let drops = self.drops.load(Ordering::Relaxed);
        let write_err = |path: &Path| {
            let path = path.to_path_buf();
            move |source| Error::Write { path, source }
        };
        let mut pairs: BTreeMap<String, String> = summary.into_iter().collect();
        for (k, v) in [
            ("recorder.messages", self.messages),
            ("recorder.ticks", self.ticks),
            ("recorder.events", self.events),
            ("recorder.queue_drops", drops),
        ] {
            pairs.insert(k.to_string(), v.to_string());
        }
        self.writer
            .write_metadata(&Metadata {
                name: metadata::RUN_SUMMARY.to_string(),
                metadata: pairs,
            })
            .map_err(write_err(&self.path))?;
        self.writer.finish().map_err(write_err(&self.path))?;
        let file = self
            .writer
            .into_inner()
            .into_inner()
            .into_inner()
            .map_err(|e| Error::Write {
                path: self.path.clone(),
                source: e.into_error().into(),
            })?;
        let io_err = |source: std::io::Error| Error::Write {
            path: self.path.clone(),
            source: source.into(),
        };
        file.sync_all().map_err(io_err)?;
        let bytes = file.metadata().map_err(io_err)?.len();
        Ok(RecordingInfo {
            path: self.path,
            messages: self.messages,
            drops,
            bytes,
        })
    }
}

/// Keeps letters, digits, `-`, `_` and `.`; anything else becomes `-`. Empty → `run`.
fn sanitize(name: &str) -> String {
    let s: String = name
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '-'
            }
        })
        .collect();
    if s.is_empty() || s.chars().all(|c| c == '.') {
        "run".to_string()
    } else {
        s
    }
}

/// Creates `<stem>.mcap`, or `<stem>-2.mcap`, … if taken (never overwrites a recording).
fn create_new(folder: &Path, stem: &str) -> Result<(PathBuf, File)> {
    let mut n = 1u32;
    loop {
        let name = if n == 1 {
            format!("{stem}.mcap")
        } else {
            format!("{stem}-{n}.mcap")
        };
        let path = folder.join(name);
        match OpenOptions::new().write(true).create_new(true).open(&path) {
            Ok(file) => return Ok((path, file)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < 1000 => n += 1,
            Err(source) => return Err(Error::CreateFile { path, source }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_names_are_made_safe_for_file_names() {
        assert_eq!(sanitize("hongze-synthetic"), "hongze-synthetic");
        assert_eq!(sanitize("step 5.7°/release"), "step-5.7--release");
        assert_eq!(sanitize("  "), "run");
        assert_eq!(sanitize(".."), "run");
        assert_eq!(sanitize("a_b.C-1"), "a_b.C-1");
    }

    #[test]
    fn options_are_clamped() {
        let o = RecorderOptions {
            flush_interval_ns: 5_000_000_000,
            chunk_target_bytes: 8 * 1024 * 1024,
            metrics_every_ticks: 0,
            drops_every_ticks: 0,
            compress: false,
        }
        .clamped();
        assert_eq!(o.flush_interval_ns, 1_000_000_000);
        assert_eq!(o.chunk_target_bytes, MAX_CHUNK_TARGET_BYTES);
        assert_eq!(o.metrics_every_ticks, 1);
        assert_eq!(o.drops_every_ticks, 1);
    }
}
