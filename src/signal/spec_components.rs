//! Validation of the synthetic components of a spec's `[[source.components]]`.

use super::dof::{Dof, DofSet};
use super::error::SignalError;
use super::road::{RoadClass, RoadDrive};
use super::spec::{Component, Ctx};
use super::spec_raw::{RawComponent, RawSweep, RawTone, RawVehicle};
use super::synth::{Sweep, Tone, Waveform};
use crate::physics::vehicle::SprayerVehicle;

fn tone(ctx: &Ctx<'_>, dof: Dof, i: usize, t: &RawTone) -> Result<Tone, SignalError> {
    let sub = Ctx {
        file: ctx.file,
        line: ctx.line,
        key: format!("{}.tones[{i}]", ctx.key),
    };
    Ok(Tone {
        amplitude: sub.unit_value(dof, "amplitude", "", t.amplitude_deg, t.amplitude_m)?,
        frequency_hz: sub.non_negative("frequency_hz", t.frequency_hz)?,
        phase_rad: sub
            .finite("phase_deg", t.phase_deg.unwrap_or(0.0))?
            .to_radians(),
    })
}

pub(super) fn component(
    ctx: &Ctx<'_>,
    raw: RawComponent,
    duration_s: f64,
) -> Result<Component, SignalError> {
    let wave = |dof: &str, f: &dyn Fn(Dof) -> Result<Waveform, SignalError>| {
        let dof = ctx.dof(dof)?;
        Ok(Component::Wave {
            dof,
            waveform: f(dof)?,
        })
    };
    match raw {
        RawComponent::Step {
            dof,
            amplitude_deg,
            amplitude_m,
            start_s,
            rise_time_s,
            smooth,
        } => wave(&dof, &|d| {
            Ok(Waveform::Step {
                amplitude: ctx.unit_value(d, "amplitude", "", amplitude_deg, amplitude_m)?,
                start_s: ctx.non_negative("start_s", start_s.unwrap_or(0.0))?,
                rise_time_s: ctx.non_negative("rise_time_s", rise_time_s.unwrap_or(0.0))?,
                smooth: smooth.unwrap_or(true),
            })
        }),
        RawComponent::Ramp {
            dof,
            slope_deg_per_s,
            slope_m_per_s,
            start_s,
            end_s,
        } => wave(&dof, &|d| {
            let start_s = ctx.non_negative("start_s", start_s.unwrap_or(0.0))?;
            if let Some(e) = end_s
                && e.partial_cmp(&start_s) != Some(std::cmp::Ordering::Greater)
            {
                return Err(ctx.err("end_s", format!("= {e} must be after start_s = {start_s}")));
            }
            Ok(Waveform::Ramp {
                slope_per_s: ctx.unit_value(
                    d,
                    "slope",
                    "_per_s",
                    slope_deg_per_s,
                    slope_m_per_s,
                )?,
                start_s,
                end_s,
            })
        }),
        RawComponent::Sine {
            dof,
            amplitude_deg,
            amplitude_m,
            frequency_hz,
            phase_deg,
        } => wave(&dof, &|d| {
            Ok(Waveform::Sine(Tone {
                amplitude: ctx.unit_value(d, "amplitude", "", amplitude_deg, amplitude_m)?,
                frequency_hz: ctx.non_negative("frequency_hz", frequency_hz)?,
                phase_rad: ctx
                    .finite("phase_deg", phase_deg.unwrap_or(0.0))?
                    .to_radians(),
            }))
        }),
        RawComponent::Chirp {
            dof,
            amplitude_deg,
            amplitude_m,
            f0_hz,
            f1_hz,
            start_s,
            duration_s: sweep_s,
            sweep,
            phase_deg,
        } => wave(&dof, &|d| {
            let start_s = ctx.non_negative("start_s", start_s.unwrap_or(0.0))?;
            let sweep_s = ctx.positive("duration_s", sweep_s.unwrap_or(duration_s - start_s))?;
            let sweep = match sweep.unwrap_or(RawSweep::Linear) {
                RawSweep::Linear => Sweep::Linear,
                RawSweep::Logarithmic => Sweep::Logarithmic,
            };
            if sweep == Sweep::Logarithmic && (f0_hz <= 0.0 || f1_hz <= 0.0) {
                return Err(ctx.err("f0_hz", "a logarithmic sweep needs f0_hz and f1_hz above 0"));
            }
            Ok(Waveform::Chirp {
                amplitude: ctx.unit_value(d, "amplitude", "", amplitude_deg, amplitude_m)?,
                f0_hz: ctx.non_negative("f0_hz", f0_hz)?,
                f1_hz: ctx.non_negative("f1_hz", f1_hz)?,
                start_s,
                duration_s: sweep_s,
                sweep,
                phase_rad: ctx
                    .finite("phase_deg", phase_deg.unwrap_or(0.0))?
                    .to_radians(),
            })
        }),
        RawComponent::Multisine { dof, tones } => wave(&dof, &|d| {
            if tones.is_empty() {
                return Err(ctx.err("tones", "is empty"));
            }
            let t = tones
                .iter()
                .enumerate()
                .map(|(i, t)| tone(ctx, d, i, t))
                .collect::<Result<_, _>>()?;
            Ok(Waveform::Multisine(t))
        }),
        RawComponent::Noise {
            dof,
            rms_deg,
            rms_m,
            low_hz,
            high_hz,
            seed,
        } => wave(&dof, &|d| {
            let rms = ctx.unit_value(d, "rms", "", rms_deg, rms_m)?;
            Ok(Waveform::Noise {
                rms: ctx.non_negative(if d.is_angular() { "rms_deg" } else { "rms_m" }, rms)?,
                low_hz: ctx.non_negative("low_hz", low_hz)?,
                high_hz: ctx.positive("high_hz", high_hz)?,
                seed: seed.unwrap_or(0),
            })
        }),
        RawComponent::Iso8608Road {
            class,
            speed_km_per_h,
            seed,
            dofs,
            fade_in_s,
            min_wavenumber_per_m,
            max_wavenumber_per_m,
            vehicle,
        } => {
            let class = RoadClass::from_letter(&class).ok_or_else(|| {
                ctx.err("class", format!("`{class}` is not an ISO 8608 class A–H"))
            })?;
            let speed = ctx.positive("speed_km_per_h", speed_km_per_h)? / 3.6;
            let mut drive = RoadDrive::new(class, speed, seed.unwrap_or(0));
            drive.vehicle = vehicle_params(ctx, vehicle.unwrap_or_default())?;
            if let Some(f) = fade_in_s {
                drive.fade_in_s = ctx.non_negative("fade_in_s", f)?;
            }
            if let Some(n) = min_wavenumber_per_m {
                drive.min_wavenumber_per_m = Some(ctx.positive("min_wavenumber_per_m", n)?);
            }
            if let Some(n) = max_wavenumber_per_m {
                drive.max_wavenumber_per_m = ctx.positive("max_wavenumber_per_m", n)?;
            }
            let dofs = match &dofs {
                None => DofSet::of(&[Dof::Roll, Dof::Sway, Dof::Heave]),
                Some(n) => ctx.dofs(n)?,
            };
            if let Some(d) = dofs
                .iter()
                .find(|d| !matches!(d, Dof::Roll | Dof::Sway | Dof::Heave))
            {
                return Err(ctx.err(
                    "dofs",
                    format!("the road drive gives mount roll, sway and heave, not {d}"),
                ));
            }
            Ok(Component::Road { drive, dofs })
        }
    }
}

fn vehicle_params(ctx: &Ctx<'_>, raw: RawVehicle) -> Result<SprayerVehicle, SignalError> {
    let r = SprayerVehicle::REFERENCE;
    let v = SprayerVehicle {
        mass_kg: raw.mass_kg.unwrap_or(r.mass_kg),
        roll_inertia_kg_m2: raw.roll_inertia_kg_m2.unwrap_or(r.roll_inertia_kg_m2),
        cg_height_m: raw.cg_height_m.unwrap_or(r.cg_height_m),
        track_m: raw.track_m.unwrap_or(r.track_m),
        wheelbase_m: raw.wheelbase_m.unwrap_or(r.wheelbase_m),
        tyre_stiffness_n_per_m: raw
            .tyre_stiffness_n_per_m
            .unwrap_or(r.tyre_stiffness_n_per_m),
        tyre_damping_n_s_per_m: raw
            .tyre_damping_n_s_per_m
            .unwrap_or(r.tyre_damping_n_s_per_m),
        tyres_per_side: raw.tyres_per_side.unwrap_or(r.tyres_per_side),
        tyre_contact_length_m: raw.tyre_contact_length_m.unwrap_or(r.tyre_contact_length_m),
        mount_height_m: raw.mount_height_m.unwrap_or(r.mount_height_m),
    };
    v.validate().map_err(|m| ctx.err("vehicle", m))?;
    Ok(v)
}
