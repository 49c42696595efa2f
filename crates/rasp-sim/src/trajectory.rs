//! One closed-loop trajectory: integration with events and certificate monitoring.

use std::cell::RefCell;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::closed_loop::ClosedLoop;
use crate::config::SimConfig;
use crate::dopri5::{StepFailure, Stepper};
use crate::drive::{Drive, Stop};
use crate::error::SimError;
use crate::events::locate;

/// How a trajectory ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// It entered the target, `phi(y) < 0`.
    Reached,
    /// It left the safe set, `psi(y) <= 0`.
    LeftSafeSet,
    /// The controller reported a singular decoupling matrix.
    Singular,
    /// The input or the state became NaN or infinite.
    NonFinite,
    /// The horizon passed without reaching the target.
    TimedOut,
    /// The step limit was used up before the horizon.
    StepLimit,
    /// The error control demanded a step below the smallest allowed.
    Stalled,
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Outcome::Reached => "reached the target",
            Outcome::LeftSafeSet => "left the safe set",
            Outcome::Singular => "singular decoupling matrix",
            Outcome::NonFinite => "non-finite input or state",
            Outcome::TimedOut => "timed out",
            Outcome::StepLimit => "step limit",
            Outcome::Stalled => "step size underflow",
        })
    }
}

/// Points along a trajectory, thinned to a bounded number.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Path {
    /// Number of states per point.
    pub nx: usize,
    /// Number of outputs per point.
    pub ny: usize,
    /// Times.
    pub t: Vec<f64>,
    /// States, `nx` numbers per point.
    pub x: Vec<f64>,
    /// Outputs, `ny` numbers per point.
    pub y: Vec<f64>,
    /// The certificate `Psi(x)` at each point.
    pub certificate: Vec<f64>,
}

impl Path {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether the path has no points.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The state at point `i`, if there is one.
    pub fn state(&self, i: usize) -> Option<&[f64]> {
        self.x.get(i * self.nx..(i + 1) * self.nx)
    }

    /// The output at point `i`, if there is one.
    pub fn output(&self, i: usize) -> Option<&[f64]> {
        self.y.get(i * self.ny..(i + 1) * self.ny)
    }

    fn push(&mut self, t: f64, x: &[f64], y: &[f64], certificate: f64) {
        self.t.push(t);
        self.x.extend_from_slice(x);
        self.y.extend_from_slice(y);
        self.certificate.push(certificate);
    }

    // Keeps every other point (and always the first); halves memory use.
    fn thin(&mut self) {
        let keep = |i: &usize| i.is_multiple_of(2);
        let n = self.len();
        let (nx, ny) = (self.nx, self.ny);
        let mut t = Vec::with_capacity(n / 2 + 1);
        let mut x = Vec::with_capacity((n / 2 + 1) * nx);
        let mut y = Vec::with_capacity((n / 2 + 1) * ny);
        let mut c = Vec::with_capacity(n / 2 + 1);
        for i in (0..n).filter(keep) {
            t.push(self.t[i]);
            x.extend_from_slice(self.state(i).unwrap_or_default());
            y.extend_from_slice(self.output(i).unwrap_or_default());
            c.push(self.certificate[i]);
        }
        self.t = t;
        self.x = x;
        self.y = y;
        self.certificate = c;
    }
}

// Records every `stride`-th offered point, doubling the stride whenever the
// path is full, so a long trajectory keeps an evenly thinned outline.
struct Recorder {
    path: Path,
    max_points: usize,
    stride: usize,
    offered: usize,
}

impl Recorder {
    fn new(nx: usize, ny: usize, max_points: usize) -> Self {
        Recorder {
            path: Path {
                nx,
                ny,
                ..Path::default()
            },
            max_points,
            stride: 1,
            offered: 0,
        }
    }

    fn offer(&mut self, t: f64, x: &[f64], y: &[f64], certificate: f64, last: bool) {
        let take = self.offered.is_multiple_of(self.stride);
        self.offered += 1;
        if !(take || last) {
            return;
        }
        if self.path.len() >= self.max_points {
            self.path.thin();
            self.stride *= 2;
        }
        self.path.push(t, x, y, certificate);
    }
}

/// The record of one simulated trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Position among the sampled initial states.
    pub index: usize,
    /// Initial state.
    pub x0: Vec<f64>,
    /// How it ended.
    pub outcome: Outcome,
    /// Time of the outcome (located to the event tolerance).
    pub t_end: f64,
    /// State at `t_end`.
    pub x_end: Vec<f64>,
    /// Accepted integration steps.
    pub steps: usize,
    /// Rejected trial steps.
    pub rejected_steps: usize,
    /// Least value of `dPsi/dt - lambda Psi` at the checked points inside `C` outside the target.
    pub min_psi_margin: Option<f64>,
    /// Time of the first certificate violation beyond the tolerance, if any.
    pub certificate_violation: Option<f64>,
    /// Largest `|u_j|` at the accepted points.
    pub max_abs_u: f64,
    /// Least and largest value of each input at the accepted points.
    pub input_range: Vec<(f64, f64)>,
    /// Least and largest value of each state at the accepted points.
    pub state_range: Vec<(f64, f64)>,
    /// The sampled path, when it was stored.
    pub path: Option<Path>,
}

// Scratch buffers and running results of one trajectory.
struct Monitor<'a> {
    loop_: &'a dyn ClosedLoop,
    cfg: &'a SimConfig,
    y: Vec<f64>,
    min_margin: Option<f64>,
    violation: Option<f64>,
    max_abs_u: f64,
    input_range: Vec<(f64, f64)>,
    state_range: Vec<(f64, f64)>,
}

impl Monitor<'_> {
    fn inside(&mut self, x: &[f64]) -> Option<Outcome> {
        self.loop_.outputs(x, &mut self.y);
        let (psi, phi) = (self.loop_.psi(&self.y), self.loop_.phi(&self.y));
        if psi.is_nan() || phi.is_nan() {
            Some(Outcome::NonFinite)
        } else if psi <= 0.0 {
            Some(Outcome::LeftSafeSet)
        } else if phi < 0.0 {
            Some(Outcome::Reached)
        } else {
            None
        }
    }

    // dPsi/dt - r lambda Psi at x (r the expected share of the rate), with
    // the derivative xdot already known.
    fn margin(&self, x: &[f64], xdot: &[f64]) -> (f64, f64) {
        let lp = self.cfg.rate_share * self.loop_.lambda() * self.loop_.certificate(x);
        (self.loop_.certificate_rate(x, xdot) - lp, lp)
    }

    fn violated(&self, margin: f64, lambda_psi: f64) -> bool {
        margin.is_nan() || margin < -self.cfg.certificate_tol * (1.0 + lambda_psi.abs())
    }
}

/// Simulates one trajectory from `x0` until an event, the horizon or a limit,
/// storing its path when `store_path` is set.
pub fn simulate_one(
    loop_: &dyn ClosedLoop,
    x0: &[f64],
    cfg: &SimConfig,
    index: usize,
    store_path: bool,
) -> Result<Trajectory, SimError> {
    cfg.validate_run()?;
    let (nx, nu, ny) = (loop_.nx(), loop_.nu(), loop_.ny());
    if x0.len() != nx {
        return Err(SimError::StateDimension {
            expected: nx,
            got: x0.len(),
        });
    }
    let mut mon = Monitor {
        loop_,
        cfg,
        y: vec![0.0; ny],
        min_margin: None,
        violation: None,
        max_abs_u: 0.0,
        input_range: Vec::new(),
        state_range: x0.iter().map(|&v| (v, v)).collect(),
    };
    let mut recorder = store_path.then(|| Recorder::new(nx, ny, cfg.max_path_points));
    let u_cell = RefCell::new(vec![0.0; nu]);
    let drive = RefCell::new(None::<Drive>);
    let mut rhs = |_t: f64, x: &[f64], xdot: &mut [f64]| -> Result<(), Stop> {
        let d = drive.borrow();
        d.as_ref()
            .expect("the drive starts first")
            .rhs(x, &mut u_cell.borrow_mut(), xdot)
    };

    let finish =
        |mon: &Monitor, rec: Option<Recorder>, outcome, t, x: &[f64], steps, rej| Trajectory {
            index,
            x0: x0.to_vec(),
            outcome,
            t_end: t,
            x_end: x.to_vec(),
            steps,
            rejected_steps: rej,
            min_psi_margin: mon.min_margin,
            certificate_violation: mon.violation,
            max_abs_u: mon.max_abs_u,
            input_range: mon.input_range.clone(),
            state_range: mon.state_range.clone(),
            path: rec.map(|r| r.path),
        };
    let stop_outcome = |s: Stop| match s {
        Stop::Singular => Outcome::Singular,
        Stop::NonFinite => Outcome::NonFinite,
    };

    if x0.iter().any(|v| !v.is_finite()) {
        return Ok(finish(&mon, recorder, Outcome::NonFinite, 0.0, x0, 0, 0));
    }
    let offer = |rec: &mut Option<Recorder>, mon: &mut Monitor, t: f64, x: &[f64], last: bool| {
        if let Some(r) = rec {
            mon.loop_.outputs(x, &mut mon.y);
            r.offer(t, x, &mon.y, mon.loop_.certificate(x), last);
        }
    };
    offer(&mut recorder, &mut mon, 0.0, x0, false);
    if let Some(outcome) = mon.inside(x0) {
        offer(&mut recorder, &mut mon, 0.0, x0, true);
        return Ok(finish(&mon, recorder, outcome, 0.0, x0, 0, 0));
    }
    match Drive::new(loop_, cfg, index, x0) {
        Ok(d) => *drive.borrow_mut() = Some(d),
        Err(e) => return Ok(finish(&mon, recorder, stop_outcome(e), 0.0, x0, 0, 0)),
    }
    let mut stepper = match Stepper::new(&mut rhs, 0.0, x0, &cfg.integrator) {
        Ok(s) => s,
        Err(StepFailure::Rhs { error, .. }) => {
            return Ok(finish(&mon, recorder, stop_outcome(error), 0.0, x0, 0, 0));
        }
        Err(_) => return Ok(finish(&mon, recorder, Outcome::NonFinite, 0.0, x0, 0, 0)),
    };
    // The point just integrated to: certificate margin and input size there.
    let check_point = |mon: &mut Monitor, stepper: &Stepper, u: &[f64]| -> bool {
        mon.max_abs_u = u.iter().fold(mon.max_abs_u, |m, v| m.max(v.abs()));
        if mon.input_range.len() != u.len() {
            mon.input_range = u.iter().map(|&v| (v, v)).collect();
        }
        for (r, &v) in mon.input_range.iter_mut().zip(u) {
            *r = (r.0.min(v), r.1.max(v));
        }
        for (r, &v) in mon.state_range.iter_mut().zip(stepper.x()) {
            *r = (r.0.min(v), r.1.max(v));
        }
        let (m, lp) = mon.margin(stepper.x(), stepper.xdot());
        mon.min_margin = Some(mon.min_margin.map_or(m, |old| old.min(m)));
        mon.violated(m, lp)
    };
    if check_point(&mut mon, &stepper, &u_cell.borrow()) {
        mon.violation = Some(0.0);
    }

    let mut x = vec![0.0; nx];
    loop {
        let (t_now, steps, rej) = (stepper.t(), stepper.accepted(), stepper.rejected());
        if t_now >= cfg.horizon {
            offer(&mut recorder, &mut mon, t_now, stepper.x(), true);
            let xe = stepper.x().to_vec();
            return Ok(finish(
                &mon,
                recorder,
                Outcome::TimedOut,
                t_now,
                &xe,
                steps,
                rej,
            ));
        }
        if steps >= cfg.integrator.max_steps {
            offer(&mut recorder, &mut mon, t_now, stepper.x(), true);
            let xe = stepper.x().to_vec();
            return Ok(finish(
                &mon,
                recorder,
                Outcome::StepLimit,
                t_now,
                &xe,
                steps,
                rej,
            ));
        }
        let switch = drive
            .borrow()
            .as_ref()
            .map_or(f64::INFINITY, Drive::next_switch);
        if let Err(failure) = stepper.step(&mut rhs, cfg.horizon.min(switch)) {
            let (outcome, t) = match failure {
                StepFailure::Rhs { t, error } => (stop_outcome(error), t),
                StepFailure::NonFinite { t } => (Outcome::NonFinite, t),
                StepFailure::StepTooSmall { t } => (Outcome::Stalled, t),
            };
            offer(&mut recorder, &mut mon, t, stepper.x(), true);
            let xe = stepper.x().to_vec();
            let (steps, rej) = (stepper.accepted(), stepper.rejected());
            return Ok(finish(&mon, recorder, outcome, t, &xe, steps, rej));
        }
        let (ta, tb) = (stepper.t_prev(), stepper.t());
        let k = cfg.event_samples;
        let mut t_left = ta;
        for j in 1..=k {
            let tj = if j == k {
                tb
            } else {
                ta + (tb - ta) * j as f64 / k as f64
            };
            if j == k {
                x.copy_from_slice(stepper.x());
            } else {
                stepper.dense(tj, &mut x);
            }
            if mon.inside(&x).is_some() {
                let mut xs = vec![0.0; nx];
                let te = locate(t_left, tj, cfg.event_tol, |t| {
                    stepper.dense(t, &mut xs);
                    mon.inside(&xs).is_some()
                });
                if te == tb {
                    x.copy_from_slice(stepper.x());
                } else {
                    stepper.dense(te, &mut x);
                }
                let outcome = mon.inside(&x).unwrap_or(Outcome::NonFinite);
                offer(&mut recorder, &mut mon, te, &x, true);
                let (steps, rej) = (stepper.accepted(), stepper.rejected());
                return Ok(finish(&mon, recorder, outcome, te, &x, steps, rej));
            }
            offer(&mut recorder, &mut mon, tj, &x, false);
            t_left = tj;
        }
        if check_point(&mut mon, &stepper, &u_cell.borrow()) && mon.violation.is_none() {
            let (mut xs, mut xd) = (vec![0.0; nx], vec![0.0; nx]);
            let tv = locate(ta, tb, cfg.event_tol, |t| {
                stepper.dense(t, &mut xs);
                match rhs(t, &xs, &mut xd) {
                    Ok(()) => {
                        let (m, lp) = mon.margin(&xs, &xd);
                        mon.violated(m, lp)
                    }
                    Err(_) => false,
                }
            });
            mon.violation = Some(tv);
        }
        // A held input or a random disturbance switches here: the
        // right-hand side changes, so the integrator starts afresh.
        let switched = {
            let mut d = drive.borrow_mut();
            d.as_mut()
                .expect("the drive starts first")
                .switch(stepper.t(), stepper.x())
        };
        let restarted = match switched {
            Ok(true) => stepper.restart(&mut rhs).map_err(|f| match f {
                StepFailure::Rhs { error, .. } => stop_outcome(error),
                _ => Outcome::NonFinite,
            }),
            Ok(false) => Ok(()),
            Err(e) => Err(stop_outcome(e)),
        };
        if let Err(outcome) = restarted {
            let (t, xe) = (stepper.t(), stepper.x().to_vec());
            offer(&mut recorder, &mut mon, t, &xe, true);
            let (steps, rej) = (stepper.accepted(), stepper.rejected());
            return Ok(finish(&mon, recorder, outcome, t, &xe, steps, rej));
        }
    }
}
