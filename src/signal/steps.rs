//! The preprocessing steps of a signal spec's `[[steps]]` chain, applied in order.

use super::data::Signal;
use super::dof::{Dof, DofSet};
use super::error::ProcessError;
use super::filter::{Butterworth, FilterKind};
use super::resample::resample;

/// Which DOF a step acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Targets {
    /// Every DOF the signal drives (the default when a step has no `dofs` key).
    AllDriven,
    /// The listed DOF; each must be driven (except for `offset`, which may create one).
    Only(DofSet),
}

/// One preprocessing step, validated, values in SI.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Subtract the mean.
    RemoveMean {
        /// DOF acted on.
        dofs: Targets,
    },
    /// Subtract the least-squares straight line over time.
    Detrend {
        /// DOF acted on.
        dofs: Targets,
    },
    /// Zero-phase Butterworth low-pass (forward-backward: −6.02 dB at the cutoff).
    LowPass {
        /// DOF acted on.
        dofs: Targets,
        /// Order of the single-pass design.
        order: usize,
        /// −3.01 dB frequency of the single-pass design, Hz.
        cutoff_hz: f64,
    },
    /// Zero-phase Butterworth high-pass.
    HighPass {
        /// DOF acted on.
        dofs: Targets,
        /// Order of the single-pass design.
        order: usize,
        /// −3.01 dB frequency of the single-pass design, Hz.
        cutoff_hz: f64,
    },
    /// Cubic-spline resampling onto a uniform grid; `None` = the spec's control rate.
    Resample {
        /// Target rate, Hz.
        rate_hz: Option<f64>,
    },
    /// Multiply by a factor.
    Scale {
        /// DOF acted on.
        dofs: Targets,
        /// Factor.
        factor: f64,
    },
    /// Add a constant (SI: m or rad); creates an absent channel.
    Offset {
        /// DOF acted on.
        dofs: Targets,
        /// Offset, m or rad.
        offset: f64,
    },
    /// Keep `[start_s, end_s]` of the current time axis, then restart time at 0.
    Crop {
        /// Start, s.
        start_s: f64,
        /// End, s; `None` = to the end.
        end_s: Option<f64>,
    },
    /// Raised-cosine fade from 0 over the first `fade_in_s` and to 0 over the last
    /// `fade_out_s`.
    Fade {
        /// DOF acted on.
        dofs: Targets,
        /// Fade-in length, s.
        fade_in_s: f64,
        /// Fade-out length, s.
        fade_out_s: f64,
    },
    /// Multiply the time axis by `factor` (> 1 slows the motion down and lowers every
    /// frequency by the factor).
    TimeScale {
        /// Factor.
        factor: f64,
    },
}

impl Step {
    /// The step's `kind` as written in specs.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Step::RemoveMean { .. } => "remove_mean",
            Step::Detrend { .. } => "detrend",
            Step::LowPass { .. } => "lowpass",
            Step::HighPass { .. } => "highpass",
            Step::Resample { .. } => "resample",
            Step::Scale { .. } => "scale",
            Step::Offset { .. } => "offset",
            Step::Crop { .. } => "crop",
            Step::Fade { .. } => "fade",
            Step::TimeScale { .. } => "time_scale",
        }
    }

    /// Applies the step to `signal`; `control_rate_hz` is the default resampling rate.
    pub fn apply(&self, signal: &mut Signal, control_rate_hz: f64) -> Result<(), ProcessError> {
        match self {
            Step::RemoveMean { dofs } => for_each(signal, *dofs, false, |_, x| {
                let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
                x.iter_mut().for_each(|v| *v -= mean);
                Ok(())
            }),
            Step::Detrend { dofs } => {
                let t = signal.time_s.clone();
                for_each(signal, *dofs, false, |_, x| {
                    detrend(&t, x);
                    Ok(())
                })
            }
            Step::LowPass {
                dofs,
                order,
                cutoff_hz,
            } => filter(signal, *dofs, FilterKind::LowPass, *order, *cutoff_hz),
            Step::HighPass {
                dofs,
                order,
                cutoff_hz,
            } => filter(signal, *dofs, FilterKind::HighPass, *order, *cutoff_hz),
            Step::Resample { rate_hz } => {
                *signal = resample(signal, rate_hz.unwrap_or(control_rate_hz))?;
                Ok(())
            }
            Step::Scale { dofs, factor } => for_each(signal, *dofs, false, |_, x| {
                x.iter_mut().for_each(|v| *v *= factor);
                Ok(())
            }),
            Step::Offset { dofs, offset } => for_each(signal, *dofs, true, |_, x| {
                x.iter_mut().for_each(|v| *v += offset);
                Ok(())
            }),
            Step::Crop { start_s, end_s } => crop(signal, *start_s, *end_s),
            Step::Fade {
                dofs,
                fade_in_s,
                fade_out_s,
            } => {
                let duration = signal.duration_s();
                if fade_in_s + fade_out_s > duration + 1e-9 {
                    return Err(ProcessError::new(format!(
                        "fade_in_s + fade_out_s = {} s exceeds the signal's {duration} s",
                        fade_in_s + fade_out_s
                    )));
                }
                let w: Vec<f64> = signal
                    .time_s
                    .iter()
                    .map(|&t| fade_weight(t, duration, *fade_in_s, *fade_out_s))
                    .collect();
                for_each(signal, *dofs, false, |_, x| {
                    x.iter_mut().zip(&w).for_each(|(v, w)| *v *= w);
                    Ok(())
                })
            }
            Step::TimeScale { factor } => {
                signal.time_s.iter_mut().for_each(|t| *t *= factor);
                Ok(())
            }
        }
    }
}

/// Runs `f` on every targeted channel; with `create`, absent listed channels start at zero.
fn for_each(
    signal: &mut Signal,
    targets: Targets,
    create: bool,
    mut f: impl FnMut(Dof, &mut Vec<f64>) -> Result<(), ProcessError>,
) -> Result<(), ProcessError> {
    let n = signal.len();
    let dofs: Vec<Dof> = match targets {
        Targets::AllDriven => signal.driven().collect(),
        Targets::Only(set) => set.iter().collect(),
    };
    for d in dofs {
        let slot = &mut signal.channels[d.index()];
        if slot.is_none() {
            if create {
                *slot = Some(vec![0.0; n]);
            } else {
                return Err(ProcessError::new(format!(
                    "dofs lists `{d}`, which the signal does not drive"
                )));
            }
        }
        if let Some(x) = slot.as_mut() {
            f(d, x)?;
        }
    }
    Ok(())
}

/// Removes the least-squares line `a + b·t` from `x` (in place).
pub fn detrend(t: &[f64], x: &mut [f64]) {
    let n = x.len().min(t.len());
    if n == 0 {
        return;
    }
    let nf = n as f64;
    let tm = t[..n].iter().sum::<f64>() / nf;
    let xm = x[..n].iter().sum::<f64>() / nf;
    let (mut stt, mut stx) = (0.0, 0.0);
    for (ti, xi) in t.iter().zip(x.iter()) {
        let dt = ti - tm;
        stt += dt * dt;
        stx += dt * (xi - xm);
    }
    let slope = if stt > 0.0 { stx / stt } else { 0.0 };
    for (ti, xi) in t.iter().zip(x.iter_mut()) {
        *xi -= xm + slope * (ti - tm);
    }
}

fn filter(
    signal: &mut Signal,
    targets: Targets,
    kind: FilterKind,
    order: usize,
    cutoff_hz: f64,
) -> Result<(), ProcessError> {
    let Some(rate) = signal.uniform_rate_hz() else {
        return Err(ProcessError::new(
            "needs uniformly sampled data; add a `resample` step before it",
        ));
    };
    let f = Butterworth::design(kind, order, cutoff_hz, rate)?;
    for_each(signal, targets, false, |_, x| {
        *x = f.filtfilt(x);
        Ok(())
    })
}

fn crop(signal: &mut Signal, start_s: f64, end_s: Option<f64>) -> Result<(), ProcessError> {
    let end = end_s.unwrap_or(f64::INFINITY);
    let first = signal.time_s.partition_point(|&t| t < start_s - 1e-9);
    let last = signal.time_s.partition_point(|&t| t <= end + 1e-9);
    if last < first + 2 {
        return Err(ProcessError::new(format!(
            "window [{start_s}, {}] s keeps fewer than 2 samples of the {} s signal",
            end_s.map_or("end".to_string(), |e| e.to_string()),
            signal.duration_s()
        )));
    }
    signal.time_s.truncate(last);
    signal.time_s.drain(..first);
    for x in signal.channels.iter_mut().flatten() {
        x.truncate(last);
        x.drain(..first);
    }
    signal.rezero_time();
    Ok(())
}

/// Raised-cosine fade weight at time `t` of a signal lasting `duration_s`.
fn fade_weight(t: f64, duration_s: f64, fade_in_s: f64, fade_out_s: f64) -> f64 {
    let half_cos = |tau: f64| 0.5 * (1.0 - (std::f64::consts::PI * tau.clamp(0.0, 1.0)).cos());
    let mut w = 1.0;
    if fade_in_s > 0.0 && t < fade_in_s {
        w *= half_cos(t / fade_in_s);
    }
    let from_end = duration_s - t;
    if fade_out_s > 0.0 && from_end < fade_out_s {
        w *= half_cos(from_end / fade_out_s);
    }
    w
}

/// Applies `steps` in order; on failure returns the failing step's index with the reason.
pub fn apply_steps(
    signal: &mut Signal,
    steps: &[Step],
    control_rate_hz: f64,
) -> Result<(), (usize, ProcessError)> {
    for (i, s) in steps.iter().enumerate() {
        s.apply(signal, control_rate_hz).map_err(|e| (i, e))?;
        signal.validate().map_err(|e| (i, e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp_signal() -> Signal {
        let mut s = Signal::uniform(100.0, 1001);
        let roll: Vec<f64> = s.time_s.iter().map(|t| 0.3 + 0.02 * t).collect();
        let heave: Vec<f64> = s
            .time_s
            .iter()
            .map(|t| -0.1 + 0.005 * t + 0.01 * (std::f64::consts::TAU * 0.5 * t).sin())
            .collect();
        s.set_channel(Dof::Roll, roll).unwrap();
        s.set_channel(Dof::Heave, heave).unwrap();
        s
    }

    #[test]
    fn detrend_removes_a_line_exactly() {
        let mut s = ramp_signal();
        Step::Detrend {
            dofs: Targets::Only(DofSet::of(&[Dof::Roll])),
        }
        .apply(&mut s, 500.0)
        .unwrap();
        assert!(
            s.channel(Dof::Roll)
                .unwrap()
                .iter()
                .all(|v| v.abs() < 1e-13)
        );
        // Heave untouched.
        assert!((s.channel(Dof::Heave).unwrap()[0] + 0.1).abs() < 1e-15);
    }

    #[test]
    fn crop_fade_and_time_scale_reshape_the_axis() {
        let mut s = ramp_signal();
        Step::Crop {
            start_s: 2.0,
            end_s: Some(8.0),
        }
        .apply(&mut s, 500.0)
        .unwrap();
        assert_eq!(s.len(), 601);
        assert_eq!(s.time_s[0], 0.0);
        assert!((s.channel(Dof::Roll).unwrap()[0] - 0.34).abs() < 1e-12);
        Step::Fade {
            dofs: Targets::AllDriven,
            fade_in_s: 1.0,
            fade_out_s: 2.0,
        }
        .apply(&mut s, 500.0)
        .unwrap();
        let r = s.channel(Dof::Roll).unwrap();
        assert_eq!(r[0], 0.0);
        assert!(r[600].abs() < 1e-15);
        assert!((r[300] - (0.34 + 0.02 * 3.0)).abs() < 1e-12);
        assert!((r[50] - 0.5 * (0.34 + 0.01)).abs() < 1e-12);
        Step::TimeScale { factor: 2.0 }
            .apply(&mut s, 500.0)
            .unwrap();
        assert!((s.duration_s() - 12.0).abs() < 1e-12);
        assert!((s.uniform_rate_hz().unwrap() - 50.0).abs() < 1e-9);
    }

    #[test]
    fn listed_dofs_must_exist_except_for_offset() {
        let mut s = ramp_signal();
        let e = Step::Scale {
            dofs: Targets::Only(DofSet::of(&[Dof::Pitch])),
            factor: 2.0,
        }
        .apply(&mut s, 500.0)
        .unwrap_err();
        assert!(e.0.contains("`pitch`"), "{e}");
        Step::Offset {
            dofs: Targets::Only(DofSet::of(&[Dof::Pitch])),
            offset: 0.01,
        }
        .apply(&mut s, 500.0)
        .unwrap();
        assert!(s.channel(Dof::Pitch).unwrap().iter().all(|v| *v == 0.01));
    }

    #[test]
    fn filters_refuse_uneven_sampling() {
        let mut s = ramp_signal();
        s.time_s[10] += 0.003;
        let e = Step::LowPass {
            dofs: Targets::AllDriven,
            order: 2,
            cutoff_hz: 5.0,
        }
        .apply(&mut s, 500.0)
        .unwrap_err();
        assert!(e.0.contains("resample"), "{e}");
    }
}
