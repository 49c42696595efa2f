//! The rasp text language: grammar, parser, validator and the typed model.

pub mod model;
pub use model::*;
