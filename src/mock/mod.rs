//! Mock rig.
