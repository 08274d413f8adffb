//! Whole runs: engage → run → park, hold, release, stop, e-stop, fault latch and reset, and
//! the engage preconditions.

use rigd::config::LEGS;
use rigd::control::{
    CommandOutcome, ControlEvent, ControlState, EngageRefusal, Phase, PreparedRun, ReleaseTarget,
    RunEnd, RunKind, RunRig,
};
use rigd::drivers::cia402::PowerState;
use rigd::kinematics::Pose;
use rigd::physics::{SuspensionParams, roll_release_state};

use super::util::{Bench, BenchBuilder};

fn max_abs_diff(a: &[f64; LEGS], b: &[f64; LEGS]) -> f64 {
    (0..LEGS).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

#[test]
fn a_sine_run_engages_plays_fades_and_parks() {
    let mut b = Bench::parked();
    b.keep_ticks = true;
    let run = b.sine_run(8.0, 0.4, 0.03, 2f64.to_radians());
    let n_poses = run.poses().len();
    b.start(run);
    b.until_state(10, ControlState::Engaging);
    b.until_state(20_000, ControlState::Parked);
    // The state sequence of a clean run.
    let states = b.states();
    assert_eq!(
        states,
        [
            ControlState::Initialising,
            ControlState::Parked,
            ControlState::Engaging,
            ControlState::Running,
            ControlState::Parking,
            ControlState::Parked
        ],
        "{states:?}"
    );
    // Each change says why.
    use rigd::control::Transition as T;
    assert_eq!(
        b.transitions(),
        [
            T::DrivesStarted,
            T::RunStarted,
            T::Engaged,
            T::RunCompleted,
            T::Parked
        ]
    );
    assert_eq!(b.cl.fault(), None);
    // Every phase of the run was passed through, in order.
    let mut phases: Vec<Phase> = b.reports.iter().map(|r| r.phase).collect();
    phases.dedup();
    let order = [
        Phase::Enabling,
        // (Aligning is too short to be seen: the drives start exactly at park.)
        Phase::EngageMove,
        Phase::FadeIn,
        Phase::Steady,
        Phase::FadeOut,
        Phase::FinishMove,
        Phase::Settling,
        Phase::Disabling,
    ];
    let mut at = 0;
    for p in &phases {
        if at < order.len() && *p == order[at] {
            at += 1;
        }
    }
    assert_eq!(at, order.len(), "{phases:?}");
    // Every playout sample went out once, in the Running state.
    let running = b
        .reports
        .iter()
        .filter(|r| r.state == ControlState::Running)
        .count();
    assert_eq!(running, n_poses);
    // The drives followed: following error inside the limit (the mock's 15 Hz position loop
    // has no velocity feed-forward and lags ≈ 19 ms × leg speed), no protocol violation.
    let worst = b
        .ticks
        .iter()
        .filter(|t| t.state == ControlState::Running)
        .flat_map(|t| t.following_error_m)
        .fold(0.0_f64, |m, e| m.max(e.abs()));
    assert!(worst < b.cfg.safety.following_error_limit_m, "{worst}");
    assert!(worst > 0.0);
    assert_eq!(b.drives.violations().count(), 0);
    // Setpoint leg speed never above the actuator limit.
    let mut prev: Option<[f64; LEGS]> = None;
    for t in b.ticks.iter().filter(|t| t.state != ControlState::Parked) {
        if let Some(p) = prev {
            let v = max_abs_diff(&t.leg_setpoint_m, &p) / b.cfg.control_period_s();
            assert!(v <= b.cfg.actuators.max_velocity_m_per_s, "{v}");
        }
        prev = Some(t.leg_setpoint_m);
    }
    // Back at park, drives disabled.
    assert!(max_abs_diff(&b.drive_lengths(), &b.park_lengths()) < 0.002);
    assert!(
        b.drives
            .drives()
            .iter()
            .all(|d| d.power_state() == PowerState::SwitchOnDisabled)
    );
    // The summary: a completed run with model and IMU/LVDT moving together (the truth has
    // the optimum parameters, the model the initial set).
    let s = b.cl.last_summary().unwrap();
    assert_eq!((s.kind, s.end), (RunKind::Signal, RunEnd::Completed));
    assert!((s.played_s - 8.0).abs() < 0.01, "{}", s.played_s);
    assert!(s.roll.samples > 1000 && s.disp.samples > 1000, "{s:?}");
    assert!(s.roll.rms_measured > 0.1f64.to_radians(), "{:?}", s.roll);
    assert!(s.roll.correlation.unwrap() > 0.8, "{:?}", s.roll);
    assert!(s.disp.correlation.unwrap() > 0.8, "{:?}", s.disp);
    assert!(s.roll.rmse < s.roll.rms_measured, "{:?}", s.roll);
    assert!(s.roll.peak_measured >= s.roll.rms_measured);
    assert!(
        b.events
            .iter()
            .any(|e| matches!(e, ControlEvent::RunFinished { summary, .. } if *summary == s))
    );
    // The status slot shows the end state and the summary.
    let st = b.status.latest();
    assert_eq!((st.state, st.last_run), (ControlState::Parked, Some(s)));
}

#[test]
fn a_hold_run_holds_the_pose_then_parks() {
    let mut b = Bench::parked();
    let pose = Pose {
        heave_m: 0.05,
        roll_rad: 2f64.to_radians(),
        ..Pose::NEUTRAL
    };
    let run = PreparedRun::hold(b.cl.run_rig(), pose, 2.0).unwrap();
    b.start(run);
    b.until(8000, |b| {
        b.reports.last().is_some_and(|r| r.phase == Phase::Holding)
    });
    b.step(900);
    assert_eq!(b.reports.last().unwrap().phase, Phase::Holding);
    let (measured, ok) = b.cl.measured_pose();
    assert!(ok);
    assert!((measured.heave_m - 0.05).abs() < 2e-4, "{measured:?}");
    assert!(
        (measured.roll_rad - pose.roll_rad).abs() < 2e-4,
        "{measured:?}"
    );
    b.until_state(8000, ControlState::Parked);
    assert_eq!(b.cl.last_summary().unwrap().kind, RunKind::Hold);
}

#[test]
fn a_release_test_resets_the_model_from_the_measured_boom_and_tracks_the_free_response() {
    // Truth and model share the parameter set here, so the comparison isolates the loop.
    let mut builder = BenchBuilder::new();
    builder.truth_params = SuspensionParams::initial();
    let mut b = builder.build();
    let theta0 = 5.7f64.to_radians();
    let held = roll_release_state(&SuspensionParams::initial(), theta0).unwrap();
    b.truth.hold = Some(held);
    b.boot();
    let target = ReleaseTarget::Roll { roll_rad: theta0 };
    let run = PreparedRun::release(b.cl.run_rig(), target, 1.0, 10.0).unwrap();
    b.start(run);
    b.until_state(10, ControlState::Engaging);
    b.until_state(30_000, ControlState::Parked);
    let releases: Vec<_> = b.reports.iter().filter(|r| r.release.is_some()).collect();
    assert_eq!(releases.len(), 1);
    let (roll, disp) = b
        .events
        .iter()
        .find_map(|e| match e {
            ControlEvent::ReleaseRequested {
                target: t,
                roll_rad,
                disp_m,
                ..
            } => {
                assert_eq!(*t, target);
                Some((*roll_rad, *disp_m))
            }
            _ => None,
        })
        .unwrap();
    // The model starts where the sensors saw the held boom: 5.7° and u0 = +19.761 mm.
    assert!((roll - theta0).abs() < 1e-12, "{roll}");
    assert!((disp - 0.019761).abs() < 5e-6, "{disp}");
    let s = b.cl.last_summary().unwrap();
    assert_eq!(
        (s.kind, s.end),
        (RunKind::Release(target), RunEnd::Completed)
    );
    // The free response: first overshoot −2.378° (initial set) within the 10 s window.
    assert!(s.roll.peak_measured > 5.6f64.to_radians());
    assert!(s.roll.samples > 1500, "{:?}", s.roll);
    // Paper: RMSE 0.0146° on the real rig; model against its own truth is far below.
    assert!(s.roll.rmse < 0.005f64.to_radians(), "{:?}", s.roll);
    assert!(s.disp.rmse < 0.1e-3, "{:?}", s.disp);
    assert!(s.roll.correlation.unwrap() > 0.999);
}

#[test]
fn saf_016_estop_mid_run_disables_the_drives_within_one_tick_and_latches() {
    let mut b = Bench::parked();
    let run = b.sine_run(6.0, 0.4, 0.03, 0.02);
    b.run_to_running(run);
    b.step(300);
    b.send(rigd::control::Command::EStop);
    b.step(1);
    // The tick that took the command sent disable voltage; the drives applied it.
    let r = *b.reports.last().unwrap();
    assert_eq!(r.state, ControlState::EStopped);
    assert!(!r.setpoints_applied);
    assert!(
        b.drives
            .drives()
            .iter()
            .all(|d| d.power_state() == PowerState::SwitchOnDisabled)
    );
    let f = b.cl.fault().unwrap();
    assert_eq!((f.id(), f.reaction.stop_category()), ("SAF-016", 0));
    assert_eq!(b.cl.last_summary().unwrap().end, RunEnd::Aborted);
    assert_eq!(
        b.transitions().last(),
        Some(&rigd::control::Transition::EStop)
    );
    // Latched: a new run is refused, stop is refused.
    let id = b.start(b.sine_run(2.0, 0.4, 0.01, 0.0));
    b.step(5);
    assert_eq!(
        b.outcome_of(id),
        Some(CommandOutcome::EngageRefused(EngageRefusal::NotParked))
    );
    assert_eq!(b.state(), ControlState::EStopped);
    // Reset re-arms to Parked and nothing moves.
    let id = b.send(rigd::control::Command::ResetFault);
    b.until_state(500, ControlState::Parked);
    assert_eq!(b.outcome_of(id), Some(CommandOutcome::Accepted));
    let before = b.drive_lengths();
    b.step(500);
    assert!(
        b.reports
            .iter()
            .rev()
            .take(500)
            .all(|r| !r.setpoints_applied)
    );
    assert!(max_abs_diff(&before, &b.drive_lengths()) < 1e-6);
    assert_eq!(b.cl.fault(), None);
}

#[test]
fn stop_mid_run_parks_under_control_without_a_fault() {
    let mut b = Bench::parked();
    b.keep_ticks = true;
    let run = b.sine_run(10.0, 0.4, 0.03, 0.02);
    b.run_to_running(run);
    b.step(1500);
    let id = b.send(rigd::control::Command::Stop);
    b.step(1);
    assert_eq!(b.outcome_of(id), Some(CommandOutcome::Accepted));
    assert_eq!(b.reports.last().unwrap().phase, Phase::ParkMove);
    b.until_state(10_000, ControlState::Parked);
    assert_eq!(b.cl.fault(), None);
    assert_eq!(b.cl.last_summary().unwrap().end, RunEnd::Stopped);
    assert!(max_abs_diff(&b.drive_lengths(), &b.park_lengths()) < 0.002);
    // The park move is jerk-limited: the setpoint acceleration stays inside the leg limit
    // (and no setpoint rule tripped).
    assert!(b.reports.iter().all(|r| r.trip.is_none()));
}

#[test]
fn a_latched_fault_needs_a_reset_and_the_reset_does_not_restart_motion() {
    let mut b = Bench::parked();
    let run = b.sine_run(10.0, 0.4, 0.03, 0.02);
    b.run_to_running(run);
    b.step(500);
    b.feed.imu_on = false;
    b.until_state(10_000, ControlState::Fault);
    assert_eq!(b.cl.fault().unwrap().id(), "SAF-010");
    // Parked physically (controlled park), but latched.
    assert!(max_abs_diff(&b.drive_lengths(), &b.park_lengths()) < 0.002);
    b.feed.imu_on = true;
    b.step(200);
    assert_eq!(b.state(), ControlState::Fault);
    let id = b.start(b.sine_run(2.0, 0.4, 0.01, 0.0));
    b.step(2);
    assert_eq!(
        b.outcome_of(id),
        Some(CommandOutcome::EngageRefused(EngageRefusal::NotParked))
    );
    b.send(rigd::control::Command::ResetFault);
    b.until_state(500, ControlState::Parked);
    b.step(1000);
    assert_eq!(b.state(), ControlState::Parked);
    assert!(
        b.reports
            .iter()
            .rev()
            .take(1000)
            .all(|r| !r.setpoints_applied)
    );
    // A fresh start works after the reset.
    b.run_to_running(b.sine_run(2.0, 0.4, 0.01, 0.0));
}

#[test]
fn engage_is_refused_when_the_sensors_are_not_live() {
    let mut b = Bench::new();
    b.feed.imu_on = false;
    b.boot();
    let id = b.start(b.sine_run(2.0, 0.4, 0.01, 0.0));
    b.step(5);
    assert_eq!(
        b.outcome_of(id),
        Some(CommandOutcome::EngageRefused(EngageRefusal::SensorsNotLive))
    );
    assert_eq!(b.state(), ControlState::Parked);
    assert!(!b.status.latest().readiness.sensors_live);
    // In Parked a stale sensor is no fault: it only blocks engaging.
    assert_eq!(b.cl.fault(), None);
    b.feed.imu_on = true;
    b.step(5);
    assert!(b.status.latest().readiness.sensors_live);
}

#[test]
fn engage_is_refused_for_a_run_preflighted_against_another_rig() {
    let mut b = Bench::parked();
    let mut other = b.cfg.clone();
    other.actuators.max_velocity_m_per_s = 0.4;
    let other_rig = RunRig::from_config(&other);
    let run = PreparedRun::hold(&other_rig, Pose::NEUTRAL, 1.0).unwrap();
    let id = b.start(run);
    b.step(5);
    assert_eq!(
        b.outcome_of(id),
        Some(CommandOutcome::EngageRefused(
            EngageRefusal::PreflightNotForThisRig
        ))
    );
    assert_eq!(b.state(), ControlState::Parked);
}

#[test]
fn preflight_refuses_a_run_that_exceeds_the_limits_naming_the_sample() {
    let b = Bench::new();
    let rig = b.cl.run_rig();
    let dt = rig.period_s;
    // 0.2 m heave at 2 Hz: 2.5 m/s of heave, far beyond the legs' 0.5 m/s.
    let poses: Vec<Pose> = (0..2500)
        .map(|k| Pose {
            heave_m: 0.2 * (2.0 * std::f64::consts::PI * 2.0 * k as f64 * dt).sin(),
            ..Pose::NEUTRAL
        })
        .collect();
    let e = PreparedRun::signal(rig, poses, 1.0).unwrap_err();
    let text = e.to_string();
    assert!(
        text.starts_with("pre-flight failed in the playout at sample "),
        "{text}"
    );
    assert!(
        text.contains("speed") || text.contains("acceleration"),
        "{text}"
    );
    // Outside the pose soft limits (roll 20° > 15°), reached slowly.
    let poses: Vec<Pose> = (0..5000)
        .map(|k| Pose {
            roll_rad: 20f64.to_radians() * rigd::control::run::quintic_fade(k as f64 / 5000.0),
            ..Pose::NEUTRAL
        })
        .collect();
    let e = PreparedRun::signal(rig, poses, 0.0).unwrap_err();
    assert!(e.to_string().contains("roll_deg"), "{e}");
}

#[test]
fn engage_is_refused_when_the_drives_are_not_healthy() {
    let mut b = Bench::parked();
    let now = b.now();
    b.drives.drive_mut(2).inject(
        rigd::mock::DriveInjection::PersistentFault { code: 0x2310 },
        now,
    );
    // The fault shows in the feedback of the next tick; the command arrives with it.
    let id = b.start(b.sine_run(2.0, 0.4, 0.01, 0.0));
    b.step(1);
    assert_eq!(
        b.outcome_of(id),
        Some(CommandOutcome::EngageRefused(
            EngageRefusal::DrivesNotHealthy
        ))
    );
    // The drive fault latches even while parked (SAF-007).
    b.step(5);
    assert_eq!(b.state(), ControlState::Fault);
    assert_eq!(b.cl.fault().unwrap().id(), "SAF-007");
    assert!(!b.status.latest().readiness.drives_healthy);
    // The reset cannot re-arm while the cause is present.
    b.send(rigd::control::Command::ResetFault);
    b.step(600);
    assert_eq!(b.state(), ControlState::Fault);
    let id = b.start(b.sine_run(2.0, 0.4, 0.01, 0.0));
    b.step(2);
    assert_eq!(
        b.outcome_of(id),
        Some(CommandOutcome::EngageRefused(EngageRefusal::NotParked))
    );
    // Cause gone: the reset works.
    let now = b.now();
    b.drives
        .drive_mut(2)
        .inject(rigd::mock::DriveInjection::ClearFault, now);
    b.send(rigd::control::Command::ResetFault);
    b.until_state(1000, ControlState::Parked);
    b.step(5);
    assert!(b.status.latest().readiness.drives_healthy);
}

#[test]
fn engage_is_refused_away_from_park_and_stop_brings_the_platform_home() {
    let mut builder = BenchBuilder::new();
    builder.initial_lengths_m = Some([1.70; LEGS]);
    let mut b = builder.build();
    b.boot();
    let id = b.start(b.sine_run(2.0, 0.4, 0.01, 0.0));
    b.step(2);
    assert_eq!(
        b.outcome_of(id),
        Some(CommandOutcome::EngageRefused(EngageRefusal::NotAtPark))
    );
    let id = b.send(rigd::control::Command::Stop);
    b.step(1);
    assert_eq!(b.outcome_of(id), Some(CommandOutcome::Accepted));
    assert_eq!(b.state(), ControlState::Parking);
    b.until_state(8000, ControlState::Parked);
    assert_eq!(b.cl.fault(), None);
    assert!(max_abs_diff(&b.drive_lengths(), &b.park_lengths()) < 0.002);
    b.step(5);
    assert!(b.status.latest().readiness.at_park);
}

#[test]
fn saf_016_a_reset_queued_before_an_estop_press_does_not_rearm() {
    let mut b = Bench::parked();
    b.send(rigd::control::Command::EStop);
    b.until_state(10, ControlState::EStopped);
    b.step(50);
    // The operator asks for a reset; before the next tick someone presses the e-stop: the
    // switch is taken first in the tick, and the queued reset must not clear it.
    let reset = b.send(rigd::control::Command::ResetFault);
    b.estop.press();
    b.step(1);
    assert_eq!(
        b.outcome_of(reset),
        Some(rigd::control::CommandOutcome::InvalidInState(
            ControlState::EStopped
        ))
    );
    b.step(2000);
    assert_eq!(
        b.state(),
        ControlState::EStopped,
        "re-armed by a stale reset"
    );
    // A reset sent after the press re-arms as usual.
    let reset = b.send(rigd::control::Command::ResetFault);
    b.until_state(4000, ControlState::Parked);
    assert_eq!(
        b.outcome_of(reset),
        Some(rigd::control::CommandOutcome::Accepted)
    );
}

#[test]
fn each_tick_carries_the_sensor_rates_the_loop_sees_and_a_silent_sensor_reads_zero() {
    let mut b = Bench::parked();
    b.keep_ticks = true;
    b.step(700);
    let last = |b: &Bench| *b.ticks.last().unwrap();
    let period_ns = last(&b).time.nanos_since(b.ticks[b.ticks.len() - 2].time);
    // The feed sends a sample on the first tick at least its period after the last one.
    let expected_hz =
        |feed_period_ns: u64| 1e9 / (feed_period_ns.div_ceil(period_ns) * period_ns) as f64;
    let imu_hz = expected_hz(b.feed.imu_period_ns);
    let lvdt_hz = expected_hz(b.feed.lvdt_period_ns);
    let t = last(&b);
    assert!(
        (t.imu_roll.rate_hz - imu_hz).abs() <= 2.0,
        "{imu_hz}: {t:?}"
    );
    assert!(
        (t.lvdt_disp.rate_hz - lvdt_hz).abs() <= 2.0,
        "{lvdt_hz}: {t:?}"
    );
    // Unplugged: its next whole second reads 0, the other sensor plays on.
    b.feed.imu_on = false;
    b.step(1100);
    let t = last(&b);
    assert_eq!(t.imu_roll.rate_hz, 0.0, "{t:?}");
    assert!(
        (t.lvdt_disp.rate_hz - lvdt_hz).abs() <= 2.0,
        "{lvdt_hz}: {t:?}"
    );
}

#[test]
fn a_drive_power_cycled_mid_run_is_started_again_by_the_reset_and_the_rig_runs_again() {
    use rigd::control::Transition as T;
    let mut b = Bench::parked();
    b.run_to_running(b.sine_run(10.0, 0.4, 0.03, 0.02));
    b.step(300);
    let now = b.now();
    b.drives
        .drive_mut(5)
        .inject(rigd::mock::DriveInjection::PowerCycle, now);
    b.until_state(2000, ControlState::Fault);
    assert_eq!(b.cl.fault().unwrap().id(), "SAF-008");
    // The quick stop ends with the five configured drives off; the rebooted one is
    // pre-operational, unconfigured, and keeps the rig unhealthy.
    b.step(1500);
    assert_eq!(b.state(), ControlState::Fault);
    assert!(!b.status.latest().readiness.drives_healthy);
    let reset = b.send(rigd::control::Command::ResetFault);
    b.until_state(5000, ControlState::Parked);
    assert_eq!(b.outcome_of(reset), Some(CommandOutcome::Accepted));
    let transitions = b.transitions();
    assert_eq!(
        &transitions[transitions.len() - 2..],
        &[T::Restart, T::DrivesStarted],
        "{transitions:?}"
    );
    assert_eq!(b.cl.fault(), None);
    b.step(20);
    assert!(b.status.latest().readiness.drives_healthy);
    // Configured again: the quick stop left the platform where it stopped, so it is
    // brought home under control, and then a new run engages, plays and parks.
    let id = b.start(b.sine_run(1.0, 0.4, 0.01, 0.0));
    b.step(2);
    assert_eq!(
        b.outcome_of(id),
        Some(CommandOutcome::EngageRefused(EngageRefusal::NotAtPark))
    );
    b.send(rigd::control::Command::Stop);
    b.step(1);
    assert_eq!(b.state(), ControlState::Parking);
    b.until_state(8000, ControlState::Parked);
    b.step(5);
    b.run_to_running(b.sine_run(1.0, 0.4, 0.01, 0.0));
    b.until_state(10_000, ControlState::Parked);
    assert_eq!(b.cl.fault(), None);
    assert_eq!(b.cl.last_summary().unwrap().end, RunEnd::Completed);
}

#[test]
fn a_run_with_its_own_parameter_set_predicts_with_it_and_the_next_run_is_back_on_the_config_set() {
    // The bench's boom truth runs the optimum set; the loop's config names the initial one.
    let mut b = Bench::parked();
    let play = |b: &mut Bench, run: PreparedRun| {
        b.run_to_running(run);
        b.until_state(20_000, ControlState::Parked);
        // Let the boom settle before the next engage restarts the model from the sensors.
        b.step(2500);
        let s = b.cl.last_summary().unwrap();
        assert_eq!(s.end, RunEnd::Completed);
        s
    };
    let sine = |b: &Bench| b.sine_run(8.0, 0.4, 0.03, 0.02);
    let run = sine(&b);
    let config_set = play(&mut b, run);
    let optimum = sine(&b)
        .with_model_params(SuspensionParams::optimum())
        .unwrap();
    let own_set = play(&mut b, optimum);
    let run = sine(&b);
    let config_again = play(&mut b, run);
    // The model on the truth's own set predicts the measured boom far better.
    for (name, a, own, again) in [
        ("roll", config_set.roll, own_set.roll, config_again.roll),
        ("disp", config_set.disp, own_set.disp, config_again.disp),
    ] {
        assert!(
            own.rmse < 0.5 * a.rmse,
            "{name}: {} vs {}",
            own.rmse,
            a.rmse
        );
        // Back on the config's set: the first run's error again.
        assert!(
            (again.rmse - a.rmse).abs() < 0.1 * a.rmse,
            "{name}: {} vs {}",
            again.rmse,
            a.rmse
        );
    }
}

#[test]
fn invalid_model_parameters_are_refused_with_the_run() {
    let b = Bench::parked();
    let bad = SuspensionParams {
        k_lat: -1.0,
        ..SuspensionParams::optimum()
    };
    let e = b
        .sine_run(2.0, 0.4, 0.01, 0.0)
        .with_model_params(bad)
        .unwrap_err();
    assert!(e.to_string().contains("k_lat"), "{e}");
}

#[test]
fn a_reset_restarts_the_drives_only_when_it_is_given_with_every_other_drive_heard_and_off() {
    use rigd::control::Transition as T;
    use rigd::mock::DriveInjection as D;
    let mut b = Bench::parked();
    let now = b.now();
    b.drives.drive_mut(2).inject(D::Silent, now);
    b.until_state(500, ControlState::Fault);
    assert_eq!(b.cl.fault().unwrap().id(), "SAF-008");
    // A reset given now stays pending: leg 3 is not heard.
    let reset = b.send(rigd::control::Command::ResetFault);
    b.step(500);
    assert_eq!(b.outcome_of(reset), Some(CommandOutcome::Accepted));
    // Someone power-cycles leg 6 meanwhile: the pending reset must not restart the bus.
    let now = b.now();
    b.drives.drive_mut(5).inject(D::PowerCycle, now);
    b.step(2000);
    assert_eq!(b.state(), ControlState::Fault);
    assert!(
        !b.transitions().contains(&T::Restart),
        "{:?}",
        b.transitions()
    );
    // A new reset with leg 3 still silent: refused to restart as well.
    b.send(rigd::control::Command::ResetFault);
    b.step(500);
    assert_eq!(b.state(), ControlState::Fault);
    assert!(!b.transitions().contains(&T::Restart));
    // The fault shows while the cause is there; once leg 3 is heard again, a reset
    // restarts all six and the rig parks.
    let now = b.now();
    b.drives.drive_mut(2).inject(D::Resume, now);
    b.step(500);
    // The resets given earlier are still pending, and now every other drive is heard and
    // off: still, only a reset given now restarts.
    assert_eq!(b.state(), ControlState::Fault);
    assert!(!b.transitions().contains(&T::Restart));
    assert_eq!(b.cl.fault().unwrap().id(), "SAF-008");
    b.send(rigd::control::Command::ResetFault);
    b.until_state(5000, ControlState::Parked);
    assert!(
        b.transitions().contains(&T::Restart),
        "{:?}",
        b.transitions()
    );
    assert_eq!(b.cl.fault(), None);
}
