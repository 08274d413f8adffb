//! The CiA 402 master's half of one test control period and the event log queries, shared by
//! the cia402 bench (master + mock drives) and the mock_rig bench (master + mock rig).

// Test helper: a rejected target is a failed test.
#![allow(clippy::unwrap_used)]

use rigd::config::LEGS;
use rigd::drivers::cia402::{Cia402Master, MasterEvent};
use rigd::hw::RigTime;
use rigd::mock::MockCanEndpoint;

/// Every master event so far, with the time of the tick that produced it.
pub type EventLog = Vec<(RigTime, MasterEvent)>;

/// The master's side of one period at `now`: poll, log the events, write `targets` (if any),
/// send the cycle. The caller then steps what is on the other end of the bus.
pub fn master_cycle(
    master: &mut Cia402Master<MockCanEndpoint>,
    events: &mut EventLog,
    now: RigTime,
    targets: Option<&[f64; LEGS]>,
) {
    master.poll(now);
    while let Some(e) = master.pop_event() {
        events.push((now, e));
    }
    if let Some(t) = targets {
        master.write_targets(t).unwrap();
    }
    master.send_cycle(now);
}

/// Whether any logged event matches `f`.
pub fn has_event(events: &EventLog, f: impl Fn(&MasterEvent) -> bool) -> bool {
    events.iter().any(|(_, e)| f(e))
}

/// The tick time of the first logged event matching `f`.
pub fn event_time(events: &EventLog, f: impl Fn(&MasterEvent) -> bool) -> Option<RigTime> {
    events.iter().find(|(_, e)| f(e)).map(|(t, _)| *t)
}
