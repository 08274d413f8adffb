//! The mock rig in lock-step with the control tick: a [`RigIo`] that drives the real CiA 402
//! master on the mock rig's CAN endpoint and steps the rig's physics at the start of each tick, and a
//! release hand-off from the record sink (where the loop reports `ReleaseRequested`) to the
//! rig, both on the control thread.

use std::sync::atomic::{AtomicU8, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::config::LEGS;
use crate::control::{IoEvent, IoHealth, LegIo, PowerCommand, ReleaseTarget, RigIo};
use crate::drivers::cia402::Cia402Master;
use crate::hw::RigTime;
use crate::mock::rig::BoomRelease;
use crate::mock::{MockCanEndpoint, MockFault, MockRig};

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

/// Faults handed to the rig from another thread (e.g. the daemon's main, relative to the
/// start of a run), scheduled on the rig at [`MockRigIo`]'s next cycle.
#[derive(Debug, Clone, Default)]
pub struct FaultInbox(Arc<Mutex<Vec<(RigTime, MockFault)>>>);

impl FaultInbox {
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
    faults_refused: u64,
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
            faults_refused: 0,
        }
    }

    /// Takes the faults handed to `inbox` at each cycle.
    pub fn with_fault_inbox(mut self, inbox: FaultInbox) -> Self {
        self.faults = Some(inbox);
        self
    }

    /// Faults from the inbox the rig refused (e.g. a leg that does not exist).
    pub fn faults_refused(&self) -> u64 {
        self.faults_refused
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
        if let Some(inbox) = &self.faults {
            self.faults_refused += inbox.drain_into(&mut self.rig);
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
