//! Report errors. Each names the file or folder concerned; the stable part of the message
//! comes first.

use std::path::PathBuf;

/// Result alias of the `report` module.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why a report could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The recording could not be read: unreadable, not MCAP, or a message that does not
    /// decode (the reader's error names the file).
    #[error(transparent)]
    Record(#[from] crate::record::Error),
    /// The file holds no MCAP record at all (empty, or cut before its first record).
    #[error("no MCAP records in the file (empty or not a recording): {path}")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The output folder could not be created.
    #[error("cannot create report folder: {source}: {path}")]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A report file could not be written.
    #[error("cannot write report file: {source}: {path}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The report could not be encoded as JSON (a bug rather than an input problem).
    #[error("cannot encode report as JSON: {source}")]
    Json {
        /// serde_json's reason.
        #[from]
        source: serde_json::Error,
    },
    /// A plot could not be drawn or saved.
    #[error("cannot draw plot: {reason}: {path}")]
    Plot {
        /// The plot file.
        path: PathBuf,
        /// The plotting library's reason.
        reason: String,
    },
    /// The shipped plot font could not be registered.
    #[error("cannot load the plot font (assets/fonts/DejaVuSans.ttf)")]
    Font,
}
