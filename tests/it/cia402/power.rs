//! Power commands after start-up, with the exact controlwords of table 7.2, and motion in
//! CSP: targets in metres reach the drives as counts with each leg's scaling.

use rigd::drivers::cia402::{MasterEvent, PowerMode, PowerState, TargetUse};
use rigd::mock::DriveInjection;

use super::util::*;

#[test]
fn quick_stop_shutdown_disable_voltage_use_the_table_values() {
    let mut rig = Rig::started_and_enabled();
    // Moving at 0.1 m/s when the quick stop comes, so the ramp takes a few cycles.
    for k in 1..=100 {
        let l = NEUTRAL_M + 0.0002 * k as f64;
        rig.tick(Some(&[l; 6]));
    }
    rig.take_log();
    rig.master.quick_stop();
    rig.run_until(100, |r| {
        r.drives
            .drives()
            .iter()
            .all(|d| d.power_state() == PowerState::SwitchOnDisabled)
    });
    let log = rig.take_log();
    assert_eq!(controlwords(&log, 1), [0x0002]);
    // Through Quick stop active (transition 11), then option 2 ends in Switch on disabled.
    assert!(rig.has_event(|e| *e
        == MasterEvent::PowerStateChanged {
            leg: 0,
            from: Some(PowerState::OperationEnabled),
            to: PowerState::QuickStopActive
        }));
    // Commanded, so not reported as a drop-out.
    assert!(!rig.has_event(|e| matches!(e, MasterEvent::LeftOperationEnabled { .. })));

    // Enable again, then Shutdown: Operation enabled → Ready to switch on (transition 8).
    rig.enable();
    rig.take_log();
    rig.master.shutdown();
    rig.run_until(10, |r| {
        r.drives
            .drives()
            .iter()
            .all(|d| d.power_state() == PowerState::ReadyToSwitchOn)
    });
    assert_eq!(controlwords(&rig.take_log(), 2), [0x0006]);
    rig.master.disable_voltage();
    rig.run_until(10, |r| {
        r.drives
            .drives()
            .iter()
            .all(|d| d.power_state() == PowerState::SwitchOnDisabled)
    });
    assert_eq!(controlwords(&rig.take_log(), 3), [0x0000]);
    // Holding 0x000F from Switch on disabled does not re-enable a drive.
    assert_eq!(rig.drives.violations().count(), 0);
}

#[test]
fn a_drive_that_drops_out_is_not_re_enabled_behind_the_supervisors_back() {
    let mut rig = Rig::started_and_enabled();
    rig.inject(3, DriveInjection::Fault { code: 0x2310 });
    rig.run_until(20, |r| r.drives.drive(3).power_state() == PowerState::Fault);
    assert!(rig.has_event(|e| matches!(e, MasterEvent::LeftOperationEnabled { leg: 3, .. })));
    rig.master.fault_reset(rig.now());
    rig.run_until(20, |r| {
        r.drives.drive(3).power_state() == PowerState::SwitchOnDisabled
    });
    for _ in 0..50 {
        rig.tick(None);
    }
    // Still enabled mode for the others, 0x000F is sent, but leg 4 stays off.
    assert_eq!(rig.master.mode(), PowerMode::Enabled);
    assert_eq!(
        rig.drives.drive(3).power_state(),
        PowerState::SwitchOnDisabled
    );
    assert_eq!(
        rig.drives.drive(0).power_state(),
        PowerState::OperationEnabled
    );
    // A new enable brings it back.
    rig.enable();
    assert_eq!(
        rig.drives.drive(3).power_state(),
        PowerState::OperationEnabled
    );
    assert_eq!(rig.drives.violations().count(), 0);
}

#[test]
fn targets_are_held_until_enabled_then_followed() {
    let mut rig = Rig::new();
    rig.start();
    let lengths = [1.72, 1.68, 1.71, 1.69, 1.73, 1.67];
    assert_eq!(rig.master.write_targets(&lengths), Ok(TargetUse::Held));
    rig.enable();
    assert_eq!(rig.master.write_targets(&lengths), Ok(TargetUse::Applied));
    rig.move_to(&lengths, 0.5, 250);
    for (leg, l) in lengths.iter().enumerate() {
        let fb = rig.master.leg_feedback(leg);
        assert!(
            (fb.position_m - l).abs() < 2e-6,
            "leg {}: {}",
            leg + 1,
            fb.position_m
        );
        assert!(!fb.following_error);
        assert!(fb.follows_command);
        // Feedback answers the latest SYNC.
        assert_eq!(rig.master.feedback_age_cycles(leg), 1);
    }
    // 1.72 m is 0.32 m above the 1.40 m minimum.
    assert_eq!(rig.drives.drive(0).target_counts(), 8_388_608);
    // A length without an INTEGER32 count is refused with the leg named; nothing changes.
    let mut bad = lengths;
    bad[4] = 200.0;
    let err = rig.master.write_targets(&bad).unwrap_err();
    assert_eq!(err.leg, 4);
    assert!(
        err.to_string().starts_with("target of leg 5 refused"),
        "{err}"
    );
    bad[4] = f64::NAN;
    assert!(rig.master.write_targets(&bad).is_err());
}

#[test]
fn scaling_round_trip_with_negative_direction_and_offsets() {
    let text = MOCK
        .replacen(
            "node_id = 2\ncounts_per_m = 26214400.0\noffset_counts = 0\ndirection = 1",
            "node_id = 2\ncounts_per_m = 26214400.0\noffset_counts = 20000000\ndirection = -1",
            1,
        )
        .replacen(
            "node_id = 5\ncounts_per_m = 26214400.0\noffset_counts = 0\ndirection = 1",
            "node_id = 5\ncounts_per_m = 1000000.0\noffset_counts = -300000\ndirection = 1",
            1,
        );
    let mut b = RigBuilder::new();
    b.cfg = rig_config(&text);
    assert_eq!(b.cfg.legs[1].direction, -1);
    let mut rig = b.build();
    rig.start();
    // The drive's count for 1.70 m: 20 000 000 − 26 214 400 · 0.30.
    assert_eq!(
        rig.drives.drive(1).position_counts(),
        20_000_000 - 7_864_320
    );
    assert_eq!(rig.drives.drive(4).position_counts(), -300_000 + 300_000);
    for leg in 0..6 {
        assert!((rig.master.leg_feedback(leg).position_m - NEUTRAL_M).abs() < 1e-6);
    }
    rig.enable();
    let lengths = [1.70, 1.80, 1.70, 1.70, 1.60, 1.70];
    rig.move_to(&lengths, 1.0, 250);
    assert_eq!(rig.drives.drive(1).target_counts(), 20_000_000 - 10_485_760);
    assert_eq!(rig.drives.drive(4).target_counts(), -300_000 + 200_000);
    for (leg, l) in lengths.iter().enumerate() {
        let p = rig.master.leg_feedback(leg).position_m;
        assert!((p - l).abs() < 2e-6, "leg {}: {p}", leg + 1);
    }
    // Software limits 0x607D are ordered for the reversed leg too.
    let d = rig.drives.drive(1);
    let lo = d.read_object(0x607D, 1).unwrap() as i32;
    let hi = d.read_object(0x607D, 2).unwrap() as i32;
    assert_eq!((lo, hi), (20_000_000 - 15_728_640, 20_000_000));
    assert_eq!(rig.drives.violations().count(), 0);
}

#[test]
fn a_sine_is_tracked_with_one_cycle_of_transport_delay() {
    let mut rig = Rig::started_and_enabled();
    let amplitude_m = 0.05;
    let f_hz = 0.5;
    let mut worst: f64 = 0.0;
    for k in 0..2000 {
        let t = k as f64 * 0.002;
        let l = NEUTRAL_M + amplitude_m * (2.0 * std::f64::consts::PI * f_hz * t).sin();
        rig.tick(Some(&[l; 6]));
        if k > 500 {
            let lag = (rig.master.last_target_m(0) - rig.master.leg_feedback(0).position_m).abs();
            worst = worst.max(lag);
        }
    }
    // Peak speed 0.157 m/s; a 15 Hz, ζ 0.9 loop plus 1–2 cycles lags a few mm at most,
    // inside the 5 mm following-error window.
    assert!(worst < 0.005, "{worst}");
    assert!(!rig.has_event(|e| matches!(e, MasterEvent::FollowingError { .. })));
    assert_eq!(rig.drives.violations().count(), 0);
}
