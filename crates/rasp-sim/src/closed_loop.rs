//! The interface between a synthesised controller and the simulator.

/// What the controller reports alongside the input it computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ControlStatus {
    /// The input is valid.
    Ok,
    /// The decoupling matrix is (numerically) singular at this state.
    Singular,
    /// The computation produced a NaN or an infinity.
    NonFinite,
}

/// A closed loop `xdot = f(x) + g(x) u(x)` with its safe set, target and certificate.
///
/// Object safe and `Sync`, so one loop is shared by all Monte Carlo threads.
pub trait ClosedLoop: Sync {
    /// Number of states.
    fn nx(&self) -> usize;
    /// Number of inputs.
    fn nu(&self) -> usize;
    /// Number of outputs.
    fn ny(&self) -> usize;
    /// Evaluates the feedback law `u(x)` into `u` and reports whether it is valid.
    fn control(&self, x: &[f64], u: &mut [f64]) -> ControlStatus;
    /// Evaluates the open-loop dynamics `f(x) + g(x) u` into `xdot`.
    fn dynamics(&self, x: &[f64], u: &[f64], xdot: &mut [f64]);
    /// Evaluates the output map `y = h(x)` into `y`.
    fn outputs(&self, x: &[f64], y: &mut [f64]);
    /// The safe-set function: the safe set is `psi(y) > 0`.
    fn psi(&self, y: &[f64]) -> f64;
    /// The target function: the target is `phi(y) < 0`.
    fn phi(&self, y: &[f64]) -> f64;
    /// The reach-avoid certificate `Psi(x)`.
    fn certificate(&self, x: &[f64]) -> f64;
    /// The rate `grad Psi(x) . xdot` of the certificate along `xdot`.
    fn certificate_rate(&self, x: &[f64], xdot: &[f64]) -> f64;
    /// The certified exponential rate `lambda` in `dPsi/dt >= lambda Psi`.
    fn lambda(&self) -> f64;
    /// The single-integrator field `k1(y)` into `v`, drawn in the output-plane plot.
    fn k1(&self, y: &[f64], v: &mut [f64]);
    /// Number of disturbances.
    fn nd(&self) -> usize {
        0
    }
    /// The fields `p_k(x)` through which the disturbances enter, all at
    /// once: `p[k * nx + i]` is component `i` of `p_k(x)`.
    fn disturbance_fields(&self, _x: &[f64], p: &mut [f64]) {
        p.iter_mut().for_each(|v| *v = 0.0);
    }
    /// The guide `psi_g(y)` used in place of `psi`, if any (drawn in the output plane).
    fn guide(&self, _y: &[f64]) -> Option<f64> {
        None
    }
    /// Points of the output plane to mark as obstructions (critical points of `psi`).
    fn obstruction_points(&self) -> Vec<Vec<f64>> {
        Vec::new()
    }
    /// Name of output `i`, for axis labels.
    fn output_name(&self, i: usize) -> String {
        format!("y{}", i + 1)
    }
    /// Name of state `i`, for titles that name a slice of the state space.
    fn state_name(&self, i: usize) -> String {
        format!("x{}", i + 1)
    }
}
