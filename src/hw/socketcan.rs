//! [`CanTransport`] over Linux SocketCAN (`socketcan` crate 4.x, raw `CAN_RAW` socket in
//! non-blocking mode, error frames enabled).
//!
//! The bit rate cannot be set from user space without netlink and `CAP_NET_ADMIN`: the
//! interface is brought up at the configured rate by systemd or by hand (`ip link set can0 up
//! type can bitrate 1000000`), and this transport only opens it. It verifies nothing more
//! than that the interface exists; a wrong bit rate shows up as error frames and bus-off,
//! which [`CanTransport::bus_status`] reports.
//!
//! Only the lab machine can exercise this code (the CI kernel has no vcan); its test lives in
//! `hil-tests/` behind `RIGD_HIL_CAN`. The error-frame decoding is a pure function tested here.

use std::io;

use socketcan::{
    CanDataFrame, CanFrame as SocketFrame, CanSocket, EmbeddedFrame, Frame, Socket, SocketOptions,
    StandardId,
};

use super::can::{BusState, BusStatus, CanFrame, CanIoError, CanTransport};

/// Error-frame class bits of the CAN id word (Linux `include/uapi/linux/can/error.h`).
mod err {
    pub const CRTL: u32 = 0x0004;
    pub const BUSOFF: u32 = 0x0040;
    pub const RESTARTED: u32 = 0x0100;
    pub const CNT: u32 = 0x0200;
    /// `data[1]` controller-status flags for [`CRTL`].
    pub const CRTL_RX_OVERFLOW: u8 = 0x01;
    pub const CRTL_TX_OVERFLOW: u8 = 0x02;
    pub const CRTL_RX_WARNING: u8 = 0x04;
    pub const CRTL_TX_WARNING: u8 = 0x08;
    pub const CRTL_RX_PASSIVE: u8 = 0x10;
    pub const CRTL_TX_PASSIVE: u8 = 0x20;
    pub const CRTL_ACTIVE: u8 = 0x40;
}

/// Why the SocketCAN interface could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum SocketCanError {
    /// Opening, binding or configuring the socket failed.
    #[error(
        "cannot open SocketCAN interface {interface} (is it up? see systemd/rigd-can@.service)"
    )]
    Open {
        /// Interface name, e.g. `can0`.
        interface: String,
        /// The operating system's reason.
        source: io::Error,
    },
    /// The rig config does not name a SocketCAN interface (mock backend).
    #[error("the rig config uses the mock backend: no SocketCAN interface to open")]
    NotHardware,
}

/// A non-blocking SocketCAN endpoint.
#[derive(Debug)]
pub struct SocketCanTransport {
    socket: CanSocket,
    status: BusStatus,
    /// Frames consumed without being returned (29-bit ids, remote frames).
    foreign_frames: u64,
}

impl SocketCanTransport {
    /// Opens `interface` (e.g. `can0`) non-blocking, with all error classes reported as error
    /// frames. The interface must already be up at its bit rate.
    pub fn open(interface: &str) -> Result<Self, SocketCanError> {
        let wrap = |source| SocketCanError::Open {
            interface: interface.to_string(),
            source,
        };
        let socket = CanSocket::open(interface).map_err(wrap)?;
        socket.set_nonblocking(true).map_err(wrap)?;
        socket.set_error_filter_accept_all().map_err(wrap)?;
        Ok(Self {
            socket,
            status: BusStatus::default(),
            foreign_frames: 0,
        })
    }

    /// Opens the interface of a `Backend::Hardware` rig config. The configured bit rate is
    /// not checked: user space cannot read or set it without netlink; systemd brings the
    /// interface up at that rate (see `systemd/`).
    pub fn open_backend(backend: &crate::config::Backend) -> Result<Self, SocketCanError> {
        match backend {
            crate::config::Backend::Hardware { can_interface, .. } => Self::open(can_interface),
            crate::config::Backend::Mock => Err(SocketCanError::NotHardware),
        }
    }

    /// Frames read from the socket that this rig cannot use (29-bit ids, remote frames).
    pub fn foreign_frames(&self) -> u64 {
        self.foreign_frames
    }
}

/// Maps an OS error of a non-blocking socket call to [`CanIoError`].
fn map_io(e: &io::Error) -> CanIoError {
    if e.kind() == io::ErrorKind::WouldBlock {
        return CanIoError::WouldBlock;
    }
    match e.raw_os_error() {
        // The CAN qdisc answers a full transmit queue with ENOBUFS rather than EAGAIN.
        Some(errno) if errno == libc_errno::ENOBUFS => CanIoError::WouldBlock,
        Some(errno)
            if errno == libc_errno::ENETDOWN
                || errno == libc_errno::ENXIO
                || errno == libc_errno::ENODEV =>
        {
            CanIoError::InterfaceDown { errno }
        }
        Some(errno) => CanIoError::Os { errno },
        None => CanIoError::Os { errno: 0 },
    }
}

/// Linux errno values used above (stable kernel ABI on every Linux architecture we build for).
mod libc_errno {
    pub const ENXIO: i32 = 6;
    pub const ENODEV: i32 = 19;
    pub const ENETDOWN: i32 = 100;
    pub const ENOBUFS: i32 = 105;
}

/// Folds one SocketCAN error frame (class bits of the id word, 8 data bytes) into `status`.
pub fn apply_error_frame(status: &mut BusStatus, class_bits: u32, data: &[u8; 8]) {
    status.error_report_count = status.error_report_count.saturating_add(1);
    if class_bits & err::CNT != 0 {
        status.tx_error_count = data[6];
        status.rx_error_count = data[7];
    }
    if class_bits & err::CRTL != 0 {
        let flags = data[1];
        if flags & (err::CRTL_RX_OVERFLOW | err::CRTL_TX_OVERFLOW) != 0 {
            status.rx_overrun_count = status.rx_overrun_count.saturating_add(1);
        }
        if flags & (err::CRTL_RX_PASSIVE | err::CRTL_TX_PASSIVE) != 0 {
            status.state = BusState::ErrorPassive;
        } else if flags & (err::CRTL_RX_WARNING | err::CRTL_TX_WARNING) != 0 {
            status.state = BusState::ErrorWarning;
        } else if flags & err::CRTL_ACTIVE != 0 {
            status.state = BusState::ErrorActive;
        }
    }
    if class_bits & err::BUSOFF != 0 {
        if status.state != BusState::BusOff {
            status.bus_off_count = status.bus_off_count.saturating_add(1);
        }
        status.state = BusState::BusOff;
    } else if class_bits & err::RESTARTED != 0 {
        // The driver restarted the controller after bus-off (`restart-ms`).
        status.state = BusState::ErrorActive;
    }
}

impl CanTransport for SocketCanTransport {
    fn try_send(&mut self, frame: &CanFrame) -> Result<(), CanIoError> {
        if self.status.state == BusState::BusOff {
            return Err(CanIoError::BusOff);
        }
        let id = StandardId::new(frame.id()).ok_or(CanIoError::Os { errno: 0 })?;
        let out = CanDataFrame::new(id, frame.data()).ok_or(CanIoError::Os { errno: 0 })?;
        self.socket.write_frame(&out).map_err(|e| map_io(&e))
    }

    fn try_recv(&mut self) -> Result<CanFrame, CanIoError> {
        loop {
            match self.socket.read_frame() {
                Ok(SocketFrame::Data(f)) if !f.is_extended() => {
                    let id = f.raw_id() as u16;
                    return CanFrame::new(id, f.data()).map_err(|_| CanIoError::Os { errno: 0 });
                }
                Ok(SocketFrame::Data(_)) | Ok(SocketFrame::Remote(_)) => {
                    self.foreign_frames = self.foreign_frames.saturating_add(1);
                }
                Ok(SocketFrame::Error(e)) => {
                    let mut data = [0u8; 8];
                    let n = e.data().len().min(8);
                    data[..n].copy_from_slice(&e.data()[..n]);
                    apply_error_frame(&mut self.status, e.error_bits(), &data);
                }
                Err(e) => return Err(map_io(&e)),
            }
        }
    }

    fn bus_status(&self) -> BusStatus {
        self.status
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_state_changes_and_counters_are_decoded() {
        let mut s = BusStatus::default();
        // CRTL | CNT, RX warning, counters tx 12 rx 100.
        apply_error_frame(&mut s, 0x0204, &[0, 0x04, 0, 0, 0, 0, 12, 100]);
        assert_eq!(s.state, BusState::ErrorWarning);
        assert_eq!((s.tx_error_count, s.rx_error_count), (12, 100));
        apply_error_frame(&mut s, 0x0204, &[0, 0x20, 0, 0, 0, 0, 130, 100]);
        assert_eq!(s.state, BusState::ErrorPassive);
        apply_error_frame(&mut s, 0x0040, &[0; 8]);
        assert_eq!(s.state, BusState::BusOff);
        assert_eq!(s.bus_off_count, 1);
        // A second bus-off report while still off does not count twice.
        apply_error_frame(&mut s, 0x0040, &[0; 8]);
        assert_eq!(s.bus_off_count, 1);
        apply_error_frame(&mut s, 0x0100, &[0; 8]);
        assert_eq!(s.state, BusState::ErrorActive);
        apply_error_frame(&mut s, 0x0004, &[0, 0x01, 0, 0, 0, 0, 0, 0]);
        assert_eq!(s.rx_overrun_count, 1);
        apply_error_frame(&mut s, 0x0004, &[0, 0x40, 0, 0, 0, 0, 0, 0]);
        assert_eq!(s.state, BusState::ErrorActive);
        assert_eq!(s.error_report_count, 7);
    }

    #[test]
    fn os_errors_map_to_transport_errors() {
        assert_eq!(
            map_io(&io::Error::from(io::ErrorKind::WouldBlock)),
            CanIoError::WouldBlock
        );
        assert_eq!(
            map_io(&io::Error::from_raw_os_error(105)),
            CanIoError::WouldBlock
        );
        assert_eq!(
            map_io(&io::Error::from_raw_os_error(100)),
            CanIoError::InterfaceDown { errno: 100 }
        );
        assert_eq!(
            map_io(&io::Error::from_raw_os_error(5)),
            CanIoError::Os { errno: 5 }
        );
    }

    #[test]
    fn the_mock_backend_has_no_interface() {
        let err = SocketCanTransport::open_backend(&crate::config::Backend::Mock).unwrap_err();
        assert!(matches!(err, SocketCanError::NotHardware));
        let hw = crate::config::Backend::Hardware {
            can_interface: "rigdnope1".into(),
            can_bitrate: 1_000_000,
        };
        let err = SocketCanTransport::open_backend(&hw)
            .unwrap_err()
            .to_string();
        // The interface, the OS's reason, and where the interface is brought up.
        assert_eq!(
            err,
            "cannot open SocketCAN interface rigdnope1 (is it up? see systemd/rigd-can@.service)"
        );
    }

    #[test]
    fn opening_a_missing_interface_names_it() {
        let err = SocketCanTransport::open("rigdnope0").unwrap_err();
        assert!(err.to_string().contains("rigdnope0"), "{err}");
        assert!(std::error::Error::source(&err).is_some());
    }
}
