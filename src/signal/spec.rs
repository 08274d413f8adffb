//! Signal specs: TOML → raw serde shapes (private `spec_raw`) → validated [`SignalSpec`] →
//! trajectory.
//!
//! Every error names the spec file, the line of the table holding the key and the key path
//! (`steps[2].cutoff_hz`), or — for unknown keys, kinds and wrong types — the parser's line,
//! column and reason.

use std::path::{Path, PathBuf};

use super::data::Signal;
use super::dof::{Dof, DofSet};
use super::error::SignalError;
use super::road::{RoadDrive, mount_motion};
use super::sbg_source::{ImuMounting, SbgOptions};
use super::spec_raw::{RawSource, RawSourceKind, RawSpec, RawStep};
use super::steps::{Step, Targets, apply_steps};
use super::synth::Waveform;
use super::trajectory::Trajectory;

/// Control rate used when a spec gives no `rate_hz`, Hz.
pub const DEFAULT_RATE_HZ: f64 = 500.0;

/// Where a spec's signal comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// A CSV file (`time_s` + `<dof>_<unit>` columns).
    Csv {
        /// Resolved path.
        path: PathBuf,
    },
    /// An sbgECom capture of an Ellipse on a vehicle.
    Sbg {
        /// Resolved path.
        path: PathBuf,
        /// Channels, gap policy and mounting.
        options: SbgOptions,
    },
    /// A sum of synthetic components sampled at the control rate.
    Synthetic {
        /// Record length, s.
        duration_s: f64,
        /// Components, summed per DOF.
        components: Vec<Component>,
    },
}

/// One synthetic component.
#[derive(Debug, Clone, PartialEq)]
pub enum Component {
    /// A waveform on one DOF.
    Wave {
        /// Target DOF.
        dof: Dof,
        /// The waveform (SI).
        waveform: Waveform,
    },
    /// An ISO 8608 road through the sprayer model: mount roll, sway and heave.
    Road {
        /// The drive.
        drive: RoadDrive,
        /// Which of roll, sway, heave to use.
        dofs: DofSet,
    },
}

/// A validated signal spec.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalSpec {
    /// Spec file name used in messages.
    pub file: String,
    /// Free text (`description`).
    pub description: String,
    /// Control rate of the trajectory, Hz (`rate_hz`, default 500).
    pub rate_hz: f64,
    /// Control point C in {P}, m (`control_point_in_platform_m`, default the {P} origin).
    pub control_point_m: [f64; 3],
    /// The source.
    pub source: Source,
    /// The preprocessing chain, in order.
    pub steps: Vec<Step>,
    step_lines: Vec<usize>,
    component_lines: Vec<usize>,
}

/// 1-based line of byte offset `pos` in `text`.
pub(super) fn line_of(text: &str, pos: usize) -> usize {
    text[..pos.min(text.len())].matches('\n').count() + 1
}

/// Where a value sits: file, line of its table, key path; builds the errors.
pub(super) struct Ctx<'a> {
    pub(super) file: &'a str,
    pub(super) line: usize,
    pub(super) key: String,
}

impl Ctx<'_> {
    pub(super) fn err(&self, field: &str, message: impl Into<String>) -> SignalError {
        let key = if field.is_empty() {
            self.key.clone()
        } else if self.key.is_empty() {
            field.to_string()
        } else {
            format!("{}.{field}", self.key)
        };
        SignalError::Invalid {
            file: self.file.to_string(),
            line: self.line,
            key,
            message: message.into(),
        }
    }

    pub(super) fn positive(&self, field: &str, v: f64) -> Result<f64, SignalError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("= {v} must be a positive number")))
        }
    }

    pub(super) fn non_negative(&self, field: &str, v: f64) -> Result<f64, SignalError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("= {v} must be a number ≥ 0")))
        }
    }

    pub(super) fn finite(&self, field: &str, v: f64) -> Result<f64, SignalError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("= {v} must be finite")))
        }
    }

    pub(super) fn dof(&self, name: &str) -> Result<Dof, SignalError> {
        Dof::from_name(name).ok_or_else(|| {
            self.err(
                "dof",
                format!("unknown DOF `{name}` (known: surge, sway, heave, roll, pitch, yaw)"),
            )
        })
    }

    pub(super) fn dofs(&self, names: &[String]) -> Result<DofSet, SignalError> {
        if names.is_empty() {
            return Err(self.err("dofs", "is empty; leave it out to mean every DOF"));
        }
        let mut set = DofSet::NONE;
        for n in names {
            let d = Dof::from_name(n).ok_or_else(|| {
                self.err(
                    "dofs",
                    format!("unknown DOF `{n}` (known: surge, sway, heave, roll, pitch, yaw)"),
                )
            })?;
            set.0[d.index()] = true;
        }
        Ok(set)
    }

    pub(super) fn targets(&self, names: &Option<Vec<String>>) -> Result<Targets, SignalError> {
        match names {
            None => Ok(Targets::AllDriven),
            Some(n) => Ok(Targets::Only(self.dofs(n)?)),
        }
    }

    /// Resolves a `<base>_deg` / `<base>_m` pair (suffix `tail`) for `dof` to SI.
    pub(super) fn unit_value(
        &self,
        dof: Dof,
        base: &str,
        tail: &str,
        deg: Option<f64>,
        m: Option<f64>,
    ) -> Result<f64, SignalError> {
        let deg_key = format!("{base}_deg{tail}");
        let m_key = format!("{base}_m{tail}");
        let (wanted, other, value) = if dof.is_angular() {
            (&deg_key, &m_key, deg.map(f64::to_radians))
        } else {
            (&m_key, &deg_key, m)
        };
        if deg.is_some() && m.is_some() || (value.is_none() && (deg.is_some() || m.is_some())) {
            return Err(self.err(
                other,
                format!("does not fit {dof}; give `{wanted}` instead"),
            ));
        }
        let v = value.ok_or_else(|| self.err(wanted, format!("is missing (needed for {dof})")))?;
        self.finite(wanted, v)
    }
}

impl SignalSpec {
    /// Reads and validates the spec at `path`; relative paths inside resolve against its
    /// folder.
    pub fn load(path: &Path) -> Result<Self, SignalError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| SignalError::Io {
            file: file.clone(),
            action: "read",
            reason: e.to_string(),
        })?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Self::from_toml_str(&file, &text, &base)
    }

    /// Parses and validates spec text; `file` names it in messages, `base_dir` anchors
    /// relative paths.
    pub fn from_toml_str(file: &str, text: &str, base_dir: &Path) -> Result<Self, SignalError> {
        let raw: RawSpec = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map_or((0, 0), |s| {
                let before = &text[..s.start.min(text.len())];
                let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
                (line_of(text, s.start), col)
            });
            SignalError::Parse {
                file: file.to_string(),
                line,
                column,
                message: e.message().to_string(),
            }
        })?;
        let top = Ctx {
            file,
            line: 1,
            key: String::new(),
        };
        let rate_hz = match raw.rate_hz {
            Some(r) if !(r.is_finite() && r > 0.0 && r <= 10_000.0) => {
                return Err(top.err("rate_hz", format!("= {r} must lie in (0, 10000] Hz")));
            }
            Some(r) => r,
            None => DEFAULT_RATE_HZ,
        };
        let control_point_m = match raw.control_point_in_platform_m {
            None => [0.0; 3],
            Some(v) => {
                if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                    return Err(top.err(
                        "control_point_in_platform_m",
                        "must be three finite numbers [x, y, z] in metres",
                    ));
                }
                [v[0], v[1], v[2]]
            }
        };
        let source_ctx = Ctx {
            file,
            line: line_of(text, raw.source.span().start),
            key: "source".into(),
        };
        let mut component_lines = Vec::new();
        let source = source(
            &source_ctx,
            raw.source.into_inner(),
            base_dir,
            text,
            &mut component_lines,
        )?;
        let mut steps = Vec::with_capacity(raw.steps.len());
        let mut step_lines = Vec::with_capacity(raw.steps.len());
        for (i, s) in raw.steps.into_iter().enumerate() {
            let ctx = Ctx {
                file,
                line: line_of(text, s.span().start),
                key: format!("steps[{i}]"),
            };
            steps.push(step(&ctx, s.into_inner())?);
            step_lines.push(ctx.line);
        }
        Ok(Self {
            file: file.to_string(),
            description: raw.description.unwrap_or_default(),
            rate_hz,
            control_point_m,
            source,
            steps,
            step_lines,
            component_lines,
        })
    }

    /// The raw source signal; synthetic sources are sampled at `rate_hz`.
    pub fn source_signal(&self, rate_hz: f64) -> Result<Signal, SignalError> {
        match &self.source {
            Source::Csv { path } => super::csv_source::read_csv_signal(path),
            Source::Sbg { path, options } => super::sbg_source::read_sbg_signal(path, options),
            Source::Synthetic {
                duration_s,
                components,
            } => self.synthesize(*duration_s, components, rate_hz),
        }
    }

    fn synthesize(
        &self,
        duration_s: f64,
        components: &[Component],
        rate_hz: f64,
    ) -> Result<Signal, SignalError> {
        let n =
            super::resample::grid_len(duration_s, rate_hz).map_err(|e| SignalError::Result {
                file: self.file.clone(),
                message: format!("source: {e}"),
            })?;
        let mut signal = Signal::uniform(rate_hz, n);
        for (i, c) in components.iter().enumerate() {
            let fail = |m: String| SignalError::Invalid {
                file: self.file.clone(),
                line: self.component_lines.get(i).copied().unwrap_or(0),
                key: format!("source.components[{i}]"),
                message: m,
            };
            match c {
                Component::Wave { dof, waveform } => {
                    let x = waveform.generate(rate_hz, n).map_err(|e| fail(e.0))?;
                    signal.add_to_channel(*dof, &x).map_err(|e| fail(e.0))?;
                }
                Component::Road { drive, dofs } => {
                    let m = mount_motion(drive, rate_hz, n).map_err(|e| fail(e.0))?;
                    for (d, x) in [
                        (Dof::Roll, &m.roll_rad),
                        (Dof::Sway, &m.sway_m),
                        (Dof::Heave, &m.heave_m),
                    ] {
                        if dofs.contains(d) {
                            signal.add_to_channel(d, x).map_err(|e| fail(e.0))?;
                        }
                    }
                }
            }
        }
        Ok(signal)
    }

    /// Source plus every step, at control rate `rate_hz` (before the final resampling and
    /// control-point conversion).
    pub fn processed_signal(&self, rate_hz: f64) -> Result<Signal, SignalError> {
        let mut signal = self.source_signal(rate_hz)?;
        signal.validate().map_err(|e| SignalError::Result {
            file: self.file.clone(),
            message: format!("source: {e}"),
        })?;
        apply_steps(&mut signal, &self.steps, rate_hz).map_err(|(i, e)| SignalError::Step {
            file: self.file.clone(),
            line: self.step_lines.get(i).copied().unwrap_or(0),
            index: i,
            kind: self.steps.get(i).map_or("?", Step::kind_name),
            message: e.0,
        })?;
        Ok(signal)
    }

    /// The trajectory at the spec's own rate.
    pub fn build(&self) -> Result<Trajectory, SignalError> {
        self.build_at(self.rate_hz)
    }

    /// The trajectory at `rate_hz` (overriding the spec's `rate_hz`).
    pub fn build_at(&self, rate_hz: f64) -> Result<Trajectory, SignalError> {
        let signal = self.processed_signal(rate_hz)?;
        Trajectory::from_signal(&signal, rate_hz, self.control_point_m).map_err(|e| {
            SignalError::Result {
                file: self.file.clone(),
                message: e.0,
            }
        })
    }
}

fn source(
    ctx: &Ctx<'_>,
    raw: RawSource,
    base_dir: &Path,
    text: &str,
    component_lines: &mut Vec<usize>,
) -> Result<Source, SignalError> {
    let kind_name = match raw.kind {
        RawSourceKind::Csv => "csv",
        RawSourceKind::Sbg => "sbg",
        RawSourceKind::Synthetic => "synthetic",
    };
    let only = |key: &str, given: bool, allowed: &[RawSourceKind], what: &str| {
        if given && !allowed.contains(&raw.kind) {
            Err(ctx.err(
                key,
                format!("applies only to {what} sources, not kind = \"{kind_name}\""),
            ))
        } else {
            Ok(())
        }
    };
    use RawSourceKind::*;
    only("file", raw.file.is_some(), &[Csv, Sbg], "csv and sbg")?;
    only("dofs", raw.dofs.is_some(), &[Sbg], "sbg")?;
    only("max_gap_s", raw.max_gap_s.is_some(), &[Sbg], "sbg")?;
    only("mounting", raw.mounting.is_some(), &[Sbg], "sbg")?;
    only(
        "duration_s",
        raw.duration_s.is_some(),
        &[Synthetic],
        "synthetic",
    )?;
    only(
        "components",
        raw.components.is_some(),
        &[Synthetic],
        "synthetic",
    )?;
    let path = || {
        raw.file
            .as_ref()
            .map(|f| base_dir.join(f))
            .ok_or_else(|| ctx.err("file", "is missing"))
    };
    Ok(match raw.kind {
        Csv => Source::Csv { path: path()? },
        Sbg => {
            let dofs = match &raw.dofs {
                None => DofSet::of(&[Dof::Roll, Dof::Pitch, Dof::Heave]),
                Some(n) => ctx.dofs(n)?,
            };
            if let Some(d) = dofs
                .iter()
                .find(|d| !matches!(d, Dof::Roll | Dof::Pitch | Dof::Heave))
            {
                return Err(ctx.err(
                    "dofs",
                    format!("an sbg capture provides roll, pitch and heave, not {d}"),
                ));
            }
            let m = raw.mounting.unwrap_or_default();
            let mctx = Ctx {
                file: ctx.file,
                line: ctx.line,
                key: "source.mounting".into(),
            };
            let mounting = ImuMounting {
                roll_offset_rad: mctx
                    .finite("roll_offset_deg", m.roll_offset_deg.unwrap_or(0.0))?
                    .to_radians(),
                pitch_offset_rad: mctx
                    .finite("pitch_offset_deg", m.pitch_offset_deg.unwrap_or(0.0))?
                    .to_radians(),
                swap_roll_pitch: m.swap_roll_pitch.unwrap_or(false),
                invert_roll: m.invert_roll.unwrap_or(false),
                invert_pitch: m.invert_pitch.unwrap_or(false),
            };
            let max_gap_s = ctx.non_negative(
                "max_gap_s",
                raw.max_gap_s
                    .unwrap_or(super::sbg_source::DEFAULT_MAX_GAP_S),
            )?;
            Source::Sbg {
                path: path()?,
                options: SbgOptions {
                    dofs,
                    max_gap_s,
                    mounting,
                },
            }
        }
        Synthetic => {
            let duration_s = ctx.positive(
                "duration_s",
                raw.duration_s
                    .ok_or_else(|| ctx.err("duration_s", "is missing"))?,
            )?;
            if duration_s > 24.0 * 3600.0 {
                return Err(ctx.err("duration_s", format!("= {duration_s} exceeds 24 h")));
            }
            let raw_components = raw.components.unwrap_or_default();
            if raw_components.is_empty() {
                return Err(ctx.err(
                    "components",
                    "is missing: add at least one [[source.components]] table",
                ));
            }
            let mut components = Vec::with_capacity(raw_components.len());
            for (i, c) in raw_components.into_iter().enumerate() {
                let cctx = Ctx {
                    file: ctx.file,
                    line: line_of(text, c.span().start),
                    key: format!("source.components[{i}]"),
                };
                components.push(super::spec_components::component(
                    &cctx,
                    c.into_inner(),
                    duration_s,
                )?);
                component_lines.push(cctx.line);
            }
            Source::Synthetic {
                duration_s,
                components,
            }
        }
    })
}

fn step(ctx: &Ctx<'_>, raw: RawStep) -> Result<Step, SignalError> {
    let order = |o: u32| {
        let o = o as usize;
        if (1..=super::filter::MAX_ORDER).contains(&o) {
            Ok(o)
        } else {
            Err(ctx.err(
                "order",
                format!("= {o} must lie in 1..={}", super::filter::MAX_ORDER),
            ))
        }
    };
    Ok(match raw {
        RawStep::RemoveMean { dofs } => Step::RemoveMean {
            dofs: ctx.targets(&dofs)?,
        },
        RawStep::Detrend { dofs } => Step::Detrend {
            dofs: ctx.targets(&dofs)?,
        },
        RawStep::Lowpass {
            dofs,
            order: o,
            cutoff_hz,
        } => Step::LowPass {
            dofs: ctx.targets(&dofs)?,
            order: order(o)?,
            cutoff_hz: ctx.positive("cutoff_hz", cutoff_hz)?,
        },
        RawStep::Highpass {
            dofs,
            order: o,
            cutoff_hz,
        } => Step::HighPass {
            dofs: ctx.targets(&dofs)?,
            order: order(o)?,
            cutoff_hz: ctx.positive("cutoff_hz", cutoff_hz)?,
        },
        RawStep::Resample { rate_hz } => Step::Resample {
            rate_hz: rate_hz.map(|r| ctx.positive("rate_hz", r)).transpose()?,
        },
        RawStep::Scale { dofs, factor } => Step::Scale {
            dofs: ctx.targets(&dofs)?,
            factor: ctx.finite("factor", factor)?,
        },
        RawStep::Offset {
            dofs,
            offset_m,
            offset_deg,
        } => {
            let set = ctx.dofs(&dofs)?;
            let angular: Vec<bool> = set.iter().map(Dof::is_angular).collect();
            if angular.iter().any(|a| *a) && angular.iter().any(|a| !*a) {
                return Err(ctx.err(
                    "dofs",
                    "mixes angles and translations; use one offset step for each",
                ));
            }
            let first = set.iter().next().unwrap_or(Dof::Heave);
            Step::Offset {
                dofs: Targets::Only(set),
                offset: ctx.unit_value(first, "offset", "", offset_deg, offset_m)?,
            }
        }
        RawStep::Crop { start_s, end_s } => {
            let start_s = ctx.non_negative("start_s", start_s.unwrap_or(0.0))?;
            if let Some(e) = end_s
                && !(e > start_s && e.is_finite())
            {
                return Err(ctx.err("end_s", format!("= {e} must be after start_s = {start_s}")));
            }
            Step::Crop { start_s, end_s }
        }
        RawStep::Fade {
            dofs,
            fade_in_s,
            fade_out_s,
        } => {
            if fade_in_s.is_none() && fade_out_s.is_none() {
                return Err(ctx.err("", "needs fade_in_s, fade_out_s or both"));
            }
            Step::Fade {
                dofs: ctx.targets(&dofs)?,
                fade_in_s: ctx.non_negative("fade_in_s", fade_in_s.unwrap_or(0.0))?,
                fade_out_s: ctx.non_negative("fade_out_s", fade_out_s.unwrap_or(0.0))?,
            }
        }
        RawStep::TimeScale { factor } => Step::TimeScale {
            factor: ctx.positive("factor", factor)?,
        },
    })
}
