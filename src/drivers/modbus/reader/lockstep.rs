//! The LVDT reader without a task or a port, for the mock rig's lock-step simulation: the
//! same polling, calibration, zeroing, counters, slots and status as [`super::LvdtReader`],
//! with the request and the reply framed by the pure RTU codec ([`crate::drivers::modbus::rtu`])
//! and every instant on rig time, handed in by the caller:
//!
//! ```text
//! poll due ─► start(t) ─► request bytes on the line ─► device ─► reply bytes ─► receive(b, t)
//!                                         no whole reply by t_request + timeout ─► expire(t)
//! ```
//!
//! Polls sit on the grid of the poll period from the first; one that overran its period is
//! followed by the next at once. A reply that fails its CRC is dropped and the request
//! times out (as tokio-modbus's RTU client does on the real port). Allocation-free on
//! every path but a mismatched reply's message.

use super::super::client::Reading;
use super::super::error::{DaqError, ExceptionCode, LinkFailure, ModbusException};
use super::super::registers::decode;
use super::super::rtu::{self, MAX_REPLY_LEN, ReadRequest, ReplyStatus, RtuError};
use super::{LvdtOutputs, LvdtReaderConfig, Task};
use crate::drivers::link::{LinkError, LinkState};

/// A request on its way.
#[derive(Debug, Clone, Copy)]
struct InFlight {
    requested_ns: u64,
    deadline_ns: u64,
}

/// The lock-step LVDT poller; see the module doc.
pub struct LvdtLockstepReader {
    task: Task,
    request: ReadRequest,
    period_ns: u64,
    timeout_ns: u64,
    silence_ns: u64,
    next_poll_ns: Option<u64>,
    in_flight: Option<InFlight>,
    rx: [u8; MAX_REPLY_LEN],
    rx_len: usize,
    timeouts_in_a_row: u32,
    last_good_ns: u64,
    connected: bool,
}

impl std::fmt::Debug for LvdtLockstepReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LvdtLockstepReader")
            .field("counters", &self.task.counters)
            .field("status", &self.task.status)
            .finish_non_exhaustive()
    }
}

fn nanos(d: std::time::Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

impl LvdtLockstepReader {
    /// A poller for `config` (its port is not used), not connected yet.
    pub fn new(config: &LvdtReaderConfig) -> (Self, LvdtOutputs) {
        let (mut task, outputs) = Task::new(config);
        task.publish_status(0);
        let p = config.poll;
        let reader = Self {
            task,
            request: ReadRequest {
                slave: p.slave_id,
                function: p.function_code(),
                address: p.register,
                count: p.register_type.register_count(),
            },
            period_ns: nanos(config.poll_period).max(1),
            timeout_ns: nanos(p.timeout),
            silence_ns: nanos(config.silence_timeout),
            next_poll_ns: None,
            in_flight: None,
            rx: [0; MAX_REPLY_LEN],
            rx_len: 0,
            timeouts_in_a_row: 0,
            last_good_ns: 0,
            connected: false,
        };
        (reader, outputs)
    }

    /// The port is open at `now_ns`: the first poll is due then.
    pub fn connect(&mut self, now_ns: u64) {
        if !self.connected {
            if self.task.status.connects == 0 {
                // The silence window starts at the first connect; a reopen keeps the time
                // of the last good reply, so a dead DAQ stays silent.
                self.last_good_ns = now_ns;
            }
            self.connected = true;
            self.next_poll_ns = Some(now_ns);
            self.task.status.connects += 1;
            self.task.set_link(LinkState::Connected, now_ns);
        }
    }

    /// When the next poll is due (`None` while a request is on its way or unconnected).
    pub fn next_poll_ns(&self) -> Option<u64> {
        match self.in_flight {
            None if self.connected => self.next_poll_ns,
            _ => None,
        }
    }

    /// When the request on its way times out.
    pub fn deadline_ns(&self) -> Option<u64> {
        self.in_flight.map(|f| f.deadline_ns)
    }

    /// Starts the poll due at `t_ns` (call at [`Self::next_poll_ns`]); returns the request's
    /// bytes to put on the line at `t_ns`. Bytes of an earlier, abandoned reply are
    /// discarded.
    pub fn start(&mut self, t_ns: u64) -> [u8; rtu::REQUEST_LEN] {
        self.rx_len = 0;
        self.task.counters.polls += 1;
        self.in_flight = Some(InFlight {
            requested_ns: t_ns,
            deadline_ns: t_ns.saturating_add(self.timeout_ns),
        });
        let grid = self.next_poll_ns.unwrap_or(t_ns);
        self.next_poll_ns = Some(grid.saturating_add(self.period_ns));
        rtu::read_request(self.request)
    }

    /// Reply bytes that arrived at `at_ns`.
    pub fn receive(&mut self, bytes: &[u8], at_ns: u64) {
        let Some(flight) = self.in_flight else {
            return; // Late bytes of an abandoned request: dropped at the next start.
        };
        let room = self.rx.len() - self.rx_len;
        let n = bytes.len().min(room);
        self.rx[self.rx_len..self.rx_len + n].copy_from_slice(&bytes[..n]);
        self.rx_len += n;
        let slave = self.request.slave;
        let result = match rtu::decode_read_reply(self.request, &self.rx[..self.rx_len]) {
            Ok(ReplyStatus::Incomplete) if self.rx_len < self.rx.len() => return,
            Ok(ReplyStatus::Incomplete) => Err(protocol(slave, "reply longer than asked")),
            // Dropped as noise; the request runs into its timeout.
            Err(RtuError::Crc) => {
                self.rx_len = 0;
                return;
            }
            Err(e) => Err(protocol(slave, &e.to_string())),
            Ok(ReplyStatus::Exception(code)) => Err(DaqError::Exception(ModbusException {
                slave,
                function: self.request.function,
                code: ExceptionCode(code),
            })),
            Ok(ReplyStatus::Registers(words)) => {
                let s = self.task.config.poll;
                decode(words.as_slice(), s.register_type, s.word_order)
                    .map(|raw| Reading { words, raw })
                    .map_err(|e| LinkFailure::register(slave, e).into())
            }
        };
        self.finish(result, flight, at_ns);
    }

    /// Times out the request on its way if its deadline is at or before `now_ns`.
    pub fn expire(&mut self, now_ns: u64) {
        if let Some(flight) = self.in_flight
            && now_ns >= flight.deadline_ns
        {
            let timeout = LinkFailure::Timeout {
                slave: self.request.slave,
                timeout_ms: self.timeout_ns / 1_000_000,
            };
            self.finish(Err(timeout.into()), flight, flight.deadline_ns);
        }
    }

    fn finish(&mut self, result: Result<Reading, DaqError>, flight: InFlight, at_ns: u64) {
        self.in_flight = None;
        // A poll that overran its period: the next one at once.
        if let Some(next) = self.next_poll_ns
            && next < at_ns
        {
            self.next_poll_ns = Some(at_ns);
        }
        if result.is_ok() {
            self.last_good_ns = at_ns;
        }
        let reopen = self.task.outcome(
            result,
            flight.requested_ns,
            at_ns,
            &mut self.timeouts_in_a_row,
        );
        let silent = at_ns.saturating_sub(self.last_good_ns) > self.silence_ns;
        self.task.judge_silence(silent, at_ns);
        if let Some(e) = reopen {
            self.reopen(e, at_ns);
        }
    }

    /// The real reader closes and reopens the port; here the line is simply taken up again.
    fn reopen(&mut self, e: LinkError, at_ns: u64) {
        self.task.lose_link(e, at_ns);
        self.timeouts_in_a_row = 0;
        self.connected = false;
        self.connect(at_ns);
        // Still silent: no good reply since before the reopen.
        self.task.status.silent = true;
        self.task.publish_status(at_ns);
    }

    /// Judges silence at `now_ns` between polls.
    pub fn poll(&mut self, now_ns: u64) {
        if self.connected && !self.task.status.silent {
            let silent = now_ns.saturating_sub(self.last_good_ns) > self.silence_ns;
            self.task.judge_silence(silent, now_ns);
        }
    }
}

fn protocol(slave: u8, reason: &str) -> DaqError {
    LinkFailure::Protocol {
        slave,
        reason: reason.to_string(),
    }
    .into()
}
