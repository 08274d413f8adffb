//! Serde shapes mirroring the signal-spec TOML one to one; [`super::spec`] validates them.
//! Unknown keys and unknown `kind`s are refused by serde with the allowed names listed.

use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSpec {
    pub description: Option<String>,
    pub rate_hz: Option<f64>,
    pub control_point_in_platform_m: Option<Vec<f64>>,
    pub source: Spanned<RawSource>,
    #[serde(default)]
    pub steps: Vec<Spanned<RawStep>>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RawSourceKind {
    Csv,
    Sbg,
    Synthetic,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSource {
    pub kind: RawSourceKind,
    pub file: Option<String>,
    pub dofs: Option<Vec<String>>,
    pub max_gap_s: Option<f64>,
    pub mounting: Option<RawMounting>,
    pub duration_s: Option<f64>,
    pub components: Option<Vec<Spanned<RawComponent>>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMounting {
    pub roll_offset_deg: Option<f64>,
    pub pitch_offset_deg: Option<f64>,
    pub swap_roll_pitch: Option<bool>,
    pub invert_roll: Option<bool>,
    pub invert_pitch: Option<bool>,
}

#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RawSweep {
    Linear,
    Logarithmic,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTone {
    pub amplitude_deg: Option<f64>,
    pub amplitude_m: Option<f64>,
    pub frequency_hz: f64,
    pub phase_deg: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVehicle {
    pub mass_kg: Option<f64>,
    pub roll_inertia_kg_m2: Option<f64>,
    pub cg_height_m: Option<f64>,
    pub track_m: Option<f64>,
    pub wheelbase_m: Option<f64>,
    pub tyre_stiffness_n_per_m: Option<f64>,
    pub tyre_damping_n_s_per_m: Option<f64>,
    pub tyres_per_side: Option<f64>,
    pub tyre_contact_length_m: Option<f64>,
    pub mount_height_m: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RawComponent {
    Step {
        dof: String,
        amplitude_deg: Option<f64>,
        amplitude_m: Option<f64>,
        start_s: Option<f64>,
        rise_time_s: Option<f64>,
        smooth: Option<bool>,
    },
    Ramp {
        dof: String,
        slope_deg_per_s: Option<f64>,
        slope_m_per_s: Option<f64>,
        start_s: Option<f64>,
        end_s: Option<f64>,
    },
    Sine {
        dof: String,
        amplitude_deg: Option<f64>,
        amplitude_m: Option<f64>,
        frequency_hz: f64,
        phase_deg: Option<f64>,
    },
    Chirp {
        dof: String,
        amplitude_deg: Option<f64>,
        amplitude_m: Option<f64>,
        f0_hz: f64,
        f1_hz: f64,
        start_s: Option<f64>,
        duration_s: Option<f64>,
        sweep: Option<RawSweep>,
        phase_deg: Option<f64>,
    },
    Multisine {
        dof: String,
        tones: Vec<RawTone>,
    },
    Noise {
        dof: String,
        rms_deg: Option<f64>,
        rms_m: Option<f64>,
        low_hz: f64,
        high_hz: f64,
        seed: Option<u64>,
    },
    Iso8608Road {
        class: String,
        speed_km_per_h: f64,
        seed: Option<u64>,
        dofs: Option<Vec<String>>,
        fade_in_s: Option<f64>,
        min_wavenumber_per_m: Option<f64>,
        max_wavenumber_per_m: Option<f64>,
        vehicle: Option<RawVehicle>,
    },
}

#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RawStep {
    RemoveMean {
        dofs: Option<Vec<String>>,
    },
    Detrend {
        dofs: Option<Vec<String>>,
    },
    Lowpass {
        dofs: Option<Vec<String>>,
        order: u32,
        cutoff_hz: f64,
    },
    Highpass {
        dofs: Option<Vec<String>>,
        order: u32,
        cutoff_hz: f64,
    },
    Resample {
        rate_hz: Option<f64>,
    },
    Scale {
        dofs: Option<Vec<String>>,
        factor: f64,
    },
    Offset {
        dofs: Vec<String>,
        offset_m: Option<f64>,
        offset_deg: Option<f64>,
    },
    Crop {
        start_s: Option<f64>,
        end_s: Option<f64>,
    },
    Fade {
        dofs: Option<Vec<String>>,
        fade_in_s: Option<f64>,
        fade_out_s: Option<f64>,
    },
    TimeScale {
        factor: f64,
    },
}
