//! Reads a recording back for reports and regression tests.
//!
//! [`Reader`] streams a file record by record (memory bounded by one chunk) and yields every
//! message decoded into its channel's typed row, plus the metadata records. [`read`] collects
//! a whole file into a [`Recording`] with the per-tick channels joined into [`TickRow`]s.
//!
//! A file left by a killed daemon has no summary or footer and may end inside a chunk. The
//! reader checks each chunk whole (length and CRC) before yielding anything from it, so it
//! returns every intact chunk, then stops with [`Reader::truncated`] set and a warning instead
//! of failing. Only a file that is not MCAP at all is an error.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use mcap::McapError;
use mcap::records::Record as McapRecord;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use serde::de::DeserializeOwned;

use super::error::{Error, Result};
use super::message::{
    DrivesMsg, DropsMsg, EventMsg, ImuMsg, LegsMsg, LogMsg, LvdtMsg, MeasuredPoseMsg, MetricsMsg,
    PoseMsg, PredictionMsg, StateMsg, TimingMsg, topic,
};

/// Upper bound on one record's length, so a damaged length field cannot ask for a huge buffer.
/// rigd's chunks are ≤ 1 MiB; metadata holds config texts.
const RECORD_LENGTH_LIMIT: usize = 256 * 1024 * 1024;

/// One decoded message, by channel.
#[derive(Debug, Clone, PartialEq)]
pub enum Row {
    /// `/rig/state`
    State(StateMsg),
    /// `/pose/commanded`
    PoseCommanded(PoseMsg),
    /// `/pose/measured`
    PoseMeasured(MeasuredPoseMsg),
    /// `/legs/setpoint`
    LegsSetpoint(LegsMsg),
    /// `/legs/feedback`
    LegsFeedback(LegsMsg),
    /// `/legs/following_error`
    LegsFollowingError(LegsMsg),
    /// `/drives/state`
    Drives(DrivesMsg),
    /// `/imu`
    Imu(ImuMsg),
    /// `/lvdt`
    Lvdt(LvdtMsg),
    /// `/model/prediction`
    Prediction(PredictionMsg),
    /// `/metrics/live`
    Metrics(MetricsMsg),
    /// `/timing/loop`
    Timing(TimingMsg),
    /// `/recorder/drops`
    Drops(DropsMsg),
    /// `/events`
    Event(EventMsg),
    /// `/log`
    Log(LogMsg),
}

/// What [`Reader`] yields.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A message on a known channel.
    Message {
        /// The channel's topic.
        topic: &'static str,
        /// MCAP log time, ns since the Unix epoch.
        log_time_ns: u64,
        /// The decoded message.
        row: Row,
    },
    /// An MCAP metadata record (`rig_config`, `signal_spec`, `software`, `run`, `run_summary`).
    Metadata {
        /// Record name.
        name: String,
        /// Its key/value pairs.
        pairs: BTreeMap<String, String>,
    },
}

struct ChannelInfo {
    /// `None` for a topic this reader does not know (skipped).
    topic: Option<&'static str>,
    json: bool,
}

/// Streams a recording's messages and metadata in file order.
pub struct Reader {
    path: PathBuf,
    file: BufReader<File>,
    linear: LinearReader,
    channels: HashMap<u16, ChannelInfo>,
    bytes_read: u64,
    file_len: u64,
    saw_record: bool,
    done: bool,
    truncated: bool,
    warnings: Vec<String>,
    messages: u64,
    skipped: u64,
}

impl Reader {
    /// Opens a recording.
    pub fn open(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let read_err = |source| Error::Read {
            path: path.clone(),
            source,
        };
        let file = File::open(&path).map_err(read_err)?;
        let file_len = file.metadata().map_err(read_err)?.len();
        let options = LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(RECORD_LENGTH_LIMIT);
        Ok(Self {
            path,
            file: BufReader::with_capacity(256 * 1024, file),
            linear: LinearReader::new_with_options(options),
            channels: HashMap::new(),
            bytes_read: 0,
            file_len,
            saw_record: false,
            done: false,
            truncated: false,
            warnings: Vec::new(),
            messages: 0,
            skipped: 0,
        })
    }

    /// Whether the file ended before its footer (cut short or damaged). Meaningful once the
    /// iteration has ended.
    pub fn truncated(&self) -> bool {
        self.truncated
    }

    /// What went wrong on the way, readable.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// MCAP messages read so far, including skipped ones.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// Messages on channels this reader does not know, or not JSON-encoded, skipped.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    fn stop(&mut self, err: McapError) -> Option<Result<Item>> {
        self.done = true;
        if !self.saw_record && matches!(err, McapError::BadMagic) {
            return Some(Err(Error::NotMcap {
                path: self.path.clone(),
                source: err,
            }));
        }
        self.truncated = true;
        let what = if matches!(err, McapError::UnexpectedEof) {
            "file cut short"
        } else {
            "file damaged"
        };
        self.warnings.push(format!(
            "recording incomplete ({what}: {err}) after {} of {} bytes; read every intact \
             chunk before that point: {}",
            self.bytes_read,
            self.file_len,
            self.path.display()
        ));
        None
    }

    fn channel(&mut self, c: &mcap::records::Channel) {
        let topic = KNOWN_TOPICS.iter().copied().find(|t| *t == c.topic);
        self.channels.insert(
            c.id,
            ChannelInfo {
                topic,
                json: c.message_encoding == "json",
            },
        );
    }
}

const KNOWN_TOPICS: [&str; 15] = [
    topic::RIG_STATE,
    topic::POSE_COMMANDED,
    topic::POSE_MEASURED,
    topic::LEGS_SETPOINT,
    topic::LEGS_FEEDBACK,
    topic::LEGS_FOLLOWING_ERROR,
    topic::DRIVES_STATE,
    topic::IMU,
    topic::LVDT,
    topic::MODEL_PREDICTION,
    topic::METRICS_LIVE,
    topic::TIMING_LOOP,
    topic::RECORDER_DROPS,
    topic::EVENTS,
    topic::LOG,
];

fn decode(path: &Path, topic: &'static str, log_time_ns: u64, data: &[u8]) -> Result<Option<Row>> {
    fn de<T: DeserializeOwned>(
        path: &Path,
        topic: &str,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<T> {
        serde_json::from_slice(data).map_err(|source| Error::Decode {
            path: path.to_path_buf(),
            topic: topic.to_string(),
            log_time_ns,
            source,
        })
    }
    let (p, t, l, b) = (path, topic, log_time_ns, data);
    Ok(Some(match topic {
        topic::RIG_STATE => Row::State(de(p, t, l, b)?),
        topic::POSE_COMMANDED => Row::PoseCommanded(de(p, t, l, b)?),
        topic::POSE_MEASURED => Row::PoseMeasured(de(p, t, l, b)?),
        topic::LEGS_SETPOINT => Row::LegsSetpoint(de(p, t, l, b)?),
        topic::LEGS_FEEDBACK => Row::LegsFeedback(de(p, t, l, b)?),
        topic::LEGS_FOLLOWING_ERROR => Row::LegsFollowingError(de(p, t, l, b)?),
        topic::DRIVES_STATE => Row::Drives(de(p, t, l, b)?),
        topic::IMU => Row::Imu(de(p, t, l, b)?),
        topic::LVDT => Row::Lvdt(de(p, t, l, b)?),
        topic::MODEL_PREDICTION => Row::Prediction(de(p, t, l, b)?),
        topic::METRICS_LIVE => Row::Metrics(de(p, t, l, b)?),
        topic::TIMING_LOOP => Row::Timing(de(p, t, l, b)?),
        topic::RECORDER_DROPS => Row::Drops(de(p, t, l, b)?),
        topic::EVENTS => Row::Event(de(p, t, l, b)?),
        topic::LOG => Row::Log(de(p, t, l, b)?),
        _ => return Ok(None),
    }))
}

impl Iterator for Reader {
    type Item = Result<Item>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            let event = match self.linear.next_event() {
                None => {
                    self.done = true;
                    return None;
                }
                Some(Err(err)) => return self.stop(err),
                Some(Ok(event)) => event,
            };
            let (opcode, data) = match event {
                LinearReadEvent::ReadRequest(n) => {
                    let buf = self.linear.insert(n);
                    match self.file.read(buf) {
                        Ok(k) => {
                            self.linear.notify_read(k);
                            self.bytes_read += k as u64;
                        }
                        // Nothing was read; the reader asks again.
                        Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                        Err(source) => {
                            self.done = true;
                            return Some(Err(Error::Read {
                                path: self.path.clone(),
                                source,
                            }));
                        }
                    }
                    continue;
                }
                LinearReadEvent::Record { opcode, data } => (opcode, data),
            };
            self.saw_record = true;
            let record = match mcap::parse_record(opcode, data) {
                Ok(r) => r,
                Err(err) => return self.stop(err),
            };
            match record {
                McapRecord::Channel(c) => self.channel(&c),
                McapRecord::Metadata(m) => {
                    return Some(Ok(Item::Metadata {
                        name: m.name,
                        pairs: m.metadata,
                    }));
                }
                McapRecord::Message { header, data } => {
                    self.messages += 1;
                    let known = self
                        .channels
                        .get(&header.channel_id)
                        .and_then(|c| if c.json { c.topic } else { None });
                    let Some(topic) = known else {
                        self.skipped += 1;
                        continue;
                    };
                    return match decode(&self.path, topic, header.log_time, &data) {
                        Ok(Some(row)) => Some(Ok(Item::Message {
                            topic,
                            log_time_ns: header.log_time,
                            row,
                        })),
                        Ok(None) => {
                            self.skipped += 1;
                            continue;
                        }
                        Err(e) => Some(Err(e)),
                    };
                }
                _ => {}
            }
        }
        None
    }
}

/// A row stamped with its MCAP log time.
#[derive(Debug, Clone, PartialEq)]
pub struct Stamped<T> {
    /// MCAP log time, ns since the Unix epoch.
    pub log_time_ns: u64,
    /// The message.
    pub msg: T,
}

/// One control tick, joined from the per-tick channels by `cycle`.
#[derive(Debug, Clone, PartialEq)]
pub struct TickRow {
    /// MCAP log time of the tick, ns since the Unix epoch.
    pub log_time_ns: u64,
    /// `/rig/state` (cycle, tick time, run time, state).
    pub state: StateMsg,
    /// `/pose/commanded`
    pub commanded: PoseMsg,
    /// `/pose/measured`
    pub measured: MeasuredPoseMsg,
    /// `/legs/setpoint`
    pub leg_setpoint: LegsMsg,
    /// `/legs/feedback`
    pub leg_feedback: LegsMsg,
    /// `/legs/following_error`
    pub following_error: LegsMsg,
    /// `/drives/state`
    pub drives: DrivesMsg,
    /// `/imu`
    pub imu: ImuMsg,
    /// `/lvdt`
    pub lvdt: LvdtMsg,
    /// `/model/prediction`
    pub prediction: PredictionMsg,
    /// `/timing/loop`
    pub timing: TimingMsg,
}

impl TickRow {
    /// The tick counter.
    pub fn cycle(&self) -> u64 {
        self.state.cycle
    }
}

/// A whole recording in memory.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    /// The file.
    pub path: PathBuf,
    /// Metadata records by name (a later record of the same name replaces an earlier one).
    pub metadata: BTreeMap<String, BTreeMap<String, String>>,
    /// Every complete tick, in order.
    pub ticks: Vec<TickRow>,
    /// `/metrics/live` (decimated).
    pub metrics: Vec<Stamped<MetricsMsg>>,
    /// `/recorder/drops` (decimated and on change).
    pub drops: Vec<Stamped<DropsMsg>>,
    /// `/events`, in order.
    pub events: Vec<Stamped<EventMsg>>,
    /// `/log`, in order.
    pub log: Vec<Stamped<LogMsg>>,
    /// MCAP messages read.
    pub messages: u64,
    /// Whether the file ended before its footer (see [`Reader::truncated`]).
    pub truncated: bool,
    /// What went wrong on the way, readable.
    pub warnings: Vec<String>,
}

#[derive(Default)]
struct PartialTick {
    log_time_ns: u64,
    cycle: u64,
    state: Option<StateMsg>,
    commanded: Option<PoseMsg>,
    measured: Option<MeasuredPoseMsg>,
    leg_setpoint: Option<LegsMsg>,
    leg_feedback: Option<LegsMsg>,
    following_error: Option<LegsMsg>,
    drives: Option<DrivesMsg>,
    imu: Option<ImuMsg>,
    lvdt: Option<LvdtMsg>,
    prediction: Option<PredictionMsg>,
    timing: Option<TimingMsg>,
}

impl PartialTick {
    fn complete(self) -> Option<TickRow> {
        Some(TickRow {
            log_time_ns: self.log_time_ns,
            state: self.state?,
            commanded: self.commanded?,
            measured: self.measured?,
            leg_setpoint: self.leg_setpoint?,
            leg_feedback: self.leg_feedback?,
            following_error: self.following_error?,
            drives: self.drives?,
            imu: self.imu?,
            lvdt: self.lvdt?,
            prediction: self.prediction?,
            timing: self.timing?,
        })
    }
}

struct TickJoiner {
    current: Option<PartialTick>,
    incomplete: u64,
}

impl TickJoiner {
    /// The tick a per-tick message with `cycle` belongs to; a new cycle closes the previous.
    fn slot(&mut self, cycle: u64, log_time_ns: u64, out: &mut Vec<TickRow>) -> &mut PartialTick {
        if self.current.as_ref().is_some_and(|p| p.cycle != cycle) {
            self.close(out);
        }
        self.current.get_or_insert_with(|| PartialTick {
            log_time_ns,
            cycle,
            ..PartialTick::default()
        })
    }

    fn close(&mut self, out: &mut Vec<TickRow>) {
        if let Some(p) = self.current.take() {
            match p.complete() {
                Some(row) => out.push(row),
                None => self.incomplete += 1,
            }
        }
    }
}

/// Reads a whole recording, joining per-tick channels into [`TickRow`]s. A truncated file is
/// not an error: see [`Recording::truncated`] and [`Recording::warnings`].
pub fn read(path: impl AsRef<Path>) -> Result<Recording> {
    let mut reader = Reader::open(path)?;
    let mut rec = Recording {
        path: reader.path.clone(),
        ..Recording::default()
    };
    let mut joiner = TickJoiner {
        current: None,
        incomplete: 0,
    };
    for item in reader.by_ref() {
        let (log_time_ns, row) = match item? {
            Item::Metadata { name, pairs } => {
                rec.metadata.insert(name, pairs);
                continue;
            }
            Item::Message {
                log_time_ns, row, ..
            } => (log_time_ns, row),
        };
        let ticks = &mut rec.ticks;
        macro_rules! part {
            ($field:ident, $m:expr) => {{
                let m = $m;
                let cycle = m.cycle;
                let slot = joiner.slot(cycle, log_time_ns, ticks);
                if slot.$field.is_some() {
                    // The same channel twice in one cycle: close what we have, start afresh.
                    joiner.close(ticks);
                    joiner.slot(cycle, log_time_ns, ticks).$field = Some(m);
                } else {
                    slot.$field = Some(m);
                }
            }};
        }
        match row {
            Row::State(m) => part!(state, m),
            Row::PoseCommanded(m) => part!(commanded, m),
            Row::PoseMeasured(m) => part!(measured, m),
            Row::LegsSetpoint(m) => part!(leg_setpoint, m),
            Row::LegsFeedback(m) => part!(leg_feedback, m),
            Row::LegsFollowingError(m) => part!(following_error, m),
            Row::Drives(m) => part!(drives, m),
            Row::Imu(m) => part!(imu, m),
            Row::Lvdt(m) => part!(lvdt, m),
            Row::Prediction(m) => part!(prediction, m),
            Row::Timing(m) => part!(timing, m),
            Row::Metrics(msg) => rec.metrics.push(Stamped { log_time_ns, msg }),
            Row::Drops(msg) => rec.drops.push(Stamped { log_time_ns, msg }),
            Row::Event(msg) => rec.events.push(Stamped { log_time_ns, msg }),
            Row::Log(msg) => rec.log.push(Stamped { log_time_ns, msg }),
        }
    }
    joiner.close(&mut rec.ticks);
    rec.messages = reader.messages();
    rec.truncated = reader.truncated();
    rec.warnings = reader.warnings().to_vec();
    if joiner.incomplete > 0 {
        rec.warnings.push(format!(
            "{} tick(s) lacked some per-tick channel and were left out: {}",
            joiner.incomplete,
            rec.path.display()
        ));
    }
    if reader.skipped() > 0 {
        rec.warnings.push(format!(
            "{} message(s) on unknown or non-JSON channels skipped: {}",
            reader.skipped(),
            rec.path.display()
        ));
    }
    Ok(rec)
}
