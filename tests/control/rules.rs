//! One test per supervisor rule.
