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
mod power;
mod rx;

use crate::config::LEGS;
use crate::hw::{BusStatus, CanIoError, CanTransport, RigTime};

use super::cob::NodeId;
use super::error::Error;
use super::nmt::{NmtState, heartbeat_frame, sync_frame};
use super::pdo::Rpdo1;
use super::power::PowerState;
use super::scaling::ScalingError;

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
        for d in &mut self.drives {
            // A started drive answers every SYNC before the next poll; no sample for the
            // latest SYNC is a miss.
            if matches!(d.startup, Startup::Done)
                && self.counters.syncs_sent > 0
                && d.feedback.sync_count < self.counters.syncs_sent
            {
                d.missed_feedback += 1;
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
            let cw = self.controlword_for(leg, min_stage);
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
}
