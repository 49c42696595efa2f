//! Hand-written closed loops whose behaviour is known in closed form.
#![allow(dead_code)]

use rasp_sim::{ClosedLoop, ControlStatus};

/// A double integrator per output, `xdot = [x2, u1, x4, u2]`, `y = (x1, x3)`,
/// safe set the unit disk, target the disk of radius `r`, `k1 = -y`, and the
/// backstepped law written out: `u_i = D k1_i + mu dpsi/dy_i + kappa e_i`
/// with `e_i = ydot_i - k1_i` and `Psi = psi - |e|^2 / (2 mu)`.
pub struct DoubleIntegrator {
    pub mu: f64,
    pub kappa: f64,
    pub lambda: f64,
    pub r: f64,
    /// Replaces the law by `u = +y`, which drives states out of the disk.
    pub bad: bool,
    /// Reports a singular decoupling matrix where `x1 > singular_above`.
    pub singular_above: f64,
}

impl DoubleIntegrator {
    /// The certified loop: `grad psi . k1 = 2|y|^2 >= lambda psi` for
    /// `|y| >= r` needs `lambda <= 2 r^2 / (1 - r^2)`, here 0.198 for r = 0.3.
    pub fn certified() -> Self {
        DoubleIntegrator {
            mu: 1.0,
            kappa: -0.5,
            lambda: 0.15,
            r: 0.3,
            bad: false,
            singular_above: f64::INFINITY,
        }
    }

    pub fn bad() -> Self {
        DoubleIntegrator {
            bad: true,
            ..Self::certified()
        }
    }

    pub fn singular_above(limit: f64) -> Self {
        DoubleIntegrator {
            singular_above: limit,
            ..Self::certified()
        }
    }

    fn errors(&self, x: &[f64]) -> [f64; 2] {
        // e_i = ydot_i - k1_i(y) = velocity + position.
        [x[1] + x[0], x[3] + x[2]]
    }

    pub fn bounds() -> Vec<(f64, f64)> {
        vec![(-1.0, 1.0); 4]
    }
}

impl ClosedLoop for DoubleIntegrator {
    fn nx(&self) -> usize {
        4
    }
    fn nu(&self) -> usize {
        2
    }
    fn ny(&self) -> usize {
        2
    }
    fn control(&self, x: &[f64], u: &mut [f64]) -> ControlStatus {
        if x[0] > self.singular_above {
            return ControlStatus::Singular;
        }
        if self.bad {
            u[0] = x[0];
            u[1] = x[2];
            return ControlStatus::Ok;
        }
        let e = self.errors(x);
        let (y, v) = ([x[0], x[2]], [x[1], x[3]]);
        for i in 0..2 {
            // D k1_i = -ydot_i, dpsi/dy_i = -2 y_i.
            u[i] = -v[i] - 2.0 * self.mu * y[i] + self.kappa * e[i];
        }
        ControlStatus::Ok
    }
    fn dynamics(&self, x: &[f64], u: &[f64], xdot: &mut [f64]) {
        xdot[0] = x[1];
        xdot[1] = u[0];
        xdot[2] = x[3];
        xdot[3] = u[1];
    }
    fn outputs(&self, x: &[f64], y: &mut [f64]) {
        y[0] = x[0];
        y[1] = x[2];
    }
    fn psi(&self, y: &[f64]) -> f64 {
        1.0 - y[0] * y[0] - y[1] * y[1]
    }
    fn phi(&self, y: &[f64]) -> f64 {
        y[0] * y[0] + y[1] * y[1] - self.r * self.r
    }
    fn certificate(&self, x: &[f64]) -> f64 {
        let e = self.errors(x);
        self.psi(&[x[0], x[2]]) - (e[0] * e[0] + e[1] * e[1]) / (2.0 * self.mu)
    }
    fn certificate_rate(&self, x: &[f64], xdot: &[f64]) -> f64 {
        let e = self.errors(x);
        // dPsi/dx: psi part on positions, error part on positions and velocities.
        let g = [
            -2.0 * x[0] - e[0] / self.mu,
            -e[0] / self.mu,
            -2.0 * x[2] - e[1] / self.mu,
            -e[1] / self.mu,
        ];
        g.iter().zip(xdot).map(|(a, b)| a * b).sum()
    }
    fn lambda(&self) -> f64 {
        self.lambda
    }
    fn k1(&self, y: &[f64], v: &mut [f64]) {
        v[0] = -y[0];
        v[1] = -y[1];
    }
    fn output_name(&self, i: usize) -> String {
        ["y₁ = x₁", "y₂ = x₃"][i].to_string()
    }
}

/// The scalar loop `xdot = a x`, `y = x`, with safe set `y < psi_at` and
/// target `y < phi_at`; with `a < 0` from `x0 > phi_at` the target is reached
/// at `ln(x0 / phi_at) / -a`.
pub struct Scalar {
    pub a: f64,
    pub psi_at: f64,
    pub phi_at: f64,
    /// Reports a singular matrix where `x >= singular_at`.
    pub singular_at: f64,
}

impl ClosedLoop for Scalar {
    fn nx(&self) -> usize {
        1
    }
    fn nu(&self) -> usize {
        1
    }
    fn ny(&self) -> usize {
        1
    }
    fn control(&self, x: &[f64], u: &mut [f64]) -> ControlStatus {
        if x[0] >= self.singular_at {
            return ControlStatus::Singular;
        }
        u[0] = self.a * x[0];
        ControlStatus::Ok
    }
    fn dynamics(&self, _x: &[f64], u: &[f64], xdot: &mut [f64]) {
        xdot[0] = u[0];
    }
    fn outputs(&self, x: &[f64], y: &mut [f64]) {
        y[0] = x[0];
    }
    fn psi(&self, y: &[f64]) -> f64 {
        self.psi_at - y[0]
    }
    fn phi(&self, y: &[f64]) -> f64 {
        y[0] - self.phi_at
    }
    fn certificate(&self, x: &[f64]) -> f64 {
        self.psi_at - x[0]
    }
    fn certificate_rate(&self, _x: &[f64], xdot: &[f64]) -> f64 {
        -xdot[0]
    }
    fn lambda(&self) -> f64 {
        0.0
    }
    fn k1(&self, y: &[f64], v: &mut [f64]) {
        v[0] = self.a * y[0];
    }
}
