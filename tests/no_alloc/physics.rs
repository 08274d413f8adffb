//! The per-tick parts of the model and the live metrics do not allocate: a counting global
//! allocator watches 10 000 steps.

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use crate::counting_alloc::allocations_during;

use rigd::metrics::{RunningComparison, RunningStats, WindowedRms};
use rigd::physics::{Interpolation, MountInput, SuspensionModel, SuspensionParams};

#[test]
fn model_step_and_live_metrics_do_not_allocate() {
    let mut model =
        SuspensionModel::new(SuspensionParams::initial(), 2e-3, Interpolation::Quadratic).unwrap();
    let mut window = WindowedRms::new(500).unwrap();
    let mut comparison = RunningComparison::new();
    let mut stats = RunningStats::new();
    model.reset_from_measured(0.05, 0.01);

    let (allocations, ()) = allocations_during(|| {
        for k in 0..10_000 {
            let t = k as f64 * 2e-3;
            let input = MountInput {
                roll_rad: 0.02 * (1.3 * t).sin(),
                roll_rate_rad_per_s: 0.026 * (1.3 * t).cos(),
                sway_rate_m_per_s: 0.01 * (0.7 * t).cos(),
                heave_rate_m_per_s: 0.05 * (2.1 * t).sin(),
            };
            let y = model.step(&input).unwrap();
            let measured = y.roll_rad + 1e-4 * (7.0 * t).sin();
            comparison.push(y.roll_rad, measured);
            window.push(y.roll_rad - measured);
            stats.push(y.disp_m);
            let _ =
                std::hint::black_box((comparison.rmse(), comparison.correlation(), window.rms()));
        }
    });
    assert_eq!(allocations, 0, "allocations during 10 000 ticks");
    assert_eq!(comparison.count(), 10_000);
    assert!(stats.rms().unwrap() > 0.0);
}
