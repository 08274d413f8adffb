//! Pseudo-terminal pairs for the sensor emulators: the emulator drives the master side, and
//! the reader under test opens the slave side by path exactly as it would open
//! `/dev/ttyUSB0`.
//!
//! The pair is made by `tokio_serial::SerialStream::pair` (posix_openpt + grantpt +
//! unlockpt, slave set to raw mode with `cfmakeraw`, so 0x0D, 0x11 and 0x13 pass
//! untouched). The emulator keeps its own slave handle open: the raw settings stay in force
//! between reader connections and the master never sees a hang-up while no reader is
//! attached. Closing the pair removes the `/dev/pts/N` node, which is what a reader sees
//! when a USB adapter is unplugged (end of file, then "no such file").
//!
//! Optionally a symlink at a fixed path points at the current slave (as udev's
//! `/dev/serial/by-id/…` links do); re-creating the pair re-points it atomically, so a
//! reader configured with the link path finds the "replugged" device at the same path.

use std::io;
use std::path::{Path, PathBuf};

use tokio_serial::{SerialPort as _, SerialStream};

/// One open pseudo-terminal pair.
#[derive(Debug)]
pub struct PtyPort {
    master: SerialStream,
    guard: PtyGuard,
}

impl PtyPort {
    /// Opens a new pair; if `link` is given, (re-)points the symlink there at the slave.
    pub fn open(link: Option<&Path>) -> io::Result<Self> {
        let (master, slave) = SerialStream::pair().map_err(io::Error::from)?;
        let slave_path = slave
            .name()
            .map(PathBuf::from)
            .ok_or_else(|| io::Error::other("pseudo-terminal slave has no path"))?;
        if let Some(link) = link {
            point_link(link, &slave_path)?;
        }
        Ok(Self {
            master,
            guard: PtyGuard {
                _slave: slave,
                slave_path,
                link: link.map(Path::to_path_buf),
            },
        })
    }

    /// The slave device, e.g. `/dev/pts/3`.
    pub fn slave_path(&self) -> &Path {
        &self.guard.slave_path
    }

    /// The path a reader should open: the symlink if one is managed, else the slave.
    pub fn device_path(&self) -> &Path {
        self.guard.device_path()
    }

    /// The master side, for the emulator's I/O.
    pub fn master(&mut self) -> &mut SerialStream {
        &mut self.master
    }

    /// Splits off the master (for a server that wants to own it); the returned guard keeps
    /// the slave open and the symlink in place until dropped.
    pub fn into_master(self) -> (SerialStream, PtyGuard) {
        (self.master, self.guard)
    }
}

/// Keeps the slave side of a pair (and its symlink) alive after [`PtyPort::into_master`].
#[derive(Debug)]
pub struct PtyGuard {
    _slave: SerialStream,
    slave_path: PathBuf,
    link: Option<PathBuf>,
}

impl PtyGuard {
    /// The path a reader should open.
    pub fn device_path(&self) -> &Path {
        self.link.as_deref().unwrap_or(&self.slave_path)
    }
}

impl Drop for PtyGuard {
    fn drop(&mut self) {
        remove_link(self.link.as_deref(), &self.slave_path);
    }
}

/// Points `link` at `target`, replacing an existing link atomically (symlink + rename).
fn point_link(link: &Path, target: &Path) -> io::Result<()> {
    let mut tmp = link.as_os_str().to_owned();
    tmp.push(format!(".tmp{}", std::process::id()));
    let tmp = PathBuf::from(tmp);
    let _ = std::fs::remove_file(&tmp);
    std::os::unix::fs::symlink(target, &tmp)?;
    std::fs::rename(&tmp, link)
}

/// Removes `link` if it still points at `target` (a newer pair may own it by now).
fn remove_link(link: Option<&Path>, target: &Path) {
    if let Some(link) = link
        && std::fs::read_link(link).is_ok_and(|t| t == target)
    {
        let _ = std::fs::remove_file(link);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn link_follows_the_pair_and_disappears_with_it() {
        let dir = std::env::temp_dir().join(format!("rigd-pty-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let link = dir.join("imu");
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        rt.block_on(async {
            let a = PtyPort::open(Some(&link)).unwrap();
            assert_eq!(a.device_path(), link);
            assert_eq!(std::fs::read_link(&link).unwrap(), a.slave_path());
            let first = a.slave_path().to_path_buf();
            let b = PtyPort::open(Some(&link)).unwrap();
            assert_eq!(std::fs::read_link(&link).unwrap(), b.slave_path());
            // Dropping the older pair must not remove the link the newer one owns.
            drop(a);
            assert!(!first.exists(), "slave node of a closed pair is gone");
            assert!(link.exists());
            drop(b);
            assert!(std::fs::symlink_metadata(&link).is_err(), "link removed");
        });
        let _ = std::fs::remove_dir_all(&dir);
    }
}
