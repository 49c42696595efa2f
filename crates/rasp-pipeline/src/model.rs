//! The first stage: a model's text, parsed and validated, kept with its
//! source so that later diagnostics can point into it.

use crate::error::PipelineError;
use std::time::{Duration, Instant};

/// A parsed and validated model with its source.
#[derive(Clone, Debug)]
pub struct Model {
    /// The path (or any name) the source is reported under.
    pub path: String,
    /// The model's text.
    pub source: String,
    /// The validated model.
    pub model: rasp_dsl::Model,
    /// Time to parse (the command line adds the time to read the file).
    pub parse_time: Duration,
}

impl Model {
    /// Parses and validates `source`, reported as `path` in diagnostics
    /// and reports; every error of an invalid model is returned, with spans.
    pub fn parse(source: impl Into<String>, path: &str) -> Result<Model, PipelineError> {
        let t = Instant::now();
        let source = source.into();
        match rasp_dsl::parse_model(&source, path) {
            Ok(model) => Ok(Model {
                path: path.to_string(),
                source,
                model,
                parse_time: t.elapsed(),
            }),
            Err(d) => Err(PipelineError::Invalid(d)),
        }
    }
}
