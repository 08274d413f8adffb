//! CAN bring-up, platform truth and boom truth.

use rigd::config::LEGS;
use rigd::drivers::cia402::{MasterEvent, PowerState};
use rigd::kinematics::Pose;
use rigd::mock::{BoomRelease, MockRig, MockRigOptions};
use rigd::physics::{PivotOffset, SuspensionParams};

use super::util::*;

#[test]
fn six_drives_reach_operation_enabled_through_the_real_master() {
    let mut b = Bench::new();
    b.start();
    assert!(b.has_event(|e| *e == MasterEvent::StartupComplete));
    b.enable();
    assert!(b.has_event(|e| *e == MasterEvent::Enabled));
    for leg in 0..LEGS {
        assert_eq!(b.rig.drive(leg).power_state(), PowerState::OperationEnabled);
        assert_eq!(b.rig.drive(leg).mode_display(), 8, "CSP");
        assert_eq!(
            b.master.leg_feedback(leg).state,
            Some(PowerState::OperationEnabled)
        );
    }
    // The strict drives saw no protocol violation, and the platform did not move: it still
    // stands at the park pose it powered on at.
    assert_eq!(b.rig.drives().violations().count(), 0);
    let park = Pose::from_array(b.cfg.park_pose);
    let pose = b.rig.platform().pose().to_array();
    for (k, want) in park.to_array().iter().enumerate() {
        assert!((pose[k] - want).abs() < 1e-6, "{k}: {pose:?}");
    }
    assert_eq!(b.rig.platform().fk_failures(), 0);
}

#[test]
fn the_platform_truth_follows_a_commanded_trajectory_within_the_drive_lag() {
    let mut b = Bench::enabled_with(|o| o.initial_pose = Pose::NEUTRAL);
    // A combined heave + roll + sway sine, 0.5 Hz, faded in over 1 s.
    let pose_at = |t: f64| {
        let w = std::f64::consts::TAU * 0.5;
        let a = fade(t, 1.0);
        Pose {
            sway_m: 0.03 * a * (w * t).sin(),
            heave_m: 0.05 * a * (w * t).sin(),
            roll_rad: 3f64.to_radians() * a * (w * t).cos(),
            ..Pose::NEUTRAL
        }
    };
    let mut worst_lag_m = 0.0_f64;
    let mut worst_delayed_m = 0.0_f64;
    let mut commanded: Vec<Pose> = Vec::new();
    b.follow(4.0, pose_at, |b, _, pose| {
        commanded.push(*pose);
        let truth = b.rig.platform().leg_lengths_m();
        // FK of the simulated legs is consistent with them.
        let ik_of_truth = b.hexapod.inverse(b.rig.platform().pose());
        for i in 0..LEGS {
            assert!((ik_of_truth[i] - truth[i]).abs() < 1e-9);
        }
        let now = b.hexapod.inverse(pose);
        // The drives (velocity feed-forward: no servo lag at constant speed) lag the command
        // by one interpolation period + the SYNC latch: 2 + 2 ms. Compare with the command
        // of 2 ticks (4 ms) ago too.
        let k = commanded.len();
        let late = b.hexapod.inverse(&commanded[k.saturating_sub(2)]);
        for i in 0..LEGS {
            worst_lag_m = worst_lag_m.max((now[i] - truth[i]).abs());
            worst_delayed_m = worst_delayed_m.max((late[i] - truth[i]).abs());
        }
    });
    // Legs move at up to ≈ 0.2 m/s: 4 ms of lag are under a mm; delayed by the lag the
    // command matches to what the acceleration leaves, a/ω² (0.11 mm per m/s² at 15 Hz).
    assert!(worst_lag_m < 0.0015, "{worst_lag_m}");
    assert!(
        worst_delayed_m < 0.0002 && worst_delayed_m < 0.5 * worst_lag_m,
        "{worst_delayed_m} {worst_lag_m}"
    );
    // Held still, the truth settles onto the IK of the command (counts are 38 nm).
    let last = *commanded.last().unwrap();
    b.follow(0.5, |_| last, |_, _, _| {});
    let pose = b.rig.platform().pose().to_array();
    for (k, want) in last.to_array().iter().enumerate() {
        assert!((pose[k] - want).abs() < 1e-6, "{k}: {pose:?} vs {last:?}");
    }
}

/// Boom roll amplitude over platform roll amplitude for a 0.2 Hz roll about the pivot,
/// with an ideal, frictionless boom truth of `params`.
fn roll_gain_at_0_2_hz(params: SuspensionParams) -> f64 {
    let mut b = Bench::enabled_with(|o| {
        *o = o.clone().ideal(params);
        o.initial_pose = Pose::NEUTRAL;
    });
    let PivotOffset { d_y_m, d_z_m } = b.rig.options().pivot_in_platform;
    assert_eq!(d_y_m, 0.0);
    let amp = 2f64.to_radians();
    let w = std::f64::consts::TAU * 0.2;
    // Rolling about the pivot: the {P} origin moves so that O stays put.
    let pose_at = |t: f64| {
        let phi = amp * fade(t, 5.0) * (w * t).sin();
        Pose {
            sway_m: d_z_m * phi.sin(),
            heave_m: d_z_m * (1.0 - phi.cos()),
            roll_rad: phi,
            ..Pose::NEUTRAL
        }
    };
    let (mut boom_max, mut platform_max, mut pivot_sway_max) = (0.0_f64, 0.0_f64, 0.0_f64);
    b.follow(30.0, pose_at, |b, t, _| {
        let truth = b.rig.truth();
        pivot_sway_max = pivot_sway_max.max(truth.pivot.sway_m.abs());
        // The last two periods, once the free transient has decayed (ζω ≈ 0.38 /s).
        if t >= 20.0 {
            boom_max = boom_max.max(truth.boom.theta_rad.abs());
            platform_max = platform_max.max(truth.pose.roll_rad.abs());
        }
    });
    // The pivot really stayed (within the drive lag), so this is pure roll.
    assert!(pivot_sway_max < 5e-4, "{pivot_sway_max}");
    assert!((platform_max / amp - 1.0).abs() < 0.01, "{platform_max}");
    boom_max / platform_max
}

#[test]
fn the_boom_truth_amplifies_a_0_2_hz_roll_like_the_model_initial() {
    // suspension-model.md section 6: |θ/φ_v| = 1.88 at 0.2 Hz (initial).
    let g = roll_gain_at_0_2_hz(SuspensionParams::initial());
    assert!((g - 1.88).abs() < 0.03, "{g}");
}

#[test]
fn the_boom_truth_amplifies_a_0_2_hz_roll_like_the_model_optimum() {
    // |θ/φ_v| = 1.55 at 0.2 Hz (optimum).
    let g = roll_gain_at_0_2_hz(SuspensionParams::optimum());
    assert!((g - 1.55).abs() < 0.03, "{g}");
}

#[test]
fn a_roll_release_follows_the_free_response_of_section_8_2() {
    let cfg = rig_config();
    let options = MockRigOptions::from_config(&cfg)
        .unwrap()
        .ideal(SuspensionParams::initial());
    let mut rig = MockRig::new(&cfg, options).unwrap();
    // Drives powered but not enabled: the platform stands still at park.
    rig.step(rigd::hw::RigTime::ZERO);
    let x0 = rig
        .release(BoomRelease::Roll {
            roll_rad: 5.7f64.to_radians(),
        })
        .unwrap();
    // Section 8.1: s0′ = 1.0802385670893564 m (u0 = +19.761 mm).
    assert!((x0.s_m - 1.080_238_567_089_356_4).abs() < 1e-12);
    let t0 = rig.now();
    let (mut min_roll, mut t_min) = (f64::INFINITY, 0.0);
    for k in 1..=1500u64 {
        rig.step(t0.add_nanos(k * 2_000_000));
        let roll = rig.truth().boom.theta_rad;
        if roll < min_roll {
            min_roll = roll;
            t_min = k as f64 * 2e-3;
        }
    }
    // First overshoot −2.378° at 2.314 s.
    assert!(
        (min_roll.to_degrees() + 2.378).abs() < 0.002,
        "{}",
        min_roll.to_degrees()
    );
    assert!((t_min - 2.314).abs() < 0.005, "{t_min}");
}

#[test]
fn a_lift_release_creeps_back_like_section_8_3_and_friction_damps_roll_faster() {
    let cfg = rig_config();
    let options = MockRigOptions::from_config(&cfg)
        .unwrap()
        .ideal(SuspensionParams::initial());
    let mut rig = MockRig::new(&cfg, options).unwrap();
    rig.step(rigd::hw::RigTime::ZERO);
    rig.release(BoomRelease::Lift { lift_m: 0.05 }).unwrap();
    assert!((rig.truth().boom_disp_m - 0.05).abs() < 1e-15);
    let t0 = rig.now();
    let mut crossing = None;
    let mut undershoot = 0.0_f64;
    for k in 1..=1000u64 {
        rig.step(t0.add_nanos(k * 2_000_000));
        let u = rig.truth().boom_disp_m;
        if crossing.is_none() && u < 0.0 {
            crossing = Some(k as f64 * 2e-3);
        }
        undershoot = undershoot.min(u);
    }
    // First zero crossing 0.918 s, undershoot −1.764 mm.
    let crossing = crossing.unwrap();
    assert!((crossing - 0.918).abs() < 0.004, "{crossing}");
    assert!((undershoot * 1e3 + 1.764).abs() < 0.01, "{undershoot}");

    // The shipped config's pivot friction (20 N·m) rings a roll release down faster: by
    // the second extremum the Coulomb torque has cost more than T/k_θ · r of amplitude
    // (r = 0.418, the first overshoot ratio).
    let second_extremum = |options: MockRigOptions| {
        let mut rig = MockRig::new(&cfg, options).unwrap();
        rig.step(rigd::hw::RigTime::ZERO);
        rig.release(BoomRelease::Roll {
            roll_rad: 5.7f64.to_radians(),
        })
        .unwrap();
        let mut max_after = 0.0_f64;
        for k in 1..=3000u64 {
            rig.step(rigd::hw::RigTime::from_millis(2 * k));
            if k as f64 * 2e-3 > 3.7 {
                max_after = max_after.max(rig.truth().boom.theta_rad);
            }
        }
        max_after
    };
    let ideal_options = MockRigOptions::from_config(&cfg)
        .unwrap()
        .ideal(SuspensionParams::initial());
    let ideal = second_extremum(ideal_options.clone());
    let shipped_friction = MockRigOptions::from_config(&cfg).unwrap().pivot_friction;
    assert_eq!(shipped_friction.torque_n_m, 20.0);
    let rubbing = second_extremum(MockRigOptions {
        pivot_friction: shipped_friction,
        ..ideal_options
    });
    // Doc: +0.993° at 4.619 s for the ideal boom.
    assert!(
        (ideal.to_degrees() - 0.993).abs() < 0.003,
        "{}",
        ideal.to_degrees()
    );
    let p = SuspensionParams::initial();
    let k_theta = p.gravity_roll_stiffness_n_m_per_rad() + p.k_lat * p.h_a_m * p.h_a_m;
    assert!(
        ideal - rubbing > 0.418 * 20.0 / k_theta,
        "{rubbing} vs {ideal}"
    );
}
