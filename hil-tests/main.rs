//! Hardware-in-the-loop tests, run on the lab machine only:
//! `cargo test --features hil --test hil`. Environment variables name the hardware; a test
//! whose variable is unset prints that it was skipped and why. See `hil-tests/README.md`.

mod can_socket;
