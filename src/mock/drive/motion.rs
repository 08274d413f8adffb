//! The mock drive's mechanics: a second-order position response to the interpolated CSP
//! demand, with velocity feed-forward, velocity and stroke limits, and the quick-stop ramp.
//!
//! `ẍ = ω²·(d − x) + 2ζω·(k_ff·ḋ − ẋ)`, integrated semi-implicitly in sub-steps of at most
//! [`MAX_SUBSTEP_NS`], `|ẋ| ≤ v_max`, `x` held inside the stroke (end stops). `d` is the
//! demand and `ḋ` its slope over the interpolation segment. With full feed-forward
//! (`k_ff` = 1, as a servo drive in CSP mode is tuned) the error `e = d − x` obeys
//! `ë + 2ζω·ė + ω²·e = d̈`: a demand at constant speed is followed without lag (but for the
//! integration's one sub-step), and a constant acceleration `a` leaves about `a/ω²`
//! (0.1 mm per m/s² at 15 Hz). Without it (`k_ff` = 0) the
//! axis lags a ramp by `2ζ/ω·v` (19 ms × v at 15 Hz, ζ 0.9: 4.4 mm at 0.23 m/s).

/// Longest integration sub-step, ns (ω·dt stays ≪ 1 for the response frequencies used).
pub const MAX_SUBSTEP_NS: u64 = 100_000;

/// How the motor is driven during an integration interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Drive {
    /// Position control towards the demand.
    Follow,
    /// Decelerate to standstill at the quick-stop deceleration.
    Ramp,
    /// Brake: standstill.
    Hold,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Motion {
    pub position: f64,
    pub velocity: f64,
    /// Interpolation segment: demand goes from `from` to `to` over `period_ns` from `start_ns`.
    pub from: f64,
    pub to: f64,
    pub start_ns: u64,
    pub period_ns: u64,
    pub omega: f64,
    pub zeta: f64,
    /// Gain on the demand's slope in the velocity loop (1: full feed-forward).
    pub velocity_feedforward: f64,
    pub max_velocity: f64,
    pub min_position: f64,
    pub max_position: f64,
    /// True while an end stop or the velocity limit acts.
    pub limited: bool,
}

impl Motion {
    /// The demand at `t_ns`: linear interpolation over the current segment, then hold.
    pub fn demand(&self, t_ns: u64) -> f64 {
        if self.period_ns == 0 || t_ns >= self.start_ns + self.period_ns {
            return self.to;
        }
        let s = t_ns.saturating_sub(self.start_ns) as f64 / self.period_ns as f64;
        self.from + (self.to - self.from) * s
    }

    /// The demand's slope at `t_ns`: that of the current segment while it runs, then 0.
    pub fn demand_velocity(&self, t_ns: u64) -> f64 {
        if self.period_ns == 0 || t_ns < self.start_ns || t_ns >= self.start_ns + self.period_ns {
            return 0.0;
        }
        (self.to - self.from) / (self.period_ns as f64 * 1e-9)
    }

    /// Starts a new segment at `t_ns` from the current demand to `target`.
    pub fn retarget(&mut self, t_ns: u64, target: f64, period_ns: u64) {
        self.from = self.demand(t_ns);
        self.to = target;
        self.start_ns = t_ns;
        self.period_ns = period_ns;
    }

    /// Holds the demand where the axis is (bumpless start of position control).
    pub fn hold_here(&mut self, t_ns: u64) {
        self.from = self.position;
        self.to = self.position;
        self.start_ns = t_ns;
    }

    /// Integrates from `t0_ns` to `t1_ns`.
    pub fn integrate(&mut self, t0_ns: u64, t1_ns: u64, mode: Drive, decel: f64) {
        let mut t = t0_ns;
        self.limited = false;
        while t < t1_ns {
            let dt_ns = (t1_ns - t).min(MAX_SUBSTEP_NS);
            let dt = dt_ns as f64 * 1e-9;
            t += dt_ns;
            match mode {
                Drive::Follow => {
                    // The slope at the sub-step's middle: a sub-step ending on the segment's
                    // end still lies inside it.
                    let v_ff = self.velocity_feedforward * self.demand_velocity(t - dt_ns / 2);
                    let a = self.omega * self.omega * (self.demand(t) - self.position)
                        + 2.0 * self.zeta * self.omega * (v_ff - self.velocity);
                    self.velocity += a * dt;
                }
                Drive::Ramp => {
                    let dv = decel.abs() * dt;
                    self.velocity = if self.velocity.abs() <= dv {
                        0.0
                    } else {
                        self.velocity - dv * self.velocity.signum()
                    };
                }
                Drive::Hold => self.velocity = 0.0,
            }
            if self.velocity.abs() > self.max_velocity {
                self.velocity = self.max_velocity * self.velocity.signum();
                self.limited = true;
            }
            self.position += self.velocity * dt;
            if self.position < self.min_position || self.position > self.max_position {
                self.position = self.position.clamp(self.min_position, self.max_position);
                self.velocity = 0.0;
                self.limited = true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m() -> Motion {
        Motion {
            position: 0.0,
            velocity: 0.0,
            from: 0.0,
            to: 0.0,
            start_ns: 0,
            period_ns: 2_000_000,
            omega: 2.0 * std::f64::consts::PI * 10.0,
            zeta: 0.7,
            velocity_feedforward: 0.0,
            max_velocity: 1e9,
            min_position: -1e9,
            max_position: 1e9,
            limited: false,
        }
    }

    #[test]
    fn a_step_settles_with_the_second_order_overshoot() {
        let mut m = m();
        m.retarget(0, 1000.0, 2_000_000);
        let mut peak: f64 = 0.0;
        for k in 0..1000u64 {
            m.integrate(k * 1_000_000, (k + 1) * 1_000_000, Drive::Follow, 0.0);
            peak = peak.max(m.position);
        }
        assert!((m.position - 1000.0).abs() < 1.0, "{}", m.position);
        // ζ = 0.7: overshoot exp(−πζ/√(1−ζ²)) ≈ 4.6 %, a little less for the ramped step.
        assert!(peak > 1020.0 && peak < 1050.0, "peak {peak}");
    }

    /// Follows a demand at `v` counts/s, 2 ms segments, for 1 s; the largest error over the
    /// last half second (the settled lag).
    fn settled_lag(velocity_feedforward: f64, omega: f64, zeta: f64, v: f64) -> f64 {
        let mut m = m();
        m.omega = omega;
        m.zeta = zeta;
        m.velocity_feedforward = velocity_feedforward;
        let period = 2_000_000u64;
        let mut worst: f64 = 0.0;
        for k in 0..500u64 {
            let t = k * period;
            m.retarget(t, v * ((k + 1) * period) as f64 * 1e-9, period);
            m.integrate(t, t + period, Drive::Follow, 0.0);
            if k >= 250 {
                worst = worst.max((m.demand(t + period) - m.position).abs());
            }
        }
        worst
    }

    #[test]
    fn without_feed_forward_a_ramp_lags_by_two_zeta_over_omega_times_v() {
        // The mock rig's 15 Hz, ζ 0.9 drive at the Hongze replay's peak leg speed,
        // 0.228 m/s = 5.98e6 counts/s of a 26 214.4 counts/mm leg.
        let omega = 2.0 * std::f64::consts::PI * 15.0;
        let v = 0.228 * 26_214_400.0;
        let lag = settled_lag(0.0, omega, 0.9, v);
        let expected = 2.0 * 0.9 / omega * v;
        assert!((lag / expected - 1.0).abs() < 0.01, "{lag} vs {expected}");
        // 4.35 mm: above the supervisor's 4 mm following-error limit.
        assert!(lag / 26_214.4 > 4.3, "{} mm", lag / 26_214.4);
    }

    #[test]
    fn with_full_feed_forward_a_ramp_is_followed_without_lag() {
        let omega = 2.0 * std::f64::consts::PI * 15.0;
        let v = 0.228 * 26_214_400.0;
        let lag = settled_lag(1.0, omega, 0.9, v);
        // What is left is the integration's one sub-step (0.1 ms × v = 0.023 mm) where the
        // plain loop lags 4.35 mm.
        let sub_step = v * MAX_SUBSTEP_NS as f64 * 1e-9;
        assert!((lag / sub_step - 1.0).abs() < 0.01, "{lag} counts");
    }

    #[test]
    fn limits_and_ramp() {
        let mut m = m();
        m.max_velocity = 100.0;
        m.max_position = 50.0;
        m.retarget(0, 1000.0, 0);
        m.integrate(0, 2_000_000_000, Drive::Follow, 0.0);
        assert_eq!(m.position, 50.0);
        assert!(m.limited);
        m.position = 0.0;
        m.velocity = 100.0;
        m.integrate(0, 50_000_000, Drive::Ramp, 4000.0);
        assert_eq!(m.velocity, 0.0);
        // v²/2a = 1.25 counts of ramp distance.
        assert!((m.position - 1.25).abs() < 0.05, "{}", m.position);
    }

    #[test]
    fn demand_interpolates_then_holds() {
        let mut m = m();
        m.retarget(1_000_000, 100.0, 2_000_000);
        assert_eq!(m.demand(1_000_000), 0.0);
        assert_eq!(m.demand(2_000_000), 50.0);
        assert_eq!(m.demand(5_000_000), 100.0);
    }
}
