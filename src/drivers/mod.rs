//! Wire-protocol drivers: pure codecs plus their I/O loops, each depending only on [`crate::hw`].

pub mod cia402;
