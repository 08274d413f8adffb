//! Device wire protocols, each as a pure codec (bytes or frames in, typed values out) plus
//! its I/O loop. The codecs never touch a port, so tests, the mock rig and the offline tools
//! run them on buffers. Drivers depend only on [`crate::hw`].

pub mod cia402;
pub mod sbg;
