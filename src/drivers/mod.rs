//! Device wire protocols, each as a pure codec (bytes or frames in, typed values out) plus
//! its I/O loop. The codecs never touch a port, so tests, the mock rig and the offline tools
//! run them on buffers; the serial I/O loops (the IMU reader in [`sbg::reader`], the LVDT
//! reader in [`modbus::reader`]) are tokio tasks that publish into latest-value slots
//! ([`crate::slot`]) and share their port handling ([`link`]). The CAN master
//! ([`cia402`]) is driven from the control thread and depends only on [`crate::hw`].

pub mod cia402;
pub mod link;
pub mod modbus;
pub mod sbg;
