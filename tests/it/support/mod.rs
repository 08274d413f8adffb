//! Helpers shared by the test modules of this binary (and, where a file says so, included by
//! another test target with `#[path]`).

pub mod api_double;
pub mod cli;
pub mod master_bench;
pub mod record_common;
pub mod report_common;
pub mod sbg_fixtures;
pub mod sine_spec;
