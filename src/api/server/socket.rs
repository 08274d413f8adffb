//! Creating the listening socket: refuse a live one, replace a stale one, mode 0660.

use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::time::Duration;

use tokio::net::{UnixListener, UnixStream};

use super::ServerError;
use crate::config::ApiConfig;

/// Mode of the socket file: owner and group may connect (the service's group is the
/// operators'), others not.
pub(super) const SOCKET_MODE: u32 = 0o660;

/// How long probing an existing socket may take before we call it unusable.
const PROBE_TIMEOUT: Duration = Duration::from_secs(2);

/// Identity of the socket file we created, so we only ever remove our own.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct FileId {
    dev: u64,
    ino: u64,
}

impl FileId {
    fn of(path: &Path) -> std::io::Result<Self> {
        let m = std::fs::symlink_metadata(path)?;
        Ok(Self {
            dev: m.dev(),
            ino: m.ino(),
        })
    }
}

fn io_error(path: &Path, action: &'static str, source: std::io::Error) -> ServerError {
    ServerError::Io {
        path: path.to_path_buf(),
        action,
        source,
    }
}

/// Binds `path`: creates missing parent folders, refuses if a server answers on an existing
/// socket there, removes the file if it is a stale socket (nobody listening), refuses any
/// other kind of file, then binds and sets mode 0660.
pub(super) async fn bind(path: &Path) -> Result<(UnixListener, FileId), ServerError> {
    let len = path.as_os_str().len();
    if len == 0 || len > ApiConfig::MAX_SOCKET_PATH_BYTES {
        return Err(ServerError::BadPath {
            path: path.to_path_buf(),
            reason: format!(
                "a Unix socket path must have 1..={} bytes, this one has {len}",
                ApiConfig::MAX_SOCKET_PATH_BYTES
            ),
        });
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| io_error(parent, "create the socket's folder", e))?;
    }
    match std::fs::symlink_metadata(path) {
        Ok(meta) if meta.file_type().is_socket() => remove_if_stale(path).await?,
        Ok(_) => {
            return Err(ServerError::NotASocket {
                path: path.to_path_buf(),
            });
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(io_error(path, "inspect", e)),
    }
    let listener = UnixListener::bind(path).map_err(|e| io_error(path, "bind", e))?;
    // bind() creates the file with the umask's mode; tighten (or widen) it at once, before
    // the first accept.
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(SOCKET_MODE))
        .map_err(|e| io_error(path, "set mode 0660 on", e))?;
    let id = FileId::of(path).map_err(|e| io_error(path, "inspect", e))?;
    Ok((listener, id))
}

async fn remove_if_stale(path: &Path) -> Result<(), ServerError> {
    match tokio::time::timeout(PROBE_TIMEOUT, UnixStream::connect(path)).await {
        Ok(Ok(_)) => Err(ServerError::InUse {
            path: path.to_path_buf(),
        }),
        // Nobody listens: a socket left behind by a daemon that died.
        Ok(Err(e)) if e.kind() == std::io::ErrorKind::ConnectionRefused => {
            std::fs::remove_file(path).map_err(|e| io_error(path, "remove the stale socket", e))
        }
        Ok(Err(e)) => Err(io_error(path, "probe the existing socket", e)),
        // Something holds it but does not accept: not ours to remove.
        Err(_) => Err(ServerError::InUse {
            path: path.to_path_buf(),
        }),
    }
}

/// Removes the socket file at `path` if it is still the one we created.
pub(super) fn remove_own(path: &PathBuf, id: FileId) {
    if FileId::of(path).is_ok_and(|now| now == id) {
        // Nothing to do if it fails: the next start treats the file as stale.
        let _ = std::fs::remove_file(path);
    }
}
