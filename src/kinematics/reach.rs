//! Single-DOF reach: how far each DOF alone can move from neutral before any check fails.

use std::f64::consts::PI;

use super::forward::PITCH_GUARD_RAD;
use super::{Hexapod, Pose};

/// Scan step along a translation axis, m: finer than any reachable interval of a real rig.
const TRANSLATION_STEP_M: f64 = 0.002;
/// Scan step along a rotation axis, rad (0.1°).
const ROTATION_STEP_RAD: f64 = 0.1 * PI / 180.0;
/// Farthest translation scanned, m.
const TRANSLATION_SPAN_M: f64 = 5.0;
/// Boundaries are bisected until the bracket is this narrow (m or rad).
const BISECTION_WIDTH: f64 = 1e-10;

impl Hexapod {
    /// Reachable extent `[min, max]` of each DOF alone from neutral, in pose order (surge,
    /// sway, heave in m; roll, pitch, yaw in rad), by the full [`Hexapod::check`].
    ///
    /// Each direction is scanned outward in small steps until the first unreachable pose, then
    /// the boundary is bisected to 1e-10. A direction reachable to the end of the scan
    /// (5 m, ±89° pitch, ±180° roll/yaw) reports the end of the scan. All zeros when neutral
    /// itself is not reachable. Runs a few thousand checks; meant for start-up and tools, not
    /// the control tick.
    pub fn single_dof_reach(&self) -> [[f64; 2]; 6] {
        let mut out = [[0.0; 2]; 6];
        if !self.is_reachable(&Pose::NEUTRAL) {
            return out;
        }
        for (dof, extent) in out.iter_mut().enumerate() {
            let (step, span) = match dof {
                0..=2 => (TRANSLATION_STEP_M, TRANSLATION_SPAN_M),
                4 => (ROTATION_STEP_RAD, PITCH_GUARD_RAD),
                _ => (ROTATION_STEP_RAD, PI),
            };
            for (side, sign) in [-1.0, 1.0].into_iter().enumerate() {
                extent[side] = sign * self.reach_along_axis(dof, sign, step, span);
            }
        }
        out
    }

    /// Distance from neutral along `sign`·axis `dof` to the first unreachable pose.
    fn reach_along_axis(&self, dof: usize, sign: f64, step: f64, span: f64) -> f64 {
        let reachable = |t: f64| {
            let mut q = [0.0; 6];
            q[dof] = sign * t;
            self.is_reachable(&Pose::from_array(q))
        };
        let mut inside = 0.0;
        let mut n = 1;
        loop {
            let t = (n as f64 * step).min(span);
            if !reachable(t) {
                let mut outside = t;
                while outside - inside > BISECTION_WIDTH {
                    let mid = 0.5 * (inside + outside);
                    if reachable(mid) {
                        inside = mid;
                    } else {
                        outside = mid;
                    }
                }
                return inside;
            }
            inside = t;
            if t >= span {
                return span;
            }
            n += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::testdata::reference;

    #[test]
    fn reproduces_the_single_dof_reach_table() {
        // Kinematics notes 6.3: metres to 4 decimals, degrees to 2.
        let reach = reference().single_dof_reach();
        let expected = [
            ([-0.5303, 0.4620], 1.0, 0.5e-4),
            ([-0.4491, 0.4491], 1.0, 0.5e-4),
            ([-0.4038, 0.3617], 1.0, 0.5e-4),
            ([-17.85, 17.85], 1f64.to_degrees(), 0.5e-2),
            ([-19.55, 18.23], 1f64.to_degrees(), 0.5e-2),
            ([-21.51, 21.51], 1f64.to_degrees(), 0.5e-2),
        ];
        for (dof, (want, scale, tol)) in expected.iter().enumerate() {
            for side in 0..2 {
                let got = reach[dof][side] * scale;
                assert!(
                    (got - want[side]).abs() <= *tol,
                    "dof {dof} side {side}: {got} vs {}",
                    want[side]
                );
            }
        }
    }

    #[test]
    fn reach_boundaries_are_tight() {
        let h = reference();
        let reach = h.single_dof_reach();
        for (dof, extent) in reach.iter().enumerate() {
            for &t in extent {
                let mut q = [0.0; 6];
                q[dof] = t;
                assert!(h.is_reachable(&super::Pose::from_array(q)));
                q[dof] = t * (1.0 + 1e-6);
                assert!(!h.is_reachable(&super::Pose::from_array(q)));
            }
        }
    }
}
