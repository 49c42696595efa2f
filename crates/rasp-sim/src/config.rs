//! Settings of a Monte Carlo simulation.

use serde::{Deserialize, Serialize};

use crate::dopri5::IntegratorConfig;
use crate::error::SimError;

/// Everything a simulation run needs besides the closed loop.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// Number of initial states to simulate.
    pub samples: usize,
    /// Seed of the sampler; the same seed gives the same run on any number of threads.
    pub seed: u64,
    /// Sampling box, one `(lo, hi)` per state.
    pub bounds: Vec<(f64, f64)>,
    /// Most candidate states drawn before sampling gives up.
    pub max_attempts: usize,
    /// Simulated time after which a trajectory counts as timed out.
    pub horizon: f64,
    /// Step-size control of the integrator.
    pub integrator: IntegratorConfig,
    /// Time tolerance to which target and safe-set events are located.
    pub event_tol: f64,
    /// Points per step (besides its start) at which the event functions are checked.
    pub event_samples: usize,
    /// Relative tolerance of the certificate test `dPsi/dt - lambda Psi >= -tol (1 + |lambda Psi|)`.
    pub certificate_tol: f64,
    /// Paths are stored for this many of the first trajectories.
    pub stored_paths: usize,
    /// Most points kept per stored path (older points are thinned out beyond it).
    pub max_path_points: usize,
    /// Worker threads; the global rayon pool when `None`.
    pub threads: Option<usize>,
    /// Shows a progress bar when standard error is a terminal.
    pub progress: bool,
    /// Sampled-data control: `u` is computed every `period` and held in
    /// between (zero-order hold); continuous when `None`.
    #[serde(default)]
    pub period: Option<f64>,
    /// How the disturbances are driven; the nominal model when `None`.
    #[serde(default)]
    pub disturbance: Option<DisturbanceDrive>,
    /// The rate the certificate test expects, as a share of `lambda`: 1 for
    /// the nominal model, 1/2 under a certified disturbance bound.
    #[serde(default = "one")]
    pub rate_share: f64,
}

fn one() -> f64 {
    1.0
}

/// How a simulation drives the disturbances `w_k` within `|w_k| <= D_k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DisturbanceMode {
    /// At every state the sign that decreases `Psi` most: `w_k = -D_k
    /// sign(L_{p_k} Psi(x))`.
    Worst,
    /// Uniform in the box, piecewise constant over `hold`, seeded per
    /// trajectory.
    Random,
}

/// The disturbances of a simulation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DisturbanceDrive {
    /// How they are driven.
    pub mode: DisturbanceMode,
    /// `D_k` per disturbance.
    pub bounds: Vec<f64>,
    /// Time each random value is held.
    pub hold: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            samples: 1000,
            seed: 0,
            bounds: Vec::new(),
            max_attempts: 1_000_000,
            horizon: 100.0,
            integrator: IntegratorConfig::default(),
            event_tol: 1e-10,
            event_samples: 4,
            certificate_tol: 1e-6,
            stored_paths: 100,
            max_path_points: 2000,
            threads: None,
            progress: true,
            period: None,
            disturbance: None,
            rate_share: 1.0,
        }
    }
}

impl SimConfig {
    /// Default settings with the given sampling box.
    pub fn new(bounds: Vec<(f64, f64)>) -> Self {
        SimConfig {
            bounds,
            ..SimConfig::default()
        }
    }

    /// Checks every setting, and the box against the number of states `nx`.
    pub fn validate(&self, nx: usize) -> Result<(), SimError> {
        self.validate_run()?;
        if self.bounds.len() != nx {
            return Err(SimError::BoundsDimension {
                expected: nx,
                got: self.bounds.len(),
            });
        }
        for (index, &(lo, hi)) in self.bounds.iter().enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(SimError::InvalidBound { index, lo, hi });
            }
        }
        if self.max_attempts == 0 && self.samples > 0 {
            return Err(SimError::InvalidConfig(
                "max_attempts must be at least 1".into(),
            ));
        }
        if self.threads == Some(0) {
            return Err(SimError::InvalidConfig("threads must be at least 1".into()));
        }
        Ok(())
    }

    /// Checks the settings a single trajectory uses.
    pub(crate) fn validate_run(&self) -> Result<(), SimError> {
        self.integrator.validate()?;
        let bad = |what: &str| Err(SimError::InvalidConfig(what.to_string()));
        if !(self.horizon >= 0.0 && self.horizon.is_finite()) {
            return bad("horizon must be finite and not negative");
        }
        if !(self.event_tol >= 0.0 && self.event_tol.is_finite()) {
            return bad("event_tol must be finite and not negative");
        }
        if self.event_samples == 0 {
            return bad("event_samples must be at least 1");
        }
        if !(self.certificate_tol >= 0.0 && self.certificate_tol.is_finite()) {
            return bad("certificate_tol must be finite and not negative");
        }
        if self.max_path_points < 2 {
            return bad("max_path_points must be at least 2");
        }
        if self.period.is_some_and(|h| !(h > 0.0 && h.is_finite())) {
            return bad("period must be positive and finite");
        }
        if let Some(d) = &self.disturbance {
            if d.bounds.iter().any(|b| !(*b >= 0.0 && b.is_finite())) {
                return bad("disturbance bounds must be finite and not negative");
            }
            if d.mode == DisturbanceMode::Random && !(d.hold > 0.0 && d.hold.is_finite()) {
                return bad("the hold of a random disturbance must be positive and finite");
            }
        }
        if !(self.rate_share > 0.0 && self.rate_share <= 1.0) {
            return bad("rate_share must be in (0, 1]");
        }
        Ok(())
    }
}
