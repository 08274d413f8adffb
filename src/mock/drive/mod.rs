//! One simulated CiA 402 drive in cyclic synchronous position mode, on an in-process bus
//! endpoint, stepped on injected time with [`MockDrive::step`].
//!
//! What it does, from the drive side of the CANopen CiA 402 notes: NMT states with boot-up
//! (section 2), an SDO server for the objects the master configures, with aborts for unknown
//! objects, sizes and values (section 3), PDO remapping rules (4), synchronous RPDOs
//! latched on reception and applied at the next SYNC, synchronous TPDOs built from their
//! mapping (4, 5), the power state machine (7), the 0x6060/0x6061 mode handshake, a
//! second-order position response with stroke and speed limits, the following
//! error window → statusword bit 13 → fault 0x8611 with EMCY, RPDO timeout → EMCY 0x8250 and
//! master-heartbeat loss → EMCY 0x8130, both with the 0x6007 reaction, quick-stop ramp and
//! the 0x605A option, heartbeat production, fault reset. It also records protocol violations
//! of the master ([`Violation`]).

mod config;
mod motion;
mod od;

use crate::drivers::cia402::cob::{CobKind, NodeId};
use crate::drivers::cia402::emcy::{Emergency, code as emcy_code};
use crate::drivers::cia402::nmt::{NmtCommand, NmtState, NmtTarget, decode_nmt, heartbeat_frame};
use crate::drivers::cia402::pdo::MappingEntry;
use crate::drivers::cia402::power::{Controlword, PowerState, Statusword, status_bit};
use crate::drivers::cia402::sdo::{SdoAbortCode, SdoRequest, SdoResponse};
use crate::hw::{CanFrame, CanTransport, RigTime};

use super::can_bus::{EndpointId, MockCanEndpoint};

pub use config::{DriveInjection, END_STOP_MARGIN_M, MockDriveConfig, SdoAbortRule, Violation};
use motion::{Drive, Motion};
use od::{Defaults, Live, Od, Written};

/// Most frames one `step` handles.
const MAX_FRAMES_PER_STEP: usize = 512;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Nmt {
    Booting { at_ns: u64 },
    PreOperational,
    Operational,
    Stopped,
}

/// A simulated drive.
#[derive(Debug)]
pub struct MockDrive {
    cfg: MockDriveConfig,
    node: NodeId,
    endpoint: MockCanEndpoint,
    od: Od,
    nmt: Nmt,
    power: PowerState,
    motion: Motion,
    controlword: Controlword,
    pending: Option<(Option<Controlword>, Option<i32>)>,
    target: i32,
    last_ns: u64,
    sample: i32,
    sync_count: u64,
    rpdo_count: u64,
    last_rpdo_ns: Option<u64>,
    rpdo_timeout_tripped: bool,
    master_heartbeat_ns: Option<u64>,
    master_heartbeat_tripped: bool,
    next_heartbeat_ns: u64,
    following_error_since: Option<u64>,
    following_error: bool,
    error_code: u16,
    error_register: u8,
    fault_reaction_until_ns: u64,
    mode_display: i8,
    mode_display_at_ns: Option<u64>,
    silent: bool,
    fault_cause_present: bool,
    drop_rpdos: u32,
    violations: Vec<Violation>,
    schedule: Vec<(RigTime, DriveInjection)>,
    frames_suppressed: u64,
    send_failures: u64,
}

impl MockDrive {
    /// A drive that powers on at time zero and sends its boot-up after the boot delay.
    /// A node id outside 1..=127 is clamped into it.
    pub fn new(endpoint: MockCanEndpoint, cfg: MockDriveConfig) -> Self {
        let node = NodeId::clamped(cfg.node_id);
        let od = Od::power_on(node, cfg.device_type, cfg.identity, &defaults(&cfg));
        let position = f64::from(cfg.initial_position_counts);
        let motion = Motion {
            position,
            velocity: 0.0,
            from: position,
            to: position,
            start_ns: 0,
            period_ns: od.interpolation_period_ns(),
            omega: 2.0 * std::f64::consts::PI * cfg.natural_frequency_hz,
            zeta: cfg.damping_ratio,
            velocity_feedforward: cfg.velocity_feedforward,
            max_velocity: cfg.max_velocity_counts_per_s.abs(),
            min_position: f64::from(cfg.min_position_counts),
            max_position: f64::from(cfg.max_position_counts),
            limited: false,
        };
        Self {
            nmt: Nmt::Booting {
                at_ns: cfg.boot_delay_ns,
            },
            node,
            endpoint,
            od,
            power: PowerState::NotReadyToSwitchOn,
            motion,
            controlword: Controlword(0),
            pending: None,
            target: cfg.initial_position_counts,
            last_ns: 0,
            sample: cfg.initial_position_counts,
            sync_count: 0,
            rpdo_count: 0,
            last_rpdo_ns: None,
            rpdo_timeout_tripped: false,
            master_heartbeat_ns: None,
            master_heartbeat_tripped: false,
            next_heartbeat_ns: 0,
            following_error_since: None,
            following_error: false,
            error_code: 0,
            error_register: 0,
            fault_reaction_until_ns: 0,
            mode_display: 0,
            mode_display_at_ns: None,
            silent: false,
            fault_cause_present: false,
            drop_rpdos: 0,
            violations: Vec::with_capacity(16),
            schedule: Vec::new(),
            frames_suppressed: 0,
            send_failures: 0,
            cfg,
        }
    }

    /// Advances the drive to `now`: scheduled faults, mechanics, received frames, timers.
    /// Allocation-free unless a violation is recorded.
    pub fn step(&mut self, now: RigTime) {
        let t = now.as_nanos();
        self.apply_schedule(now);
        if t > self.last_ns {
            let mode = match self.power {
                PowerState::OperationEnabled => Drive::Follow,
                PowerState::QuickStopActive | PowerState::FaultReactionActive => Drive::Ramp,
                _ => Drive::Hold,
            };
            let decel = f64::from(self.od.quick_stop_deceleration);
            self.motion.integrate(self.last_ns, t, mode, decel);
            self.last_ns = t;
        }
        self.after_motion(t);
        for _ in 0..MAX_FRAMES_PER_STEP {
            let Ok(frame) = self.endpoint.try_recv() else {
                break;
            };
            self.handle(&frame, t);
        }
        self.timers(t);
    }

    /// Schedules `injection` for the first step at or after `at`.
    pub fn schedule(&mut self, at: RigTime, injection: DriveInjection) {
        self.schedule.push((at, injection));
    }

    /// Applies `injection` now.
    pub fn inject(&mut self, injection: DriveInjection, now: RigTime) {
        let t = now.as_nanos();
        match injection {
            DriveInjection::Fault { code } => self.enter_fault(code, t),
            DriveInjection::PersistentFault { code } => {
                self.fault_cause_present = true;
                self.enter_fault(code, t);
            }
            DriveInjection::ClearFault => self.fault_cause_present = false,
            DriveInjection::Silent => self.silent = true,
            DriveInjection::Resume => self.silent = false,
            DriveInjection::DropRpdos { count } => self.drop_rpdos += count,
            DriveInjection::EncoderJump { counts } => {
                self.motion.position += f64::from(counts);
            }
            DriveInjection::PowerCycle => self.reset_node(t),
        }
    }

    /// Node id.
    pub fn node_id(&self) -> u8 {
        self.node.get()
    }

    /// The bus endpoint's id (for bus fault injection).
    pub fn endpoint_id(&self) -> EndpointId {
        self.endpoint.id()
    }

    /// NMT state; `None` while booting.
    pub fn nmt_state(&self) -> Option<NmtState> {
        match self.nmt {
            Nmt::Booting { .. } => None,
            Nmt::PreOperational => Some(NmtState::PreOperational),
            Nmt::Operational => Some(NmtState::Operational),
            Nmt::Stopped => Some(NmtState::Stopped),
        }
    }

    /// Power state.
    pub fn power_state(&self) -> PowerState {
        self.power
    }

    /// Statusword as it would be sent now.
    pub fn statusword(&self) -> Statusword {
        let mut w = self.power.mask_value().1 | status_bit::REMOTE;
        if self.power.voltage_enabled() {
            w |= status_bit::VOLTAGE_ENABLED;
        }
        if self.power == PowerState::OperationEnabled && self.od.mode == 8 {
            w |= status_bit::FOLLOWS_COMMAND;
        }
        if self.following_error {
            w |= status_bit::FOLLOWING_ERROR;
        }
        if self.motion.limited {
            w |= status_bit::INTERNAL_LIMIT;
        }
        if (self.rpdo_timeout_tripped || self.master_heartbeat_tripped)
            && !matches!(
                self.power,
                PowerState::Fault | PowerState::FaultReactionActive
            )
        {
            w |= status_bit::WARNING;
        }
        Statusword(w)
    }

    /// Position actual, counts.
    pub fn position_counts(&self) -> i32 {
        round_counts(self.motion.position)
    }

    /// Velocity actual, counts/s.
    pub fn velocity_counts_per_s(&self) -> f64 {
        self.motion.velocity
    }

    /// Active target 0x607A, counts.
    pub fn target_counts(&self) -> i32 {
        self.target
    }

    /// Latest controlword applied.
    pub fn controlword(&self) -> Controlword {
        self.controlword
    }

    /// 0x6061 modes of operation display.
    pub fn mode_display(&self) -> i8 {
        self.mode_display
    }

    /// 0x603F error code (0 when no error).
    pub fn error_code(&self) -> u16 {
        self.error_code
    }

    /// Protocol violations of the master recorded so far.
    pub fn violations(&self) -> &[Violation] {
        &self.violations
    }

    /// SYNCs received in Operational.
    pub fn sync_count(&self) -> u64 {
        self.sync_count
    }

    /// RPDOs received in Operational.
    pub fn rpdo_count(&self) -> u64 {
        self.rpdo_count
    }

    /// Frames not sent because the drive was silent.
    pub fn frames_suppressed(&self) -> u64 {
        self.frames_suppressed
    }

    /// Reads an object as the SDO server would (tests inspect the configuration with it).
    pub fn read_object(&self, index: u16, subindex: u8) -> Result<u32, SdoAbortCode> {
        self.od
            .read(
                crate::drivers::cia402::sdo::ObjectAddr::new(index, subindex),
                &self.live(),
            )
            .map(|(v, _)| v)
    }

    fn live(&self) -> Live {
        Live {
            statusword: self.statusword().0,
            controlword: self.controlword.0,
            position: self.position_counts(),
            velocity: round_counts(self.motion.velocity),
            following_error: round_counts(self.motion.demand(self.last_ns) - self.motion.position),
            target: self.target,
            error_code: self.error_code,
            error_register: self.error_register,
            mode_display: self.mode_display,
        }
    }

    fn send(&mut self, frame: &CanFrame) {
        if self.silent {
            self.frames_suppressed += 1;
            return;
        }
        if self.endpoint.try_send(frame).is_err() {
            self.send_failures += 1;
        }
    }

    fn violation(&mut self, v: Violation) {
        self.violations.push(v);
    }

    fn apply_schedule(&mut self, now: RigTime) {
        let mut i = 0;
        while i < self.schedule.len() {
            if self.schedule[i].0 <= now {
                let (_, inj) = self.schedule.swap_remove(i);
                self.inject(inj, now);
            } else {
                i += 1;
            }
        }
    }

    /// State changes that follow from the mechanics: end of quick-stop ramp, end of the
    /// fault reaction, following-error monitoring.
    fn after_motion(&mut self, t: u64) {
        let stopped = self.motion.velocity == 0.0;
        match self.power {
            // Option codes 1–4 end in Switch on disabled, 5–8 hold in Quick stop active.
            PowerState::QuickStopActive
                if stopped && (0..=4).contains(&self.od.quick_stop_option) =>
            {
                self.power = PowerState::SwitchOnDisabled;
            }
            PowerState::FaultReactionActive if stopped && t >= self.fault_reaction_until_ns => {
                self.power = PowerState::Fault;
            }
            _ => {}
        }
        if self.power != PowerState::OperationEnabled || self.od.following_error_window == u32::MAX
        {
            self.following_error = false;
            self.following_error_since = None;
            return;
        }
        let error = (self.motion.demand(t) - self.motion.position).abs();
        if error > f64::from(self.od.following_error_window) {
            self.following_error = true;
            let since = *self.following_error_since.get_or_insert(t);
            if t - since > u64::from(self.od.following_error_timeout_ms) * 1_000_000 {
                self.enter_fault(emcy_code::FOLLOWING_ERROR, t);
            }
        } else {
            self.following_error = false;
            self.following_error_since = None;
        }
    }

    fn handle(&mut self, frame: &CanFrame, t: u64) {
        if matches!(self.nmt, Nmt::Booting { .. }) {
            return;
        }
        match CobKind::of(frame.id()) {
            CobKind::Nmt => {
                if let Some((cmd, target)) = decode_nmt(frame.data())
                    && (target == NmtTarget::All || target == NmtTarget::Node(self.node))
                {
                    self.on_nmt(cmd, t);
                }
            }
            CobKind::Sync if self.nmt == Nmt::Operational => self.on_sync(t),
            CobKind::SdoRequest(n) if n == self.node && self.nmt != Nmt::Stopped => {
                self.on_sdo(frame.data(), t);
            }
            CobKind::Heartbeat(n)
                if self.od.consumer().is_some_and(|(node, _)| node == n.get()) =>
            {
                self.master_heartbeat_ns = Some(t);
                self.master_heartbeat_tripped = false;
            }
            _ if self.od.rpdo1.valid() && frame.id() == self.od.rpdo1.id() => {
                if self.nmt == Nmt::Operational {
                    self.on_rpdo(frame, t);
                } else {
                    self.violation(Violation::PdoWhileNotOperational {
                        at: RigTime::from_nanos(t),
                        cob_id: frame.id(),
                    });
                }
            }
            _ => {}
        }
    }

    fn on_nmt(&mut self, cmd: NmtCommand, t: u64) {
        match cmd {
            NmtCommand::StartRemoteNode => {
                if matches!(self.nmt, Nmt::PreOperational | Nmt::Stopped) {
                    self.nmt = Nmt::Operational;
                    self.last_rpdo_ns = None;
                    self.rpdo_timeout_tripped = false;
                }
            }
            NmtCommand::StopRemoteNode => self.nmt = Nmt::Stopped,
            NmtCommand::EnterPreOperational => self.nmt = Nmt::PreOperational,
            NmtCommand::ResetCommunication => {
                self.od.reset_communication(self.node);
                self.reboot(t);
            }
            NmtCommand::ResetNode => self.reset_node(t),
        }
    }

    fn reset_node(&mut self, t: u64) {
        self.od = Od::power_on(
            self.node,
            self.cfg.device_type,
            self.cfg.identity,
            &defaults(&self.cfg),
        );
        self.power = PowerState::NotReadyToSwitchOn;
        self.mode_display = 0;
        self.mode_display_at_ns = None;
        self.error_code = 0;
        self.error_register = 0;
        self.motion.velocity = 0.0;
        self.motion.hold_here(t);
        self.reboot(t);
    }

    fn reboot(&mut self, t: u64) {
        self.nmt = Nmt::Booting {
            at_ns: t + self.cfg.boot_delay_ns,
        };
        self.pending = None;
        self.last_rpdo_ns = None;
        self.rpdo_timeout_tripped = false;
        self.master_heartbeat_ns = None;
        self.master_heartbeat_tripped = false;
    }

    fn on_sync(&mut self, t: u64) {
        self.sync_count += 1;
        if let Some((cw, target)) = self.pending.take() {
            self.apply_rpdo(cw, target, t);
        }
        self.sample = self.position_counts();
        for i in 0..self.od.tpdo.len() {
            let pdo = self.od.tpdo[i];
            let every = u64::from(pdo.transmission_type);
            if !pdo.valid() || pdo.count == 0 || every == 0 || every > 240 {
                continue;
            }
            if !self.sync_count.is_multiple_of(every) {
                continue;
            }
            let live = self.live();
            let mut data = [0u8; 8];
            let mut len = 0usize;
            for e in pdo.entries() {
                let bytes = tpdo_value(e, &live);
                let n = usize::from(e.bits / 8);
                if len + n > 8 {
                    break;
                }
                data[len..len + n].copy_from_slice(&bytes[..n]);
                len += n;
            }
            if let Ok(frame) = CanFrame::new(pdo.id(), &data[..len]) {
                self.send(&frame);
            }
        }
    }

    fn on_rpdo(&mut self, frame: &CanFrame, t: u64) {
        if self.drop_rpdos > 0 {
            self.drop_rpdos -= 1;
            return;
        }
        let pdo = self.od.rpdo1;
        let expected = pdo.len_bytes();
        if frame.len() < expected {
            self.violation(Violation::RpdoTooShort {
                at: RigTime::from_nanos(t),
                len: frame.len() as u8,
                expected: expected as u8,
            });
            self.emergency(0x8210 + 1);
            return;
        }
        let d = frame.data();
        let (mut cw, mut target, mut at) = (None, None, 0usize);
        for e in pdo.entries() {
            let n = usize::from(e.bits / 8);
            let bytes = &d[at..at + n];
            match (e.index, n) {
                (0x6040, 2) => cw = Some(Controlword(u16::from_le_bytes([bytes[0], bytes[1]]))),
                (0x607A, 4) => {
                    target = Some(i32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]));
                }
                _ => {}
            }
            at += n;
        }
        self.rpdo_count += 1;
        self.last_rpdo_ns = Some(t);
        self.rpdo_timeout_tripped = false;
        if pdo.transmission_type <= 240 {
            // Synchronous: latched now, applied at the next SYNC.
            self.pending = Some((cw, target));
        } else {
            self.apply_rpdo(cw, target, t);
        }
    }

    fn apply_rpdo(&mut self, cw: Option<Controlword>, target: Option<i32>, t: u64) {
        let at = RigTime::from_nanos(t);
        if let Some(target) = target {
            let standing = !matches!(
                self.power,
                PowerState::OperationEnabled
                    | PowerState::QuickStopActive
                    | PowerState::FaultReactionActive
            );
            if standing && target != self.sample && target != self.position_counts() {
                self.violation(Violation::TargetBeforeEnabled {
                    at,
                    state: self.power,
                    target,
                    position: self.sample,
                });
            }
            self.target = target;
        }
        if let Some(cw) = cw {
            let previous = self.controlword;
            self.controlword = cw;
            if let Some(cmd) = cw.command(previous) {
                let holds = (5..=8).contains(&self.od.quick_stop_option);
                let next = self.power.on_command(cmd, holds);
                let blocked = self.power == PowerState::Fault && self.fault_cause_present;
                if next != self.power && !blocked {
                    self.transition(next, t);
                }
            }
        }
        if self.power == PowerState::OperationEnabled && target.is_some() && self.od.mode == 8 {
            let period = self.od.interpolation_period_ns();
            self.motion.retarget(t, f64::from(self.target), period);
        }
    }

    fn transition(&mut self, next: PowerState, t: u64) {
        let at = RigTime::from_nanos(t);
        let from = self.power;
        self.power = next;
        match next {
            PowerState::OperationEnabled => {
                if self.od.mode != 8 {
                    self.violation(Violation::EnableWithoutCsp {
                        at,
                        mode: self.od.mode,
                    });
                }
                let position = self.position_counts();
                if self.target != position && self.target != self.sample {
                    self.violation(Violation::JumpOnEnable {
                        at,
                        target: self.target,
                        position,
                    });
                }
                self.motion.hold_here(t);
            }
            PowerState::QuickStopActive if self.od.quick_stop_option == 0 => {
                // Option 0: disable drive, the motor coasts (modelled as held by the brake).
                self.power = PowerState::SwitchOnDisabled;
            }
            PowerState::SwitchOnDisabled if from == PowerState::Fault => {
                self.error_code = 0;
                self.error_register = 0;
                self.emergency(emcy_code::NO_ERROR);
            }
            _ => {}
        }
    }

    fn on_sdo(&mut self, data: &[u8], t: u64) {
        let response = match SdoRequest::decode(data) {
            Err((Some(addr), code)) => SdoResponse::Aborted { addr, code },
            Err((None, _)) => return,
            Ok(req) => {
                let addr = req.addr();
                let rule = self.cfg.sdo_aborts.iter().find(|r| {
                    r.index == addr.index && r.subindex.is_none_or(|s| s == addr.subindex)
                });
                if let Some(rule) = rule {
                    SdoResponse::Aborted {
                        addr,
                        code: rule.code,
                    }
                } else {
                    match req {
                        SdoRequest::Upload { addr } => match self.od.read(addr, &self.live()) {
                            Ok((value, size)) => SdoResponse::Uploaded { addr, value, size },
                            Err(code) => SdoResponse::Aborted { addr, code },
                        },
                        SdoRequest::Download { addr, value, size } => {
                            let operational = self.nmt == Nmt::Operational;
                            match self.od.write(addr, value, size, operational) {
                                Ok(w) => {
                                    self.after_write(addr.index, w, t);
                                    SdoResponse::Downloaded { addr }
                                }
                                Err(code) => SdoResponse::Aborted { addr, code },
                            }
                        }
                    }
                }
            }
        };
        self.send(&response.frame(self.node));
    }

    fn after_write(&mut self, index: u16, w: Written, t: u64) {
        match (index, w) {
            (_, Written::Controlword(cw)) => self.apply_rpdo(Some(Controlword(cw)), None, t),
            (_, Written::Target(p)) => self.target = p,
            (0x1017, _) => {
                self.next_heartbeat_ns = t + u64::from(self.od.producer_heartbeat_ms) * 1_000_000
            }
            (0x6060, _) => {
                self.mode_display_at_ns = Some(t + self.cfg.mode_display_delay_ns);
                if self.cfg.mode_display_delay_ns == 0 {
                    self.mode_display = self.od.mode;
                }
            }
            (0x60C2, _) => self.motion.period_ns = self.od.interpolation_period_ns(),
            _ => {}
        }
    }

    fn timers(&mut self, t: u64) {
        if let Nmt::Booting { at_ns } = self.nmt {
            if t < at_ns {
                return;
            }
            self.nmt = Nmt::PreOperational;
            if self.power == PowerState::NotReadyToSwitchOn {
                self.power = PowerState::SwitchOnDisabled; // transition 1
            }
            self.send(&heartbeat_frame(self.node, NmtState::BootUp));
            self.next_heartbeat_ns = t + u64::from(self.od.producer_heartbeat_ms) * 1_000_000;
        }
        if let Some(at) = self.mode_display_at_ns
            && t >= at
        {
            self.mode_display = self.od.mode;
            self.mode_display_at_ns = None;
        }
        let period_ns = u64::from(self.od.producer_heartbeat_ms) * 1_000_000;
        if period_ns > 0 && t >= self.next_heartbeat_ns {
            let state = self.nmt_state().unwrap_or(NmtState::PreOperational);
            self.send(&heartbeat_frame(self.node, state));
            self.next_heartbeat_ns = (self.next_heartbeat_ns + period_ns).max(t);
        }
        let timer_ns = u64::from(self.od.rpdo1.event_timer_ms) * 1_000_000;
        if self.nmt == Nmt::Operational
            && timer_ns > 0
            && !self.rpdo_timeout_tripped
            && self.last_rpdo_ns.is_some_and(|l| t - l > timer_ns)
        {
            self.rpdo_timeout_tripped = true;
            self.communication_error(emcy_code::RPDO_TIMEOUT, t);
        }
        if let Some((_, ms)) = self.od.consumer()
            && !self.master_heartbeat_tripped
            && self
                .master_heartbeat_ns
                .is_some_and(|l| t - l > u64::from(ms) * 1_000_000)
        {
            self.master_heartbeat_tripped = true;
            self.communication_error(emcy_code::HEARTBEAT, t);
        }
    }

    /// EMCY for a communication error, then the 0x6007 reaction.
    fn communication_error(&mut self, code: u16, t: u64) {
        if self.od.abort_connection_option == 1 {
            self.enter_fault(code, t);
            return;
        }
        self.error_code = code;
        self.error_register |= Emergency::register_for(code).0;
        self.emergency(code);
        match self.od.abort_connection_option {
            2 if self.power.voltage_enabled() => {
                self.power = PowerState::SwitchOnDisabled;
                self.motion.velocity = 0.0;
            }
            3 => match self.power {
                PowerState::OperationEnabled => self.transition(PowerState::QuickStopActive, t),
                PowerState::ReadyToSwitchOn | PowerState::SwitchedOn => {
                    self.power = PowerState::SwitchOnDisabled;
                }
                _ => {}
            },
            _ => {}
        }
    }

    fn enter_fault(&mut self, code: u16, t: u64) {
        self.error_code = code;
        self.error_register = Emergency::register_for(code).0;
        self.emergency(code);
        if !matches!(
            self.power,
            PowerState::Fault | PowerState::FaultReactionActive
        ) {
            self.power = PowerState::FaultReactionActive; // transition 13
            self.fault_reaction_until_ns = t + self.cfg.fault_reaction_ns;
        }
    }

    fn emergency(&mut self, code: u16) {
        let register = if code == emcy_code::NO_ERROR {
            Default::default()
        } else {
            crate::drivers::cia402::emcy::ErrorRegister(
                self.error_register | Emergency::register_for(code).0,
            )
        };
        let e = Emergency {
            code,
            register,
            vendor: [0; 5],
        };
        self.send(&e.frame(self.node));
    }
}

fn tpdo_value(e: MappingEntry, live: &Live) -> [u8; 4] {
    match e.index {
        0x6041 => u32::from(live.statusword).to_le_bytes(),
        0x6064 => live.position.to_le_bytes(),
        0x606C => live.velocity.to_le_bytes(),
        0x60F4 => live.following_error.to_le_bytes(),
        0x6061 => u32::from(live.mode_display as u8).to_le_bytes(),
        0x603F => u32::from(live.error_code).to_le_bytes(),
        _ => [0; 4],
    }
}

fn round_counts(x: f64) -> i32 {
    x.round().clamp(f64::from(i32::MIN), f64::from(i32::MAX)) as i32
}

fn defaults(cfg: &MockDriveConfig) -> Defaults {
    Defaults {
        following_error_window: cfg.following_error_window_counts,
        following_error_timeout_ms: cfg.following_error_timeout_ms,
        quick_stop_deceleration: cfg
            .quick_stop_deceleration_counts_per_s2
            .clamp(1.0, f64::from(u32::MAX)) as u32,
    }
}
