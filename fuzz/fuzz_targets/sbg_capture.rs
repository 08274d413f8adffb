//! Arbitrary bytes as an sbgECom capture file through the drive-signal `sbg` source
//! (`signal::sbg_source::read_sbg_signal`: decoding, time unwrapping, usable span, gap
//! bridging, spline onto the EKF grid). Every capture ends in a valid signal or in an
//! error naming the capture file.
//!
//! Input layout: byte 0 = channel set (bits 0-2: roll, pitch, heave), mounting flags
//! (bits 3-5) and framing (bit 6), byte 1 = longest bridged gap (× 10 ms), then the
//! capture. With bit 6 set the rest is not bytes of a capture but a list of logs, each a
//! selector byte (EKF_EULER, SHIP_MOTION, SHIP_MOTION_HP or STATUS) and its payload,
//! which the target frames with valid CRCs, so the fuzzer works on time stamps, values
//! and status bits instead of on getting CRCs right.

#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use rigd::drivers::sbg::encode;
use rigd::signal::sbg_source::{ImuMounting, SbgOptions, read_sbg_signal};
use rigd::signal::{Dof, DofSet, SignalError};

fn capture_path() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("rigd-fuzz-sbg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch folder");
        dir.join("capture.sbg")
    })
}

/// Frames `(selector, payload)` records as valid sbgECom frames of class 0.
fn frame_logs(mut records: &[u8]) -> Vec<u8> {
    // (message id, payload length): EKF_EULER 40, SHIP_MOTION and _HP 46, STATUS 22.
    const KINDS: [(u8, usize); 4] = [(6, 40), (9, 46), (32, 46), (1, 22)];
    let mut out = Vec::new();
    while let Some((&selector, rest)) = records.split_first() {
        let (msg_id, len) = KINDS[usize::from(selector % 4)];
        let len = len.min(rest.len());
        encode::frame(msg_id, 0, &rest[..len], &mut out).expect("short payload");
        records = &rest[len..];
    }
    out
}

fuzz_target!(|data: &[u8]| {
    let [flags, gap, capture @ ..] = data else {
        return;
    };
    let mut dofs = DofSet::NONE;
    for (bit, dof) in [(1, Dof::Roll), (2, Dof::Pitch), (4, Dof::Heave)] {
        dofs.0[dof.index()] = flags & bit != 0;
    }
    let options = SbgOptions {
        dofs,
        max_gap_s: f64::from(*gap) * 0.01,
        mounting: ImuMounting {
            roll_offset_rad: 0.01,
            pitch_offset_rad: -0.02,
            swap_roll_pitch: flags & 8 != 0,
            invert_roll: flags & 16 != 0,
            invert_pitch: flags & 32 != 0,
        },
    };
    let framed;
    let capture = if flags & 64 != 0 {
        framed = frame_logs(capture);
        &framed[..]
    } else {
        capture
    };
    let path = capture_path();
    std::fs::write(path, capture).expect("write the capture");
    let file = path.display().to_string();
    match read_sbg_signal(path, &options) {
        Ok(signal) => {
            assert!(signal.len() >= 2);
            assert_eq!(signal.time_s[0], 0.0);
            if let Err(e) = signal.validate() {
                panic!("the sbg source returned an invalid signal: {e}");
            }
            for d in signal.driven() {
                assert!(dofs.contains(d), "{d} was not requested");
            }
        }
        Err(SignalError::Sbg { file: f, message }) => {
            assert_eq!(f, file);
            assert!(!message.is_empty());
        }
        Err(other) => panic!("unexpected error kind: {other:?}"),
    }
});
