//! Tests of the workspace checks against the worked examples of the kinematics notes.

use super::super::testdata::{EXAMPLES, reference};
use super::*;

fn check_file_units(h: &Hexapod, pose: [f64; 6]) -> WorkspaceCheck {
    h.check(&Pose::from_file_units(pose))
}

#[test]
fn examples_one_to_seven_are_reachable() {
    let h = reference();
    for (n, (pose, _)) in EXAMPLES.iter().take(7).enumerate() {
        let c = check_file_units(&h, *pose);
        assert!(c.is_reachable(), "example {}: {c}", n + 1);
        assert_eq!(c.to_string(), "");
    }
}

#[test]
fn example_8_violates_exactly_l2_and_l3_max() {
    let h = reference();
    let c = check_file_units(&h, EXAMPLES[7].0);
    assert!(!c.is_reachable());
    assert!(!c.near_singular);
    assert_eq!(c.violations.to_string(), "L2:max;L3:max");
    assert_eq!(c.to_string(), "L2:max;L3:max");
    assert!(c.violations.contains(Violation::LegTooLong { leg: 2 }));
    assert_eq!(c.violations.len(), 2);
    // Overshoot of the 2.00 m limit as printed.
    assert!((c.lengths_m[1] - 2.0 - 0.049864).abs() <= 0.5e-6);
    assert!((c.lengths_m[2] - 2.0 - 0.122358).abs() <= 0.5e-6);
    // Cones within limits, largest platform 19.45°, base 7.90°; clearance 0.4454 m.
    assert!((c.max_platform_deflection_rad.to_degrees() - 19.45).abs() <= 0.005);
    assert!((c.max_base_deflection_rad.to_degrees() - 7.90).abs() <= 0.005);
    assert!((c.min_clearance_m - 0.4454).abs() <= 0.00005);
}

#[test]
fn largest_joint_deflections_of_the_examples() {
    let h = reference();
    // Section 9 notes: (example index, base °, platform °).
    for (k, base, platform) in [(1, 4.65, 11.19), (3, 9.43, 13.62), (6, 4.54, 9.55)] {
        let c = check_file_units(&h, EXAMPLES[k].0);
        let (b, p) = (
            c.max_base_deflection_rad.to_degrees(),
            c.max_platform_deflection_rad.to_degrees(),
        );
        assert!((b - base).abs() <= 0.005, "example {}: base {b}", k + 1);
        assert!(
            (p - platform).abs() <= 0.005,
            "example {}: platform {p}",
            k + 1
        );
    }
}

#[test]
fn neutral_has_zero_deflection_and_base_pair_clearance() {
    let h = reference();
    let c = h.check(&Pose::NEUTRAL);
    assert!(c.max_base_deflection_rad < 1e-12);
    assert!(c.max_platform_deflection_rad < 1e-12);
    // Closest approach is the base pair spacing 2·R_B·sin β_B = 0.4454 m, at legs sharing a
    // base pair.
    let spacing = 2.0 * 1.6 * 8f64.to_radians().sin();
    assert!((c.min_clearance_m - spacing).abs() < 1e-12);
    assert!([(1, 2), (3, 4), (5, 6)].contains(&c.min_clearance_pair));
    assert!((c.conditioning.sigma_min_norm - 1.0474).abs() <= 0.5e-4);
}

#[test]
fn limits_are_inclusive() {
    let mut h = reference();
    let legs = h.inverse(&Pose::NEUTRAL);
    let (lo, hi) = legs.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &l| {
        (lo.min(l), hi.max(l))
    });
    h.limits.leg_min_length_m = lo;
    h.limits.leg_max_length_m = hi;
    assert!(h.check(&Pose::NEUTRAL).is_reachable());
    h.limits.leg_max_length_m = hi.next_down();
    let c = h.check(&Pose::NEUTRAL);
    assert!(!c.violations.is_empty());
    assert!(
        c.violations
            .iter()
            .all(|v| matches!(v, Violation::LegTooLong { .. }))
    );
    // The same for the clearance limit: exactly the neutral minimum distance passes.
    let mut h = reference();
    let d = h.check(&Pose::NEUTRAL).min_clearance_m;
    h.limits.leg_clearance_m = d;
    assert!(h.check(&Pose::NEUTRAL).is_reachable());
    h.limits.leg_clearance_m = d.next_up();
    let tags = h.check(&Pose::NEUTRAL).to_string();
    assert!(tags.contains("clearance"), "{tags}");
}

#[test]
fn tags_follow_the_normative_order() {
    // Build the expected order independently from the reporting convention.
    let mut expected = Vec::new();
    for i in 1..=6 {
        expected.push(format!("L{i}:min"));
        expected.push(format!("L{i}:max"));
    }
    for i in 1..=6 {
        expected.push(format!("B{i}:angle"));
    }
    for i in 1..=6 {
        expected.push(format!("P{i}:angle"));
    }
    let mut pairs = Vec::new();
    for i in 1..=6 {
        for j in i + 1..=6 {
            pairs.push(format!("C{i}-{j}:clearance"));
        }
    }
    pairs.sort();
    expected.extend(pairs);
    // Insert in reverse order; the set must still print in the normative order.
    let mut all = ViolationSet::EMPTY;
    let mut every: Vec<Violation> = Vec::new();
    for leg in 1..=6u8 {
        every.push(Violation::LegTooShort { leg });
        every.push(Violation::LegTooLong { leg });
        every.push(Violation::BaseCone { leg });
        every.push(Violation::PlatformCone { leg });
        for leg_j in leg + 1..=6 {
            every.push(Violation::Clearance { leg_i: leg, leg_j });
        }
    }
    for v in every.iter().rev() {
        all.insert(*v);
    }
    assert_eq!(all.len(), 39);
    assert_eq!(all.to_string(), expected.join(";"));
    let mut two = ViolationSet::EMPTY;
    two.insert(Violation::PlatformCone { leg: 1 });
    two.insert(Violation::LegTooShort { leg: 6 });
    assert_eq!(two.to_string(), "L6:min;P1:angle");
    // Out-of-range legs are not representable and are ignored.
    let mut none = ViolationSet::EMPTY;
    none.insert(Violation::LegTooShort { leg: 7 });
    none.insert(Violation::Clearance { leg_i: 3, leg_j: 2 });
    assert!(none.is_empty());
}

#[test]
fn sigma_guard_is_flagged_separately() {
    let h = reference();
    let c = check_file_units(&h, [0.0, 0.0, 0.0, 0.0, 0.0, 80.0]);
    assert!(c.near_singular);
    assert!(c.to_string().ends_with(SIGMA_GUARD_TAG), "{c}");
    assert!(!c.violations.to_string().contains(SIGMA_GUARD_TAG));
}

#[test]
fn non_finite_pose_is_never_reachable() {
    let h = reference();
    let mut p = Pose::NEUTRAL;
    p.roll_rad = f64::NAN;
    let c = h.check(&p);
    assert!(!c.is_reachable());
    assert!(c.near_singular);
}

#[test]
fn clearance_shrinks_with_extreme_yaw() {
    // Large yaw tilts the two legs of a base pair towards each other.
    let mut h = reference();
    let mild = check_file_units(&h, [0.0, 0.0, 0.0, 0.0, 0.0, 20.0]);
    let extreme = check_file_units(&h, [0.0, 0.0, 0.0, 0.0, 0.0, 45.0]);
    assert!(mild.min_clearance_m >= 0.22, "{}", mild.min_clearance_m);
    assert!(extreme.min_clearance_m < mild.min_clearance_m - 1e-3);
    // With a limit between the two, the three base pairs (3-fold symmetric under yaw) are
    // reported, after every other tag.
    h.limits.leg_clearance_m = 0.5 * (mild.min_clearance_m + extreme.min_clearance_m);
    let tags = check_file_units(&h, [0.0, 0.0, 0.0, 0.0, 0.0, 45.0]).to_string();
    assert!(
        tags.ends_with("P6:angle;C1-2:clearance;C3-4:clearance;C5-6:clearance"),
        "{tags}"
    );
}

fn brute_force_distance(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    let n = 400;
    let mut best = f64::INFINITY;
    for a in 0..=n {
        let x = p1 + (q1 - p1) * (a as f64 / n as f64);
        for b in 0..=n {
            let y = p2 + (q2 - p2) * (b as f64 / n as f64);
            best = best.min((x - y).norm());
        }
    }
    best
}

#[test]
fn segment_distance_cases() {
    let v = Vector3::new;
    // Crossing in the middle, 1 m apart in z.
    let d = segment_distance(
        &v(-1.0, 0.0, 0.0),
        &v(1.0, 0.0, 0.0),
        &v(0.0, -1.0, 1.0),
        &v(0.0, 1.0, 1.0),
    );
    assert!((d - 1.0).abs() < 1e-15);
    // Lines cross but the segments stop short: endpoint to segment.
    let d = segment_distance(
        &v(0.0, 0.0, 0.0),
        &v(1.0, 0.0, 0.0),
        &v(3.0, -1.0, 0.0),
        &v(3.0, 1.0, 0.0),
    );
    assert!((d - 2.0).abs() < 1e-15);
    // Parallel, overlapping and disjoint.
    let d = segment_distance(
        &v(0.0, 0.0, 0.0),
        &v(2.0, 0.0, 0.0),
        &v(1.0, 0.5, 0.0),
        &v(3.0, 0.5, 0.0),
    );
    assert!((d - 0.5).abs() < 1e-15);
    let d = segment_distance(
        &v(0.0, 0.0, 0.0),
        &v(1.0, 0.0, 0.0),
        &v(2.0, 0.0, 0.0),
        &v(3.0, 0.0, 0.0),
    );
    assert!((d - 1.0).abs() < 1e-15);
    // Degenerate: point to segment.
    let d = segment_distance(
        &v(0.5, 1.0, 0.0),
        &v(0.5, 1.0, 0.0),
        &v(0.0, 0.0, 0.0),
        &v(1.0, 0.0, 0.0),
    );
    assert!((d - 1.0).abs() < 1e-15);
    // Skew segments against a dense sampling.
    for (p1, q1, p2, q2) in [
        (
            v(0.1, 0.2, 0.0),
            v(1.3, -0.4, 1.9),
            v(-0.5, 0.9, 0.3),
            v(1.1, 0.1, 1.2),
        ),
        (
            v(1.6, 0.2, 0.0),
            v(0.8, 0.9, 1.35),
            v(-0.6, 1.5, 0.0),
            v(0.4, 1.1, 1.35),
        ),
    ] {
        let exact = segment_distance(&p1, &q1, &p2, &q2);
        let sampled = brute_force_distance(&p1, &q1, &p2, &q2);
        assert!(exact <= sampled + 1e-12);
        assert!(sampled - exact < 1e-4, "{exact} vs {sampled}");
    }
}
