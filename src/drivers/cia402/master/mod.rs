//! The CiA 402 master: six CSP drives on one CAN transport, driven by the control thread.
//!
//! Per tick, in this order (none of these calls blocks or allocates):
//!
//! 1. [`Cia402Master::poll`]`(now)`: drain received frames (TPDOs, heartbeats, EMCY, SDO
//!    responses), advance each drive's start-up and the power sequence, check timeouts and
//!    heartbeats, compare the controller's bus state.
//! 2. read [`Cia402Master::feedback`] and drain [`Cia402Master::pop_event`];
//! 3. [`Cia402Master::write_targets`]`(&lengths_m)`: convert leg lengths to counts; used only
//!    while all six are enabled;
//! 4. [`Cia402Master::send_cycle`]`(now)`: one RPDO1 per started drive (controlword + target),
//!    then SYNC, then the master heartbeat when due. RPDOs go before SYNC so the drives latch
//!    them on this SYNC.
//!
//! Start-up ([`Cia402Master::start`]) is a per-drive state machine advanced by `poll`: NMT
//! reset communication → boot-up → SDO configuration ([`config::startup_steps`]) → NMT
//! start → heartbeat "operational" → first TPDO1. Any drive failing a step aborts all six.
//! Power commands ([`Cia402Master::enable`], [`Cia402Master::quick_stop`], …) then drive the
//! controlwords; the enable sequence runs the six in lock-step and copies each drive's
//! position actual into its target until it is enabled, so enabling causes no jump.
//!
//! The master never decides a safety reaction on its own: it reports ([`MasterEvent`]) and
//! the supervisor commands.

pub mod config;
mod drive;
pub mod events;

use crate::config::LEGS;
use crate::hw::{BusStatus, CanFrame, CanIoError, CanTransport, RigTime};

use super::cob::{CobKind, NodeId};
use super::emcy::Emergency;
use super::error::{Error, SdoProtocolError, Waiting};
use super::nmt::{
    NmtCommand, NmtState, NmtTarget, decode_heartbeat, heartbeat_frame, nmt_frame, sync_frame,
};
use super::pdo::{Rpdo1, Tpdo1, Tpdo2};
use super::power::{Controlword, PowerState};
use super::scaling::ScalingError;
use super::sdo::{SdoRequest, SdoResponse};

pub use config::{MasterConfig, SdoStep};
pub use drive::{DriveStatus, LegFeedback, StartupStage};
pub use events::{EVENT_CAPACITY, MasterEvent};

use drive::{DriveSlot, FaultReset, Startup};
use events::EventQueue;

/// Most frames handled by one `poll`; the rest wait for the next tick, bounding its time.
pub const MAX_FRAMES_PER_POLL: usize = 256;

/// Where the master is in its life.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MasterPhase {
    /// [`Cia402Master::start`] not called yet.
    Idle,
    /// Start-up running.
    Starting,
    /// All six drives are NMT operational and sending feedback.
    Started,
    /// Start-up failed for `leg`; all six were aborted.
    Failed {
        /// Leg index (0-based).
        leg: usize,
        /// The failed step.
        error: Error,
    },
}

/// What the controlwords ask of the drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PowerMode {
    /// 0x0000 to all (the state after start-up).
    DisableVoltage,
    /// 0x0006 to all: Ready to switch on.
    Shutdown,
    /// The enable sequence is running.
    Enabling {
        /// When it began.
        since: RigTime,
    },
    /// All six enabled; 0x000F to all, targets from [`Cia402Master::write_targets`].
    Enabled,
    /// 0x0002 to all.
    QuickStop,
}

/// Whether [`Cia402Master::write_targets`] will send the targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TargetUse {
    /// All six are enabled: these targets go out with the next cycle.
    Applied,
    /// Not enabled: each drive keeps receiving its own position actual.
    Held,
}

/// A target that cannot be sent.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("target of leg {} refused: {error}", leg + 1)]
pub struct TargetError {
    /// Leg index (0-based).
    pub leg: usize,
    /// Why.
    pub error: ScalingError,
}

/// Traffic counters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MasterCounters {
    /// SYNC frames sent.
    pub syncs_sent: u64,
    /// RPDO1 frames sent.
    pub rpdos_sent: u64,
    /// Frames received and used.
    pub frames_received: u64,
    /// Frames received that were not for this master (other nodes, other objects, bad length).
    pub frames_ignored: u64,
    /// Frames that could not be sent.
    pub send_failures: u64,
}

/// The CiA 402 master over a CAN transport `T`.
#[derive(Debug)]
pub struct Cia402Master<T> {
    transport: T,
    config: MasterConfig,
    master_node: NodeId,
    drives: [DriveSlot; LEGS],
    leg_of_node: [u8; 128],
    phase: MasterPhase,
    mode: PowerMode,
    events: EventQueue,
    next_heartbeat: RigTime,
    bus: BusStatus,
    tx_failing: bool,
    rx_failing: bool,
    counters: MasterCounters,
}

const NO_LEG: u8 = u8::MAX;

impl<T: CanTransport> Cia402Master<T> {
    /// A master for the six drives of `config` on `transport`. Sends nothing until
    /// [`Cia402Master::start`].
    pub fn new(transport: T, config: MasterConfig) -> Result<Self, Error> {
        config.validate().map_err(Error::Config)?;
        let master_node = NodeId::new(config.master_node_id).ok_or(Error::Config(
            super::error::ConfigProblem::NodeId {
                leg: 0,
                node: config.master_node_id,
            },
        ))?;
        let mut leg_of_node = [NO_LEG; 128];
        let mut drives = Vec::with_capacity(LEGS);
        for (leg, d) in config.legs.iter().enumerate() {
            let node = NodeId::new(d.node_id).ok_or(Error::Config(
                super::error::ConfigProblem::NodeId {
                    leg: leg as u8 + 1,
                    node: d.node_id,
                },
            ))?;
            leg_of_node[usize::from(node.get())] = leg as u8;
            drives.push(DriveSlot::new(
                node,
                config.scaling(leg),
                config::startup_steps(&config, leg),
            ));
        }
        let drives: [DriveSlot; LEGS] = drives
            .try_into()
            .map_err(|_| Error::Config(super::error::ConfigProblem::NodeId { leg: 0, node: 0 }))?;
        let bus = transport.bus_status();
        Ok(Self {
            transport,
            config,
            master_node,
            drives,
            leg_of_node,
            phase: MasterPhase::Idle,
            mode: PowerMode::DisableVoltage,
            events: EventQueue::default(),
            next_heartbeat: RigTime::ZERO,
            bus,
            tx_failing: false,
            rx_failing: false,
            counters: MasterCounters::default(),
        })
    }

    /// Begins (or restarts) the start-up of all six drives. Frames go out on the next
    /// `poll`.
    pub fn start(&mut self, now: RigTime) {
        for d in &mut self.drives {
            d.reset();
            d.startup = Startup::Reset {
                since: now,
                sent: false,
            };
        }
        self.phase = MasterPhase::Starting;
        self.mode = PowerMode::DisableVoltage;
        self.next_heartbeat = now;
    }

    /// Phase 1 of a tick: receive, advance state machines, check timeouts. Never blocks.
    pub fn poll(&mut self, now: RigTime) {
        self.check_bus();
        for d in &mut self.drives {
            // A started drive answers every SYNC; no fresh sample since the last one is a miss.
            if matches!(d.startup, Startup::Done)
                && self.counters.syncs_sent > 0
                && d.feedback.sync_count < self.counters.syncs_sent
            {
                d.missed_feedback += 1;
            }
        }
        for _ in 0..MAX_FRAMES_PER_POLL {
            match self.transport.try_recv() {
                Ok(frame) => {
                    self.rx_failing = false;
                    self.handle(&frame, now);
                }
                Err(CanIoError::WouldBlock) => break,
                Err(error) => {
                    if !self.rx_failing {
                        self.events.push(MasterEvent::RxFailed { error });
                    }
                    self.rx_failing = true;
                    break;
                }
            }
        }
        for leg in 0..LEGS {
            self.advance_startup(leg, now);
            self.watch_heartbeat(leg, now);
        }
        self.check_startup_outcome(now);
        self.advance_power(now);
    }

    /// Phase 3 of a tick: stages leg lengths (m) as targets. They are sent by `send_cycle`
    /// only while all six drives are enabled ([`TargetUse::Applied`]); otherwise each drive
    /// keeps receiving its own position actual. A length without an INTEGER32 count refuses
    /// the whole set and leaves the previous targets in place.
    pub fn write_targets(&mut self, lengths_m: &[f64; LEGS]) -> Result<TargetUse, TargetError> {
        let mut counts = [0i32; LEGS];
        for (leg, (c, l)) in counts.iter_mut().zip(lengths_m).enumerate() {
            *c = self.drives[leg]
                .scaling
                .counts_from_length_m(*l)
                .map_err(|error| TargetError { leg, error })?;
        }
        if self.mode != PowerMode::Enabled {
            return Ok(TargetUse::Held);
        }
        for (d, c) in self.drives.iter_mut().zip(counts) {
            d.commanded = Some(c);
        }
        Ok(TargetUse::Applied)
    }

    /// Phase 4 of a tick: RPDO1 to every started drive, SYNC, and the master heartbeat when
    /// due. Frames that cannot be sent are counted and reported, never retried later (a late
    /// setpoint is worse than a missed one).
    pub fn send_cycle(&mut self, now: RigTime) {
        let mut failed = 0u32;
        let mut first_error = None;
        let min_stage = self.min_enable_stage();
        for leg in 0..LEGS {
            if !matches!(self.drives[leg].startup, Startup::Done) {
                continue;
            }
            let cw = self.controlword_for(leg, min_stage, now);
            let d = &mut self.drives[leg];
            let target = match d.state() {
                Some(PowerState::OperationEnabled) => d.commanded.unwrap_or(d.last_target),
                // Not enabled: stream the position actual so enabling causes no jump.
                _ => d.feedback.position_counts,
            };
            let frame = Rpdo1 {
                controlword: cw,
                target_position: target,
            }
            .frame(d.node);
            d.last_cw = cw;
            d.last_target = target;
            match self.transport.try_send(&frame) {
                Ok(()) => self.counters.rpdos_sent += 1,
                Err(e) => {
                    failed += 1;
                    first_error.get_or_insert(e);
                }
            }
        }
        match self.transport.try_send(&sync_frame(None)) {
            Ok(()) => self.counters.syncs_sent += 1,
            Err(e) => {
                failed += 1;
                first_error.get_or_insert(e);
            }
        }
        if now >= self.next_heartbeat {
            let state = match self.phase {
                MasterPhase::Started => NmtState::Operational,
                _ => NmtState::PreOperational,
            };
            let period = u64::from(self.config.master_heartbeat_ms) * 1_000_000;
            self.next_heartbeat = self.next_heartbeat.add_nanos(period).max(now);
            if let Err(e) = self
                .transport
                .try_send(&heartbeat_frame(self.master_node, state))
            {
                failed += 1;
                first_error.get_or_insert(e);
            }
        }
        self.counters.send_failures += u64::from(failed);
        match first_error {
            Some(error) if !self.tx_failing => {
                self.tx_failing = true;
                self.events.push(MasterEvent::TxFailed {
                    error,
                    frames: failed,
                });
            }
            None if self.tx_failing => {
                self.tx_failing = false;
                self.events.push(MasterEvent::TxRecovered);
            }
            _ => {}
        }
    }

    /// Starts the enable sequence (doc 7.6 steps 5–7) for all six drives.
    pub fn enable(&mut self, now: RigTime) -> Result<(), Error> {
        if self.phase != MasterPhase::Started {
            return Err(Error::NotStarted);
        }
        for d in &mut self.drives {
            d.commanded = None;
        }
        self.mode = PowerMode::Enabling { since: now };
        Ok(())
    }

    /// Shutdown (0x0006) to all: enabled drives go to Ready to switch on (transition 8).
    pub fn shutdown(&mut self) {
        self.set_mode(PowerMode::Shutdown);
    }

    /// Disable voltage (0x0000) to all: every drive to Switch on disabled.
    pub fn disable_voltage(&mut self) {
        self.set_mode(PowerMode::DisableVoltage);
    }

    /// Quick stop (0x0002) to all: enabled drives ramp down per 0x605A (transition 11).
    pub fn quick_stop(&mut self) {
        self.set_mode(PowerMode::QuickStop);
    }

    /// Fault reset for every drive now in Fault (or Fault reaction active): 0x0000 until
    /// the drive is in Fault with bit 7 low, then the 0 → 1 edge 0x0080, held until the drive
    /// reports Switch on disabled or the power timeout passes
    /// ([`MasterEvent::FaultResetFailed`]).
    pub fn fault_reset(&mut self, now: RigTime) {
        for d in &mut self.drives {
            if d.fault_reset != FaultReset::Idle {
                continue;
            }
            d.fault_reset = match d.state() {
                Some(PowerState::Fault) if !d.last_cw.fault_reset_bit() => {
                    FaultReset::Assert { since: now }
                }
                Some(PowerState::Fault | PowerState::FaultReactionActive) => {
                    FaultReset::Release { since: now }
                }
                _ => FaultReset::Idle,
            };
        }
    }

    /// Latest feedback of all six legs.
    pub fn feedback(&self) -> [LegFeedback; LEGS] {
        std::array::from_fn(|leg| self.drives[leg].feedback)
    }

    /// Latest feedback of one leg (0-based; out of range gives leg 6).
    pub fn leg_feedback(&self, leg: usize) -> &LegFeedback {
        &self.drives[leg.min(LEGS - 1)].feedback
    }

    /// SYNCs between the latest feedback of `leg` and now: 0 right after `poll` if the
    /// drive answered the latest SYNC.
    pub fn feedback_age_cycles(&self, leg: usize) -> u64 {
        self.counters
            .syncs_sent
            .saturating_sub(self.leg_feedback(leg).sync_count)
    }

    /// Target of the latest RPDO1 of `leg` as a leg length, m.
    pub fn last_target_m(&self, leg: usize) -> f64 {
        let d = &self.drives[leg.min(LEGS - 1)];
        d.scaling.length_m_from_counts(d.last_target)
    }

    /// Status of one drive (0-based leg; out of range gives leg 6).
    pub fn drive(&self, leg: usize) -> DriveStatus {
        self.drives[leg.min(LEGS - 1)].status()
    }

    /// Oldest pending event.
    pub fn pop_event(&mut self) -> Option<MasterEvent> {
        self.events.pop()
    }

    /// Events lost because the queue was full.
    pub fn events_dropped(&self) -> u64 {
        self.events.dropped()
    }

    /// Start-up phase.
    pub fn phase(&self) -> MasterPhase {
        self.phase
    }

    /// Power mode.
    pub fn mode(&self) -> PowerMode {
        self.mode
    }

    /// Bus status as of the latest `poll`.
    pub fn bus_status(&self) -> BusStatus {
        self.bus
    }

    /// Traffic counters.
    pub fn counters(&self) -> MasterCounters {
        self.counters
    }

    /// The configuration.
    pub fn config(&self) -> &MasterConfig {
        &self.config
    }

    /// The transport.
    pub fn transport(&self) -> &T {
        &self.transport
    }

    /// The transport, mutably (tests inject frames through it).
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    fn set_mode(&mut self, mode: PowerMode) {
        if self.mode != mode {
            for d in &mut self.drives {
                d.commanded = None;
            }
        }
        self.mode = mode;
    }

    fn check_bus(&mut self) {
        let now = self.transport.bus_status();
        if now.state != self.bus.state {
            self.events.push(MasterEvent::BusStateChanged {
                from: self.bus.state,
                to: now.state,
                status: now,
            });
        }
        if now.rx_overrun_count > self.bus.rx_overrun_count {
            self.events.push(MasterEvent::RxOverrun {
                total: now.rx_overrun_count,
            });
        }
        self.bus = now;
    }

    fn handle(&mut self, frame: &CanFrame, now: RigTime) {
        let kind = CobKind::of(frame.id());
        let node = match kind {
            CobKind::Emcy(n)
            | CobKind::Tpdo(_, n)
            | CobKind::SdoResponse(n)
            | CobKind::Heartbeat(n) => n,
            _ => {
                self.counters.frames_ignored += 1;
                return;
            }
        };
        let leg = self.leg_of_node[usize::from(node.get())];
        if leg == NO_LEG {
            self.counters.frames_ignored += 1;
            return;
        }
        let leg = usize::from(leg);
        let used = match kind {
            CobKind::Heartbeat(_) => self.on_heartbeat(leg, frame.data(), now),
            CobKind::SdoResponse(_) => self.on_sdo_response(leg, frame.data(), now),
            CobKind::Tpdo(1, _) => self.on_tpdo1(leg, frame.data(), now),
            CobKind::Tpdo(2, _) => self.on_tpdo2(leg, frame.data()),
            CobKind::Emcy(_) => self.on_emcy(leg, frame.data()),
            _ => false,
        };
        if used {
            self.counters.frames_received += 1;
        } else {
            self.counters.frames_ignored += 1;
        }
    }

    fn on_heartbeat(&mut self, leg: usize, data: &[u8], now: RigTime) -> bool {
        let Some(state) = decode_heartbeat(data) else {
            return false;
        };
        let d = &mut self.drives[leg];
        d.last_heartbeat = now;
        if d.heartbeat_lost {
            d.heartbeat_lost = false;
            self.events.push(MasterEvent::HeartbeatRestored { leg });
        }
        let previous = d.nmt.replace(state);
        match (d.startup, state) {
            (Startup::WaitBoot { .. }, NmtState::BootUp) => {
                d.startup = Startup::Sdo {
                    step: 0,
                    sent_at: None,
                    first_at: now,
                };
                self.send_sdo(leg, now);
            }
            (Startup::WaitOperational { since }, NmtState::Operational) => {
                d.startup = Startup::WaitFeedback { since };
            }
            (Startup::Done, NmtState::BootUp) => {
                d.startup = Startup::Aborted;
                d.heartbeat_watch = false;
                self.events.push(MasterEvent::DriveRebooted { leg });
            }
            (Startup::Done, s) if s != NmtState::Operational && previous != Some(s) => {
                self.events
                    .push(MasterEvent::NmtStateChanged { leg, state: s });
            }
            _ => {}
        }
        true
    }

    fn on_sdo_response(&mut self, leg: usize, data: &[u8], now: RigTime) -> bool {
        let d = &mut self.drives[leg];
        let Startup::Sdo {
            step,
            sent_at: Some(_),
            first_at,
        } = d.startup
        else {
            return false;
        };
        let Some(request) = d.steps.get(step).copied() else {
            return false;
        };
        let addr = request.addr();
        let node = d.node.get();
        let protocol = |error| Error::SdoProtocol {
            node,
            index: addr.index,
            subindex: addr.subindex,
            error,
        };
        let outcome = match SdoResponse::decode(data) {
            Err(e) => Err(protocol(SdoProtocolError::Decode(e))),
            Ok(r) if r.addr() != addr => Err(protocol(SdoProtocolError::WrongObject {
                index: r.addr().index,
                subindex: r.addr().subindex,
            })),
            Ok(SdoResponse::Aborted { code, .. }) => Err(Error::SdoAbort {
                node,
                index: addr.index,
                subindex: addr.subindex,
                code,
            }),
            Ok(SdoResponse::Downloaded { .. }) => match request {
                SdoStep::Write { .. } => Ok(true),
                SdoStep::Read { .. } => Err(protocol(SdoProtocolError::WrongKind)),
            },
            Ok(SdoResponse::Uploaded { value, .. }) => match request {
                SdoStep::Read { expect, .. } if expect.accepts(value) => Ok(true),
                SdoStep::Read {
                    retry: true,
                    expect,
                    ..
                } if now.nanos_since(first_at)
                    < u64::from(self.config.mode_confirm_timeout_ms) * 1_000_000 =>
                {
                    let _ = expect;
                    Ok(false)
                }
                SdoStep::Read { expect, .. } => Err(Error::SdoUnexpectedValue {
                    node,
                    index: addr.index,
                    subindex: addr.subindex,
                    value,
                    expected: expect.expected(),
                }),
                SdoStep::Write { .. } => Err(protocol(SdoProtocolError::WrongKind)),
            },
        };
        match outcome {
            Err(e) => d.startup = Startup::Failed(e),
            Ok(false) => {
                // Re-read the same object.
                d.startup = Startup::Sdo {
                    step,
                    sent_at: None,
                    first_at,
                };
                self.send_sdo(leg, now);
            }
            Ok(true) => {
                if addr.index == 0x1017 {
                    // From now on the drive produces heartbeats: watch them.
                    d.heartbeat_watch = true;
                    d.last_heartbeat = now;
                }
                if step + 1 < d.steps.len() {
                    d.startup = Startup::Sdo {
                        step: step + 1,
                        sent_at: None,
                        first_at: now,
                    };
                    self.send_sdo(leg, now);
                } else {
                    d.startup = Startup::Start {
                        since: now,
                        sent: false,
                    };
                    self.send_nmt(leg, now);
                }
            }
        }
        true
    }

    fn on_tpdo1(&mut self, leg: usize, data: &[u8], now: RigTime) -> bool {
        let Some(t) = Tpdo1::decode(data) else {
            return false;
        };
        let enabled_mode = self.mode == PowerMode::Enabled;
        let sync_count = self.counters.syncs_sent;
        let d = &mut self.drives[leg];
        let previous = d.state();
        let decoded = t.statusword.state();
        let fb = &mut d.feedback;
        let was_following_error = fb.valid && fb.following_error;
        fb.valid = true;
        fb.statusword = t.statusword;
        fb.state = decoded.ok();
        fb.position_counts = t.position_actual;
        fb.position_m = d.scaling.length_m_from_counts(t.position_actual);
        fb.follows_command = t.statusword.follows_command();
        fb.following_error = t.statusword.following_error();
        fb.received_at = now;
        fb.sync_count = sync_count;
        match decoded {
            Ok(s) => {
                d.statusword_invalid = false;
                if previous != Some(s) {
                    self.events.push(MasterEvent::PowerStateChanged {
                        leg,
                        from: previous,
                        to: s,
                    });
                    if enabled_mode && previous == Some(PowerState::OperationEnabled) {
                        self.events
                            .push(MasterEvent::LeftOperationEnabled { leg, to: s });
                    }
                }
            }
            Err(e) => {
                if !d.statusword_invalid {
                    self.events.push(MasterEvent::StatuswordInvalid {
                        leg,
                        statusword: e.statusword,
                    });
                }
                d.statusword_invalid = true;
            }
        }
        if fb.following_error != was_following_error {
            self.events.push(MasterEvent::FollowingError {
                leg,
                active: fb.following_error,
            });
        }
        if let Startup::WaitFeedback { .. } = d.startup {
            d.startup = Startup::Done;
        }
        true
    }

    fn on_tpdo2(&mut self, leg: usize, data: &[u8]) -> bool {
        let Some(t) = Tpdo2::decode(data) else {
            return false;
        };
        let d = &mut self.drives[leg];
        d.feedback.following_error_m = Some(
            d.scaling
                .distance_m_from_counts(f64::from(t.following_error_actual)),
        );
        d.feedback.velocity_m_per_s = Some(
            d.scaling
                .velocity_m_per_s_from_counts(f64::from(t.velocity_actual)),
        );
        true
    }

    fn on_emcy(&mut self, leg: usize, data: &[u8]) -> bool {
        let Ok(emergency) = Emergency::decode(data) else {
            return false;
        };
        self.drives[leg].last_emergency = Some(emergency);
        self.events.push(MasterEvent::Emergency { leg, emergency });
        true
    }

    fn send_sdo(&mut self, leg: usize, now: RigTime) {
        let d = &mut self.drives[leg];
        let Startup::Sdo {
            step,
            sent_at: None,
            first_at,
        } = d.startup
        else {
            return;
        };
        let Some(s) = d.steps.get(step) else {
            return;
        };
        let request = match *s {
            SdoStep::Write { addr, value, size } => SdoRequest::Download { addr, value, size },
            SdoStep::Read { addr, .. } => SdoRequest::Upload { addr },
        };
        if self.transport.try_send(&request.frame(d.node)).is_ok() {
            d.startup = Startup::Sdo {
                step,
                sent_at: Some(now),
                first_at,
            };
        } else {
            self.counters.send_failures += 1;
        }
    }

    fn send_nmt(&mut self, leg: usize, now: RigTime) {
        let d = &mut self.drives[leg];
        let (command, next) = match d.startup {
            Startup::Reset { since, sent: false } => {
                (NmtCommand::ResetCommunication, Startup::WaitBoot { since })
            }
            Startup::Start { since, sent: false } => (
                NmtCommand::StartRemoteNode,
                Startup::WaitOperational { since },
            ),
            _ => return,
        };
        let _ = now;
        if self
            .transport
            .try_send(&nmt_frame(command, NmtTarget::Node(d.node)))
            .is_ok()
        {
            d.startup = next;
        } else {
            self.counters.send_failures += 1;
        }
    }

    fn advance_startup(&mut self, leg: usize, now: RigTime) {
        let cfg = &self.config;
        let ms = |t: u32| u64::from(t) * 1_000_000;
        let d = &mut self.drives[leg];
        let node = d.node.get();
        let timeout = |what, timeout_ms| Error::Timeout {
            node,
            what,
            timeout_ms,
        };
        match d.startup {
            Startup::Reset { sent: false, .. } | Startup::Start { sent: false, .. } => {
                self.send_nmt(leg, now);
            }
            Startup::Sdo { sent_at: None, .. } => self.send_sdo(leg, now),
            Startup::Sdo {
                step,
                sent_at: Some(at),
                ..
            } if now.nanos_since(at) > ms(cfg.sdo_timeout_ms) => {
                let addr = d
                    .steps
                    .get(step)
                    .map(SdoStep::addr)
                    .unwrap_or(super::sdo::ObjectAddr::new(0, 0));
                d.startup = Startup::Failed(Error::SdoTimeout {
                    node,
                    index: addr.index,
                    subindex: addr.subindex,
                    timeout_ms: cfg.sdo_timeout_ms,
                });
            }
            Startup::WaitBoot { since } if now.nanos_since(since) > ms(cfg.boot_timeout_ms) => {
                d.startup = Startup::Failed(timeout(Waiting::BootUp, cfg.boot_timeout_ms));
            }
            Startup::WaitOperational { since }
                if now.nanos_since(since) > ms(cfg.start_timeout_ms) =>
            {
                d.startup = Startup::Failed(timeout(Waiting::Operational, cfg.start_timeout_ms));
            }
            Startup::WaitFeedback { since }
                if now.nanos_since(since) > ms(cfg.start_timeout_ms) =>
            {
                d.startup = Startup::Failed(timeout(Waiting::FirstFeedback, cfg.start_timeout_ms));
            }
            _ => {}
        }
    }

    fn watch_heartbeat(&mut self, leg: usize, now: RigTime) {
        let timeout_ns = self.config.drive_heartbeat_timeout_ns();
        let starting = self.phase == MasterPhase::Starting;
        let d = &mut self.drives[leg];
        if !d.heartbeat_watch || d.heartbeat_lost {
            return;
        }
        if now.nanos_since(d.last_heartbeat) > timeout_ns {
            d.heartbeat_lost = true;
            self.events.push(MasterEvent::HeartbeatLost { leg });
            if starting && !matches!(d.startup, Startup::Failed(_)) {
                d.startup = Startup::Failed(Error::Timeout {
                    node: d.node.get(),
                    what: Waiting::Heartbeat,
                    timeout_ms: (timeout_ns / 1_000_000) as u32,
                });
            }
        }
    }

    fn check_startup_outcome(&mut self, now: RigTime) {
        if self.phase != MasterPhase::Starting {
            return;
        }
        if let Some((leg, error)) =
            self.drives
                .iter()
                .enumerate()
                .find_map(|(i, d)| match d.startup {
                    Startup::Failed(e) => Some((i, e)),
                    _ => None,
                })
        {
            for d in &mut self.drives {
                if !matches!(d.startup, Startup::Failed(_)) {
                    d.startup = Startup::Aborted;
                }
            }
            self.phase = MasterPhase::Failed { leg, error };
            self.events.push(MasterEvent::StartupFailed { leg, error });
            return;
        }
        if self
            .drives
            .iter()
            .all(|d| matches!(d.startup, Startup::Done))
        {
            self.phase = MasterPhase::Started;
            self.events.push(MasterEvent::StartupComplete);
            if self.config.reset_faults_at_startup {
                self.fault_reset(now);
            }
        }
    }

    /// Enable-sequence completion and timeouts, fault-reset completion and timeouts.
    fn advance_power(&mut self, now: RigTime) {
        let timeout_ns = u64::from(self.config.power_timeout_ms) * 1_000_000;
        for leg in 0..LEGS {
            let d = &mut self.drives[leg];
            let (since, asserting) = match d.fault_reset {
                FaultReset::Idle => continue,
                FaultReset::Release { since } => (since, false),
                FaultReset::Assert { since } => (since, true),
            };
            let state = d.state();
            if !matches!(
                state,
                Some(PowerState::Fault | PowerState::FaultReactionActive)
            ) {
                d.fault_reset = FaultReset::Idle;
            } else if now.nanos_since(since) > timeout_ns {
                d.fault_reset = FaultReset::Idle;
                self.events.push(MasterEvent::FaultResetFailed {
                    leg,
                    error: Error::Timeout {
                        node: d.node.get(),
                        what: Waiting::PowerState(PowerState::SwitchOnDisabled),
                        timeout_ms: self.config.power_timeout_ms,
                    },
                });
            } else if !asserting && state == Some(PowerState::Fault) && !d.last_cw.fault_reset_bit()
            {
                d.fault_reset = FaultReset::Assert { since };
            } else {
                d.fault_reset = if asserting {
                    FaultReset::Assert { since }
                } else {
                    FaultReset::Release { since }
                };
            }
        }
        let PowerMode::Enabling { since } = self.mode else {
            return;
        };
        let enabled = |d: &DriveSlot| {
            d.state() == Some(PowerState::OperationEnabled) && d.feedback.follows_command
        };
        if self.drives.iter().all(enabled) {
            self.mode = PowerMode::Enabled;
            self.events.push(MasterEvent::Enabled);
            return;
        }
        let faulted = self.drives.iter().enumerate().find(|(_, d)| {
            matches!(
                d.state(),
                Some(PowerState::Fault | PowerState::FaultReactionActive)
            )
        });
        let failure = if let Some((leg, d)) = faulted {
            Some((leg, Error::DriveFault { node: d.node.get() }))
        } else if now.nanos_since(since) > timeout_ns {
            self.drives
                .iter()
                .enumerate()
                .find(|(_, d)| !enabled(d))
                .map(|(leg, d)| {
                    (
                        leg,
                        Error::Timeout {
                            node: d.node.get(),
                            what: Waiting::PowerState(PowerState::OperationEnabled),
                            timeout_ms: self.config.power_timeout_ms,
                        },
                    )
                })
        } else {
            None
        };
        if let Some((leg, error)) = failure {
            self.set_mode(PowerMode::Shutdown);
            self.events.push(MasterEvent::EnableFailed { leg, error });
        }
    }

    /// Lowest enable stage over the six drives (−1 if any is outside the sequence), for the
    /// lock-step: no drive takes the next step before all have reached its current one.
    fn min_enable_stage(&self) -> i8 {
        self.drives
            .iter()
            .map(|d| enable_stage(d.state()))
            .min()
            .unwrap_or(-1)
    }

    fn controlword_for(&mut self, leg: usize, min_stage: i8, now: RigTime) -> Controlword {
        let d = &mut self.drives[leg];
        let _ = now;
        match d.fault_reset {
            FaultReset::Release { .. } => return Controlword::DISABLE_VOLTAGE,
            FaultReset::Assert { .. } => return Controlword::FAULT_RESET,
            FaultReset::Idle => {}
        }
        match self.mode {
            PowerMode::DisableVoltage => Controlword::DISABLE_VOLTAGE,
            PowerMode::Shutdown => Controlword::SHUTDOWN,
            PowerMode::QuickStop => Controlword::QUICK_STOP,
            PowerMode::Enabled => Controlword::ENABLE_OPERATION,
            PowerMode::Enabling { .. } => {
                let state = d.state();
                let stage = enable_stage(state);
                match state {
                    Some(PowerState::OperationEnabled) => Controlword::ENABLE_OPERATION,
                    Some(
                        PowerState::SwitchOnDisabled
                        | PowerState::ReadyToSwitchOn
                        | PowerState::SwitchedOn,
                    ) => {
                        let next = stage <= min_stage;
                        match (stage, next) {
                            (0, _) => Controlword::SHUTDOWN,
                            (1, true) => Controlword::SWITCH_ON,
                            (1, false) => Controlword::SHUTDOWN,
                            (_, true) => Controlword::ENABLE_OPERATION,
                            (_, false) => Controlword::SWITCH_ON,
                        }
                    }
                    // Quick stop active, not ready, fault, unknown: leave through Switch on
                    // disabled.
                    _ => Controlword::DISABLE_VOLTAGE,
                }
            }
        }
    }
}

/// Position in the enable sequence: Switch on disabled 0, Ready 1, Switched on 2, Operation
/// enabled 3; −1 for every other state.
fn enable_stage(state: Option<PowerState>) -> i8 {
    match state {
        Some(PowerState::SwitchOnDisabled) => 0,
        Some(PowerState::ReadyToSwitchOn) => 1,
        Some(PowerState::SwitchedOn) => 2,
        Some(PowerState::OperationEnabled) => 3,
        _ => -1,
    }
}
