//! Closed-loop simulation of reach-avoid controllers.
//!
//! A controller is seen through the [`ClosedLoop`] trait. [`simulate`] samples
//! initial states inside the certified set `C_Psi` outside the target, runs
//! every trajectory with an adaptive Dormand-Prince integrator that locates
//! target, safe-set and controller events, watches the certificate condition
//! `dPsi/dt >= lambda Psi`, and sums the outcomes up in a [`Summary`]. The
//! [`plot`] module draws the paper's figures as SVG and PNG.

mod closed_loop;
mod config;
pub mod dopri5;
mod drive;
mod error;
mod events;
mod monte_carlo;
pub mod plot;
mod sampling;
mod summary;
mod trajectory;

pub use closed_loop::{ClosedLoop, ControlStatus};
pub use config::{DisturbanceDrive, DisturbanceMode, SimConfig};
pub use dopri5::{IntegrateError, IntegratorConfig, Stepper, integrate};
pub use error::{PlotError, SimError};
pub use monte_carlo::{SimResult, simulate, simulate_from};
pub use plot::{
    FigureFile, PlotOptions, SliceCertificate, certificate_files, output_plane_files,
    plot_certificate, plot_output_plane, plot_slices, slices_files,
};
pub use sampling::{Samples, admissible, candidate, sample_initial_states};
pub use summary::Summary;
pub use trajectory::{Outcome, Path, Trajectory, simulate_one};
