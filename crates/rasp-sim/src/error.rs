//! Errors of the simulation crate.

use std::path::PathBuf;

/// Why a simulation could not be set up.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A configuration value is out of range.
    #[error("invalid simulation configuration: {0}")]
    InvalidConfig(String),
    /// The sampling box does not have one interval per state.
    #[error("the sampling box has {got} intervals but the loop has {expected} states")]
    BoundsDimension {
        /// Number of states of the loop.
        expected: usize,
        /// Number of intervals given.
        got: usize,
    },
    /// An interval of the sampling box is empty or not finite.
    #[error("sampling interval {index} is [{lo}, {hi}], which is empty or not finite")]
    InvalidBound {
        /// Index of the state.
        index: usize,
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// An initial state has the wrong number of components.
    #[error("an initial state has {got} components but the loop has {expected} states")]
    StateDimension {
        /// Number of states of the loop.
        expected: usize,
        /// Number of components given.
        got: usize,
    },
    /// The worker thread pool could not be built.
    #[error("could not start the worker threads: {0}")]
    ThreadPool(String),
}

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The plot needs data that is missing or has the wrong shape.
    #[error("cannot draw this plot: {0}")]
    Unsupported(String),
    /// The plotting library failed to draw.
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The SVG could not be rendered to PNG.
    #[error("rendering the PNG failed: {0}")]
    Render(String),
    /// Writing a file failed.
    #[error("writing {path}: {source}")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}
