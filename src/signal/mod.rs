//! Drive signals: the platform trajectories the rig plays, prepared before a run.
//!
//! A **signal spec** (TOML) names one `[source]` and an ordered chain of `[[steps]]`:
//!
//! ```toml
//! description = "Roll sine, 0.5 Hz"
//! rate_hz = 500                                   # control rate (default 500 Hz)
//! control_point_in_platform_m = [0.0, 0.0, 1.0]   # point the signal describes (default: {P} origin)
//!
//! [source]
//! kind = "synthetic"                               # or "csv", "sbg"
//! duration_s = 60
//!
//! [[source.components]]                            # summed per DOF
//! kind = "sine"
//! dof = "roll"
//! amplitude_deg = 2.0
//! frequency_hz = 0.5
//!
//! [[steps]]
//! kind = "fade"
//! fade_in_s = 5
//! fade_out_s = 5
//! ```
//!
//! Sources ([`Source`]): `csv` (`time_s` plus `<dof>_<unit>` columns), `sbg` (an Ellipse
//! capture: EKF_EULER roll/pitch, SHIP_MOTION heave — see [`sbg_source`] for the gap policy
//! and frame mapping), `synthetic` (a sum of `step`, `ramp`, `sine`, `chirp`, `multisine`,
//! `noise` and `iso8608_road` components). Steps ([`Step`]): `remove_mean`, `detrend`,
//! `lowpass`, `highpass`, `resample`, `scale`, `offset`, `crop`, `fade`, `time_scale`; each
//! may name `dofs = [...]` (default: every driven DOF). Files use metres and degrees with the
//! unit in the key; everything inside is SI.
//!
//! Every source's time starts at 0 s. After the chain the signal is resampled (cubic spline)
//! to the control rate if it is not on that grid already, then converted from the control
//! point C to the {P}-origin pose: `p_origin − (0, 0, h0) = c + excursion_C − R·c`.
//! [`preflight`] checks a whole trajectory against a rig before it is played.

pub mod csv_source;
pub mod data;
pub mod dof;
pub mod error;
pub mod fft;
pub mod field_log;
pub mod filter;
pub mod mount;
pub mod preflight;
pub mod resample;
pub mod rng;
pub mod road;
mod sbg_decode;
pub mod sbg_source;
pub mod spec;
mod spec_components;
mod spec_raw;
pub mod stats;
pub mod steps;
pub mod synth;
pub mod trajectory;

pub use data::Signal;
pub use dof::{Dof, DofSet};
pub use error::{ProcessError, SignalError};
pub use spec::{Component, SignalSpec, Source};
pub use steps::{Step, Targets};
pub use trajectory::Trajectory;

/// Loads the spec at `path` and builds its trajectory at the spec's control rate.
pub fn load_trajectory(path: &std::path::Path) -> Result<Trajectory, SignalError> {
    SignalSpec::load(path)?.build()
}
