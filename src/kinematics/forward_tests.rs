//! FK tests against the worked examples and the failure cases of the kinematics notes.

use super::super::testdata::{EXAMPLES, reference};
use super::*;

/// Exact-Newton iterations from neutral of the section 9 examples (the doc allows ±1 for an
/// equivalent convergence test).
const EXAMPLE_ITERATIONS: [u32; 8] = [0, 4, 3, 4, 4, 4, 4, 4];

fn assert_pose_close(got: &Pose, want: &Pose, tol: f64) {
    for (a, b) in got.to_array().iter().zip(want.to_array()) {
        assert!((a - b).abs() < tol, "{got:?} vs {want:?}");
    }
}

#[test]
fn examples_from_neutral() {
    let h = reference();
    for (n, (p, legs)) in EXAMPLES.iter().enumerate() {
        let pose = Pose::from_file_units(*p);
        // From the exact IK lengths, and from the printed 6-decimal lengths.
        let sol = h
            .forward(&h.inverse(&pose), &Pose::NEUTRAL, &FkOptions::REFERENCE)
            .unwrap();
        assert_pose_close(&sol.pose, &pose, 1e-12);
        assert!(sol.max_residual_m <= 1e-11);
        let doc = EXAMPLE_ITERATIONS[n];
        assert!(
            sol.iterations.abs_diff(doc) <= 1,
            "example {}: {} iterations, doc {doc}",
            n + 1,
            sol.iterations
        );
        if n > 0 {
            assert!((3..=4).contains(&sol.iterations), "example {}", n + 1);
        }
        let printed = h
            .forward(legs, &Pose::NEUTRAL, &FkOptions::REFERENCE)
            .unwrap();
        // 0.5e-6 m of rounding in each leg moves the pose by at most ≈ ‖ΔL‖/σ_min.
        assert_pose_close(&printed.pose, &pose, 2e-6);
    }
}

#[test]
fn exact_iteration_counts() {
    let h = reference();
    let counts: Vec<u32> = EXAMPLES
        .iter()
        .map(|(p, _)| {
            let l = h.inverse(&Pose::from_file_units(*p));
            h.forward(&l, &Pose::NEUTRAL, &FkOptions::REFERENCE)
                .unwrap()
                .iterations
        })
        .collect();
    assert_eq!(counts, EXAMPLE_ITERATIONS);
}

#[test]
fn residual_contracts_quadratically() {
    // Cap the iterations one by one and watch the residual at the cap.
    let h = reference();
    let l = h.inverse(&Pose::from_file_units(EXAMPLES[6].0));
    let mut residuals = Vec::new();
    for cap in 0..4 {
        let opts = FkOptions {
            tol_m: 0.0,
            max_iterations: cap,
        };
        match h.forward(&l, &Pose::NEUTRAL, &opts) {
            Err(FkError::NotConverged {
                iterations,
                max_residual_m,
            }) => {
                assert_eq!(iterations, cap);
                residuals.push(max_residual_m);
            }
            other => panic!("{other:?}"),
        }
    }
    for w in residuals.windows(2) {
        // Quadratic: each residual at most a modest multiple of the previous one squared.
        assert!(w[1] < 10.0 * w[0] * w[0] + 1e-15, "{residuals:?}");
    }
}

#[test]
fn example_8_beyond_the_stroke_still_converges() {
    let h = reference();
    let pose = Pose::from_file_units(EXAMPLES[7].0);
    let l = h.inverse(&pose);
    assert!(l[1] > 2.0 && l[2] > 2.0);
    let sol = h
        .forward(&l, &Pose::NEUTRAL, &FkOptions::REFERENCE)
        .unwrap();
    assert_pose_close(&sol.pose, &pose, 1e-12);
}

#[test]
fn warm_start_needs_two_iterations() {
    // One 500 Hz tick of a 0.3 m/s, 10 °/s motion.
    let h = reference();
    let prev = Pose::from_file_units([0.05, -0.03, 0.08, 5.0, -3.0, 4.0]);
    let mut next = prev;
    next.heave_m += 0.3 / 500.0;
    next.roll_rad += (10.0_f64 / 500.0).to_radians();
    let sol = h
        .forward(&h.inverse(&next), &prev, &FkOptions::REFERENCE)
        .unwrap();
    assert_eq!(sol.iterations, 2);
    assert_pose_close(&sol.pose, &next, 1e-12);
    let rt = h
        .forward(&h.inverse(&next), &prev, &FkOptions::REALTIME)
        .unwrap();
    assert!(rt.iterations <= 2 && rt.max_residual_m <= 1e-9);
}

#[test]
fn zero_iterations_when_start_fits() {
    let h = reference();
    let pose = Pose::from_file_units(EXAMPLES[1].0);
    let sol = h
        .forward(&h.inverse(&pose), &pose, &FkOptions::REFERENCE)
        .unwrap();
    assert_eq!(sol.iterations, 0);
    assert_eq!(sol.pose, pose);
}

#[test]
fn non_finite_input_is_refused() {
    let h = reference();
    let mut l = [1.7; 6];
    l[3] = f64::NAN;
    assert_eq!(
        h.forward(&l, &Pose::NEUTRAL, &FkOptions::REFERENCE),
        Err(FkError::NonFiniteInput)
    );
    l[3] = f64::INFINITY;
    assert_eq!(
        h.forward(&l, &Pose::NEUTRAL, &FkOptions::REFERENCE),
        Err(FkError::NonFiniteInput)
    );
    let mut start = Pose::NEUTRAL;
    start.yaw_rad = f64::NAN;
    assert_eq!(
        h.forward(&[1.7; 6], &start, &FkOptions::REFERENCE),
        Err(FkError::NonFiniteInput)
    );
}

#[test]
fn non_positive_length_names_the_leg() {
    let h = reference();
    let mut l = [1.7; 6];
    l[4] = 0.0;
    assert!(matches!(
        h.forward(&l, &Pose::NEUTRAL, &FkOptions::REFERENCE),
        Err(FkError::NonPositiveLength { leg: 5, .. })
    ));
}

/// The first pair (lexicographic) breaking |L_i − L_j| ≤ |b_i − b_j| + |a_i − a_j|, computed
/// here from the joint coordinates directly.
fn first_triangle_violation(h: &Hexapod, l: &[f64; 6]) -> Option<(u8, u8)> {
    let (b, a) = (h.base_joints_in_base_m(), h.platform_joints_in_platform_m());
    for i in 0..6 {
        for j in i + 1..6 {
            if (l[i] - l[j]).abs() > (b[i] - b[j]).norm() + (a[i] - a[j]).norm() {
                return Some((i as u8 + 1, j as u8 + 1));
            }
        }
    }
    None
}

#[test]
fn triangle_inequality_names_the_pair() {
    let h = reference();
    // Legs 3 and 4 share a base pair; stretch leg 4 just beyond what its neighbours allow.
    let (b, a) = (h.base_joints_in_base_m(), h.platform_joints_in_platform_m());
    let bound34 = (b[2] - b[3]).norm() + (a[2] - a[3]).norm();
    let mut l = [1.7; 6];
    l[2] = 1.5;
    l[3] = 1.5 + bound34 + 1e-3;
    let expected = first_triangle_violation(&h, &l).unwrap();
    match h.forward(&l, &Pose::NEUTRAL, &FkOptions::REFERENCE) {
        Err(FkError::TriangleInequality {
            leg_i,
            leg_j,
            difference_m,
            bound_m,
        }) => {
            assert_eq!((leg_i, leg_j), expected);
            assert!(leg_j == 4 || leg_i == 3, "{leg_i}-{leg_j}");
            assert!(difference_m > bound_m);
        }
        other => panic!("{other:?}"),
    }
    // Just inside the bound the check passes (FK may still fail, but not up front).
    l[3] = 1.5 + bound34 - 1e-3;
    if first_triangle_violation(&h, &l).is_none() {
        assert!(h.check_leg_lengths(&l).is_ok());
    }
}

#[test]
fn legs_too_short_are_refused() {
    let h = reference();
    // R_B − R_P = 0.4 m.
    assert!(matches!(
        h.forward(&[0.39; 6], &Pose::NEUTRAL, &FkOptions::REFERENCE),
        Err(FkError::AllLegsTooShort { .. })
    ));
    // Legs 1 and 6: base joints 2.52 m apart (104°), platform joints 0.50 m (24°), so
    // L1 + L6 ≥ 2.02 m in every pose.
    let (b, a) = (h.base_joints_in_base_m(), h.platform_joints_in_platform_m());
    let bound = (b[0] - b[5]).norm() - (a[0] - a[5]).norm();
    assert!((bound - 2.0226).abs() < 1e-4, "{bound}");
    let l = [1.0, 1.7, 1.7, 1.7, 1.7, 1.0];
    assert!(matches!(
        h.forward(&l, &Pose::NEUTRAL, &FkOptions::REFERENCE),
        Err(FkError::PairTooShort {
            leg_i: 1,
            leg_j: 6,
            ..
        })
    ));
    // At L_min both are fine.
    assert!(h.check_leg_lengths(&[1.4; 6]).is_ok());
}

#[test]
fn cap_reached_is_an_error() {
    let h = reference();
    let l = h.inverse(&Pose::from_file_units(EXAMPLES[1].0));
    let opts = FkOptions {
        tol_m: 1e-11,
        max_iterations: 2,
    };
    assert!(matches!(
        h.forward(&l, &Pose::NEUTRAL, &opts),
        Err(FkError::NotConverged { iterations: 2, .. })
    ));
}

#[test]
fn near_singular_solution_is_refused() {
    // Pure yaw 80°: σ_min_norm 0.146 < 0.5; starting on it, Newton "converges" at once.
    let h = reference();
    let pose = Pose::from_file_units([0.0, 0.0, 0.0, 0.0, 0.0, 80.0]);
    match h.forward(&h.inverse(&pose), &pose, &FkOptions::REFERENCE) {
        Err(FkError::IllConditioned {
            sigma_min_norm,
            guard,
        }) => {
            assert!((sigma_min_norm - 0.146).abs() < 0.0005);
            assert_eq!(guard, 0.5);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn exactly_singular_jacobian_is_refused() {
    // Pure yaw 90°: every leg line meets the Z axis, J_q is singular.
    let h = reference();
    let pose = Pose::from_file_units([0.0, 0.0, 0.0, 0.0, 0.0, 90.0]);
    let mut start = pose;
    start.heave_m += 0.01;
    assert!(matches!(
        h.forward(&h.inverse(&pose), &start, &FkOptions::REFERENCE),
        Err(FkError::SingularJacobian { iteration: 0 } | FkError::IllConditioned { .. })
    ));
}

#[test]
fn pitch_near_90_is_refused() {
    let h = reference();
    let start = Pose::from_file_units([0.0, 0.0, 0.0, 0.0, 89.5, 0.0]);
    assert!(matches!(
        h.forward(&[1.7; 6], &start, &FkOptions::REFERENCE),
        Err(FkError::PitchSingularity { iteration: 0, .. })
    ));
}

#[test]
fn angles_are_wrapped() {
    assert_eq!(wrap_angle(0.3), 0.3);
    assert!((wrap_angle(PI + 0.1) - (-PI + 0.1)).abs() < 1e-15);
    assert!((wrap_angle(-PI - 0.1) - (PI - 0.1)).abs() < 1e-15);
    assert_eq!(wrap_angle(-PI), PI);
    assert!((wrap_angle(5.0 * TAU + 0.2) - 0.2).abs() < 1e-12);
    // A start one full turn of yaw away converges to the same wrapped pose.
    let h = reference();
    let pose = Pose::from_file_units(EXAMPLES[3].0);
    let mut start = Pose::NEUTRAL;
    start.yaw_rad = TAU;
    let sol = h
        .forward(&h.inverse(&pose), &start, &FkOptions::REFERENCE)
        .unwrap();
    assert_pose_close(&sol.pose, &pose, 1e-12);
}
