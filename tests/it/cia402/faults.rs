//! Every failure of notes section 10 triggered through the mock: drive fault with EMCY,
//! following error, heartbeat loss, RPDO timeout, master death, bus-off, protocol errors.

use rigd::drivers::cia402::{ErrorFamily, ErrorRegister, MasterEvent, PowerState};
use rigd::hw::{BusState, CanIoError, CanTransport, RigTime};
use rigd::mock::{DriveInjection, Injection, Violation};

use super::util::*;

#[test]
fn a_drive_fault_is_surfaced_as_decoded_emcy_and_cleared_by_the_reset_edge() {
    let mut rig = Rig::started_and_enabled();
    rig.take_log();
    let at = rig.now().add_nanos(10_000_000);
    rig.drives.schedule(
        at,
        Injection::Drive {
            leg: 3,
            fault: DriveInjection::Fault { code: 0x3220 },
        },
    );
    rig.run_until(50, |r| {
        r.master.leg_feedback(3).state == Some(PowerState::Fault)
    });
    let emcy = rig
        .events
        .iter()
        .find_map(|(_, e)| match e {
            MasterEvent::Emergency {
                leg: 3,
                node: 4,
                emergency,
            } => Some(*emergency),
            _ => None,
        })
        .expect("EMCY surfaced");
    assert_eq!(emcy.code, 0x3220);
    assert_eq!(emcy.family(), ErrorFamily::Voltage);
    assert!(
        emcy.register
            .contains(ErrorRegister::GENERIC | ErrorRegister::VOLTAGE)
    );
    assert_eq!(emcy.meaning(), "DC-link under-voltage");
    assert_eq!(rig.master.drive(3).last_emergency, Some(emcy));
    assert!(with_id(&rig.take_log(), 0x084).contains(&frame("084 [8] 20 32 05 00 00 00 00 00")));
    // Fault reaction active, then Fault (transitions 13, 14), and the supervisor is told.
    assert!(rig.has_event(|e| *e
        == MasterEvent::PowerStateChanged {
            leg: 3,
            from: Some(PowerState::OperationEnabled),
            to: PowerState::FaultReactionActive
        }));
    assert!(rig.has_event(|e| e.is_fault() && e.leg() == Some(3)));

    rig.master.fault_reset(rig.now());
    rig.run_until(10, |r| {
        r.drives.drive(3).power_state() == PowerState::SwitchOnDisabled
    });
    rig.tick(None);
    rig.tick(None);
    let log = rig.take_log();
    let cws = controlwords(&log, 4);
    // Bit 7 was low (0x000F), so the edge comes at once: 0x0080, then back to 0x000F.
    assert_eq!(cws, [0x0080, 0x000F], "{cws:04X?}");
    // The drive announces the reset with EMCY 0x0000.
    assert!(with_id(&log, 0x084).contains(&frame("084 [8] 00 00 00 00 00 00 00 00")));
    assert_eq!(rig.drives.drive(3).error_code(), 0);
}

#[test]
fn a_fault_reset_waits_for_fault_and_a_persistent_fault_times_out() {
    let mut b = RigBuilder::new();
    b.edit_drive = Box::new(|leg, d| {
        if leg == 0 {
            d.fault_reaction_ns = 50_000_000;
        }
    });
    let mut rig = b.build();
    rig.start();
    rig.enable();
    rig.inject(0, DriveInjection::Fault { code: 0x7300 });
    rig.run_until(5, |r| {
        r.master.leg_feedback(0).state == Some(PowerState::FaultReactionActive)
    });
    rig.take_log();
    // Reset asked during the fault reaction: an edge now would be lost, so 0x0000 until
    // Fault, then 0x0080.
    rig.master.fault_reset(rig.now());
    rig.run_until(50, |r| {
        r.drives.drive(0).power_state() == PowerState::SwitchOnDisabled
    });
    rig.tick(None);
    rig.tick(None);
    assert_eq!(controlwords(&rig.take_log(), 1), [0x0000, 0x0080, 0x000F]);

    rig.inject(1, DriveInjection::PersistentFault { code: 0x4310 });
    rig.run_until(10, |r| {
        r.master.leg_feedback(1).state == Some(PowerState::Fault)
    });
    let t0 = rig.now();
    rig.master.fault_reset(t0);
    rig.run_until(600, |r| {
        r.has_event(|e| matches!(e, MasterEvent::FaultResetFailed { leg: 1, .. }))
    });
    let failed = rig
        .event_time(|e| matches!(e, MasterEvent::FaultResetFailed { leg: 1, .. }))
        .unwrap();
    assert!((1_000_000_000..=1_006_000_000).contains(&failed.nanos_since(t0)));
    assert_eq!(rig.drives.drive(1).power_state(), PowerState::Fault);
    rig.inject(1, DriveInjection::ClearFault);
    rig.master.fault_reset(rig.now());
    rig.run_until(10, |r| {
        r.drives.drive(1).power_state() == PowerState::SwitchOnDisabled
    });
}

#[test]
fn a_following_error_sets_bit_13_then_faults_with_0x8611() {
    let mut rig = Rig::started_and_enabled();
    // 0.1 m encoder jump: far outside the 5 mm window, and the 0.75 m/s drive cannot close
    // it within the 20 ms time-out.
    rig.inject(2, DriveInjection::EncoderJump { counts: 2_621_440 });
    let t0 = rig.now();
    rig.run_until(200, |r| {
        r.master.leg_feedback(2).state == Some(PowerState::Fault)
    });
    let bit13 = rig
        .event_time(|e| {
            *e == MasterEvent::FollowingError {
                leg: 2,
                active: true,
            }
        })
        .expect("bit 13 reported");
    let fault = rig
        .event_time(|e| matches!(e, MasterEvent::Emergency { leg: 2, emergency, .. } if emergency.code == 0x8611))
        .expect("EMCY 0x8611");
    assert!(bit13.nanos_since(t0) <= 4_000_000);
    let delay = fault.nanos_since(bit13);
    assert!((20_000_000..=26_000_000).contains(&delay), "{delay} ns");
}

#[test]
fn drive_heartbeat_loss_is_detected_within_its_timeout() {
    let mut rig = Rig::started_and_enabled();
    for _ in 0..37 {
        rig.tick(None);
    }
    let silent_at = rig.now();
    rig.inject(4, DriveInjection::Silent);
    rig.run_until(100, |r| {
        r.has_event(|e| *e == MasterEvent::HeartbeatLost { leg: 4 })
    });
    let lost = rig
        .event_time(|e| *e == MasterEvent::HeartbeatLost { leg: 4 })
        .unwrap();
    let after_ms = lost.nanos_since(silent_at) as f64 / 1e6;
    // Timeout 3 × 20 ms after the last heartbeat, which came at most 20 ms before silence.
    assert!((40.0..=62.0).contains(&after_ms), "{after_ms} ms");
    assert!(rig.master.drive(4).heartbeat_lost);
    assert!(rig.master.feedback_age_cycles(4) > 20);
    assert!(rig.master.drive(4).missed_feedback > 20);
    assert_eq!(rig.master.drive(3).missed_feedback, 0);
    // Only leg 5 is lost.
    assert!(!rig.has_event(|e| matches!(e, MasterEvent::HeartbeatLost { leg } if *leg != 4)));
    rig.inject(4, DriveInjection::Resume);
    rig.run_until(20, |r| {
        r.has_event(|e| *e == MasterEvent::HeartbeatRestored { leg: 4 })
    });
}

#[test]
fn lost_rpdos_trip_the_drive_timeout_emcy_0x8250_and_its_quick_stop() {
    let mut rig = Rig::started_and_enabled();
    rig.bus.drop_frames(Some(0x201), None, 1000);
    rig.run_until(30, |r| {
        r.has_event(|e| matches!(e, MasterEvent::Emergency { leg: 0, emergency, .. } if emergency.code == 0x8250))
    });
    rig.run_until(100, |r| {
        r.drives.drive(0).power_state() == PowerState::SwitchOnDisabled
    });
    rig.tick(None);
    rig.tick(None);
    // At standstill the quick-stop ramp ends at once: Quick stop active may not be sampled.
    assert!(rig.has_event(|e| matches!(
        e,
        MasterEvent::LeftOperationEnabled {
            leg: 0,
            to: PowerState::QuickStopActive | PowerState::SwitchOnDisabled
        }
    )));
    // The others carry on.
    assert_eq!(
        rig.drives.drive(1).power_state(),
        PowerState::OperationEnabled
    );
}

#[test]
fn when_the_master_dies_every_drive_quick_stops() {
    let mut rig = Rig::started_and_enabled();
    rig.move_to(&[NEUTRAL_M + 0.02; 6], 0.4, 50);
    // No more poll/send: only the drives keep running.
    for _ in 0..100 {
        let now = rig.now();
        rig.drives.step(now);
        rig.clock.advance_nanos(rig.period_ns);
    }
    let log = rig.take_log();
    for (leg, d) in rig.drives.drives().iter().enumerate() {
        assert_eq!(
            d.power_state(),
            PowerState::SwitchOnDisabled,
            "leg {}",
            leg + 1
        );
        let emcy = with_id(&log, 0x081 + leg as u16);
        let codes: Vec<u16> = emcy
            .iter()
            .map(|f| u16::from_le_bytes([f.data()[0], f.data()[1]]))
            .collect();
        // RPDO timeout (20 ms) first, then the master heartbeat (30 ms).
        assert_eq!(codes, [0x8250, 0x8130], "leg {}", leg + 1);
        assert!((d.position_counts() - 8_388_608).abs() < 100);
    }
}

#[test]
fn bus_off_and_error_passive_are_reported_never_swallowed() {
    let mut rig = Rig::started_and_enabled();
    let master_ep = rig.master.transport().id();
    rig.bus.set_error_counters(master_ep, 130, 0);
    rig.tick(None);
    rig.tick(None);
    assert!(rig.has_event(|e| matches!(e,
        MasterEvent::BusStateChanged { from: BusState::ErrorActive, to: BusState::ErrorPassive, status }
            if status.tx_error_count == 130)));
    rig.drives.schedule(
        rig.now(),
        Injection::BusOff {
            endpoint: master_ep,
        },
    );
    for _ in 0..5 {
        rig.tick(None);
    }
    assert!(rig.has_event(|e| matches!(
        e,
        MasterEvent::BusStateChanged {
            to: BusState::BusOff,
            ..
        }
    )));
    let tx_failed: Vec<_> = rig
        .events
        .iter()
        .filter(|(_, e)| matches!(e, MasterEvent::TxFailed { .. }))
        .collect();
    // Reported once, with every frame of that cycle: 6 RPDOs + SYNC (+ heartbeat if due).
    assert_eq!(tx_failed.len(), 1);
    let MasterEvent::TxFailed { error, frames } = tx_failed[0].1 else {
        unreachable!()
    };
    assert_eq!(error, CanIoError::BusOff);
    assert!(frames == 7 || frames == 8, "{frames}");
    assert!(tx_failed[0].1.is_fault());
    assert_eq!(rig.master.bus_status().bus_off_count, 1);
    // Recovery is reported too.
    rig.bus.recover(master_ep);
    rig.tick(None);
    rig.tick(None);
    assert!(rig.has_event(|e| matches!(
        e,
        MasterEvent::BusStateChanged {
            from: BusState::BusOff,
            to: BusState::ErrorActive,
            ..
        }
    )));
    assert!(rig.has_event(|e| *e == MasterEvent::TxRecovered));
    assert!(rig.master.counters().send_failures >= 7);
}

#[test]
fn protocol_errors_statusword_matching_no_state_and_a_rebooted_drive() {
    let mut rig = Rig::started_and_enabled();
    let mut rogue = rig.bus.endpoint("rogue");
    // Statusword 0x0003 matches no row of table 7.4.
    rogue.try_send(&frame("181 [6] 03 00 00 00 00 00")).unwrap();
    rig.tick(None);
    assert!(rig.has_event(|e| *e
        == MasterEvent::StatuswordInvalid {
            leg: 0,
            statusword: 0x0003
        }));
    // The next genuine TPDO restores the state.
    rig.tick(None);
    assert_eq!(
        rig.master.leg_feedback(0).state,
        Some(PowerState::OperationEnabled)
    );

    rig.inject(5, DriveInjection::PowerCycle);
    rig.run_until(20, |r| {
        r.has_event(|e| *e == MasterEvent::DriveRebooted { leg: 5 })
    });
    assert!(MasterEvent::DriveRebooted { leg: 5 }.is_fault());
}

#[test]
fn the_strict_fake_records_a_target_before_operation_enabled() {
    let mut rig = Rig::new();
    rig.start();
    let mut rogue = rig.bus.endpoint("rogue");
    // Controlword 0x0000 with a target 1 mm away from the drive's position.
    let target: i32 = 7_864_320 + 26_214;
    let b = target.to_le_bytes();
    rogue
        .try_send(&rigd::hw::CanFrame::new(0x202, &[0, 0, b[0], b[1], b[2], b[3]]).unwrap())
        .unwrap();
    rogue.try_send(&frame("080 [0]")).unwrap();
    rig.drives.step(rig.now());
    let v: Vec<_> = rig.drives.violations().collect();
    assert_eq!(v.len(), 1, "{v:?}");
    assert!(matches!(
        v[0],
        (1, Violation::TargetBeforeEnabled { state: PowerState::SwitchOnDisabled, target: t, position: 7_864_320, .. })
            if *t == target
    ));
    let _ = RigTime::ZERO;
}

#[test]
fn sync_is_sent_every_tick_and_the_master_heartbeat_every_10_ms() {
    let mut rig = Rig::started_and_enabled();
    rig.take_log();
    let syncs_before = rig.master.counters().syncs_sent;
    for _ in 0..500 {
        rig.tick(None);
    }
    let log = rig.take_log();
    assert_eq!(with_id(&log, 0x080), vec![frame("080 [0]"); 500]);
    assert_eq!(rig.master.counters().syncs_sent - syncs_before, 500);
    // 1 s of master heartbeat at 10 ms, state operational.
    let hb = with_id(&log, 0x77F);
    assert!((99..=101).contains(&hb.len()), "{}", hb.len());
    assert!(hb.iter().all(|f| f.data() == [0x05]));
    // Each SYNC is preceded by the six RPDOs of its cycle (same sender, FIFO).
    let first_sync = log.iter().position(|l| l.frame.id() == 0x080).unwrap();
    let rpdos_before = log[..first_sync]
        .iter()
        .filter(|l| (0x201..=0x206).contains(&l.frame.id()))
        .count();
    assert_eq!(rpdos_before, 6);
    // Every drive answered every SYNC with one TPDO1, and none was missed.
    for node in 1..=6 {
        assert_eq!(with_id(&log, 0x180 + node).len(), 500);
        assert_eq!(rig.master.drive(usize::from(node - 1)).missed_feedback, 0);
    }
}
