//! The LVDT reader: a tokio task that polls the DAQ at the configured rate and publishes
//! the latest [`LvdtSample`] into a latest-value slot, with [`DaqCounters`] and the
//! reader's link status for the supervisor.
//!
//! * A device exception is counted apart from link failures (timeouts, I/O, mismatched
//!   replies) and never reopens the port: the device is alive and said no.
//! * `reopen_after_timeouts` timeouts in a row, or any I/O error (port gone), close the
//!   port; it is reopened with [`Backoff`] until the path is back.
//! * No valid reading for `silence_timeout` sets [`ReaderStatus::silent`].
//! * A stuck sensor shows as a growing [`LvdtSample::unchanged_polls`]; the threshold is
//!   the supervisor's.
//!
//! tokio-modbus allocates a small `Vec` per reply: fine in this task, which is never on
//! the control thread.

use std::time::Duration;

use tokio::runtime::Handle;
use tokio::sync::watch;
use tokio::task::JoinHandle;

use super::client::{DaqClient, PollSettings, Reading};
use super::error::{DaqError, ExceptionCode, LinkFailureKind};
use super::lvdt::{Lvdt, LvdtSample, LvdtZero};
use super::registers::RegisterWords;
use crate::config::LvdtSensor;
use crate::drivers::link::{
    Backoff, Connector, LinkError, LinkState, ReaderStatus, SerialConnector, StatusSlot, TimeSource,
};
use crate::hw::wall;
use crate::slot::{SlotReader, SlotValue, SlotWriter, slot};

/// Reader of the latest LVDT sample.
pub type LvdtSlot = SlotReader<LvdtSample, 7>;
/// Reader of the DAQ counters.
pub type DaqCountersSlot = SlotReader<DaqCounters, 9>;

/// The last thing that went wrong with a poll.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PollFault {
    /// Nothing yet.
    #[default]
    None,
    /// The device answered with this exception.
    Exception(ExceptionCode),
    /// The link failed.
    Link(LinkFailureKind),
}

/// Poll outcomes so far; device exceptions and link failures are counted apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DaqCounters {
    /// Requests sent.
    pub polls: u64,
    /// Replies decoded into a sample (valid or out of range).
    pub readings: u64,
    /// Of those, outside the measuring range or not a number.
    pub out_of_range: u64,
    /// Exception replies (the device refused).
    pub exceptions: u64,
    /// No reply in time.
    pub timeouts: u64,
    /// I/O errors on the port.
    pub io_errors: u64,
    /// Replies that did not answer the request.
    pub protocol_errors: u64,
    /// The last fault.
    pub last_fault: PollFault,
    /// When it happened, ns (0 = never).
    pub last_fault_ns: u64,
}

impl DaqCounters {
    /// All link failures: timeouts, I/O and protocol errors (not exceptions).
    pub fn link_failures(&self) -> u64 {
        self.timeouts + self.io_errors + self.protocol_errors
    }
}

impl SlotValue<9> for DaqCounters {
    fn to_words(&self) -> [u64; 9] {
        let fault = match self.last_fault {
            PollFault::None => 0,
            PollFault::Exception(c) => 0x100 | u64::from(c.0),
            PollFault::Link(LinkFailureKind::Timeout) => 0x200,
            PollFault::Link(LinkFailureKind::Io) => 0x300,
            PollFault::Link(LinkFailureKind::Protocol) => 0x400,
        };
        [
            self.polls,
            self.readings,
            self.out_of_range,
            self.exceptions,
            self.timeouts,
            self.io_errors,
            self.protocol_errors,
            fault,
            self.last_fault_ns,
        ]
    }

    fn from_words(w: &[u64; 9]) -> Self {
        let last_fault = match w[7] >> 8 {
            1 => PollFault::Exception(ExceptionCode(w[7] as u8)),
            2 => PollFault::Link(LinkFailureKind::Timeout),
            3 => PollFault::Link(LinkFailureKind::Io),
            4 => PollFault::Link(LinkFailureKind::Protocol),
            _ => PollFault::None,
        };
        Self {
            polls: w[0],
            readings: w[1],
            out_of_range: w[2],
            exceptions: w[3],
            timeouts: w[4],
            io_errors: w[5],
            protocol_errors: w[6],
            last_fault,
            last_fault_ns: w[8],
        }
    }
}

/// What the LVDT reader needs to know.
#[derive(Debug, Clone, PartialEq)]
pub struct LvdtReaderConfig {
    /// Device path.
    pub port: String,
    /// Bit rate, bit/s.
    pub baud_rate: u32,
    /// Slave, register, type and timeout.
    pub poll: PollSettings,
    /// Time between polls.
    pub poll_period: Duration,
    /// Calibration and range.
    pub lvdt: Lvdt,
    /// No valid reading for this long: silent.
    pub silence_timeout: Duration,
    /// Timeouts in a row after which the port is reopened (0: never for timeouts).
    pub reopen_after_timeouts: u32,
    /// Reopen delays.
    pub backoff: Backoff,
}

impl LvdtReaderConfig {
    /// From the rig config's `[sensors.lvdt]`: silent after five poll periods plus one
    /// timeout without a reading; reopen after 10 timeouts in a row.
    pub fn from_rig(s: &LvdtSensor) -> Self {
        let poll = PollSettings::from_rig(s);
        let poll_period = Duration::from_secs_f64(1.0 / s.poll_rate_hz);
        Self {
            port: s.link.port.clone(),
            baud_rate: s.link.baud_rate,
            poll,
            poll_period,
            lvdt: Lvdt::from_rig(s),
            silence_timeout: poll_period * 5 + poll.timeout,
            reopen_after_timeouts: 10,
            backoff: Backoff::default(),
        }
    }
}

/// The reader's outputs; clone freely.
#[derive(Debug, Clone)]
pub struct LvdtOutputs {
    /// Latest sample.
    pub sample: LvdtSlot,
    /// Poll counters, republished after every poll.
    pub counters: DaqCountersSlot,
    /// Link status, republished on every change.
    pub status: StatusSlot,
    /// The displacement zero (zeroing at rest).
    pub zero: LvdtZero,
}

/// A running LVDT reader. Dropping it aborts the task; [`Self::stop`] ends it cleanly.
#[derive(Debug)]
pub struct LvdtReader {
    stop: watch::Sender<bool>,
    task: Option<JoinHandle<()>>,
}

impl LvdtReader {
    /// Starts the reader on `runtime` for the serial port of `config`.
    pub fn spawn(
        runtime: &Handle,
        config: &LvdtReaderConfig,
        time: TimeSource,
    ) -> (Self, LvdtOutputs) {
        let connector = SerialConnector::new(config.port.clone(), config.baud_rate);
        Self::spawn_with(runtime, connector, config, time)
    }

    /// Starts the reader over any [`Connector`]; the port fields of `config` are unused.
    pub fn spawn_with<C: Connector>(
        runtime: &Handle,
        connector: C,
        config: &LvdtReaderConfig,
        time: TimeSource,
    ) -> (Self, LvdtOutputs) {
        let (task, outputs) = Task::new(config);
        let (stop, stop_rx) = watch::channel(false);
        let handle = runtime.spawn(task.run(connector, time, stop_rx));
        (
            Self {
                stop,
                task: Some(handle),
            },
            outputs,
        )
    }

    /// Asks the task to close the port and end, and waits for it.
    pub async fn stop(mut self) {
        let _ = self.stop.send(true);
        if let Some(task) = self.task.take() {
            let _ = task.await;
        }
    }
}

impl Drop for LvdtReader {
    fn drop(&mut self) {
        if let Some(task) = &self.task {
            task.abort();
        }
    }
}

mod lockstep;
pub use lockstep::LvdtLockstepReader;

struct Task {
    config: LvdtReaderConfig,
    zero: LvdtZero,
    sample: SlotWriter<LvdtSample, 7>,
    counters_slot: SlotWriter<DaqCounters, 9>,
    status_slot: SlotWriter<ReaderStatus, 6>,
    counters: DaqCounters,
    status: ReaderStatus,
    previous_words: Option<RegisterWords>,
    unchanged_polls: u32,
}

/// Why a connection ended.
enum End {
    Stopped,
    Reopen(LinkError),
}

impl Task {
    /// A poller and the slots it publishes into.
    fn new(config: &LvdtReaderConfig) -> (Self, LvdtOutputs) {
        let (sample_w, sample) = slot();
        let (counters_w, counters) = slot();
        let (status_w, status) = slot();
        let zero = LvdtZero::new(sample.clone());
        let task = Task {
            config: config.clone(),
            zero: zero.clone(),
            sample: sample_w,
            counters_slot: counters_w,
            status_slot: status_w,
            counters: DaqCounters::default(),
            status: ReaderStatus {
                silent: true,
                ..Default::default()
            },
            previous_words: None,
            unchanged_polls: 0,
        };
        let outputs = LvdtOutputs {
            sample,
            counters,
            status,
            zero,
        };
        (task, outputs)
    }

    async fn run<C: Connector>(
        mut self,
        mut connector: C,
        time: TimeSource,
        mut stop: watch::Receiver<bool>,
    ) {
        let mut delay = self.config.backoff.initial;
        self.publish_status(time.now_ns());
        loop {
            let opened = tokio::select! {
                _ = stop.wait_for(|&v| v) => break,
                r = connector.connect() => r,
            };
            let stream = match opened {
                Ok(stream) => stream,
                Err(e) => {
                    self.status.open_failures += 1;
                    self.status.last_error = LinkError::from_io(&e);
                    self.status.silent = true;
                    self.set_link(LinkState::Reconnecting, time.now_ns());
                    tokio::select! {
                        _ = stop.wait_for(|&v| v) => break,
                        () = tokio::time::sleep(delay) => {}
                    }
                    delay = self.config.backoff.next(delay);
                    continue;
                }
            };
            delay = self.config.backoff.initial;
            self.status.connects += 1;
            self.set_link(LinkState::Connected, time.now_ns());
            let mut client = DaqClient::attach(stream, self.config.poll);
            match self.poll_until_end(&mut client, &time, &mut stop).await {
                End::Stopped => break,
                End::Reopen(e) => self.lose_link(e, time.now_ns()),
            }
        }
        self.set_link(LinkState::Stopped, time.now_ns());
    }

    /// The link was closed for `error`: silent and reconnecting.
    fn lose_link(&mut self, error: LinkError, now_ns: u64) {
        self.status.last_error = error;
        self.status.silent = true;
        self.status.disconnects += 1;
        self.set_link(LinkState::Reconnecting, now_ns);
    }

    /// The outcome of one poll at `received_ns`; returns why the link must be reopened,
    /// if it must. `timeouts_in_a_row` is the caller's count.
    fn outcome(
        &mut self,
        result: Result<Reading, DaqError>,
        requested_ns: u64,
        received_ns: u64,
        timeouts_in_a_row: &mut u32,
    ) -> Option<LinkError> {
        let mut reopen = None;
        match result {
            Ok(reading) => {
                *timeouts_in_a_row = 0;
                self.publish_sample(reading.words, reading.raw, requested_ns, received_ns);
            }
            Err(DaqError::Exception(e)) => {
                self.counters.exceptions += 1;
                self.fault(PollFault::Exception(e.code), received_ns);
            }
            Err(DaqError::Link(f)) => {
                let kind = f.kind();
                self.fault(PollFault::Link(kind), received_ns);
                match kind {
                    LinkFailureKind::Timeout => {
                        self.counters.timeouts += 1;
                        *timeouts_in_a_row += 1;
                        let limit = self.config.reopen_after_timeouts;
                        if limit > 0 && *timeouts_in_a_row >= limit {
                            reopen = Some(LinkError::TimedOut);
                        }
                    }
                    LinkFailureKind::Io => {
                        self.counters.io_errors += 1;
                        reopen = Some(match &f {
                            super::error::LinkFailure::Io { source, .. } => {
                                LinkError::from_io(source)
                            }
                            _ => LinkError::Io,
                        });
                    }
                    LinkFailureKind::Protocol => self.counters.protocol_errors += 1,
                }
            }
        }
        self.counters_slot.write(self.counters, received_ns);
        reopen
    }

    /// Publishes the silent flag if it changed.
    fn judge_silence(&mut self, silent: bool, now_ns: u64) {
        if silent != self.status.silent {
            self.status.silent = silent;
            self.publish_status(now_ns);
        }
    }

    async fn poll_until_end(
        &mut self,
        client: &mut DaqClient,
        time: &TimeSource,
        stop: &mut watch::Receiver<bool>,
    ) -> End {
        // Polls at the configured rate on tokio's timer (this task runs on the system
        // clock; the mock rig's lock-step simulation polls with [`LvdtLockstepReader`]); a
        // poll that overran its period is followed by the next at once, one at a time (a
        // request cannot be batched).
        let mut ticker = tokio::time::interval(self.config.poll_period);
        ticker.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        let mut last_good = wall::tokio_now();
        let mut timeouts_in_a_row = 0u32;
        loop {
            tokio::select! {
                _ = stop.wait_for(|&v| v) => return End::Stopped,
                _ = ticker.tick() => {}
            }
            let requested_ns = time.now_ns();
            self.counters.polls += 1;
            let result = tokio::select! {
                _ = stop.wait_for(|&v| v) => return End::Stopped,
                r = client.read() => r,
            };
            let received_ns = time.now_ns();
            if result.is_ok() {
                last_good = wall::tokio_now();
            }
            let reopen = self.outcome(result, requested_ns, received_ns, &mut timeouts_in_a_row);
            self.judge_silence(
                last_good.elapsed() > self.config.silence_timeout,
                received_ns,
            );
            if let Some(e) = reopen {
                return End::Reopen(e);
            }
        }
    }

    fn publish_sample(
        &mut self,
        words: RegisterWords,
        raw: super::registers::RawValue,
        requested_ns: u64,
        received_ns: u64,
    ) {
        self.unchanged_polls = if self.previous_words == Some(words) {
            self.unchanged_polls.saturating_add(1)
        } else {
            0
        };
        self.previous_words = Some(words);
        let lvdt = &self.config.lvdt;
        let volts = lvdt.volts(raw);
        let position_mm = lvdt.position_mm(volts);
        let valid = lvdt.in_range(position_mm);
        self.counters.readings += 1;
        if !valid {
            self.counters.out_of_range += 1;
        }
        self.status.last_data_ns = received_ns;
        let sample = LvdtSample {
            raw: raw.as_f64(),
            volts,
            position_mm,
            displacement_mm: position_mm - self.zero.zero_mm(),
            valid,
            unchanged_polls: self.unchanged_polls,
            requested_ns,
            received_ns,
        };
        self.sample.write(sample, received_ns);
    }

    fn fault(&mut self, fault: PollFault, now_ns: u64) {
        self.counters.last_fault = fault;
        self.counters.last_fault_ns = now_ns;
    }

    fn set_link(&mut self, link: LinkState, now_ns: u64) {
        self.status.link = link;
        self.publish_status(now_ns);
    }

    fn publish_status(&mut self, now_ns: u64) {
        self.status.changed_ns = now_ns;
        self.status_slot.write(self.status, now_ns);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_round_trip_and_keep_exceptions_apart() {
        for fault in [
            PollFault::None,
            PollFault::Exception(ExceptionCode(0x02)),
            PollFault::Exception(ExceptionCode(0xFF)),
            PollFault::Link(LinkFailureKind::Timeout),
            PollFault::Link(LinkFailureKind::Io),
            PollFault::Link(LinkFailureKind::Protocol),
        ] {
            let c = DaqCounters {
                polls: 10,
                readings: 6,
                out_of_range: 1,
                exceptions: 2,
                timeouts: 1,
                io_errors: 0,
                protocol_errors: 1,
                last_fault: fault,
                last_fault_ns: 99,
            };
            assert_eq!(DaqCounters::from_words(&c.to_words()), c);
            assert_eq!(c.link_failures(), 2, "exceptions are not link failures");
        }
    }
}
