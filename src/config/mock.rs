//! The `[mock]` section: how the mock rig simulates the hardware. Only the mock backend
//! reads it (a hardware config may carry it for offline runs); without it every key has the
//! default documented on [`MockConfig::default`].
//!
//! ```toml
//! [mock]
//! drive_natural_frequency_hz = 15.0   # closed position loop of each simulated drive
//! drive_damping_ratio = 0.9
//! drive_velocity_feedforward = 1.0    # gain on the demand's slope (CSP servo tuning)
//!
//! [mock.boom]                          # the boom "truth", may differ from [suspension]
//! parameters = "optimum"               # given: start from this set, model overrides dropped
//! pivot_friction_torque_n_m = 30.0     # Coulomb-like pivot friction, smoothed by tanh
//! pivot_friction_smoothing_deg_per_s = 0.3
//! [mock.boom.overrides]
//! k_lat = 27048.0                      # e.g. 5 % stiffer than Table 1
//!
//! [mock.imu]
//! attitude_noise_deg = 0.01            # 1σ on each Euler angle
//! gyro_noise_deg_per_s = 0.05
//! roll_bias_deg = 0.02
//! latency_ms = 5.0
//! seed = 1
//!
//! [mock.lvdt]
//! noise_mm = 0.05                      # 1σ, turned into volts by the calibration
//! rest_position_mm = 0.0               # LVDT reading with the boom at rest
//! latency_ms = 0.0
//! seed = 2
//! ```

use super::raw::{RawMock, RawMockBoom, RawMockImu, RawMockLvdt};
use super::validate::{Checker, overrides};
use super::{SuspensionConfig, SuspensionOverrides, SuspensionParameterSet};

/// Largest accepted sensor latency, ms.
pub const MAX_SENSOR_LATENCY_MS: f64 = 1000.0;

/// The mock rig's simulation settings (`[mock]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MockConfig {
    /// Natural frequency of each simulated drive's closed position loop, Hz
    /// (`drive_natural_frequency_hz`, 0.5..=200).
    pub drive_natural_frequency_hz: f64,
    /// Damping ratio of that loop (`drive_damping_ratio`, 0.05..=5).
    pub drive_damping_ratio: f64,
    /// Velocity feed-forward gain of each simulated drive on its demand's slope
    /// (`drive_velocity_feedforward`, 0..=1): 1 follows a constant-speed demand without lag,
    /// as a servo drive in CSP mode is tuned; 0 is a plain position loop lagging 2ζ/ω·v.
    pub drive_velocity_feedforward: f64,
    /// The simulated boom (`[mock.boom]`).
    pub boom: MockBoomConfig,
    /// The emulated IMU's measurement errors (`[mock.imu]`).
    pub imu: MockImuConfig,
    /// The emulated LVDT's measurement errors (`[mock.lvdt]`).
    pub lvdt: MockLvdtConfig,
}

impl Default for MockConfig {
    /// Drives at 15 Hz / ζ 0.9 with full velocity feed-forward (a servo axis in CSP mode,
    /// following within a few tenths of a millimetre); a boom truth equal to the daemon's
    /// model without pivot friction; ideal sensors (no noise, bias or latency).
    fn default() -> Self {
        Self {
            drive_natural_frequency_hz: 15.0,
            drive_damping_ratio: 0.9,
            drive_velocity_feedforward: 1.0,
            boom: MockBoomConfig::default(),
            imu: MockImuConfig::default(),
            lvdt: MockLvdtConfig::default(),
        }
    }
}

/// The simulated boom's parameters: the truth the daemon's model is compared against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MockBoomConfig {
    /// Parameter set (`parameters`). `None`: the model's set and overrides from
    /// `[suspension]`, with [`overrides`](Self::overrides) on top; given: that set with only
    /// [`overrides`](Self::overrides).
    pub parameters: Option<SuspensionParameterSet>,
    /// Lateral-absorber depth h_A, m (`h_a_m`; `None`: `[suspension].h_a_m`).
    pub h_a_m: Option<f64>,
    /// Lateral-absorber length w_A, m (`w_a_m`; `None`: `[suspension].w_a_m`).
    pub w_a_m: Option<f64>,
    /// Single-parameter overrides (`[mock.boom.overrides]`, the keys of
    /// `[suspension.overrides]`).
    pub overrides: SuspensionOverrides,
    /// Coulomb pivot friction torque, N·m (`pivot_friction_torque_n_m`, ≥ 0, default 0).
    pub pivot_friction_torque_n_m: f64,
    /// Relative roll rate over which the friction torque rises (tanh scale), rad/s
    /// (`pivot_friction_smoothing_deg_per_s`, > 0, default 0.3°/s).
    pub pivot_friction_smoothing_rad_per_s: f64,
}

impl Default for MockBoomConfig {
    /// The daemon's model exactly (no set, geometry or overrides of its own), no friction.
    fn default() -> Self {
        Self {
            parameters: None,
            h_a_m: None,
            w_a_m: None,
            overrides: SuspensionOverrides::default(),
            pivot_friction_torque_n_m: 0.0,
            pivot_friction_smoothing_rad_per_s: 0.3_f64.to_radians(),
        }
    }
}

impl MockBoomConfig {
    /// The suspension configuration of the boom truth, given the model's `[suspension]`:
    /// its pivot always, its geometry unless overridden here, and its parameter set and
    /// overrides unless [`parameters`](Self::parameters) is given.
    pub fn truth_suspension(&self, model: &SuspensionConfig) -> SuspensionConfig {
        let (parameters, base) = match self.parameters {
            Some(set) => (set, SuspensionOverrides::default()),
            None => (model.parameters, model.overrides),
        };
        let o = &self.overrides;
        SuspensionConfig {
            parameters,
            h_a_m: self.h_a_m.unwrap_or(model.h_a_m),
            w_a_m: self.w_a_m.unwrap_or(model.w_a_m),
            pivot_in_platform_m: model.pivot_in_platform_m,
            overrides: SuspensionOverrides {
                mass_kg: o.mass_kg.or(base.mass_kg),
                inertia_kg_m2: o.inertia_kg_m2.or(base.inertia_kg_m2),
                s0_m: o.s0_m.or(base.s0_m),
                k_lat: o.k_lat.or(base.k_lat),
                c_lat: o.c_lat.or(base.c_lat),
                k_vert: o.k_vert.or(base.k_vert),
                c_vert: o.c_vert.or(base.c_vert),
            },
        }
    }
}

/// The emulated IMU's errors on top of the boom truth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MockImuConfig {
    /// White noise on each Euler angle, 1σ, rad (`attitude_noise_deg`, default 0).
    pub attitude_noise_std_rad: f64,
    /// White noise on each gyro axis, 1σ, rad/s (`gyro_noise_deg_per_s`, default 0).
    pub gyro_noise_std_rad_per_s: f64,
    /// Constant bias on roll, rad (`roll_bias_deg`, within ±10°, default 0).
    pub roll_bias_rad: f64,
    /// A frame carries the truth of this long ago, s (`latency_ms`, default 0).
    pub latency_s: f64,
    /// Noise seed (`seed`, default 0).
    pub seed: u64,
}

/// The emulated LVDT's errors on top of the boom truth.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MockLvdtConfig {
    /// White noise on the displacement, 1σ, m (`noise_mm`, default 0); the DAQ emulator
    /// adds it in volts through the calibration gain.
    pub noise_std_m: f64,
    /// LVDT position reading with the boom at rest, m (`rest_position_mm`, default 0): what
    /// the reader's zeroing removes.
    pub rest_position_m: f64,
    /// A reply carries the truth of this long ago, s (`latency_ms`, default 0).
    pub latency_s: f64,
    /// Noise seed (`seed`, default 0).
    pub seed: u64,
}

pub(super) fn mock(c: &mut Checker, raw: Option<&RawMock>) -> MockConfig {
    let d = MockConfig::default();
    let Some(raw) = raw else { return d };
    let mut out = d;
    if let Some(v) = raw.drive_natural_frequency_hz {
        if v.is_finite() && (0.5..=200.0).contains(&v) {
            out.drive_natural_frequency_hz = v;
        } else {
            c.fail(
                "mock.drive_natural_frequency_hz",
                format!("= {v} must be between 0.5 and 200 Hz"),
            );
        }
    }
    if let Some(v) = raw.drive_damping_ratio {
        if v.is_finite() && (0.05..=5.0).contains(&v) {
            out.drive_damping_ratio = v;
        } else {
            c.fail(
                "mock.drive_damping_ratio",
                format!("= {v} must be between 0.05 and 5"),
            );
        }
    }
    if let Some(v) = raw.drive_velocity_feedforward {
        if v.is_finite() && (0.0..=1.0).contains(&v) {
            out.drive_velocity_feedforward = v;
        } else {
            c.fail(
                "mock.drive_velocity_feedforward",
                format!("= {v} must be between 0 and 1"),
            );
        }
    }
    out.boom = boom(c, &raw.boom);
    out.imu = imu(c, &raw.imu);
    out.lvdt = lvdt(c, &raw.lvdt);
    out
}

/// A finite value of at least 0, else a problem and the default.
fn non_negative(c: &mut Checker, key: &str, v: Option<f64>, default: f64) -> f64 {
    match v {
        None => default,
        Some(v) if v.is_finite() && v >= 0.0 => v,
        Some(v) => {
            c.fail(key, format!("= {v} must be a finite number of at least 0"));
            default
        }
    }
}

fn latency_s(c: &mut Checker, key: &str, v: Option<f64>) -> f64 {
    match v {
        None => 0.0,
        Some(v) if v.is_finite() && (0.0..=MAX_SENSOR_LATENCY_MS).contains(&v) => v * 1e-3,
        Some(v) => {
            c.fail(
                key,
                format!("= {v} must be between 0 and {MAX_SENSOR_LATENCY_MS} ms"),
            );
            0.0
        }
    }
}

fn seed(c: &mut Checker, key: &str, v: Option<i64>, default: u64) -> u64 {
    match v {
        None => default,
        Some(v) => u64::try_from(v).unwrap_or_else(|_| {
            c.fail(key, format!("= {v} must be at least 0"));
            default
        }),
    }
}

fn boom(c: &mut Checker, raw: &RawMockBoom) -> MockBoomConfig {
    let mut out = MockBoomConfig::default();
    if let Some(name) = &raw.parameters {
        out.parameters = SuspensionParameterSet::from_name(name);
        if out.parameters.is_none() {
            c.fail(
                "mock.boom.parameters",
                format!("= \"{name}\" is unknown (expected \"initial\" or \"optimum\")"),
            );
        }
    }
    for (key, v, slot) in [
        ("mock.boom.h_a_m", raw.h_a_m, &mut out.h_a_m),
        ("mock.boom.w_a_m", raw.w_a_m, &mut out.w_a_m),
    ] {
        if let Some(v) = v
            && c.positive(key, v)
        {
            *slot = Some(v);
        }
    }
    if let Some(o) = overrides(c, "mock.boom.overrides", &raw.overrides) {
        out.overrides = o;
    }
    out.pivot_friction_torque_n_m = non_negative(
        c,
        "mock.boom.pivot_friction_torque_n_m",
        raw.pivot_friction_torque_n_m,
        0.0,
    );
    if let Some(v) = raw.pivot_friction_smoothing_deg_per_s
        && c.positive("mock.boom.pivot_friction_smoothing_deg_per_s", v)
    {
        out.pivot_friction_smoothing_rad_per_s = v.to_radians();
    }
    out
}

fn imu(c: &mut Checker, raw: &RawMockImu) -> MockImuConfig {
    let mut roll_bias_rad = 0.0;
    if let Some(v) = raw.roll_bias_deg {
        if v.is_finite() && v.abs() <= 10.0 {
            roll_bias_rad = v.to_radians();
        } else {
            c.fail(
                "mock.imu.roll_bias_deg",
                format!("= {v} must be a finite angle within ±10 degrees"),
            );
        }
    }
    MockImuConfig {
        attitude_noise_std_rad: non_negative(
            c,
            "mock.imu.attitude_noise_deg",
            raw.attitude_noise_deg,
            0.0,
        )
        .to_radians(),
        gyro_noise_std_rad_per_s: non_negative(
            c,
            "mock.imu.gyro_noise_deg_per_s",
            raw.gyro_noise_deg_per_s,
            0.0,
        )
        .to_radians(),
        roll_bias_rad,
        latency_s: latency_s(c, "mock.imu.latency_ms", raw.latency_ms),
        seed: seed(c, "mock.imu.seed", raw.seed, 0),
    }
}

fn lvdt(c: &mut Checker, raw: &RawMockLvdt) -> MockLvdtConfig {
    let mut rest_position_m = 0.0;
    if let Some(v) = raw.rest_position_mm {
        if v.is_finite() && v.abs() <= 1000.0 {
            rest_position_m = v * 1e-3;
        } else {
            c.fail(
                "mock.lvdt.rest_position_mm",
                format!("= {v} must be a finite number within ±1000 mm"),
            );
        }
    }
    MockLvdtConfig {
        noise_std_m: non_negative(c, "mock.lvdt.noise_mm", raw.noise_mm, 0.0) * 1e-3,
        rest_position_m,
        latency_s: latency_s(c, "mock.lvdt.latency_ms", raw.latency_ms),
        seed: seed(c, "mock.lvdt.seed", raw.seed, 0),
    }
}
