//! The per-pose kinematics functions must not allocate (they run in the control tick). A
//! counting global allocator checks it: allocations made by this thread while a flag is set
//! are counted.

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::panic)]

use crate::counting_alloc::allocations_during;

use rigd::config::RigConfig;
use rigd::kinematics::{FkOptions, Hexapod, Pose};

/// Allocations made by `f` on this thread.
fn allocations<T>(f: impl FnOnce() -> T) -> u64 {
    allocations_during(f).0
}

#[test]
fn per_pose_functions_do_not_allocate() {
    let text = include_str!("../../rig-configs/lab-hexapod.toml");
    let h = Hexapod::from_config(&RigConfig::from_toml_str("lab", text).unwrap());
    let pose = Pose::from_file_units([0.05, -0.03, 0.08, 5.0, -3.0, 4.0]);
    let far = Pose::from_file_units([0.0, 0.0, 0.2, 15.0, 0.0, 0.0]);
    let yaw80 = Pose::from_file_units([0.0, 0.0, 0.0, 0.0, 0.0, 80.0]);
    let legs = h.inverse(&pose);
    let mut nan = Pose::NEUTRAL;
    nan.pitch_rad = f64::NAN;
    let cases: [(&str, u64); 12] = [
        ("inverse", allocations(|| h.inverse(&pose))),
        ("inverse_full", allocations(|| h.inverse_full(&pose))),
        ("twist_jacobian", allocations(|| h.twist_jacobian(&pose))),
        ("pose_jacobian", allocations(|| h.pose_jacobian(&pose))),
        ("conditioning", allocations(|| h.conditioning(&pose))),
        ("check", allocations(|| h.check(&far))),
        ("check non-finite", allocations(|| h.check(&nan))),
        (
            "forward cold",
            allocations(|| h.forward(&legs, &Pose::NEUTRAL, &FkOptions::REFERENCE)),
        ),
        (
            "forward warm",
            allocations(|| h.forward(&legs, &pose, &FkOptions::REALTIME)),
        ),
        (
            "forward infeasible",
            allocations(|| {
                h.forward(
                    &[1.0, 3.5, 1.7, 1.7, 1.7, 1.7],
                    &Pose::NEUTRAL,
                    &FkOptions::REFERENCE,
                )
            }),
        ),
        (
            "forward ill-conditioned",
            allocations(|| h.forward(&h.inverse(&yaw80), &yaw80, &FkOptions::REFERENCE)),
        ),
        (
            "violation iteration",
            allocations(|| h.check(&far).violations.iter().count()),
        ),
    ];
    for (name, n) in cases {
        assert_eq!(n, 0, "{name} allocated {n} times");
    }
    // The counter itself works.
    assert!(allocations(|| vec![1u8; 16]) >= 1);
}
