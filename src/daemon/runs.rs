//! The daemon's runs: the [`RunBook`] (the active run, every run known, the latest tick)
//! and the run manager thread that follows the control thread's telemetry hand-off.
//!
//! The manager, not the control thread, owns the recorders: a run is registered with its
//! freshly started [`RecorderHandle`] (already attached to the sink) before its start
//! command is queued; the manager finishes it with the run's summary once the run has ended
//! (completed, stopped, faulted or e-stopped) and the loop is at rest, so every run — from
//! the API or from `rigd --run` — is recorded the same way. It also turns the control
//! thread's ticks and events into the API's telemetry (at most [`TELEMETRY_RATE_HZ`]) and
//! events on the tokio broadcast channels.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::RecvTimeoutError;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

use tokio::sync::broadcast;

use crate::api::{self, Event, FaultInfo, RigState, RunInfo, RunOutcome};
use crate::control::{
    CommandOutcome, ControlEvent, ControlState, Phase, RuleId, RunEnd, RunSummary, StatusSlot,
    TickSnapshot,
};
use crate::record::RecorderHandle;

use super::recordings;
use super::sink::{SinkControl, Telemetry, TelemetryReceiver};
use super::status;

/// Highest rate the manager publishes telemetry at (the API's highest subscription rate).
pub const TELEMETRY_RATE_HZ: f64 = api::protocol::MAX_TELEMETRY_RATE_HZ;

/// How long the manager waits for the control thread's hand-off before it looks at the
/// state anyway.
const POLL: Duration = Duration::from_millis(20);

/// Time for the control thread to take a recorder detach before the file is closed.
const DETACH_GRACE: Duration = Duration::from_millis(10);

/// A run started and not yet ended (or refused at engage).
#[derive(Debug)]
pub struct ActiveRun {
    /// The id its start command was queued with.
    pub command_id: u64,
    /// Its record (outcome `active`).
    pub info: RunInfo,
    /// Playout length, s.
    pub playout_s: f64,
    recorder: Option<RecorderHandle>,
    accepted: bool,
    refused: Option<String>,
    summary: Option<RunSummary>,
}

impl ActiveRun {
    /// A run about to be queued, recorded by `recorder`.
    pub fn new(command_id: u64, info: RunInfo, playout_s: f64, recorder: RecorderHandle) -> Self {
        Self {
            command_id,
            info,
            playout_s,
            recorder: Some(recorder),
            accepted: false,
            refused: None,
            summary: None,
        }
    }

    /// Its recorder, for a run that could not be queued after all.
    pub fn take_recorder(&mut self) -> Option<RecorderHandle> {
        self.recorder.take()
    }
}

/// How a run ended, for `rigd --run`.
#[derive(Debug, Clone, PartialEq)]
pub struct FinishedRun {
    /// Its record with the final outcome and figures.
    pub info: RunInfo,
    /// The control loop's summary (`None` if the loop never sent one).
    pub summary: Option<RunSummary>,
    /// The fault latched at the end, if any (an e-stop has code `estop`).
    pub fault: Option<FaultInfo>,
    /// Why the loop refused to engage it, if it did.
    pub refused: Option<String>,
    /// The recording (removed again for a refused run).
    pub recording: PathBuf,
}

#[derive(Debug, Default)]
struct BookInner {
    past: Vec<RunInfo>,
    active: Option<ActiveRun>,
    last_tick: Option<TickSnapshot>,
    finished: Vec<FinishedRun>,
}

/// What the backend and the manager share. Locked briefly (copies in and out), never across
/// I/O.
#[derive(Debug, Default)]
pub struct RunBook {
    inner: Mutex<BookInner>,
}

impl RunBook {
    /// An empty book.
    pub fn new() -> Self {
        Self::default()
    }

    fn lock(&self) -> MutexGuard<'_, BookInner> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Every run known, oldest first: earlier lifetimes' recordings, this lifetime's
    /// finished runs, then the active one.
    pub fn list(&self) -> Vec<RunInfo> {
        let b = self.lock();
        let mut out = b.past.clone();
        if let Some(a) = &b.active {
            out.push(a.info.clone());
        }
        out
    }

    /// The active run's record and playout length, if a run is active.
    pub fn active(&self) -> Option<(RunInfo, f64)> {
        self.lock()
            .active
            .as_ref()
            .map(|a| (a.info.clone(), a.playout_s))
    }

    /// True while a run is registered and not yet finished.
    pub fn has_active(&self) -> bool {
        self.lock().active.is_some()
    }

    /// Registers `run` as the active one; gives it back if one is active already.
    pub fn begin(&self, run: ActiveRun) -> Result<(), Box<ActiveRun>> {
        let mut b = self.lock();
        if b.active.is_some() {
            return Err(Box::new(run));
        }
        b.active = Some(run);
        Ok(())
    }

    /// Takes back the active run registered with `command_id` (its start could not be
    /// queued).
    pub fn abandon(&self, command_id: u64) -> Option<ActiveRun> {
        let mut b = self.lock();
        if b.active.as_ref().map(|a| a.command_id) == Some(command_id) {
            b.active.take()
        } else {
            None
        }
    }

    /// The latest tick the control thread handed off.
    pub fn last_tick(&self) -> Option<TickSnapshot> {
        self.lock().last_tick
    }

    /// Runs finished in this lifetime, in order.
    pub fn finished(&self) -> Vec<FinishedRun> {
        self.lock().finished.clone()
    }

    /// Adds runs read from earlier recordings, keeping the list in start order and leaving
    /// out files the book knows already (this lifetime's runs).
    pub fn add_past(&self, runs: Vec<RunInfo>) {
        let mut b = self.lock();
        let known = |b: &BookInner, r: &RunInfo| {
            let path = r.recording_path.as_deref();
            path.is_some()
                && (b.past.iter().any(|p| p.recording_path.as_deref() == path)
                    || b.active
                        .as_ref()
                        .and_then(|a| a.info.recording_path.as_deref())
                        == path)
        };
        for r in runs {
            if !known(&b, &r) {
                b.past.push(r);
            }
        }
        b.past.sort_by(|x, y| {
            (x.started_utc.as_str(), x.name.as_str()).cmp(&(y.started_utc.as_str(), &y.name))
        });
    }
}

/// The broadcast channels the API's subscribers read.
#[derive(Debug, Clone)]
pub struct Broadcasts {
    /// Telemetry samples.
    pub telemetry: broadcast::Sender<api::Telemetry>,
    /// Events.
    pub events: broadcast::Sender<Event>,
}

impl Broadcasts {
    /// Channels holding `telemetry` samples and `events` events per lagging receiver.
    pub fn new(telemetry: usize, events: usize) -> Self {
        Self {
            telemetry: broadcast::channel(telemetry.max(1)).0,
            events: broadcast::channel(events.max(1)).0,
        }
    }

    fn event(&self, e: Event) {
        // No subscriber is not an error.
        let _ = self.events.send(e);
    }
}

/// The run manager's thread.
#[derive(Debug)]
pub struct RunManager {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// What the manager works with.
#[derive(Debug)]
pub struct ManagerParts {
    /// The sink's telemetry hand-off.
    pub telemetry: TelemetryReceiver,
    /// Attaches and detaches the recorder queue.
    pub sink: SinkControl,
    /// The control loop's status.
    pub status: StatusSlot,
    /// Shared with the backend.
    pub book: Arc<RunBook>,
    /// To the API.
    pub broadcasts: Broadcasts,
}

impl RunManager {
    /// Starts the manager thread (`rigd-runs`).
    pub fn spawn(parts: ManagerParts) -> std::io::Result<Self> {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let thread = std::thread::Builder::new()
            .name("rigd-runs".to_string())
            .spawn(move || Manager::new(parts).run(&flag))?;
        Ok(Self {
            stop,
            thread: Some(thread),
        })
    }

    /// Stops the thread; an active run's recording is finished with what is known (the
    /// caller parks the rig first).
    pub fn stop(mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for RunManager {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct Manager {
    parts: ManagerParts,
    last_sent_ns: Option<u64>,
    /// Rig time at which the loop was first seen at rest after the active run ended.
    rest_since: Option<crate::hw::RigTime>,
}

use super::sink::DRIVES_OFF_WAIT_NS;

impl Manager {
    fn new(parts: ManagerParts) -> Self {
        Self {
            parts,
            last_sent_ns: None,
            rest_since: None,
        }
    }

    fn run(mut self, stop: &AtomicBool) {
        loop {
            match self.parts.telemetry.recv_timeout(POLL) {
                Ok(item) => {
                    self.handle(item);
                    while let Ok(item) = self.parts.telemetry.try_recv() {
                        self.handle(item);
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            self.check_end(false);
            if stop.load(Ordering::Acquire) {
                break;
            }
        }
        self.check_end(true);
    }

    fn handle(&mut self, item: Telemetry) {
        match item {
            Telemetry::Tick(t) => self.tick(&t),
            Telemetry::Event(e) => self.event(&e),
        }
    }

    fn tick(&mut self, t: &TickSnapshot) {
        let playout = {
            let mut b = self.parts.book.lock();
            b.last_tick = Some(*t);
            b.active.as_mut().map(|a| {
                // The tick's run time is 0 outside the playout; keep what was played.
                let played = t.run_time_s.clamp(0.0, a.playout_s);
                a.info.elapsed_s = a.info.elapsed_s.max(played);
                a.playout_s
            })
        };
        let now_ns = t.time.as_nanos();
        let period_ns = (1e9 / TELEMETRY_RATE_HZ) as u64;
        if self
            .last_sent_ns
            .is_some_and(|last| now_ns.saturating_sub(last) < period_ns)
        {
            return;
        }
        self.last_sent_ns = Some(now_ns);
        if self.parts.broadcasts.telemetry.receiver_count() == 0 {
            return;
        }
        let live = self.parts.status.latest().live;
        let _ = self
            .parts
            .broadcasts
            .telemetry
            .send(status::telemetry(t, &live, playout));
    }

    fn event(&mut self, e: &ControlEvent) {
        let b = &self.parts.broadcasts;
        match *e {
            ControlEvent::StateChanged { at, from, to, .. } => {
                let (from, to) = (state(from), state(to));
                if from != to {
                    b.event(Event::StateChanged {
                        t_s: at.as_secs_f64(),
                        from,
                        to,
                    });
                }
            }
            ControlEvent::Fault { at, fault } => {
                let info = if fault.rule == RuleId::EStop {
                    estop_info(at.as_secs_f64())
                } else {
                    status::fault_of(&fault)
                };
                b.event(Event::Fault {
                    t_s: at.as_secs_f64(),
                    fault: info,
                });
            }
            ControlEvent::Command {
                at,
                id,
                command: "start_run",
                outcome,
            } => {
                let mut book = self.parts.book.lock();
                let Some(a) = book.active.as_mut().filter(|a| a.command_id == id) else {
                    return;
                };
                match outcome {
                    CommandOutcome::Accepted => {
                        a.accepted = true;
                        let run = a.info.clone();
                        drop(book);
                        b.event(Event::RunStarted {
                            t_s: at.as_secs_f64(),
                            run,
                        });
                    }
                    CommandOutcome::EngageRefused(r) => a.refused = Some(r.name().to_string()),
                    CommandOutcome::InvalidInState(s) => {
                        a.refused = Some(format!("not possible in state {}", s.name()));
                    }
                }
            }
            ControlEvent::Command { .. } => {}
            ControlEvent::ReleaseRequested { at, .. } => b.event(Event::Notice {
                t_s: at.as_secs_f64(),
                message: "boom released by the release test".to_string(),
            }),
            ControlEvent::RunFinished { summary, .. } => {
                if let Some(a) = self.parts.book.lock().active.as_mut() {
                    a.summary = Some(summary);
                }
            }
        }
    }

    /// Finishes the active run once it has ended and the loop is at rest (or at once with
    /// `force`, at shutdown).
    fn check_end(&mut self, force: bool) {
        let snapshot = self.parts.status.latest();
        // Fault is entered as a quick stop begins: the run (and its recording) ends once
        // the drives have stopped and voltage is off, so the recording shows the safe state.
        let at_rest = super::sink::at_rest(snapshot.state, snapshot.phase);
        // The drives' feedback answers a cycle or two after the loop disabled them (an
        // e-stop disables at once): record until every drive reports off, so the recording
        // ends in the safe state — or until a bounded wait for a drive that is not heard.
        let rest_since = match (at_rest, self.rest_since) {
            (false, _) => None,
            (true, None) => Some(snapshot.time),
            (true, Some(t)) => Some(t),
        };
        self.rest_since = rest_since;
        let drives_off = self
            .parts
            .book
            .last_tick()
            .is_some_and(|t| super::sink::drives_off(&t.drive_state));
        let settled = drives_off
            || rest_since.is_some_and(|t| snapshot.time.nanos_since(t) >= DRIVES_OFF_WAIT_NS);
        let run = {
            let mut b = self.parts.book.lock();
            let done = b.active.as_ref().is_some_and(|a| {
                a.refused.is_some() || (a.summary.is_some() && at_rest && settled)
            });
            if !(done || force) {
                return;
            }
            match b.active.take() {
                Some(a) => a,
                None => return,
            }
        };
        let _ = self.parts.sink.attach(None);
        std::thread::sleep(DETACH_GRACE);
        let fault = status::fault_info(&snapshot);
        let finished = finish(run, fault, snapshot.state);
        let t_s = snapshot.time.as_secs_f64();
        let b = &self.parts.broadcasts;
        // One line per run in the journal, whoever started it.
        match &finished.refused {
            Some(why) => {
                let message = format!("run {} refused at engage: {why}", finished.info.name);
                eprintln!("rigd: {message}");
                b.event(Event::Notice { t_s, message });
            }
            None => {
                eprintln!(
                    "rigd: run {} ended {} after {:.2} s",
                    finished.info.name,
                    finished.info.outcome.name(),
                    finished.info.elapsed_s
                );
                b.event(Event::RunEnded {
                    t_s,
                    run: finished.info.clone(),
                });
            }
        }
        let mut book = self.parts.book.lock();
        if finished.refused.is_none() {
            book.past.push(finished.info.clone());
        }
        book.finished.push(finished);
    }
}

/// Closes `run`'s recording with its summary; a run the loop refused leaves no file.
fn finish(mut run: ActiveRun, fault: Option<FaultInfo>, state_now: ControlState) -> FinishedRun {
    let recording = run
        .info
        .recording_path
        .as_deref()
        .map(PathBuf::from)
        .unwrap_or_default();
    let outcome = match run.summary.map(|s| s.end) {
        Some(RunEnd::Completed) => RunOutcome::Completed,
        Some(RunEnd::Stopped) => RunOutcome::Stopped,
        Some(RunEnd::Aborted) if state_now == ControlState::EStopped => RunOutcome::Estopped,
        Some(RunEnd::Aborted) => RunOutcome::Faulted,
        // Shut down before the loop reported an end.
        None => RunOutcome::Unfinished,
    };
    if let Some(recorder) = run.recorder.take() {
        if run.refused.is_some() {
            let _ = recorder.finish(vec![("end".into(), "refused".into())]);
            let _ = std::fs::remove_file(&recording);
        } else {
            let pairs = recordings::summary_pairs(run.summary.as_ref(), outcome, fault.as_ref());
            if let Err(e) = recorder.finish(pairs) {
                eprintln!("rigd: recording {}: {e}", recording.display());
            }
        }
    }
    let mut info = run.info;
    info.outcome = outcome;
    if let Some(s) = &run.summary {
        info.elapsed_s = s.played_s;
        info.comparison = status::comparison(&s.roll, &s.disp);
    }
    FinishedRun {
        info,
        summary: run.summary,
        fault,
        refused: run.refused,
        recording,
    }
}

/// The API state of a control state in an event (no phase there).
fn state(s: ControlState) -> RigState {
    status::rig_state(s, Phase::Idle)
}

/// The API fault of an operator e-stop.
pub fn estop_info(at_s: f64) -> FaultInfo {
    FaultInfo {
        code: "estop".to_string(),
        reason: "operator e-stop: drives disabled".to_string(),
        at_s,
        stop_category: 0,
    }
}

/// The folder's recordings as runs, oldest first (read on the caller's thread).
pub fn scan(files: &[PathBuf]) -> Vec<RunInfo> {
    files
        .iter()
        .filter_map(|p| recordings::run_info(p))
        .collect()
}

/// The `.mcap` files in `folder`, by name (names start with their UTC start time).
pub fn recording_files(folder: &Path) -> Vec<PathBuf> {
    let Ok(dir) = std::fs::read_dir(folder) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = dir
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    files.sort();
    files
}
