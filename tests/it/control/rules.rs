//! One test (at least) per supervisor rule, each named after its id, every rule triggered
//! through the mock: bad trajectories that bypassed pre-flight, drive faults, a silent drive,
//! bus-off, sensor faults from the feeder, clock jumps. `every_rule_has_a_test` keeps the
//! table and the tests in step.

// Test helpers: a failed step should stop the test right there.
#![allow(clippy::unwrap_used)]

use rigd::control::{ControlState, PreparedRun, RULES, Reaction, RunKind, run::quintic_fade};
use rigd::kinematics::Pose;
use rigd::mock::DriveInjection;

use super::util::{Bench, BenchBuilder};

/// Steps until a rule trips; returns its id and reaction.
fn until_trip(b: &mut Bench, max: usize) -> (&'static str, Reaction) {
    b.until(max, |b| b.cl.fault().is_some());
    let f = b.cl.fault().unwrap();
    (f.id(), f.reaction)
}

/// A bench in Running on a gentle sine.
fn running() -> Bench {
    let mut b = Bench::parked();
    let run = b.sine_run(20.0, 0.3, 0.02, 0.01);
    b.run_to_running(run);
    b.step(200);
    b
}

/// Runs a trajectory that bypassed pre-flight: neutral, then `tail` after a smooth start.
fn bad_run(b: &mut Bench, tail: impl Fn(usize, f64) -> Pose) {
    let dt = b.cfg.control_period_s();
    let poses: Vec<Pose> = (0..10_000).map(|k| tail(k, k as f64 * dt)).collect();
    let run = PreparedRun::bypass_preflight(b.cl.run_rig(), RunKind::Signal, poses);
    b.start(run);
    b.until_state(6000, ControlState::Running);
}

/// After a controlled park the platform is at park and the fault latched.
fn parks_then_latches(b: &mut Bench) {
    assert_eq!(b.state(), ControlState::Parking);
    b.until_state(8000, ControlState::Fault);
    let park = b.park_lengths();
    let d = b.drive_lengths();
    assert!((0..6).all(|i| (d[i] - park[i]).abs() < 0.002), "{d:?}");
}

/// A trip while moving towards the violated limit: the braking path of a park from the last
/// good (moving) setpoint would cross the limit too, so the reaction escalates to a quick
/// stop. Either way the platform ends stopped with the fault latched.
fn parks_or_escalates_to_quick_stop(b: &mut Bench) {
    b.until_state(8000, ControlState::Fault);
    let f = b.cl.fault().unwrap();
    assert!(
        f.reaction == Reaction::ControlledPark
            || (f.reaction == Reaction::QuickStop && f.id() == "SAF-001"),
        "{f:?}"
    );
    b.until(3000, |b| {
        b.reports.last().unwrap().phase == rigd::control::Phase::Idle
    });
}

#[test]
fn saf_001_setpoint_outside_the_workspace_parks() {
    let mut b = Bench::parked();
    // Heave 0.30 m with roll 14°: inside the pose soft limits, but legs beyond 2.0 m.
    bad_run(&mut b, |_, t| {
        let w = quintic_fade(t / 8.0);
        Pose {
            heave_m: 0.30 * w,
            roll_rad: 14f64.to_radians() * w,
            ..Pose::NEUTRAL
        }
    });
    let (id, reaction) = until_trip(&mut b, 5000);
    assert_eq!((id, reaction), ("SAF-001", Reaction::ControlledPark));
    parks_or_escalates_to_quick_stop(&mut b);
}

#[test]
fn saf_002_setpoint_leg_velocity_parks() {
    let mut b = Bench::parked();
    // A 10 mm heave step: 5 m/s of leg speed for one cycle.
    bad_run(&mut b, |k, _| Pose {
        heave_m: if k >= 100 { 0.010 } else { 0.0 },
        ..Pose::NEUTRAL
    });
    let (id, reaction) = until_trip(&mut b, 500);
    assert_eq!((id, reaction), ("SAF-002", Reaction::ControlledPark));
    let f = b.cl.fault().unwrap();
    assert!(f.value > f.limit && f.limit == b.cfg.actuators.max_velocity_m_per_s);
    parks_then_latches(&mut b);
}

#[test]
fn saf_003_setpoint_leg_acceleration_parks() {
    let mut b = Bench::parked();
    // From rest to 0.3 m/s of heave in one cycle: speed allowed, acceleration 120 m/s².
    bad_run(&mut b, |k, _| Pose {
        heave_m: 0.3 * 0.002 * k.saturating_sub(100) as f64,
        ..Pose::NEUTRAL
    });
    let (id, reaction) = until_trip(&mut b, 500);
    assert_eq!((id, reaction), ("SAF-003", Reaction::ControlledPark));
    parks_then_latches(&mut b);
}

#[test]
fn saf_004_pose_soft_limit_parks() {
    let mut b = Bench::parked();
    // Yaw creeping past its 15° soft limit.
    bad_run(&mut b, |_, t| Pose {
        yaw_rad: 16f64.to_radians() * quintic_fade(t / 10.0),
        ..Pose::NEUTRAL
    });
    let (id, reaction) = until_trip(&mut b, 6000);
    assert_eq!((id, reaction), ("SAF-004", Reaction::ControlledPark));
    let f = b.cl.fault().unwrap();
    assert_eq!(f.limit, 15f64.to_radians());
    parks_or_escalates_to_quick_stop(&mut b);
}

#[test]
fn saf_005_non_finite_setpoint_parks() {
    let mut b = Bench::parked();
    bad_run(&mut b, |k, _| Pose {
        roll_rad: if k == 300 { f64::NAN } else { 0.0 },
        ..Pose::NEUTRAL
    });
    let (id, reaction) = until_trip(&mut b, 1000);
    assert_eq!((id, reaction), ("SAF-005", Reaction::ControlledPark));
    parks_then_latches(&mut b);
}

#[test]
fn saf_006_following_error_from_an_encoder_jump_quick_stops() {
    let mut b = running();
    let now = b.now();
    // 10 mm of encoder jump on leg 4.
    let counts = (0.010 * b.cfg.legs[3].counts_per_m) as i32;
    b.drives
        .drive_mut(3)
        .inject(DriveInjection::EncoderJump { counts }, now);
    let (id, reaction) = until_trip(&mut b, 10);
    assert_eq!((id, reaction), ("SAF-006", Reaction::QuickStop));
    assert_eq!(b.cl.fault().unwrap().leg, Some(3));
    assert_eq!(b.state(), ControlState::Fault);
    assert_eq!(
        b.reports.last().unwrap().phase,
        rigd::control::Phase::QuickStopping
    );
}

#[test]
fn saf_006_following_error_from_a_slow_drive_quick_stops() {
    let mut builder = BenchBuilder::new();
    // Leg 2 a badly tuned drive: its position loop at 1.5 Hz instead of 15 Hz and without
    // velocity feed-forward, so it lags by 2ζ/ω·v (190 ms × leg speed).
    builder.edit_drive = Box::new(|i, d| {
        if i == 1 {
            d.natural_frequency_hz = 1.5;
            d.velocity_feedforward = 0.0;
        }
    });
    let mut b = builder.build();
    b.boot();
    b.start(b.sine_run(20.0, 0.4, 0.03, 0.02));
    let (id, reaction) = until_trip(&mut b, 10_000);
    assert_eq!((id, reaction), ("SAF-006", Reaction::QuickStop));
    assert_eq!(b.cl.fault().unwrap().leg, Some(1));
}

#[test]
fn saf_007_drive_fault_emcy_quick_stops() {
    let mut b = running();
    let now = b.now();
    b.drives
        .drive_mut(0)
        .inject(DriveInjection::Fault { code: 0x3220 }, now);
    let (id, reaction) = until_trip(&mut b, 5);
    assert_eq!((id, reaction), ("SAF-007", Reaction::QuickStop));
    let f = b.cl.fault().unwrap();
    assert_eq!((f.leg, f.value), (Some(0), f64::from(0x3220)));
    // The other drives ramp down in quick stop, then voltage is disabled.
    b.until(3000, |b| {
        b.reports.last().unwrap().phase == rigd::control::Phase::Idle
    });
    assert_eq!(b.state(), ControlState::Fault);
}

#[test]
fn saf_008_silent_drive_quick_stops() {
    let mut b = running();
    let now = b.now();
    b.drives.drive_mut(5).inject(DriveInjection::Silent, now);
    let (id, reaction) = until_trip(&mut b, 10);
    assert_eq!((id, reaction), ("SAF-008", Reaction::QuickStop));
    assert_eq!(b.cl.fault().unwrap().leg, Some(5));
    // Feedback age limit (3 cycles) long before the heartbeat timeout (60 ms).
    assert!(b.reports.iter().rev().take(10).any(|r| r.trip.is_some()));
}

#[test]
fn saf_009_bus_off_disables_at_once() {
    let mut b = running();
    let master = b.cl.io().transport().id();
    b.bus.inject_bus_off(master);
    let (id, reaction) = until_trip(&mut b, 3);
    assert_eq!((id, reaction), ("SAF-009", Reaction::DisableNow));
    assert_eq!(reaction.stop_category(), 0);
    assert_eq!(b.state(), ControlState::Fault);
}

#[test]
fn saf_010_imu_stale_parks() {
    let mut b = running();
    b.feed.imu_on = false;
    let n = b.until(100, |b| b.cl.fault().is_some());
    // 50 ms stale limit at 2 ms per tick (+ the last sample's own age).
    assert!((24..=30).contains(&n), "{n}");
    let f = b.cl.fault().unwrap();
    assert_eq!((f.id(), f.reaction), ("SAF-010", Reaction::ControlledPark));
    parks_then_latches(&mut b);
}

#[test]
fn saf_011_imu_attitude_invalid_parks() {
    let mut b = running();
    b.feed.imu_valid = false;
    let (id, reaction) = until_trip(&mut b, 10);
    assert_eq!((id, reaction), ("SAF-011", Reaction::ControlledPark));
    parks_then_latches(&mut b);
}

#[test]
fn saf_012_lvdt_stale_parks() {
    let mut b = running();
    b.feed.lvdt_on = false;
    let (id, reaction) = until_trip(&mut b, 100);
    assert_eq!((id, reaction), ("SAF-012", Reaction::ControlledPark));
    parks_then_latches(&mut b);
}

#[test]
fn saf_013_lvdt_out_of_range_parks() {
    let mut b = running();
    b.feed.disp_offset_m = 0.2;
    let (id, reaction) = until_trip(&mut b, 10);
    assert_eq!((id, reaction), ("SAF-013", Reaction::ControlledPark));
    let f = b.cl.fault().unwrap();
    assert!(f.value > 0.15 && f.limit == 0.15);
    parks_then_latches(&mut b);
}

#[test]
fn saf_014_boom_roll_beyond_the_limit_parks() {
    let mut b = running();
    b.feed.roll_offset_rad = 12f64.to_radians();
    let (id, reaction) = until_trip(&mut b, 10);
    assert_eq!((id, reaction), ("SAF-014", Reaction::ControlledPark));
    assert!((b.cl.fault().unwrap().limit - 10f64.to_radians()).abs() < 1e-12);
    parks_then_latches(&mut b);
}

#[test]
fn saf_015_deadline_overruns_in_a_row_quick_stop() {
    let mut b = running();
    let period = b.cl.period_ns();
    // Two late ticks are tolerated ...
    for _ in 0..2 {
        b.clock.advance_nanos(2 * period);
        b.step(1);
    }
    b.step(1);
    assert_eq!(b.cl.fault(), None);
    // ... three in a row are not.
    for _ in 0..3 {
        b.clock.advance_nanos(period + period / 2);
        b.step(1);
    }
    let f = b.cl.fault().unwrap();
    assert_eq!((f.id(), f.reaction), ("SAF-015", Reaction::QuickStop));
    assert!(b.cl.timing().stats().overruns >= 5);
}

#[test]
fn saf_016_estop_from_parked_latches() {
    let mut b = Bench::parked();
    b.send(rigd::control::Command::EStop);
    b.step(1);
    assert_eq!(b.state(), ControlState::EStopped);
    assert_eq!(b.cl.fault().unwrap().id(), "SAF-016");
    assert_eq!(b.cl.fault().unwrap().reaction, Reaction::DisableNow);
}

#[test]
fn saf_017_measured_pose_lost_quick_stops() {
    // Leg 1's mock drive without end stops, so its encoder can read nonsense.
    let mut builder = BenchBuilder::new();
    builder.edit_drive = Box::new(|i, d| {
        if i == 0 {
            d.min_position_counts = -60_000_000;
        }
    });
    let mut b = builder.build();
    b.boot();
    b.start(b.sine_run(4.0, 0.4, 0.01, 0.0));
    b.step(1);
    // While the drives enable (no setpoints yet, so no following error), leg 1's encoder
    // jumps by −1.5 m to a negative length: no pose has these leg lengths.
    let counts = (-1.5 * b.cfg.legs[0].counts_per_m) as i32;
    let now = b.now();
    b.drives
        .drive_mut(0)
        .inject(DriveInjection::EncoderJump { counts }, now);
    let (id, reaction) = until_trip(&mut b, 20);
    assert_eq!((id, reaction), ("SAF-017", Reaction::QuickStop));
    assert!(!b.cl.measured_pose().1);
}

/// Every rule in the table is in SAFETY.md and has a test whose name contains its id.
#[test]
fn every_rule_has_a_test_and_a_row_in_safety_md() {
    let tests = [
        include_str!("rules.rs"),
        include_str!("runs.rs"),
        include_str!("timing.rs"),
    ]
    .concat();
    let doc = include_str!("../../../src/control/SAFETY.md");
    for r in RULES {
        let name = format!("fn {}_", r.id.to_lowercase().replace('-', "_"));
        assert!(
            tests.contains(&name),
            "no test named `{name}…` for {}",
            r.id
        );
        let row = format!("| {} |", r.id);
        assert!(doc.contains(&row), "SAFETY.md has no row for {}", r.id);
        assert!(
            doc.contains(r.reaction.name()),
            "SAFETY.md does not name reaction {}",
            r.reaction.name()
        );
    }
}
