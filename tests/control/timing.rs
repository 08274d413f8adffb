//! Deadline keeping with a jittered mock clock.
