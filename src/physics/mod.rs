//! Physical models: the sprayer vehicle model for synthetic tracks.
pub mod vehicle;
