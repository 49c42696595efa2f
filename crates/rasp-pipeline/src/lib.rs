//! rasp as a library: every stage after a model is read, as values.
//!
//! ```text
//! Model::parse ─> synthesise ─> deliver: prepare (float check) ─> deployment
//!   (text)          (Run)          ─> simulation ─> sampled data ─> artifacts
//! ```
//!
//! [`Model::parse`] validates the text; [`synthesise`] runs the synthesis
//! (the exact SOS certificate, the backstepped law and `Psi`) into a
//! [`Run`], which carries the verdict and `report.json`; [`deliver`] checks
//! the law in floating point, proves a deployable level set (input bounds,
//! clearance from the singular set, disturbance tolerance), simulates it,
//! searches the sampling period, and returns the files — generated C and
//! Rust, plots, JSON and Markdown reports — as [`Artifacts`] in an
//! [`Outcome`]. [`synth`] is the two in one call, what `rasp synth` runs.
//! Nothing here prints or writes a file: progress goes to an [`Observer`]
//! ([`Silent`] ignores it), failures are a typed [`PipelineError`], and a
//! run that completes without certifying is a value with its reason.
//!
//! Settings live in one [`Options`] struct with documented defaults; what
//! the model says (its `synthesis` block, its limits and `simulate` box) is
//! read by the stages themselves.
//!
//! # Example
//!
//! A double integrator with an actuator limit, synthesised and deployed
//! from a string; the generated C comes back as text and the law is
//! evaluated at a state, exactly as that C computes it.
//!
//! ```
//! use rasp_pipeline::{Model, Options, Silent, synth};
//!
//! let text = "
//! model double_integrator_limits
//! state p, v
//! input a in [-2, 2]
//! der(p) = v
//! der(v) = a
//! output y = p
//! safe psi = 1 - y^2
//! target phi = y^2 - 1/100
//! synthesis {
//!   mu = 1
//!   k1_degree = 1
//!   simulate {
//!     box p in [-1, 1], v in [-1, 1]
//!     horizon = 400
//!     samples = 50
//!   }
//! }
//! ";
//! let model = Model::parse(text, "inline.rasp")?;
//! let options = Options {
//!     simulate: false,
//!     ..Options::default()
//! };
//! let outcome = synth(model, &options, &mut Silent)?;
//! assert!(outcome.certified(), "{:?}", outcome.run.synthesis.reason);
//!
//! // The input limit is proven on a level set of Psi.
//! let deployed = outcome.deployed.as_ref().expect("a proven level");
//! assert!(deployed.inputs[0].bound <= 2.0);
//!
//! // The generated C, as text.
//! let c = outcome
//!     .artifacts
//!     .text("double_integrator_limits_controller.c")
//!     .expect("C source");
//! assert!(c.contains("double_integrator_limits_control"));
//!
//! // The law at a state of the certified set.
//! let law = outcome.law.as_ref().expect("a controller");
//! let mut u = [0.0];
//! let status = law.control(&[0.1, 0.0], &mut u);
//! assert_eq!(status, rasp_codegen::Status::Ok);
//! assert!(u[0].abs() <= deployed.inputs[0].bound);
//! # Ok::<(), rasp_pipeline::PipelineError>(())
//! ```

pub mod artifacts;
pub mod bench;
pub mod check;
pub mod closed_loop;
pub mod deployment;
pub mod disturbance;
pub mod error;
pub mod float_check;
pub mod law;
pub mod model;
pub mod observer;
pub mod options;
pub mod period;
pub mod refute;
pub mod simulation;
pub mod summary;
pub mod synthesis;
pub mod verify;

pub use artifacts::{Artifacts, File, Outcome, deliver, synth};
pub use deployment::Deployed;
pub use error::PipelineError;
pub use model::Model;
pub use observer::{Observer, Silent, Stage};
pub use options::Options;
pub use simulation::{DEFAULT_SEED, SYNTH_SAMPLES};
pub use synthesis::{Run, synthesise};
