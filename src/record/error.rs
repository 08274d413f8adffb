//! Recorder and reader errors. Each names the file; the stable part of the message comes first.

use std::path::PathBuf;

/// Result alias of the `record` module.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why a recording could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The recording folder could not be created.
    #[error("cannot create recording folder: {source}: {path}")]
    CreateFolder {
        /// The folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The MCAP file could not be created.
    #[error("cannot create recording: {source}: {path}")]
    CreateFile {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// Writing MCAP records failed (disk full, I/O error, …).
    #[error("cannot write recording: {source}: {path}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The MCAP writer's reason.
        source: mcap::McapError,
    },
    /// A message could not be encoded as JSON (a bug rather than an input problem).
    #[error("cannot encode message on {topic}: {source}: {path}")]
    Encode {
        /// The file being written.
        path: PathBuf,
        /// The channel.
        topic: &'static str,
        /// serde_json's reason.
        source: serde_json::Error,
    },
    /// The recorder thread could not be started.
    #[error("cannot start recorder thread: {source}: {path}")]
    Spawn {
        /// The file that was opened for it.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The recorder has already ended (finished, or stopped by a write error that
    /// [`RecorderHandle::finish`](super::RecorderHandle::finish) reports).
    #[error("recorder has ended: {path}")]
    RecorderEnded {
        /// The file it was writing.
        path: PathBuf,
    },
    /// The recorder thread ended without reporting (it panicked).
    #[error("recorder thread ended abnormally: {path}")]
    RecorderLost {
        /// The file it was writing.
        path: PathBuf,
    },
    /// The recording could not be opened or read from disk.
    #[error("cannot read recording: {source}: {path}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not an MCAP file (or is damaged before its first record).
    #[error("not an MCAP recording: {source}: {path}")]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// The MCAP reader's reason.
        source: mcap::McapError,
    },
    /// A message on a known channel does not decode as its schema says.
    #[error("bad message on {topic} at log time {log_time_ns} ns: {source}: {path}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// The channel.
        topic: String,
        /// The message's log time.
        log_time_ns: u64,
        /// serde_json's reason.
        source: serde_json::Error,
    },
}
