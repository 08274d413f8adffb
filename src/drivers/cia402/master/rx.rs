//! Receive side of the master and the per-drive start-up state machine: what each frame
//! means for the drive it comes from, SDO steps, NMT commands, timeouts, heartbeat watch.

use crate::hw::{CanFrame, CanTransport, RigTime};

use super::super::cob::CobKind;
use super::super::emcy::Emergency;
use super::super::error::{Error, SdoProtocolError, Waiting};
use super::super::nmt::{NmtCommand, NmtState, NmtTarget, decode_heartbeat, nmt_frame};
use super::super::pdo::{Tpdo1, Tpdo2};
use super::super::power::PowerState;
use super::super::sdo::{ObjectAddr, SdoRequest, SdoResponse};
use super::config::Expect;
use super::drive::Startup;
use super::{Cia402Master, MasterEvent, MasterPhase, NO_LEG, PowerMode, SdoStep};

impl<T: CanTransport> Cia402Master<T> {
    pub(super) fn handle(&mut self, frame: &CanFrame, now: RigTime) {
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

    pub(super) fn on_heartbeat(&mut self, leg: usize, data: &[u8], now: RigTime) -> bool {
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
            // Rebooted while the others are still starting: the start-up fails (it would
            // otherwise wait forever for a drive that is neither done nor failed).
            (Startup::Done, NmtState::BootUp) if self.phase == MasterPhase::Starting => {
                d.startup = Startup::Failed(Error::RebootedDuringStartup { node: d.node.get() });
                d.heartbeat_watch = false;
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

    pub(super) fn on_sdo_response(&mut self, leg: usize, data: &[u8], now: RigTime) -> bool {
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
                SdoStep::Read { retry: true, .. }
                    if now.nanos_since(first_at)
                        < u64::from(self.config.mode_confirm_timeout_ms) * 1_000_000 =>
                {
                    Ok(false)
                }
                SdoStep::Read {
                    expect: Expect::MotorUnpowered,
                    ..
                } => Err(Error::PoweredAtStartup {
                    node,
                    statusword: value as u16,
                }),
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
                    self.send_nmt(leg);
                }
            }
        }
        true
    }

    pub(super) fn on_tpdo1(&mut self, leg: usize, data: &[u8], now: RigTime) -> bool {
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

    pub(super) fn on_tpdo2(&mut self, leg: usize, data: &[u8]) -> bool {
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

    pub(super) fn on_emcy(&mut self, leg: usize, data: &[u8]) -> bool {
        let Ok(emergency) = Emergency::decode(data) else {
            return false;
        };
        let d = &mut self.drives[leg];
        d.last_emergency = Some(emergency);
        let node = d.node.get();
        self.events.push(MasterEvent::Emergency {
            leg,
            node,
            emergency,
        });
        true
    }

    pub(super) fn send_sdo(&mut self, leg: usize, now: RigTime) {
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

    pub(super) fn send_nmt(&mut self, leg: usize) {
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

    pub(super) fn advance_startup(&mut self, leg: usize, now: RigTime) {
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
                self.send_nmt(leg);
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
                    .unwrap_or(ObjectAddr::new(0, 0));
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

    pub(super) fn watch_heartbeat(&mut self, leg: usize, now: RigTime) {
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

    pub(super) fn check_startup_outcome(&mut self, now: RigTime) {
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
}
