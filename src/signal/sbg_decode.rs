//! Capture bytes → attitude and heave records, via the sbgECom codec.

use super::error::SignalError;
use super::sbg_source::{AttitudeRecord, HeaveRecord};
use crate::drivers::sbg::decode_capture;

/// Decodes `bytes` (a raw capture) into EKF_EULER and SHIP_MOTION records with times in
/// seconds of unwrapped device time, relative to the first decoded log.
pub(super) fn records(
    file: &str,
    bytes: &[u8],
) -> Result<(Vec<AttitudeRecord>, Vec<HeaveRecord>), SignalError> {
    let capture = decode_capture(bytes);
    let Some(first) = capture.logs.first() else {
        return Err(SignalError::Sbg {
            file: file.into(),
            message: format!(
                "no sbgECom log found in {} bytes (not a capture, or a different protocol)",
                bytes.len()
            ),
        });
    };
    let t0 = first.time_us;
    // Unwrapped device µs relative to the first log: exact in f64 for any capture length.
    let seconds = |t: u64| (t as i128 - t0 as i128) as f64 * 1e-6;
    let attitude = capture
        .ekf_euler()
        .map(|(t, e)| AttitudeRecord {
            time_s: seconds(t),
            roll_rad: e.roll_rad,
            pitch_rad: e.pitch_rad,
            usable: e.solution_status.roll_usable(),
        })
        .collect();
    let heave = capture
        .ship_motion()
        .map(|(t, s)| HeaveRecord {
            time_s: seconds(t),
            heave_down_m: s.heave_m,
            usable: s.status.heave_valid(),
        })
        .collect();
    Ok((attitude, heave))
}
