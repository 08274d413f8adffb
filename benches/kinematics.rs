//! Per-pose costs of the kinematics on the reference rig: IK, warm FK (previous 500 Hz tick as
//! start), cold FK (from neutral), the workspace check and its parts.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rigd::config::RigConfig;
use rigd::kinematics::{FkOptions, Hexapod, Pose};

// Bench setup on the shipped config: a broken config should stop the bench loudly.
#[allow(clippy::panic)]
fn hexapod() -> Hexapod {
    let text = include_str!("../rig-configs/lab-hexapod.toml");
    match RigConfig::from_toml_str("lab-hexapod.toml", text) {
        Ok(cfg) => Hexapod::from_config(&cfg),
        Err(e) => panic!("{e}"),
    }
}

fn bench(c: &mut Criterion) {
    let h = hexapod();
    // Worked example 7 (combined pose) and the pose one 500 Hz tick later at 0.3 m/s heave
    // and 10 °/s roll.
    let pose = Pose::from_file_units([0.05, -0.03, 0.08, 5.0, -3.0, 4.0]);
    let mut next = pose;
    next.heave_m += 0.3 / 500.0;
    next.roll_rad += (10.0_f64 / 500.0).to_radians();
    let legs = h.inverse(&pose);
    let next_legs = h.inverse(&next);

    c.bench_function("ik", |b| b.iter(|| h.inverse(black_box(&pose))));
    c.bench_function("ik_full", |b| b.iter(|| h.inverse_full(black_box(&pose))));
    c.bench_function("pose_jacobian", |b| {
        b.iter(|| h.pose_jacobian(black_box(&pose)))
    });
    c.bench_function("fk_warm_previous_tick_realtime", |b| {
        b.iter(|| {
            h.forward(
                black_box(&next_legs),
                black_box(&pose),
                &FkOptions::REALTIME,
            )
        })
    });
    c.bench_function("fk_warm_previous_tick_reference", |b| {
        b.iter(|| {
            h.forward(
                black_box(&next_legs),
                black_box(&pose),
                &FkOptions::REFERENCE,
            )
        })
    });
    c.bench_function("fk_cold_from_neutral_reference", |b| {
        b.iter(|| h.forward(black_box(&legs), &Pose::NEUTRAL, &FkOptions::REFERENCE))
    });
    c.bench_function("workspace_check", |b| b.iter(|| h.check(black_box(&pose))));
    c.bench_function("conditioning_svd", |b| {
        b.iter(|| h.conditioning(black_box(&pose)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
