//! The suspension model against the figures of suspension-model.md (sections 5.4, 6, 8, 9).

// Test code: a failed unwrap is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f64::consts::PI;

use proptest::prelude::*;
use rigd::physics::geometry::lateral_absorber;
use rigd::physics::integrate::{
    AccelStepInputs, StepInputs, rk4_acceleration_step, rk4_momentum_step,
};
use rigd::physics::model::{acceleration_rhs, fixed_base_energy_j, momentum_rhs};
use rigd::physics::response::{ResponseFigures, analyse_free_response};
use rigd::physics::*;

fn sets() -> [(&'static str, SuspensionParams); 2] {
    [
        ("initial", SuspensionParams::initial()),
        ("optimum", SuspensionParams::optimum()),
    ]
}

fn close(what: &str, actual: f64, expected: f64, tol: f64) {
    assert!(
        (actual - expected).abs() <= tol,
        "{what}: {actual} differs from {expected} by more than {tol}"
    );
}

// ---------------------------------------------------------------------------------------
// Analytic excitations

/// Quintic fade-in w(τ) = 10τ³ − 15τ⁴ + 6τ⁵ over `ramp_s`, with its first two derivatives.
fn fade(t: f64, ramp_s: f64) -> [f64; 3] {
    if t >= ramp_s {
        return [1.0, 0.0, 0.0];
    }
    let u = t / ramp_s;
    [
        u * u * u * (10.0 - 15.0 * u + 6.0 * u * u),
        30.0 * u * u * (1.0 - u) * (1.0 - u) / ramp_s,
        60.0 * u * (1.0 - 3.0 * u + 2.0 * u * u) / (ramp_s * ramp_s),
    ]
}

/// A faded-in sum of sines: value, first and second derivative at `t`.
#[derive(Clone)]
struct Channel(Vec<(f64, f64, f64)>); // (amplitude, frequency Hz, phase rad)

impl Channel {
    /// `n` components between 0.05 and `f_max_hz` with RMS ≈ `rms`, amplitudes ∝ 1/(1 + f)²,
    /// from a fixed seed.
    fn random(seed: u64, n: usize, f_max_hz: f64, rms: f64) -> Self {
        let mut state = seed;
        let mut next = || {
            // 64-bit LCG (Knuth's MMIX constants); plenty for test signals.
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut comps: Vec<(f64, f64, f64)> = (0..n)
            .map(|_| {
                let f = 0.05 + (f_max_hz - 0.05) * next();
                // Amplitudes fall with frequency, as in field mount motion.
                (1.0 / ((1.0 + f) * (1.0 + f)), f, 2.0 * PI * next())
            })
            .collect();
        let power: f64 = comps.iter().map(|c| 0.5 * c.0 * c.0).sum();
        for c in &mut comps {
            c.0 *= rms / power.sqrt();
        }
        Self(comps)
    }

    fn eval(&self, t: f64) -> [f64; 3] {
        let mut s = [0.0; 3];
        for &(a, f, p) in &self.0 {
            let w = 2.0 * PI * f;
            let (sn, cs) = (w * t + p).sin_cos();
            s[0] += a * sn;
            s[1] += a * w * cs;
            s[2] -= a * w * w * sn;
        }
        let [w0, w1, w2] = fade(t, 5.0);
        [
            w0 * s[0],
            w1 * s[0] + w0 * s[1],
            w2 * s[0] + 2.0 * w1 * s[1] + w0 * s[2],
        ]
    }
}

/// Support-frame roll and pivot sway/heave, each a faded-in sum of sines up to 3 Hz.
struct Excitation {
    roll: Channel,
    sway: Channel,
    heave: Channel,
}

impl Excitation {
    /// Roll about O plus vertical pivot motion (section 9's "random" case).
    fn roll_and_heave() -> Self {
        Self {
            roll: Channel::random(1, 12, 3.0, 1.0_f64.to_radians()),
            sway: Channel(Vec::new()),
            heave: Channel::random(2, 12, 3.0, 0.03),
        }
    }

    /// Roll, sway and heave together.
    fn combined() -> Self {
        Self {
            sway: Channel::random(3, 10, 3.0, 0.02),
            ..Self::roll_and_heave()
        }
    }

    fn input(&self, t: f64) -> MountInput {
        let r = self.roll.eval(t);
        MountInput {
            roll_rad: r[0],
            roll_rate_rad_per_s: r[1],
            sway_rate_m_per_s: self.sway.eval(t)[1],
            heave_rate_m_per_s: self.heave.eval(t)[1],
        }
    }

    fn accel_input(&self, t: f64) -> MountAccelInput {
        let r = self.roll.eval(t);
        MountAccelInput {
            roll_rad: r[0],
            roll_rate_rad_per_s: r[1],
            sway_accel_m_per_s2: self.sway.eval(t)[2],
            heave_accel_m_per_s2: self.heave.eval(t)[2],
        }
    }
}

/// RK4 on the momentum form with the inputs evaluated analytically at each stage; returns
/// (θ, u) every `every` steps, starting with t = 0.
fn analytic_run(
    p: &SuspensionParams,
    ex: &Excitation,
    h: f64,
    steps: usize,
    every: usize,
) -> (Vec<f64>, Vec<f64>) {
    let mut x = BoomState::equilibrium(p)
        .to_momentum(p, &ex.input(0.0))
        .to_array();
    let (mut theta, mut u) = (vec![x[0]], vec![p.s0_m - x[1]]);
    for k in 0..steps {
        let t = k as f64 * h;
        let inputs = StepInputs {
            start: ex.input(t),
            half: ex.input(t + 0.5 * h),
            end: ex.input(t + h),
        };
        x = rk4_momentum_step(p, &x, h, &inputs);
        if (k + 1) % every == 0 {
            theta.push(x[0]);
            u.push(p.s0_m - x[1]);
        }
    }
    (theta, u)
}

/// max|a − b| / max|b|.
fn relative_error(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let err = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    err / b.iter().map(|v| v.abs()).fold(0.0, f64::max)
}

// ---------------------------------------------------------------------------------------
// Section 5.4 self-checks

#[test]
fn equilibrium_at_rest_gives_zero_rates() {
    for (name, p) in sets() {
        let x = [0.0, p.s0_m, 0.0, 0.0];
        assert_eq!(
            momentum_rhs(&p, &x, &MountInput::AT_REST),
            [0.0; 4],
            "{name}"
        );
        assert_eq!(
            acceleration_rhs(&p, &x, &MountAccelInput::default()),
            [0.0; 4],
            "{name}"
        );
        // And a model fed a level frame at rest stays exactly there.
        let mut m = SuspensionModel::new(p, 1e-3, Interpolation::Quadratic).unwrap();
        for _ in 0..1000 {
            let y = m.step(&MountInput::AT_REST).unwrap();
            assert_eq!((y.roll_rad, y.disp_m), (0.0, 0.0));
        }
    }
}

proptest! {
    #[test]
    fn geometric_derivatives_match_finite_differences(
        theta in -0.5f64..0.5, s in 0.9f64..1.3, phi in -0.4f64..0.4,
    ) {
        let p = SuspensionParams::initial();
        // Fourth-order central stencil: truncation ~h⁴ and round-off ~1e-16/h both stay far
        // below the tolerance even where a short absorber makes L strongly curved.
        let h = 1e-4;
        let l = |t: f64, s: f64, f: f64| lateral_absorber(&p, t, s, f).length_m;
        let g = lateral_absorber(&p, theta, s, phi);
        // Where the boom is tilted so far against the frame that the absorber collapses
        // (L → 0, far beyond its end stops), L has a kink and no derivative to compare.
        prop_assume!(g.length_m > 0.05);
        let diff = |f: &dyn Fn(f64) -> f64| {
            (-f(2.0 * h) + 8.0 * f(h) - 8.0 * f(-h) + f(-2.0 * h)) / (12.0 * h)
        };
        let d_theta = diff(&|e| l(theta + e, s, phi));
        let d_s = diff(&|e| l(theta, s + e, phi));
        let d_phi = diff(&|e| l(theta, s, phi + e));
        prop_assert!((g.dl_dtheta_m_per_rad - d_theta).abs() < 1e-8);
        prop_assert!((g.dl_ds - d_s).abs() < 1e-8);
        prop_assert!((g.dl_dphi_m_per_rad - d_phi).abs() < 1e-8);
    }
}

#[test]
fn energy_is_conserved_without_dampers() {
    // 30 s of large motion from θ0 = 8.6°, released from the along-rod equilibrium.
    for (name, p) in sets() {
        let p = p.without_damping();
        let start = roll_release_state(&p, 8.6_f64.to_radians()).unwrap();
        let e_rest = fixed_base_energy_j(&p, &BoomState::equilibrium(&p));
        let e0 = fixed_base_energy_j(&p, &start);
        let mut m = SuspensionModel::new(p, 5e-4, Interpolation::Quadratic).unwrap();
        m.reset(start);
        let mut drift = 0.0_f64;
        let mut lowest_roll = 0.0_f64;
        for _ in 0..=60_000 {
            let y = m.step(&MountInput::AT_REST).unwrap();
            lowest_roll = lowest_roll.min(y.roll_rad);
            drift = drift.max((fixed_base_energy_j(&p, &m.boom_state()) - e0).abs());
        }
        // Undamped, the boom swings through to nearly −8.6°: the motion really is large.
        assert!(lowest_roll < -8.0_f64.to_radians(), "{name}: {lowest_roll}");
        let swing = e0 - e_rest;
        assert!(swing > 500.0, "{name}: {swing} J");
        // The doc's reference integrator drifted 8e-9 J out of ≈ 6 kJ; RK4 at 0.5 ms does
        // better still (≈ 5e-11 J).
        assert!(drift < 8e-9, "{name}: drift {drift:e} J");
        assert!(
            drift / swing < 1e-11,
            "{name}: drift {drift:e} J of {swing} J"
        );
    }
}

#[test]
fn momentum_and_acceleration_forms_agree_under_combined_inputs() {
    let ex = Excitation::combined();
    let h = 1e-3;
    for (name, p) in sets() {
        let mut xm = BoomState::equilibrium(&p)
            .to_momentum(&p, &ex.input(0.0))
            .to_array();
        let mut xa = BoomState::equilibrium(&p).to_array();
        let (mut tm, mut ta, mut um, mut ua) = (vec![], vec![], vec![], vec![]);
        for k in 0..30_000 {
            let t = k as f64 * h;
            let mi = StepInputs {
                start: ex.input(t),
                half: ex.input(t + 0.5 * h),
                end: ex.input(t + h),
            };
            let ai = AccelStepInputs {
                start: ex.accel_input(t),
                half: ex.accel_input(t + 0.5 * h),
                end: ex.accel_input(t + h),
            };
            xm = rk4_momentum_step(&p, &xm, h, &mi);
            xa = rk4_acceleration_step(&p, &xa, h, &ai);
            tm.push(xm[0]);
            ta.push(xa[0]);
            um.push(p.s0_m - xm[1]);
            ua.push(p.s0_m - xa[1]);
        }
        // The motion is substantial: several tenths of a degree and tens of millimetres.
        assert!(
            ta.iter().fold(0.0_f64, |a, v| a.max(v.abs())) > 0.005,
            "{name}"
        );
        assert!(
            ua.iter().fold(0.0_f64, |a, v| a.max(v.abs())) > 0.01,
            "{name}"
        );
        let (et, eu) = (relative_error(&tm, &ta), relative_error(&um, &ua));
        assert!(et < 1e-9 && eu < 1e-9, "{name}: θ {et:e}, u {eu:e}");
        // The velocities agree too (recovered from the momenta).
        let end = MomentumState::from_array(&xm).to_boom_state(&p, &ex.input(30.0));
        close("θ̇ at 30 s", end.theta_rate_rad_per_s, xa[2], 1e-9);
        close("ṡ at 30 s", end.s_rate_m_per_s, xa[3], 1e-9);
    }
}

// ---------------------------------------------------------------------------------------
// Section 6: linear modes

#[test]
fn linear_modes_match_section_6() {
    let rows = [
        // set, roll (ω_n, f_n, ζ, T_d, overshoot), vertical (ω_n, f_n, ζ, T_d, overshoot)
        (
            SuspensionParams::initial(),
            [1.41717, 0.22555, 0.26737, 4.601, 0.418],
            [3.80394, 0.60542, 0.72802, 2.409, 0.0356],
        ),
        (
            SuspensionParams::optimum(),
            [1.30490, 0.20768, 0.35868, 5.158, 0.299],
            [3.34225, 0.53193, 0.95377, 6.255, 0.00005],
        ),
    ];
    for (p, roll, vert) in rows {
        let m = linear_modes(&p);
        for (mode, e) in [(m.roll, roll), (m.vertical, vert)] {
            close("ω_n", mode.natural_freq_rad_per_s, e[0], 5e-6);
            close("f_n", mode.natural_freq_hz, e[1], 5e-6);
            close("ζ", mode.damping_ratio, e[2], 5e-6);
            close("T_d", mode.damped_period_s.unwrap(), e[3], 5e-4);
            close("overshoot", mode.first_overshoot.unwrap(), e[4], 5e-4);
        }
    }
    let m = linear_modes(&SuspensionParams::initial());
    close("roll f_d", m.roll.damped_freq_hz.unwrap(), 0.21734, 5e-6);
    close(
        "vertical f_d",
        m.vertical.damped_freq_hz.unwrap(),
        0.41505,
        5e-6,
    );
    let m = linear_modes(&SuspensionParams::optimum());
    close("roll f_d", m.roll.damped_freq_hz.unwrap(), 0.19386, 5e-6);
    close(
        "vertical f_d",
        m.vertical.damped_freq_hz.unwrap(),
        0.15987,
        5e-6,
    );
}

#[test]
fn numerical_jacobian_reproduces_the_linear_modes() {
    for (name, p) in sets() {
        let a = linear_modes(&p);
        let j = jacobian_modes(&p);
        assert!(
            j.relative_coupling < 1e-9,
            "{name}: coupling {}",
            j.relative_coupling
        );
        for (x, y) in [(a.roll, j.roll), (a.vertical, j.vertical)] {
            close("f_n", y.natural_freq_hz, x.natural_freq_hz, 1e-9);
            close("ζ", y.damping_ratio, x.damping_ratio, 1e-9);
            close("stiffness", y.stiffness / x.stiffness, 1.0, 1e-9);
        }
        // The full 4×4 Jacobian's eigenvalues are the two modes' eigenvalues.
        for want in a
            .roll
            .eigenvalues()
            .into_iter()
            .chain(a.vertical.eigenvalues())
        {
            let nearest = j
                .eigenvalues
                .iter()
                .map(|z| (z - want).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 1e-8,
                "{name}: eigenvalue {want} missing ({nearest:e})"
            );
        }
    }
}

/// Steady-state amplitude of `x` (sampled every `dt` s) at `f_hz`, over whole periods from
/// `from_s` on.
fn amplitude_at(x: &[f64], dt: f64, f_hz: f64, from_s: f64) -> f64 {
    let w = 2.0 * PI * f_hz;
    let start = (from_s / dt) as usize;
    let periods = (((x.len() - start) as f64 * dt) * f_hz).floor();
    let n = (periods / f_hz / dt).round() as usize;
    let (mut a, mut b) = (0.0, 0.0);
    for (k, v) in x[start..start + n].iter().enumerate() {
        let t = (start + k) as f64 * dt;
        a += v * (w * t).sin();
        b += v * (w * t).cos();
    }
    2.0 * (a * a + b * b).sqrt() / n as f64
}

#[test]
fn small_amplitude_response_matches_the_linear_frequency_response_table() {
    // Section 6 table: |θ/φ_v| and |u/z_v| for the initial set, |θ/φ_v| for the optimum.
    let dt = 1e-3;
    let cases = [
        (SuspensionParams::initial(), "roll", 0.2, 1.88),
        (SuspensionParams::initial(), "roll", 1.0, 0.134),
        (SuspensionParams::optimum(), "roll", 0.3, 0.883),
        (SuspensionParams::initial(), "heave", 0.5, 0.548),
        (SuspensionParams::optimum(), "heave", 1.0, 0.805),
    ];
    for (p, channel, f, expected) in cases {
        // Small amplitudes (1 mrad, 1 mm), so the nonlinear model is effectively linear.
        let amp = 1e-3;
        let w = 2.0 * PI * f;
        let mut m = SuspensionModel::new(p, dt, Interpolation::Quadratic).unwrap();
        let mut out = Vec::new();
        for k in 0..60_000 {
            let t = k as f64 * dt;
            let mut input = MountInput::AT_REST;
            if channel == "roll" {
                input.roll_rad = amp * (w * t).sin();
                input.roll_rate_rad_per_s = amp * w * (w * t).cos();
            } else {
                input.heave_rate_m_per_s = amp * w * (w * t).cos();
            }
            let y = m.step(&input).unwrap();
            out.push(if channel == "roll" {
                y.roll_rad
            } else {
                y.disp_m
            });
        }
        let gain = amplitude_at(&out, dt, f, 40.0) / amp;
        let tol = 0.006 * expected;
        close(&format!("{channel} gain at {f} Hz"), gain, expected, tol);
    }
}

// ---------------------------------------------------------------------------------------
// Section 8: releases

fn release(p: &SuspensionParams, x0: BoomState) -> (ResponseFigures, ResponseFigures) {
    let dt = 1e-3;
    let r = free_response(p, x0, 20.0, dt).unwrap();
    let deg: Vec<f64> = r.roll_rad.iter().map(|v| v.to_degrees()).collect();
    let mm: Vec<f64> = r.disp_m.iter().map(|v| v * 1e3).collect();
    (
        analyse_free_response(&deg, dt, 1e-9, 0.05),
        analyse_free_response(&mm, dt, 1e-9, 0.05),
    )
}

#[test]
fn roll_release_initial_states_match_section_8_1() {
    let theta0 = 5.7_f64.to_radians();
    assert_eq!(theta0, 0.09948376736367678);
    let i = roll_release_state(&SuspensionParams::initial(), theta0).unwrap();
    let o = roll_release_state(&SuspensionParams::optimum(), theta0).unwrap();
    close("initial s", i.s_m, 1.0802385670893564, 1e-14);
    close("optimum s", o.s_m, 1.0788490428115856, 1e-14);
    close(
        "initial u0 mm",
        i.displacement_m(&SuspensionParams::initial()) * 1e3,
        19.761,
        5e-4,
    );
    close(
        "optimum u0 mm",
        o.displacement_m(&SuspensionParams::optimum()) * 1e3,
        21.151,
        5e-4,
    );
    assert_eq!((i.theta_rate_rad_per_s, i.s_rate_m_per_s), (0.0, 0.0));
}

struct RollReleaseRow {
    extrema: [(f64, f64); 4], // (time s, value °)
    zero_crossings: [f64; 4],
    period_s: f64,
    log_decrement: f64,
    zeta: f64,
    settle_s: f64,
    u_extrema: [(f64, f64); 4], // (time s, value mm)
    u_settle_s: f64,
}

#[test]
fn roll_release_matches_section_8_2() {
    let rows = [
        (
            SuspensionParams::initial(),
            RollReleaseRow {
                extrema: [
                    (2.314, -2.378),
                    (4.619, 0.993),
                    (6.921, -0.415),
                    (9.221, 0.174),
                ],
                zero_crossings: [1.358, 3.667, 5.968, 8.269],
                period_s: 4.610,
                log_decrement: 1.745,
                zeta: 0.268,
                settle_s: 7.54,
                u_extrema: [(1.578, -0.90), (2.643, 6.81), (3.926, -0.28), (4.882, 0.88)],
                u_settle_s: 3.50,
            },
        ),
        (
            SuspensionParams::optimum(),
            RollReleaseRow {
                extrema: [
                    (2.591, -1.705),
                    (5.172, 0.510),
                    (7.751, -0.152),
                    (10.33, 0.046),
                ],
                zero_crossings: [1.600, 4.183, 6.763, 9.342],
                period_s: 5.163,
                log_decrement: 2.414,
                zeta: 0.359,
                settle_s: 6.03,
                u_extrema: [(1.890, 0.55), (2.909, 3.24), (4.556, 0.05), (5.468, 0.23)],
                u_settle_s: 3.78,
            },
        ),
    ];
    for (p, row) in rows {
        let x0 = roll_release_state(&p, 5.7_f64.to_radians()).unwrap();
        let (roll, disp) = release(&p, x0);
        for (e, (t, v)) in roll.extrema.iter().zip(row.extrema) {
            close("roll extremum time", e.time_s, t, 6e-4);
            close("roll extremum", e.value, v, 6e-4);
        }
        for (z, t) in roll.zero_crossings_s.iter().zip(row.zero_crossings) {
            close("roll zero crossing", *z, t, 6e-4);
        }
        close(
            "first overshoot fraction",
            roll.extrema[0].value / 5.7,
            row.extrema[0].1 / 5.7,
            1e-4,
        );
        close(
            "damped period",
            roll.damped_period_s.unwrap(),
            row.period_s,
            6e-4,
        );
        close(
            "log decrement",
            roll.log_decrement.unwrap(),
            row.log_decrement,
            6e-4,
        );
        close(
            "ζ from decrement",
            roll.damping_ratio.unwrap(),
            row.zeta,
            6e-4,
        );
        close(
            "roll settling",
            roll.settling_time_s.unwrap(),
            row.settle_s,
            6e-3,
        );
        close("u0", disp.initial_value, x0.displacement_m(&p) * 1e3, 1e-12);
        for (e, (t, v)) in disp.extrema.iter().zip(row.u_extrema) {
            close("u extremum time", e.time_s, t, 6e-4);
            close("u extremum", e.value, v, 6e-3);
        }
        close(
            "u settling",
            disp.settling_time_s.unwrap(),
            row.u_settle_s,
            6e-3,
        );
    }
    // The optimum's u never crosses zero during the release.
    let p = SuspensionParams::optimum();
    let (_, disp) = release(&p, roll_release_state(&p, 5.7_f64.to_radians()).unwrap());
    assert!(
        disp.zero_crossings_s.is_empty(),
        "{:?}",
        disp.zero_crossings_s
    );
}

#[test]
fn heave_release_matches_section_8_3() {
    let p = SuspensionParams::initial();
    let (roll, disp) = release(&p, heave_release_state(&p, 0.050).unwrap());
    close("u0", disp.initial_value, 50.0, 1e-9);
    close("first zero crossing", disp.zero_crossings_s[0], 0.918, 6e-4);
    close("undershoot", disp.extrema[0].value, -1.764, 6e-4);
    close("undershoot time", disp.extrema[0].time_s, 1.207, 6e-4);
    close("next extremum", disp.extrema[1].value, 0.063, 6e-4);
    close("next extremum time", disp.extrema[1].time_s, 2.410, 6e-4);
    close("period", disp.damped_period_s.unwrap(), 2.41, 6e-3);
    close("log decrement", disp.log_decrement.unwrap(), 6.68, 6e-3);
    close("ζ", disp.damping_ratio.unwrap(), 0.728, 6e-4);
    close(
        "settling (2.5 mm)",
        disp.settling_time_s.unwrap(),
        0.80,
        6e-3,
    );
    // The one-sided lateral absorber rolls the boom slightly.
    close("roll dip", roll.extrema[0].value, -0.0009, 6e-5);
    close("roll dip time", roll.extrema[0].time_s, 0.22, 6e-3);
    let peak = roll.peak_extremum().unwrap();
    close("induced roll peak", peak.value, 0.0128, 6e-5);
    close("induced roll peak time", peak.time_s, 1.39, 6e-3);

    let p = SuspensionParams::optimum();
    let (roll, disp) = release(&p, heave_release_state(&p, 0.050).unwrap());
    close("first zero crossing", disp.zero_crossings_s[0], 2.81, 6e-3);
    close("undershoot", disp.extrema[0].value, -0.0025, 6e-5);
    close("undershoot time", disp.extrema[0].time_s, 3.12, 6e-3);
    close(
        "settling (2.5 mm)",
        disp.settling_time_s.unwrap(),
        1.32,
        6e-3,
    );
    let peak = roll.peak_extremum().unwrap();
    close("induced roll peak", peak.value, 0.0186, 6e-5);
    close("induced roll peak time", peak.time_s, 1.50, 6e-3);
}

// ---------------------------------------------------------------------------------------
// Section 9: the streaming integrator

/// Streams analytic samples at step `h` into the model and returns (θ, u) per sample.
fn streamed(
    p: &SuspensionParams,
    ex: &Excitation,
    h: f64,
    n: usize,
    interpolation: Interpolation,
) -> (Vec<f64>, Vec<f64>) {
    let mut m = SuspensionModel::new(*p, h, interpolation).unwrap();
    let (mut theta, mut u) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for k in 0..n {
        let y = m.step(&ex.input(k as f64 * h)).unwrap();
        theta.push(y.roll_rad);
        u.push(y.disp_m);
    }
    (theta, u)
}

#[test]
fn rk4_with_analytic_inputs_converges_to_a_fine_reference() {
    let ex = Excitation::roll_and_heave();
    for (name, p) in sets() {
        let (rt, ru) = analytic_run(&p, &ex, 2.5e-4, 240_000, 4);
        let (t, u) = analytic_run(&p, &ex, 1e-3, 60_000, 1);
        let (et, eu) = (relative_error(&t, &rt), relative_error(&u, &ru));
        assert!(et < 1e-9 && eu < 1e-9, "{name}: θ {et:e}, u {eu:e}");
    }
}

#[test]
fn streaming_stepper_meets_section_9_tolerances() {
    let ex = Excitation::roll_and_heave();
    for (name, p) in sets() {
        // Reference: RK4 with analytic inputs at a quarter of the step.
        let (rt, ru) = analytic_run(&p, &ex, 2.5e-4, 240_000, 4);
        let (qt, qu) = streamed(&p, &ex, 1e-3, 60_001, Interpolation::Quadratic);
        let (lt, lu) = streamed(&p, &ex, 1e-3, 60_001, Interpolation::Linear);
        let (eqt, equ) = (relative_error(&qt, &rt), relative_error(&qu, &ru));
        let (elt, elu) = (relative_error(&lt, &rt), relative_error(&lu, &ru));
        // Acceptance: 1e-6 quadratic, 1e-5 linear; the doc measured ≈1e-9/1e-8 and ≈5e-7/2e-6.
        assert!(
            eqt < 1e-7 && equ < 1e-7,
            "{name} quadratic: θ {eqt:e}, u {equ:e}"
        );
        assert!(
            elt < 1e-5 && elu < 1e-5,
            "{name} linear: θ {elt:e}, u {elu:e}"
        );
        assert!(
            elt > 10.0 * eqt && elu > 10.0 * equ,
            "{name}: quadratic should be far better"
        );
        // At 500 Hz (the default control rate) the quadratic scheme still meets 1e-6.
        let (rt2, ru2) = analytic_run(&p, &ex, 2.5e-4, 240_000, 8);
        let (qt2, qu2) = streamed(&p, &ex, 2e-3, 30_001, Interpolation::Quadratic);
        let (e2t, e2u) = (relative_error(&qt2, &rt2), relative_error(&qu2, &ru2));
        assert!(
            e2t < 1e-6 && e2u < 1e-6,
            "{name} 2 ms: θ {e2t:e}, u {e2u:e}"
        );
    }
}

#[test]
fn offline_series_run_matches_the_analytic_run() {
    // Positions sampled at 1 kHz, rates by central differences, same stepper.
    let ex = Excitation::combined();
    let p = SuspensionParams::initial();
    let h = 1e-3;
    let n = 30_001;
    let at = |c: &Channel| -> Vec<f64> { (0..n).map(|k| c.eval(k as f64 * h)[0]).collect() };
    let series =
        MountSeries::from_samples("test", 0.0, h, at(&ex.roll), at(&ex.sway), at(&ex.heave))
            .unwrap();
    let run = simulate_series(&p, &series, BoomState::equilibrium(&p)).unwrap();
    let (rt, ru) = analytic_run(&p, &ex, h, n - 1, 1);
    let (et, eu) = (
        relative_error(&run.roll_rad, &rt),
        relative_error(&run.disp_m, &ru),
    );
    assert!(et < 1e-4 && eu < 1e-4, "θ {et:e}, u {eu:e}");
    let summary = SimulationSummary::of(&series, &run).unwrap();
    assert_eq!(summary.samples, n);
    close("duration", summary.duration_s, 30.0, 1e-9);
    assert!(summary.boom_roll_deg.rms > 0.1 && summary.boom_disp_mm.rms > 5.0);
}

#[test]
fn platform_roll_about_a_point_below_the_pivot_drives_the_pendulum_sideways() {
    // Platform roll about M, with O 1 m above M (section 5.3). Driving the model through
    // `pivot_motion` must equal driving it with the pivot motion written out by hand,
    // y_v = −d sin φ, z_v = d (cos φ − 1); and the sideways swing of O changes the boom's
    // response compared with the same roll about O itself.
    let p = SuspensionParams::initial();
    let d = 1.0;
    let w = 2.0 * PI * 0.5;
    let platform = |t: f64| {
        let [f0, f1, _] = fade(t, 5.0);
        PlatformRollPlaneMotion {
            roll_rad: 0.02 * f0 * (w * t).sin(),
            roll_rate_rad_per_s: 0.02 * (f1 * (w * t).sin() + f0 * w * (w * t).cos()),
            ..Default::default()
        }
    };
    let run = |input_at: &dyn Fn(f64) -> MountInput| {
        let mut m = SuspensionModel::new(p, 1e-3, Interpolation::Quadratic).unwrap();
        (0..20_000)
            .map(|k| m.step(&input_at(k as f64 * 1e-3)).unwrap().roll_rad)
            .collect::<Vec<f64>>()
    };
    let offset = PivotOffset {
        d_y_m: 0.0,
        d_z_m: d,
    };
    let via_mount = run(&|t| pivot_motion(&offset, &platform(t)).to_input());
    let by_hand = run(&|t| {
        let m = platform(t);
        MountInput {
            roll_rad: m.roll_rad,
            roll_rate_rad_per_s: m.roll_rate_rad_per_s,
            sway_rate_m_per_s: -d * m.roll_rad.cos() * m.roll_rate_rad_per_s,
            heave_rate_m_per_s: -d * m.roll_rad.sin() * m.roll_rate_rad_per_s,
        }
    });
    let about_o = run(&|t| pivot_motion(&PivotOffset::default(), &platform(t)).to_input());
    assert!(relative_error(&via_mount, &by_hand) < 1e-12);
    assert!(relative_error(&about_o, &via_mount) > 0.03);
}
