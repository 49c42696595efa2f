//! Dormand-Prince 5(4): an embedded Runge-Kutta pair with step-size control
//! and Hairer's fourth-order dense output, written for this crate so that
//! events can be located on the interpolant and a failing right-hand side
//! (a singular controller) can be approached by step halving.

use std::convert::Infallible;

use serde::{Deserialize, Serialize};

use crate::error::SimError;

// Butcher tableau of Dormand and Prince (1980); the seventh stage is the
// fifth-order solution itself (first same as last).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Difference between the fifth- and fourth-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output weights (Hairer, Norsett and Wanner, routine CONTD5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Step-size control settings of the integrator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IntegratorConfig {
    /// Relative tolerance of the local error.
    pub rtol: f64,
    /// Absolute tolerance of the local error.
    pub atol: f64,
    /// Largest step allowed.
    pub h_max: f64,
    /// Smallest step allowed; also the time resolution to which a failing
    /// right-hand side (singular controller) is located.
    pub h_min: f64,
    /// First trial step; estimated from the problem when `None`.
    pub h_init: Option<f64>,
    /// Most accepted steps per trajectory.
    pub max_steps: usize,
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        IntegratorConfig {
            rtol: 1e-8,
            atol: 1e-10,
            h_max: f64::INFINITY,
            h_min: 1e-10,
            h_init: None,
            max_steps: 100_000,
        }
    }
}

impl IntegratorConfig {
    /// Checks that the tolerances and step bounds are positive and consistent.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: &str| Err(SimError::InvalidConfig(what.to_string()));
        if !(self.rtol > 0.0 && self.rtol.is_finite()) {
            return bad("rtol must be positive and finite");
        }
        if !(self.atol > 0.0 && self.atol.is_finite()) {
            return bad("atol must be positive and finite");
        }
        if !(self.h_min > 0.0 && self.h_min.is_finite()) {
            return bad("h_min must be positive and finite");
        }
        if self.h_max.is_nan() || self.h_max < self.h_min {
            return bad("h_max must be at least h_min");
        }
        if let Some(h) = self.h_init
            && !(h > 0.0 && h.is_finite())
        {
            return bad("h_init must be positive and finite");
        }
        if self.max_steps == 0 {
            return bad("max_steps must be at least 1");
        }
        Ok(())
    }
}

/// Why the integrator could not take a step.
#[derive(Clone, Debug, PartialEq)]
pub enum StepFailure<E> {
    /// The right-hand side failed at every step down to `h_min` beyond time `t`.
    Rhs {
        /// Last time at which the solution is valid.
        t: f64,
        /// The right-hand side's own error.
        error: E,
    },
    /// Every step down to `h_min` beyond time `t` produced NaN or infinity.
    NonFinite {
        /// Last time at which the solution is valid.
        t: f64,
    },
    /// The error test failed with a step below `h_min` at time `t`.
    StepTooSmall {
        /// Last time at which the solution is valid.
        t: f64,
    },
}

/// Step-by-step Dormand-Prince integrator of `xdot = f(t, x)`, keeping the
/// dense output of the last accepted step.
#[derive(Clone, Debug)]
pub struct Stepper {
    cfg: IntegratorConfig,
    t: f64,
    t_prev: f64,
    h_last: f64,
    h: f64,
    x: Vec<f64>,
    stages: [Vec<f64>; 7],
    trial: Vec<f64>,
    x_new: Vec<f64>,
    dense: [Vec<f64>; 5],
    accepted: usize,
    rejected: usize,
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|a| a.is_finite())
}

enum Attempt<E> {
    Rhs(E),
    NonFinite,
}

impl Stepper {
    /// Starts at `(t0, x0)`, evaluating `f` there once (and once more to
    /// estimate the first step when `cfg.h_init` is `None`).
    pub fn new<F, E>(
        f: &mut F,
        t0: f64,
        x0: &[f64],
        cfg: &IntegratorConfig,
    ) -> Result<Self, StepFailure<E>>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    {
        let n = x0.len();
        let zeros = || vec![0.0; n];
        let mut s = Stepper {
            cfg: cfg.clone(),
            t: t0,
            t_prev: t0,
            h_last: 0.0,
            h: 0.0,
            x: x0.to_vec(),
            stages: std::array::from_fn(|_| zeros()),
            trial: zeros(),
            x_new: zeros(),
            dense: std::array::from_fn(|_| zeros()),
            accepted: 0,
            rejected: 0,
        };
        if !all_finite(x0) {
            return Err(StepFailure::NonFinite { t: t0 });
        }
        f(t0, x0, &mut s.stages[0]).map_err(|error| StepFailure::Rhs { t: t0, error })?;
        if !all_finite(&s.stages[0]) {
            return Err(StepFailure::NonFinite { t: t0 });
        }
        s.h = match cfg.h_init {
            Some(h) => h,
            None => s.initial_step(f),
        }
        .max(cfg.h_min)
        .min(cfg.h_max);
        // Dense output of the degenerate step at t0 is the constant x0.
        s.dense[0].copy_from_slice(x0);
        Ok(s)
    }

    /// The current time.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The time at the start of the last accepted step.
    pub fn t_prev(&self) -> f64 {
        self.t_prev
    }

    /// The current state.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// `f(t, x)` at the current point.
    pub fn xdot(&self) -> &[f64] {
        &self.stages[0]
    }

    /// Number of accepted steps so far.
    pub fn accepted(&self) -> usize {
        self.accepted
    }

    /// Number of rejected trial steps so far.
    pub fn rejected(&self) -> usize {
        self.rejected
    }

    /// The step that will be tried next.
    pub fn next_step(&self) -> f64 {
        self.h
    }

    fn weighted_rms(&self, v: &[f64], scale_from: &[f64]) -> f64 {
        let n = v.len().max(1) as f64;
        let sum: f64 = v
            .iter()
            .zip(scale_from)
            .map(|(a, x)| {
                let sc = self.cfg.atol + self.cfg.rtol * x.abs();
                (a / sc).powi(2)
            })
            .sum();
        (sum / n).sqrt()
    }

    // Hairer's starting step: an explicit Euler step sized from the first
    // derivative, refined by a finite-difference estimate of the second.
    fn initial_step<F, E>(&mut self, f: &mut F) -> f64
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    {
        let d0 = self.weighted_rms(&self.x, &self.x);
        let d1 = self.weighted_rms(&self.stages[0], &self.x);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(self.cfg.h_max);
        for i in 0..self.x.len() {
            self.trial[i] = self.x[i] + h0 * self.stages[0][i];
        }
        let (trial, rest) = (&self.trial, &mut self.x_new);
        if f(self.t + h0, trial, rest).is_err() || !all_finite(rest) {
            return h0;
        }
        let diff: Vec<f64> = rest
            .iter()
            .zip(&self.stages[0])
            .map(|(a, b)| (a - b) / h0)
            .collect();
        let d2 = self.weighted_rms(&diff, &self.x);
        let m = d1.max(d2);
        let h1 = if m <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / m).powf(0.2)
        };
        (100.0 * h0).min(h1)
    }

    fn stage<F, E>(&mut self, f: &mut F, i: usize, t: f64) -> Result<(), Attempt<E>>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    {
        f(t, &self.trial, &mut self.stages[i]).map_err(Attempt::Rhs)?;
        if all_finite(&self.stages[i]) {
            Ok(())
        } else {
            Err(Attempt::NonFinite)
        }
    }

    fn combine(&mut self, h: f64, w: &[f64]) {
        for j in 0..self.x.len() {
            let mut acc = 0.0;
            for (s, wi) in w.iter().enumerate() {
                if *wi != 0.0 {
                    acc += wi * self.stages[s][j];
                }
            }
            self.trial[j] = self.x[j] + h * acc;
        }
    }

    // One trial of size h; on success x_new holds the fifth-order solution
    // and the returned value is the scaled error norm.
    // Component j is read from seven stage vectors at once: an index is clearer.
    #[allow(clippy::needless_range_loop)]
    fn attempt<F, E>(&mut self, f: &mut F, h: f64) -> Result<f64, Attempt<E>>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    {
        let t = self.t;
        self.combine(h, &[A21]);
        self.stage(f, 1, t + C2 * h)?;
        self.combine(h, &[A31, A32]);
        self.stage(f, 2, t + C3 * h)?;
        self.combine(h, &[A41, A42, A43]);
        self.stage(f, 3, t + C4 * h)?;
        self.combine(h, &[A51, A52, A53, A54]);
        self.stage(f, 4, t + C5 * h)?;
        self.combine(h, &[A61, A62, A63, A64, A65]);
        self.stage(f, 5, t + h)?;
        self.combine(h, &[A71, 0.0, A73, A74, A75, A76]);
        self.x_new.copy_from_slice(&self.trial);
        if !all_finite(&self.x_new) {
            return Err(Attempt::NonFinite);
        }
        self.stage(f, 6, t + h)?;
        let k = &self.stages;
        let mut sum = 0.0;
        for j in 0..self.x.len() {
            let e = h
                * (E1 * k[0][j]
                    + E3 * k[2][j]
                    + E4 * k[3][j]
                    + E5 * k[4][j]
                    + E6 * k[5][j]
                    + E7 * k[6][j]);
            let sc = self.cfg.atol + self.cfg.rtol * self.x[j].abs().max(self.x_new[j].abs());
            sum += (e / sc).powi(2);
        }
        let err = (sum / self.x.len().max(1) as f64).sqrt();
        if err.is_finite() {
            Ok(err)
        } else {
            Err(Attempt::NonFinite)
        }
    }

    #[allow(clippy::needless_range_loop)]
    fn accept(&mut self, h: f64) {
        let k = &self.stages;
        for j in 0..self.x.len() {
            let diff = self.x_new[j] - self.x[j];
            let bspl = h * k[0][j] - diff;
            self.dense[0][j] = self.x[j];
            self.dense[1][j] = diff;
            self.dense[2][j] = bspl;
            self.dense[3][j] = diff - h * k[6][j] - bspl;
            self.dense[4][j] = h
                * (D1 * k[0][j]
                    + D3 * k[2][j]
                    + D4 * k[3][j]
                    + D5 * k[4][j]
                    + D6 * k[5][j]
                    + D7 * k[6][j]);
        }
        std::mem::swap(&mut self.x, &mut self.x_new);
        self.stages.swap(0, 6);
        self.t_prev = self.t;
        self.t += h;
        self.h_last = h;
        self.accepted += 1;
    }

    /// Evaluates `f` afresh at the current point: after the right-hand
    /// side changes there (a held input or a disturbance switches), the
    /// derivative kept from the last stage belongs to the old one.
    pub fn restart<F, E>(&mut self, f: &mut F) -> Result<(), StepFailure<E>>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    {
        let t = self.t;
        f(t, &self.x, &mut self.stages[0]).map_err(|error| StepFailure::Rhs { t, error })?;
        if !all_finite(&self.stages[0]) {
            return Err(StepFailure::NonFinite { t });
        }
        Ok(())
    }

    /// Takes one accepted step, never beyond `t_max`, retrying smaller steps
    /// as the error control or a failing right-hand side demands.
    pub fn step<F, E>(&mut self, f: &mut F, t_max: f64) -> Result<(), StepFailure<E>>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    {
        let mut last_rejected = false;
        loop {
            let remaining = t_max - self.t;
            let h = self.h.min(remaining);
            if h.is_nan() || h <= 0.0 {
                return Err(StepFailure::StepTooSmall { t: self.t });
            }
            match self.attempt(f, h) {
                Ok(err) if err <= 1.0 => {
                    self.accept(h);
                    let grow = if last_rejected { 1.0 } else { 10.0 };
                    let fac = if err == 0.0 {
                        grow
                    } else {
                        (0.9 * err.powf(-0.2)).clamp(0.2, grow)
                    };
                    // A step cut short by t_max says nothing about the scale.
                    let base = if h < self.h { self.h } else { h };
                    self.h = (base * fac).clamp(self.cfg.h_min, self.cfg.h_max);
                    return Ok(());
                }
                Ok(err) => {
                    self.rejected += 1;
                    last_rejected = true;
                    let next = h * (0.9 * err.powf(-0.2)).clamp(0.2, 1.0);
                    if next < self.cfg.h_min {
                        return Err(StepFailure::StepTooSmall { t: self.t });
                    }
                    self.h = next;
                }
                Err(attempt) => {
                    self.rejected += 1;
                    last_rejected = true;
                    let next = 0.5 * h;
                    if next < self.cfg.h_min {
                        return Err(match attempt {
                            Attempt::Rhs(error) => StepFailure::Rhs { t: self.t, error },
                            Attempt::NonFinite => StepFailure::NonFinite { t: self.t },
                        });
                    }
                    self.h = next;
                }
            }
        }
    }

    /// Evaluates the dense output of the last accepted step at time `t`
    /// (meant for `t_prev <= t <= t`; it extrapolates outside).
    pub fn dense(&self, t: f64, out: &mut [f64]) {
        let theta = if self.h_last > 0.0 {
            (t - self.t_prev) / self.h_last
        } else {
            0.0
        };
        let s1 = 1.0 - theta;
        let d = &self.dense;
        for (j, o) in out.iter_mut().enumerate().take(self.x.len()) {
            *o = d[0][j] + theta * (d[1][j] + s1 * (d[2][j] + theta * (d[3][j] + s1 * d[4][j])));
        }
    }
}

/// Why [`integrate`] stopped early.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IntegrateError {
    /// The configuration or the requested times are invalid.
    #[error("invalid integration request: {0}")]
    Invalid(String),
    /// The solution became NaN or infinite after time `t`.
    #[error("the solution is not finite after t = {t}")]
    NonFinite {
        /// Last valid time.
        t: f64,
    },
    /// The step size fell below `h_min` at time `t`.
    #[error("step size below h_min at t = {t}")]
    StepTooSmall {
        /// Last valid time.
        t: f64,
    },
    /// `max_steps` steps did not reach the last requested time.
    #[error("step limit reached at t = {t}")]
    StepLimit {
        /// Time reached.
        t: f64,
    },
}

/// Integrates `xdot = f(t, x)` from `(t0, x0)` and returns the states at the
/// increasing times `t_eval` (each at least `t0`), read from the dense output.
pub fn integrate<F>(
    mut f: F,
    t0: f64,
    x0: &[f64],
    t_eval: &[f64],
    cfg: &IntegratorConfig,
) -> Result<Vec<Vec<f64>>, IntegrateError>
where
    F: FnMut(f64, &[f64], &mut [f64]),
{
    cfg.validate()
        .map_err(|e| IntegrateError::Invalid(e.to_string()))?;
    if t_eval.iter().any(|t| !t.is_finite() || *t < t0) || t_eval.windows(2).any(|w| w[1] < w[0]) {
        return Err(IntegrateError::Invalid(
            "t_eval must be finite, increasing and not before t0".into(),
        ));
    }
    let mut rhs = |t: f64, x: &[f64], dx: &mut [f64]| -> Result<(), Infallible> {
        f(t, x, dx);
        Ok(())
    };
    let lift = |e: StepFailure<Infallible>| match e {
        StepFailure::Rhs { error, .. } => match error {},
        StepFailure::NonFinite { t } => IntegrateError::NonFinite { t },
        StepFailure::StepTooSmall { t } => IntegrateError::StepTooSmall { t },
    };
    let mut stepper = Stepper::new(&mut rhs, t0, x0, cfg).map_err(lift)?;
    let t_end = t_eval.last().copied().unwrap_or(t0);
    let mut out = Vec::with_capacity(t_eval.len());
    for &te in t_eval {
        // Steps run towards the last time only, so that the intermediate
        // times are read from the interpolant rather than forcing steps.
        while stepper.t() < te {
            if stepper.accepted() >= cfg.max_steps {
                return Err(IntegrateError::StepLimit { t: stepper.t() });
            }
            stepper.step(&mut rhs, t_end).map_err(lift)?;
        }
        let mut x = vec![0.0; x0.len()];
        if te == stepper.t() {
            x.copy_from_slice(stepper.x());
        } else {
            stepper.dense(te, &mut x);
        }
        out.push(x);
    }
    Ok(out)
}
