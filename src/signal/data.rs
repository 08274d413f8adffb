//! The working signal a source produces and each preprocessing step transforms.

use super::dof::Dof;
use super::error::ProcessError;

/// Relative tolerance on sample intervals for a signal to count as uniformly sampled.
const UNIFORM_TOLERANCE: f64 = 1e-6;

/// A multi-DOF time series in SI units (m, rad), column-wise.
///
/// Time starts at 0 s at the first sample after every source and every step that changes the
/// time axis. DOF the source does not provide are `None` (zero when played).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Signal {
    /// Sample times, s, strictly increasing.
    pub time_s: Vec<f64>,
    /// One column per DOF in pose order, SI units; `None` = not driven.
    pub channels: [Option<Vec<f64>>; 6],
}

impl Signal {
    /// A signal on a uniform grid of `n` samples at `rate_hz`, with no channels yet.
    pub fn uniform(rate_hz: f64, n: usize) -> Self {
        Self {
            time_s: (0..n).map(|k| k as f64 / rate_hz).collect(),
            channels: Default::default(),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when the signal has no samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Time of the last sample, s (0 when empty).
    pub fn duration_s(&self) -> f64 {
        self.time_s.last().copied().unwrap_or(0.0) - self.time_s.first().copied().unwrap_or(0.0)
    }

    /// The channel of `dof`, if the signal drives it.
    pub fn channel(&self, dof: Dof) -> Option<&[f64]> {
        self.channels[dof.index()].as_deref()
    }

    /// Sets (or replaces) the channel of `dof`; its length must equal [`Signal::len`].
    pub fn set_channel(&mut self, dof: Dof, values: Vec<f64>) -> Result<(), ProcessError> {
        if values.len() != self.len() {
            return Err(ProcessError::new(format!(
                "channel {dof} has {} samples, the time axis {}",
                values.len(),
                self.len()
            )));
        }
        self.channels[dof.index()] = Some(values);
        Ok(())
    }

    /// Adds `values` to the channel of `dof`, creating it if absent.
    pub fn add_to_channel(&mut self, dof: Dof, values: &[f64]) -> Result<(), ProcessError> {
        if values.len() != self.len() {
            return Err(ProcessError::new(format!(
                "component for {dof} has {} samples, the time axis {}",
                values.len(),
                self.len()
            )));
        }
        let n = self.len();
        let ch = self.channels[dof.index()].get_or_insert_with(|| vec![0.0; n]);
        for (c, v) in ch.iter_mut().zip(values) {
            *c += v;
        }
        Ok(())
    }

    /// The sampling rate if the samples are evenly spaced (within a relative 1e-6), else
    /// `None`. A signal with fewer than two samples has no rate.
    pub fn uniform_rate_hz(&self) -> Option<f64> {
        let n = self.len();
        if n < 2 {
            return None;
        }
        let dt = (self.time_s[n - 1] - self.time_s[0]) / (n - 1) as f64;
        if dt.is_nan() || dt <= 0.0 {
            return None;
        }
        let ok = self
            .time_s
            .windows(2)
            .all(|w| ((w[1] - w[0]) - dt).abs() <= UNIFORM_TOLERANCE * dt);
        ok.then(|| 1.0 / dt)
    }

    /// Shifts the time axis so the first sample is at 0 s.
    pub fn rezero_time(&mut self) {
        if let Some(&t0) = self.time_s.first()
            && t0 != 0.0
        {
            for t in &mut self.time_s {
                *t -= t0;
            }
        }
    }

    /// The DOF the signal drives, in pose order.
    pub fn driven(&self) -> impl Iterator<Item = Dof> + '_ {
        Dof::ALL
            .into_iter()
            .filter(|d| self.channels[d.index()].is_some())
    }

    /// Checks every time and value is finite and time strictly increases.
    pub fn validate(&self) -> Result<(), ProcessError> {
        for (k, w) in self.time_s.windows(2).enumerate() {
            if w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater) {
                return Err(ProcessError::new(format!(
                    "time does not increase at sample {} (t = {} s after {} s)",
                    k + 1,
                    w[1],
                    w[0]
                )));
            }
        }
        if let Some(k) = self.time_s.iter().position(|t| !t.is_finite()) {
            return Err(ProcessError::new(format!(
                "time of sample {k} is not finite"
            )));
        }
        for d in self.driven() {
            if let Some(k) = self
                .channel(d)
                .and_then(|c| c.iter().position(|v| !v.is_finite()))
            {
                return Err(ProcessError::new(format!(
                    "{d} is not finite at t = {} s",
                    self.time_s[k]
                )));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_rate_is_detected_and_rejected_for_jitter() {
        let mut s = Signal::uniform(200.0, 1000);
        assert!((s.uniform_rate_hz().unwrap() - 200.0).abs() < 1e-9);
        s.time_s[500] += 1e-4;
        assert_eq!(s.uniform_rate_hz(), None);
    }

    #[test]
    fn add_creates_and_sums_channels() {
        let mut s = Signal::uniform(10.0, 3);
        s.add_to_channel(Dof::Roll, &[1.0, 2.0, 3.0]).unwrap();
        s.add_to_channel(Dof::Roll, &[1.0, 1.0, 1.0]).unwrap();
        assert_eq!(s.channel(Dof::Roll), Some(&[2.0, 3.0, 4.0][..]));
        assert!(s.add_to_channel(Dof::Heave, &[1.0]).is_err());
        assert_eq!(s.driven().collect::<Vec<_>>(), vec![Dof::Roll]);
    }
}
