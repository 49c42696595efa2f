//! What drives the closed loop besides the state: the input, computed
//! continuously or held over each sampling period (zero-order hold), and
//! the disturbances, worst-case or random within their box.

use std::cell::RefCell;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::closed_loop::{ClosedLoop, ControlStatus};
use crate::config::{DisturbanceMode, SimConfig};

/// The controller's failure as seen by the integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Stop {
    Singular,
    NonFinite,
}

/// `u(x)` into `u`, or why it cannot be used.
fn control(loop_: &dyn ClosedLoop, x: &[f64], u: &mut [f64]) -> Result<(), Stop> {
    match loop_.control(x, u) {
        ControlStatus::Ok => {}
        ControlStatus::Singular => return Err(Stop::Singular),
        ControlStatus::NonFinite => return Err(Stop::NonFinite),
    }
    if u.iter().any(|v| !v.is_finite()) {
        return Err(Stop::NonFinite);
    }
    Ok(())
}

/// A boundary of a piecewise-constant signal with period `h`: the signal
/// switches at `k h`, counted so that rounding never repeats a switch.
struct Clock {
    h: f64,
    next: u64,
}

impl Clock {
    fn time(&self) -> f64 {
        self.next as f64 * self.h
    }

    /// Whether `t` has reached the next switch (then counts past it).
    fn passed(&mut self, t: f64) -> bool {
        let due = t >= self.time() * (1.0 - 1e-12) - 1e-300;
        if due {
            self.next = ((t / self.h).floor() as u64 + 1).max(self.next + 1);
        }
        due
    }
}

/// The drive of one trajectory.
pub(crate) struct Drive<'a> {
    loop_: &'a dyn ClosedLoop,
    cfg: &'a SimConfig,
    nd: usize,
    /// The held input, when sampled.
    held: Option<Vec<f64>>,
    sampler: Option<Clock>,
    /// The current random disturbance values.
    w: Vec<f64>,
    switcher: Option<Clock>,
    rng: ChaCha8Rng,
    /// Scratch for the disturbance fields, filled once per evaluation.
    fields: RefCell<Vec<f64>>,
}

impl<'a> Drive<'a> {
    /// The drive of trajectory `index`, at `(0, x0)`.
    pub fn new(
        loop_: &'a dyn ClosedLoop,
        cfg: &'a SimConfig,
        index: usize,
        x0: &[f64],
    ) -> Result<Drive<'a>, Stop> {
        let nd = if cfg.disturbance.is_some() {
            loop_.nd()
        } else {
            0
        };
        let random = cfg
            .disturbance
            .as_ref()
            .filter(|d| d.mode == DisturbanceMode::Random && nd > 0);
        // Seeded per trajectory, so any thread count gives the same run.
        let seed = cfg.seed ^ (index as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut d = Drive {
            loop_,
            cfg,
            nd,
            held: None,
            sampler: cfg.period.map(|h| Clock { h, next: 0 }),
            w: vec![0.0; nd],
            switcher: random.map(|r| Clock { h: r.hold, next: 0 }),
            rng: ChaCha8Rng::seed_from_u64(seed),
            fields: RefCell::new(Vec::new()),
        };
        d.switch(0.0, x0)?;
        Ok(d)
    }

    /// The next time at which the input or a disturbance switches.
    pub fn next_switch(&self) -> f64 {
        [&self.sampler, &self.switcher]
            .into_iter()
            .flatten()
            .map(Clock::time)
            .fold(f64::INFINITY, f64::min)
    }

    /// Samples the input and draws the disturbances whose switch `t` has
    /// reached; true when anything switched.
    pub fn switch(&mut self, t: f64, x: &[f64]) -> Result<bool, Stop> {
        let mut changed = false;
        if self.sampler.as_mut().is_some_and(|c| c.passed(t)) {
            let mut u = vec![0.0; self.loop_.nu()];
            control(self.loop_, x, &mut u)?;
            self.held = Some(u);
            changed = true;
        }
        if self.switcher.as_mut().is_some_and(|c| c.passed(t)) {
            let bounds = &self.cfg.disturbance.as_ref().expect("random drive").bounds;
            for (w, d) in self.w.iter_mut().zip(bounds) {
                *w = self.rng.gen_range(-1.0..=1.0) * d;
            }
            changed = true;
        }
        Ok(changed)
    }

    /// `xdot = f(x) + g(x) u + sum_k p_k(x) w_k`, with `u` the held input
    /// or `u(x)`, written into `u`.
    pub fn rhs(&self, x: &[f64], u: &mut [f64], xdot: &mut [f64]) -> Result<(), Stop> {
        match &self.held {
            Some(h) => u.copy_from_slice(h),
            None => control(self.loop_, x, u)?,
        }
        self.loop_.dynamics(x, u, xdot);
        let Some(drive) = self.cfg.disturbance.as_ref().filter(|_| self.nd > 0) else {
            return Ok(());
        };
        let nx = x.len();
        let mut fields = self.fields.borrow_mut();
        fields.resize(self.nd * nx, 0.0);
        self.loop_.disturbance_fields(x, &mut fields);
        for (k, p) in fields.chunks_exact(nx).enumerate() {
            let d = drive.bounds.get(k).copied().unwrap_or(0.0);
            let w = match drive.mode {
                DisturbanceMode::Random => self.w[k],
                DisturbanceMode::Worst => {
                    let rate = self.loop_.certificate_rate(x, p);
                    if rate > 0.0 {
                        -d
                    } else if rate < 0.0 {
                        d
                    } else {
                        0.0
                    }
                }
            };
            for (xd, pk) in xdot.iter_mut().zip(p) {
                *xd += w * pk;
            }
        }
        Ok(())
    }
}
