//! Decoding of capture bytes into attitude and heave records (waits for the sbg codec).

use super::error::SignalError;
use super::sbg_source::{AttitudeRecord, HeaveRecord};

pub(super) fn records(
    file: &str,
    _bytes: &[u8],
) -> Result<(Vec<AttitudeRecord>, Vec<HeaveRecord>), SignalError> {
    Err(SignalError::Sbg {
        file: file.into(),
        message: "sbgECom decoding is not available in this build yet".into(),
    })
}
