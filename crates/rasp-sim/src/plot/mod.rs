//! The paper's figures, as SVG (plotters) and PNG (the SVG rendered by resvg
//! with an embedded font, so no system library is involved).

mod certificate;
mod chart;
mod contour;
mod output_plane;
mod render;
mod slices;
mod style;

pub use certificate::{certificate_files, plot_certificate};
pub use output_plane::{output_plane_files, plot_output_plane};
pub use render::{FigureFile, svg_to_png};
pub use slices::{SliceCertificate, plot_slices, slices_files};

use serde::{Deserialize, Serialize};

use crate::monte_carlo::SimResult;
use crate::trajectory::Trajectory;

/// Settings shared by the plot functions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlotOptions {
    /// Prefix of the file names, e.g. `"dubins_"` for `dubins_output_plane.svg`.
    pub prefix: String,
    /// Name of the system, put in front of the titles when given.
    pub system_name: Option<String>,
    /// Width of the SVG in pixels.
    pub width: u32,
    /// The PNG is the SVG rendered at this many pixels per SVG pixel.
    pub png_scale: f32,
    /// Output-plane window `[(y1_lo, y1_hi), (y2_lo, y2_hi)]`; for the output
    /// plane it defaults to the extent of the stored paths.
    pub window: Option<[(f64, f64); 2]>,
    /// Most trajectories drawn.
    pub max_trajectories: usize,
    /// Grid points per axis for contours and filled sets.
    pub grid: usize,
    /// Arrows per axis of the `k1` field.
    pub arrows: usize,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions {
            prefix: String::new(),
            system_name: None,
            width: 900,
            png_scale: 2.0,
            window: None,
            max_trajectories: 100,
            grid: 241,
            arrows: 19,
        }
    }
}

impl PlotOptions {
    fn title(&self, what: &str) -> String {
        match &self.system_name {
            Some(name) => format!("{name}: {what}"),
            None => what.to_string(),
        }
    }

    /// The trajectories the figures draw, the same ones in each figure.
    fn shown<'r>(&self, result: &'r SimResult) -> Vec<&'r Trajectory> {
        result
            .trajectories
            .iter()
            .filter(|t| t.path.as_ref().is_some_and(|p| !p.is_empty()))
            .take(self.max_trajectories)
            .collect()
    }

    fn file(&self, stem: &str) -> String {
        format!("{}{stem}", self.prefix)
    }
}
