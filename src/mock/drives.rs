//! The six simulated leg drives of the mock rig on one [`MockCanBus`], stepped together, with
//! faults scheduled at given times (drive fault, silent drive, bus-off of any endpoint).

use crate::config::{LEGS, RigConfig};
use crate::hw::RigTime;

use super::can_bus::{EndpointId, MockCanBus};
use super::drive::{DriveInjection, MockDrive, MockDriveConfig, Violation};

/// A fault scheduled on the set.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Injection {
    /// A fault of one drive (`leg` 0-based).
    Drive {
        /// Leg index.
        leg: usize,
        /// What happens to it.
        fault: DriveInjection,
    },
    /// An endpoint's controller goes bus-off (the master's, or a drive's).
    BusOff {
        /// The endpoint.
        endpoint: EndpointId,
    },
    /// An endpoint's controller recovers from bus-off.
    BusRecover {
        /// The endpoint.
        endpoint: EndpointId,
    },
}

/// Six [`MockDrive`]s, legs 1..6 at indices 0..5.
#[derive(Debug)]
pub struct MockDriveSet {
    bus: MockCanBus,
    drives: [MockDrive; LEGS],
    schedule: Vec<(RigTime, Injection)>,
}

impl MockDriveSet {
    /// Six drives on `bus` with the given configurations.
    pub fn new(bus: &MockCanBus, configs: [MockDriveConfig; LEGS]) -> Self {
        let mut k = 0;
        let drives = configs.map(|cfg| {
            const NAMES: [&str; LEGS] = [
                "drive 1", "drive 2", "drive 3", "drive 4", "drive 5", "drive 6",
            ];
            let e = bus.endpoint(NAMES[k % LEGS]);
            k += 1;
            MockDrive::new(e, cfg)
        });
        Self {
            bus: bus.clone(),
            drives,
            schedule: Vec::new(),
        }
    }

    /// The drives of a rig config, each leg starting at `initial_lengths_m`.
    pub fn from_rig(bus: &MockCanBus, cfg: &RigConfig, initial_lengths_m: &[f64; LEGS]) -> Self {
        let configs = std::array::from_fn(|i| {
            MockDriveConfig::for_leg(
                &cfg.legs[i],
                &cfg.limits,
                &cfg.actuators,
                initial_lengths_m[i],
            )
        });
        Self::new(bus, configs)
    }

    /// Steps every drive to `now`, applying scheduled injections first.
    pub fn step(&mut self, now: RigTime) {
        let mut i = 0;
        while i < self.schedule.len() {
            if self.schedule[i].0 <= now {
                let (_, inj) = self.schedule.swap_remove(i);
                self.apply(inj, now);
            } else {
                i += 1;
            }
        }
        for d in &mut self.drives {
            d.step(now);
        }
    }

    /// Schedules `injection` for the first step at or after `at`.
    pub fn schedule(&mut self, at: RigTime, injection: Injection) {
        self.schedule.push((at, injection));
    }

    /// Applies `injection` now.
    pub fn apply(&mut self, injection: Injection, now: RigTime) {
        match injection {
            Injection::Drive { leg, fault } => {
                if let Some(d) = self.drives.get_mut(leg) {
                    d.inject(fault, now);
                }
            }
            Injection::BusOff { endpoint } => self.bus.inject_bus_off(endpoint),
            Injection::BusRecover { endpoint } => self.bus.recover(endpoint),
        }
    }

    /// Drive of leg `leg` (0-based; out of range gives leg 6).
    pub fn drive(&self, leg: usize) -> &MockDrive {
        &self.drives[leg.min(LEGS - 1)]
    }

    /// Drive of leg `leg`, mutably.
    pub fn drive_mut(&mut self, leg: usize) -> &mut MockDrive {
        &mut self.drives[leg.min(LEGS - 1)]
    }

    /// All six drives.
    pub fn drives(&self) -> &[MockDrive; LEGS] {
        &self.drives
    }

    /// The bus.
    pub fn bus(&self) -> &MockCanBus {
        &self.bus
    }

    /// Every violation recorded by any drive, with its leg index.
    pub fn violations(&self) -> impl Iterator<Item = (usize, &Violation)> {
        self.drives
            .iter()
            .enumerate()
            .flat_map(|(i, d)| d.violations().iter().map(move |v| (i, v)))
    }
}
