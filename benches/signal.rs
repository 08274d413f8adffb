//! A one-hour drive signal through the whole preprocessing chain to a 500 Hz trajectory.
//!
//! Source: 1 h at 200 Hz (an IMU-rate log) of roll, pitch and heave with drift and noise.
//! Chain: detrend → high-pass heave 0.05 Hz (order 2) → low-pass 5 Hz (order 4) → resample to
//! 500 Hz → scale → crop → fade → control-point conversion. Target: ≤ 1 s.
//!
//! Also: pre-flight of a 120 s trajectory (60 001 samples) on the lab hexapod.

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rigd::config::RigConfig;
use rigd::signal::preflight::preflight;
use rigd::signal::synth::band_limited_noise;
use rigd::signal::{
    Dof, DofSet, Signal, SignalSpec, Step, Targets, Trajectory, steps::apply_steps,
};

fn source() -> Signal {
    let rate = 200.0;
    let n = 3600 * 200 + 1;
    let mut s = Signal::uniform(rate, n);
    let noise = band_limited_noise(n, rate, 0.01, 0.05, 8.0, 1).unwrap_or_default();
    for (dof, amp, f) in [
        (Dof::Roll, 0.02, 0.3),
        (Dof::Pitch, 0.01, 0.7),
        (Dof::Heave, 0.03, 1.1),
    ] {
        let x: Vec<f64> = s
            .time_s
            .iter()
            .zip(&noise)
            .map(|(t, e)| amp * (std::f64::consts::TAU * f * t).sin() + 1e-6 * t + amp * e)
            .collect();
        let _ = s.set_channel(dof, x);
    }
    s
}

fn chain() -> Vec<Step> {
    let heave = Targets::Only(DofSet::of(&[Dof::Heave]));
    vec![
        Step::Detrend {
            dofs: Targets::AllDriven,
        },
        Step::HighPass {
            dofs: heave,
            order: 2,
            cutoff_hz: 0.05,
        },
        Step::LowPass {
            dofs: Targets::AllDriven,
            order: 4,
            cutoff_hz: 5.0,
        },
        Step::Resample { rate_hz: None },
        Step::Scale {
            dofs: Targets::AllDriven,
            factor: 0.9,
        },
        Step::Crop {
            start_s: 1.0,
            end_s: Some(3599.0),
        },
        Step::Fade {
            dofs: Targets::AllDriven,
            fade_in_s: 5.0,
            fade_out_s: 5.0,
        },
    ]
}

fn bench(c: &mut Criterion) {
    let src = source();
    let steps = chain();
    let mut g = c.benchmark_group("signal");
    g.sample_size(10);
    g.bench_function("chain_1h_200hz_to_500hz", |b| {
        b.iter_batched(
            || src.clone(),
            |mut s| {
                if apply_steps(&mut s, &steps, 500.0).is_ok() {
                    Trajectory::from_signal(&s, 500.0, [0.0, 0.0, 1.0]).ok()
                } else {
                    None
                }
            },
            BatchSize::LargeInput,
        )
    });
    // Pre-flight of the shipped class D road (120 s at 500 Hz) on the lab hexapod.
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let cfg = RigConfig::load(&root.join("rig-configs/lab-hexapod.toml"));
    let tr = SignalSpec::load(&root.join("drive-signals/iso8608-class-d-7kmh.toml"))
        .and_then(|s| s.build());
    if let (Ok(cfg), Ok(tr)) = (cfg, tr) {
        g.bench_function("preflight_class_d_120s_500hz", |b| {
            b.iter(|| preflight(&tr, &cfg).passed())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
