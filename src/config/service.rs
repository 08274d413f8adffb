//! Validation of the service sections: `[api]` (the operator socket) and `[recording]`
//! (where runs are recorded).

use std::path::PathBuf;

use super::raw::{RawApi, RawRecording};
use super::validate::Checker;
use super::{ApiConfig, RecordingConfig};

pub(super) fn api(c: &mut Checker, a: Option<&RawApi>) -> Option<ApiConfig> {
    let Some(a) = a else {
        return Some(ApiConfig::default());
    };
    let key = "api.socket_path";
    let p = &a.socket_path;
    let reason = if p.trim().is_empty() {
        Some("must name a socket file".to_string())
    } else if p.contains('\0') {
        Some("must not contain a NUL character".to_string())
    } else if !p.starts_with('/') {
        // The daemon runs from systemd with an arbitrary working directory.
        Some("must be an absolute path".to_string())
    } else if p.ends_with('/') {
        Some("must name a file, not a directory".to_string())
    } else if p.len() > ApiConfig::MAX_SOCKET_PATH_BYTES {
        Some(format!(
            "is {} bytes long; a Unix socket path may have at most {} bytes",
            p.len(),
            ApiConfig::MAX_SOCKET_PATH_BYTES
        ))
    } else {
        None
    };
    match reason {
        Some(r) => {
            c.fail(key, format!("= \"{p}\" {r}"));
            None
        }
        None => Some(ApiConfig {
            socket_path: PathBuf::from(p),
        }),
    }
}

pub(super) fn recording(c: &mut Checker, r: Option<&RawRecording>) -> Option<RecordingConfig> {
    let Some(r) = r else {
        return Some(RecordingConfig::default());
    };
    let f = &r.folder;
    let reason = if f.trim().is_empty() {
        Some("must name a folder")
    } else if f.contains('\0') {
        Some("must not contain a NUL character")
    } else {
        None
    };
    match reason {
        Some(why) => {
            c.fail("recording.folder", format!("= \"{f}\" {why}"));
            None
        }
        None => Some(RecordingConfig {
            folder: PathBuf::from(f),
        }),
    }
}
