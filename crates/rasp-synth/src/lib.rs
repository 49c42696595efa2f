//! Reach-avoid synthesis: can `psi` guide, the SOS program for `k1`, guides,
//! and the pipeline from a validated model to a certified controller.

pub mod deploy;
pub mod domain;
pub mod guide;
pub mod internal;
pub mod k1;
pub mod obstruction;
pub mod pipeline;
pub mod report;
pub mod scaling;
pub mod search;
pub mod verify;

pub use pipeline::{Controller, StageTimes, SynthConfig, SynthError, Synthesis, synthesize};
