//! Device wire protocols, each as a pure codec (bytes in, typed values out) plus, later, its
//! I/O loop. The codecs never touch a port, so tests, the mock rig and the offline tools run
//! them on byte buffers.

pub mod sbg;
