//! The one pre-flight of a signal run, shared by `rigctl signal check` and the daemon's
//! `start_run`, so the two refuse exactly the same specs for the same reasons:
//!
//! 1. the trajectory report ([`crate::signal::preflight`]): every sample through IK and the
//!    workspace, leg speed and acceleration, pose soft limits — every violation span with
//!    its limit and worst value, and the smallest margins;
//! 2. the run as the daemon plays it ([`PreparedRun::signal`]): the run-length limit and the
//!    jerk-limited engage and finish moves, checked sample by sample like the playout.
//!
//! The run passes when both do. [`SignalVerdict::findings`] lists what failed, each with its
//! limit, in the words `signal check` prints.

use crate::config::RigConfig;
use crate::signal::Trajectory;
use crate::signal::preflight::{PreflightReport, preflight};

use super::run::{PreflightError, PreparedRun, RunRig};

/// Findings listed at most in one refusal; the rest are counted.
pub const MAX_FINDINGS: usize = 20;

/// The verdict of [`preflight_signal`].
#[derive(Debug)]
pub struct SignalVerdict {
    /// The trajectory's report (what `rigctl signal check` prints).
    pub report: PreflightReport,
    /// The run as the daemon would play it, or why it cannot be built.
    pub run: Result<PreparedRun, PreflightError>,
}

impl SignalVerdict {
    /// Both checks passed.
    pub fn passed(&self) -> bool {
        self.report.passed() && self.run.is_ok()
    }

    /// The run's own failure (`run: …`), unless the report names it already: a playout
    /// sample over a limit is one of the report's spans; the run-length limit and the
    /// engage and finish moves are the run's own.
    pub fn run_finding(&self) -> Option<String> {
        let e = self.run.as_ref().err()?;
        let named = !self.report.passed()
            && e.part == super::run::RunPart::Playout
            && e.failure.is_sample_limit();
        (!named).then(|| format!("run: {e}"))
    }

    /// What failed, at most `max` lines (then one line counting the rest): every violation
    /// span of the report, then [`Self::run_finding`].
    pub fn findings(&self, max: usize) -> Vec<String> {
        let mut all: Vec<String> = self
            .report
            .violations
            .iter()
            .map(|v| v.to_string().trim().to_string())
            .collect();
        all.extend(self.run_finding());
        if all.len() > max {
            let rest = all.len() - max;
            all.truncate(max);
            all.push(format!("… and {rest} more"));
        }
        all
    }

    /// The run, if it passed.
    pub fn into_run(self) -> Option<PreparedRun> {
        if self.report.passed() {
            self.run.ok()
        } else {
            None
        }
    }
}

/// Pre-flights `trajectory` (at the rig's control rate) on the rig of `config` with every
/// excursion scaled by `amplitude_scale`; see the module doc.
pub fn preflight_signal(
    config: &RigConfig,
    rig: &RunRig,
    trajectory: &Trajectory,
    amplitude_scale: f64,
) -> SignalVerdict {
    // A copy only when scaled: a 30-minute signal is 50 MB of columns.
    let scaled_copy;
    let scaled = if amplitude_scale == 1.0 {
        trajectory
    } else {
        let mut t = trajectory.clone();
        for column in &mut t.dof {
            for v in column.iter_mut() {
                *v *= amplitude_scale;
            }
        }
        scaled_copy = t;
        &scaled_copy
    };
    let report = preflight(scaled, config);
    let poses = (0..scaled.len()).map(|k| scaled.pose_at(k)).collect();
    // The report has checked every playout sample; the run adds its length and its moves
    // (the spec's preprocessing has faded the signal in and out already).
    let run = PreparedRun::signal_after_report(rig, poses, &report);
    SignalVerdict { report, run }
}
