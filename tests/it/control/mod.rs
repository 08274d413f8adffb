//! The control loop in-process against the mock drives with the mock clock: runs, stops,
//! faults, engage refusals, every supervisor rule, deadline keeping and the control thread.

mod util;

mod rules;
mod runs;
mod timing;
