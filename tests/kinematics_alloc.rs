//! The per-pose kinematics functions must not allocate (they run in the control tick). A
//! counting global allocator checks it: allocations made by this thread while a flag is set
//! are counted.

// Test code: a failed unwrap is a failed test. The allocator wrapper needs `unsafe impl`.
#![allow(clippy::unwrap_used, clippy::panic, unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use rigd::config::RigConfig;
use rigd::kinematics::{FkOptions, Hexapod, Pose};

struct Counting;

thread_local! {
    static TRACKING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards every call unchanged to the system allocator; the bookkeeping touches only
// const-initialised thread-locals, which do not allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if TRACKING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations<T>(f: impl FnOnce() -> T) -> usize {
    COUNT.with(|c| c.set(0));
    TRACKING.with(|t| t.set(true));
    let out = f();
    TRACKING.with(|t| t.set(false));
    drop(std::hint::black_box(out));
    COUNT.with(Cell::get)
}

#[test]
fn per_pose_functions_do_not_allocate() {
    let text = include_str!("../rig-configs/lab-hexapod.toml");
    let h = Hexapod::from_config(&RigConfig::from_toml_str("lab", text).unwrap());
    let pose = Pose::from_file_units([0.05, -0.03, 0.08, 5.0, -3.0, 4.0]);
    let far = Pose::from_file_units([0.0, 0.0, 0.2, 15.0, 0.0, 0.0]);
    let yaw80 = Pose::from_file_units([0.0, 0.0, 0.0, 0.0, 0.0, 80.0]);
    let legs = h.inverse(&pose);
    let mut nan = Pose::NEUTRAL;
    nan.pitch_rad = f64::NAN;
    let cases: [(&str, usize); 12] = [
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
