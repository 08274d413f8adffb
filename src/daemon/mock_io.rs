//! The mock rig in lock-step with the control tick: a [`RigIo`] that drives the real CiA 402
//! master on the mock rig's CAN endpoint and steps the rig's physics at the start of each tick, a
//! release hand-off from the record sink (where the loop reports `ReleaseRequested`) to the
//! rig, both on the control thread, and the fault inbox the API's `inject_fault` feeds
//! ([`fault_inbox`]): a bounded, preallocated channel drained with `try_recv` each tick.

use std::sync::atomic::{AtomicU8, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::config::LEGS;
use crate::control::{IoEvent, IoHealth, LegIo, PowerCommand, ReleaseTarget, RigIo};
use crate::drivers::cia402::Cia402Master;
use crate::hw::RigTime;
use crate::mock::rig::BoomRelease;
use crate::mock::{MockCanEndpoint, MockFault, MockRig};

/// Faults the inbox holds before `inject_fault` is answered `busy`.
pub const FAULT_INBOX_CAPACITY: usize = 16;

/// The API side of the fault inbox. Cloneable; never blocks.
#[derive(Debug, Clone)]
pub struct FaultSender {
    tx: SyncSender<MockFault>,
}

/// Why a fault could not be handed to the control thread.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FaultSendError {
    /// The inbox is full (the control thread is behind).
    #[error("the mock rig's fault inbox is full")]
    Full,
    /// The control loop (and its mock rig) is gone.
    #[error("the mock rig is gone")]
    Gone,
}

impl FaultSender {
    /// Queues `fault` for the mock rig's next step.
    pub fn send(&self, fault: MockFault) -> Result<(), FaultSendError> {
        self.tx.try_send(fault).map_err(|e| match e {
            TrySendError::Full(_) => FaultSendError::Full,
            TrySendError::Disconnected(_) => FaultSendError::Gone,
        })
    }
}

/// The control side of the fault inbox, owned by [`MockRigIo`].
#[derive(Debug)]
pub struct FaultInbox {
    rx: Receiver<MockFault>,
}

/// A fault inbox of [`FAULT_INBOX_CAPACITY`].
pub fn fault_inbox() -> (FaultSender, FaultInbox) {
    let (tx, rx) = sync_channel(FAULT_INBOX_CAPACITY);
    (FaultSender { tx }, FaultInbox { rx })
}

/// A fault the mock rig took from the inbox, at the tick it was applied: what the recording
/// notes as an `inject_fault` command event, so a fault's time to safe state can be read
/// from the recording alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AppliedFault {
    /// Tick time the rig applied it (start of that tick's cycle).
    pub at: RigTime,
    /// The fault's name ([`MockFault::name`]).
    pub name: &'static str,
    /// False when the rig refused it (e.g. a sensor fault before the emulators run).
    pub accepted: bool,
}

/// The control side's notes of applied faults, from [`MockRigIo`] to the record sink (both
/// on the control thread); bounded and preallocated like the inbox.
#[derive(Debug)]
pub struct AppliedFaults {
    tx: SyncSender<AppliedFault>,
    rx: Receiver<AppliedFault>,
}

impl AppliedFaults {
    /// Room for as many notes as the inbox holds faults.
    pub fn new() -> Self {
        let (tx, rx) = sync_channel(FAULT_INBOX_CAPACITY);
        Self { tx, rx }
    }

    /// The writing end for [`MockRigIo::with_applied_faults`].
    pub fn notes(&self) -> AppliedFaultNotes {
        AppliedFaultNotes {
            tx: self.tx.clone(),
        }
    }

    /// The oldest note not taken yet.
    pub fn take(&self) -> Option<AppliedFault> {
        self.rx.try_recv().ok()
    }
}

impl Default for AppliedFaults {
    fn default() -> Self {
        Self::new()
    }
}

/// The writing end of [`AppliedFaults`]; a full channel drops the note (never blocks).
#[derive(Debug, Clone)]
pub struct AppliedFaultNotes {
    tx: SyncSender<AppliedFault>,
}

impl AppliedFaultNotes {
    /// Notes `f`; false if the note was dropped (channel full or reader gone).
    pub fn note(&self, f: AppliedFault) -> bool {
        self.tx.try_send(f).is_ok()
    }
}

const NONE: u8 = 0;
const ROLL: u8 = 1;
const LIFT: u8 = 2;

/// A pending boom release, set by the sink and taken by [`MockRigIo`] at its next cycle.
/// Lock-free (two atomics; the kind is published after the value).
#[derive(Debug, Clone, Default)]
pub struct ReleaseCell {
    kind: Arc<AtomicU8>,
    value_bits: Arc<AtomicU64>,
}

impl ReleaseCell {
    /// No release pending.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks for the boom to be released from `target`.
    pub fn request(&self, target: ReleaseTarget) {
        let (kind, value) = match target {
            ReleaseTarget::Roll { roll_rad } => (ROLL, roll_rad),
            ReleaseTarget::Lift { lift_m } => (LIFT, lift_m),
        };
        self.value_bits.store(value.to_bits(), Ordering::Relaxed);
        self.kind.store(kind, Ordering::Release);
    }

    /// Takes the pending release, if any.
    pub fn take(&self) -> Option<BoomRelease> {
        let kind = self.kind.swap(NONE, Ordering::Acquire);
        let value = f64::from_bits(self.value_bits.load(Ordering::Relaxed));
        match kind {
            ROLL => Some(BoomRelease::Roll { roll_rad: value }),
            LIFT => Some(BoomRelease::Lift { lift_m: value }),
            _ => None,
        }
    }
}

/// Faults handed to the rig from another thread for a rig time (e.g. by the daemon's main,
/// relative to the start of the `--run` run), scheduled on the rig at [`MockRigIo`]'s next
/// cycle. The API's `inject_fault` goes through the [`fault_inbox`] instead.
#[derive(Debug, Clone, Default)]
pub struct FaultSchedule(Arc<Mutex<Vec<(RigTime, MockFault)>>>);

impl FaultSchedule {
    /// Nothing pending.
    pub fn new() -> Self {
        Self::default()
    }

    /// Hands over each `(offset, fault)` for rig time `start` + offset.
    pub fn schedule_from(&self, start: RigTime, faults: &[(Duration, MockFault)]) {
        let mut q = self
            .0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        for (offset, fault) in faults {
            let ns = u64::try_from(offset.as_nanos()).unwrap_or(u64::MAX);
            q.push((start.add_nanos(ns), *fault));
        }
    }

    /// Schedules what was handed over on `rig`; the lock is only tried (never blocks the
    /// tick), and draining allocates nothing. Returns the faults the rig refused.
    fn drain_into(&self, rig: &mut MockRig) -> u64 {
        let Ok(mut q) = self.0.try_lock() else {
            return 0;
        };
        let mut refused = 0;
        for (at, fault) in q.drain(..) {
            if rig.schedule(at, fault).is_err() {
                refused += 1;
            }
        }
        refused
    }
}

/// The master on the mock rig's bus, with the rig stepped to the tick's time at the start of each cycle.
#[derive(Debug)]
pub struct MockRigIo {
    master: Cia402Master<MockCanEndpoint>,
    rig: MockRig,
    release: ReleaseCell,
    release_failures: u64,
    faults: Option<FaultInbox>,
    schedule: Option<FaultSchedule>,
    faults_applied: u64,
    faults_refused: u64,
    applied: Option<AppliedFaultNotes>,
}

impl MockRigIo {
    /// `master` must talk on `rig`'s CAN endpoint; releases asked for through `release` are
    /// applied to the rig before its next step.
    pub fn new(master: Cia402Master<MockCanEndpoint>, rig: MockRig, release: ReleaseCell) -> Self {
        Self {
            master,
            rig,
            release,
            release_failures: 0,
            faults: None,
            schedule: None,
            faults_applied: 0,
            faults_refused: 0,
            applied: None,
        }
    }

    /// Takes faults from `inbox` too, applied at the start of each cycle before the step.
    #[must_use]
    pub fn with_fault_inbox(mut self, inbox: FaultInbox) -> Self {
        self.faults = Some(inbox);
        self
    }

    /// Schedules the faults handed to `schedule` on the rig at each cycle.
    #[must_use]
    pub fn with_fault_schedule(mut self, schedule: FaultSchedule) -> Self {
        self.schedule = Some(schedule);
        self
    }

    /// Notes every fault taken from the inbox (applied or refused) with its tick time.
    #[must_use]
    pub fn with_applied_faults(mut self, notes: AppliedFaultNotes) -> Self {
        self.applied = Some(notes);
        self
    }

    /// Faults from the inbox applied, and refused by the rig (e.g. a sensor fault before
    /// the emulators run).
    pub fn inbox_faults(&self) -> (u64, u64) {
        (self.faults_applied, self.faults_refused)
    }

    /// The mock rig.
    pub fn rig(&self) -> &MockRig {
        &self.rig
    }

    /// Releases the rig refused (e.g. a target outside the boom's range).
    pub fn release_failures(&self) -> u64 {
        self.release_failures
    }
}

impl RigIo for MockRigIo {
    fn poll(&mut self, now: RigTime, feedback: &mut [LegIo; LEGS]) {
        if let Some(r) = self.release.take()
            && self.rig.release(r).is_err()
        {
            self.release_failures += 1;
        }
        if let Some(schedule) = &self.schedule {
            self.faults_refused += schedule.drain_into(&mut self.rig);
        }
        if let Some(inbox) = &self.faults {
            while let Ok(f) = inbox.rx.try_recv() {
                let accepted = self.rig.inject(f).is_ok();
                if accepted {
                    self.faults_applied += 1;
                } else {
                    self.faults_refused += 1;
                }
                if let Some(notes) = &self.applied {
                    notes.note(AppliedFault {
                        at: now,
                        name: f.name(),
                        accepted,
                    });
                }
            }
        }
        // The rig catches up to the tick's time before the master looks at the bus, as real
        // drives would have kept running: a late tick must not look like a silent drive.
        // The drives answer the previous tick's SYNC in this step.
        self.rig.step(now);
        RigIo::poll(&mut self.master, now, feedback);
    }

    fn pop_event(&mut self) -> Option<IoEvent> {
        RigIo::pop_event(&mut self.master)
    }

    fn send_cycle(&mut self, setpoints_m: Option<&[f64; LEGS]>, now: RigTime) -> bool {
        RigIo::send_cycle(&mut self.master, setpoints_m, now)
    }

    fn power(&mut self, command: PowerCommand, now: RigTime) {
        RigIo::power(&mut self.master, command, now);
    }

    fn health(&self) -> IoHealth {
        RigIo::health(&self.master)
    }
}
