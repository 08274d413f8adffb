//! The allocation tests, in one test binary of their own: `counting_alloc` installs this
//! binary's global allocator, which counts the heap allocations a thread makes while it is
//! asked to (per thread, so the harness and other threads do not disturb a count). Each module
//! checks that one real-time path allocates nothing.

mod counting_alloc;

mod cia402;
mod control;
mod kinematics;
mod mock_rig;
mod physics;
mod record;
mod sbg;
mod slot;
