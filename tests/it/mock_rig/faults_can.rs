//! CAN-side faults through the mock rig's one schedule API, each observed where the driver
//! layer reports it: the CiA 402 master's events, drive status and bus status.

use rigd::drivers::cia402::{ErrorFamily, MasterEvent, PowerState};
use rigd::hw::{BusState, CanIoError};
use rigd::mock::{CanNode, DriveInjection, MockFault, MockRigError};

use super::util::*;

#[test]
fn fault_drive_emcy_is_reported_as_a_decoded_emergency_and_a_fault_state() {
    let mut b = Bench::enabled();
    let at = b.now().add_nanos(20_000_000);
    b.rig
        .schedule(
            at,
            MockFault::DriveFault {
                leg: 2,
                code: 0x3220,
            },
        )
        .unwrap();
    b.run_until(40, |b| {
        b.master.leg_feedback(2).state == Some(PowerState::Fault)
    });
    let (t, emcy) = b
        .events
        .iter()
        .find_map(|(t, e)| match e {
            MasterEvent::Emergency {
                leg: 2,
                node: 3,
                emergency,
            } => Some((*t, *emergency)),
            _ => None,
        })
        .expect("EMCY reported");
    // Applied at the first step at or after `at`; the master reads it at the next poll.
    assert!(
        t >= at && t.nanos_since(at) <= 2 * b.period_ns,
        "{t} vs {at}"
    );
    assert_eq!(emcy.code, 0x3220);
    assert_eq!(emcy.family(), ErrorFamily::Voltage);
    assert!(b.has_event(|e| matches!(
        e,
        MasterEvent::LeftOperationEnabled {
            leg: 2,
            to: PowerState::FaultReactionActive | PowerState::Fault
        }
    )));
    assert_eq!(b.rig.faults_applied(), 1);
    assert!(b.rig.pending_faults().is_empty());
    // The others are untouched.
    assert_eq!(b.rig.drive(0).power_state(), PowerState::OperationEnabled);
}

#[test]
fn fault_drive_silent_is_reported_as_heartbeat_lost_and_missing_feedback() {
    let mut b = Bench::enabled();
    b.run(17);
    let at = b.now();
    b.rig.inject(MockFault::DriveSilent { leg: 4 }).unwrap();
    b.run_until(60, |b| {
        b.has_event(|e| *e == MasterEvent::HeartbeatLost { leg: 4 })
    });
    let lost = b
        .event_time(|e| *e == MasterEvent::HeartbeatLost { leg: 4 })
        .unwrap();
    // 3 × the 20 ms producer time after the last heartbeat (at most 20 ms before).
    let ms = lost.nanos_since(at) as f64 / 1e6;
    assert!((40.0..=64.0).contains(&ms), "{ms} ms");
    assert!(b.master.drive(4).heartbeat_lost);
    // No TPDO1 either: the feedback ages and misses are counted for that leg only.
    assert!(b.master.feedback_age_cycles(4) > 15);
    assert!(b.master.drive(4).missed_feedback > 15);
    assert_eq!(b.master.drive(3).missed_feedback, 0);
    b.rig.inject(MockFault::DriveResume { leg: 4 }).unwrap();
    b.run_until(30, |b| {
        b.has_event(|e| *e == MasterEvent::HeartbeatRestored { leg: 4 })
    });
}

#[test]
fn fault_can_bus_off_is_reported_as_bus_state_and_failed_sends() {
    let mut b = Bench::enabled();
    let at = b.now().add_nanos(10_000_000);
    b.rig
        .schedule(
            at,
            MockFault::CanBusOff {
                node: CanNode::Master,
            },
        )
        .unwrap();
    b.rig
        .schedule(
            at.add_nanos(100_000_000),
            MockFault::CanBusRecover {
                node: CanNode::Master,
            },
        )
        .unwrap();
    b.run(20);
    assert!(b.has_event(|e| matches!(
        e,
        MasterEvent::BusStateChanged {
            to: BusState::BusOff,
            ..
        }
    )));
    assert!(b.has_event(|e| matches!(
        e,
        MasterEvent::TxFailed {
            error: CanIoError::BusOff,
            ..
        }
    )));
    assert_eq!(b.master.bus_status().bus_off_count, 1);
    // Cut off from the master, the drives lose its heartbeat and RPDOs and quick-stop on
    // their own (0x6007 = 3).
    b.run(60);
    for leg in 0..6 {
        assert_ne!(
            b.rig.drive(leg).power_state(),
            PowerState::OperationEnabled,
            "leg {}",
            leg + 1
        );
    }
    // After the recovery the master hears about it, and about the drives having left
    // Operation enabled.
    assert!(b.has_event(|e| matches!(
        e,
        MasterEvent::BusStateChanged {
            from: BusState::BusOff,
            to: BusState::ErrorActive,
            ..
        }
    )));
    assert!(b.has_event(|e| *e == MasterEvent::TxRecovered));
    assert!(b.has_event(|e| matches!(e, MasterEvent::LeftOperationEnabled { .. })));
}

#[test]
fn a_drive_controller_bus_off_silences_that_drive() {
    let mut b = Bench::enabled();
    b.rig
        .inject(MockFault::CanBusOff {
            node: CanNode::Drive(1),
        })
        .unwrap();
    b.run_until(60, |b| {
        b.has_event(|e| *e == MasterEvent::HeartbeatLost { leg: 1 })
    });
    assert_eq!(b.master.bus_status().state, BusState::ErrorActive);
}

#[test]
fn other_drive_injections_pass_through_and_bad_legs_are_refused() {
    let mut b = Bench::enabled();
    b.rig
        .inject(MockFault::Drive {
            leg: 0,
            injection: DriveInjection::PowerCycle,
        })
        .unwrap();
    b.run_until(30, |b| {
        b.has_event(|e| *e == MasterEvent::DriveRebooted { leg: 0 })
    });
    assert!(matches!(
        b.rig.inject(MockFault::DriveSilent { leg: 6 }),
        Err(MockRigError::NoSuchLeg { leg: 6 })
    ));
    assert!(
        b.rig
            .schedule(
                b.now(),
                MockFault::CanBusOff {
                    node: CanNode::Drive(9)
                }
            )
            .is_err()
    );
    assert!(b.rig.pending_faults().is_empty());
}
