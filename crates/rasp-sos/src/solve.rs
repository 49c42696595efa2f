//! Handing the standard form to Clarabel in one of two embeddings, and
//! reading the answer back.
//!
//! Clarabel solves `min q^T x  s.t.  b - A x in K` and its dual
//! `max -b^T z  s.t.  A^T z + q = 0, z in K*`.
//!
//! - Kernel form: Clarabel's `x` is `w` itself. The equalities `F w = g` are
//!   zero-cone rows and each cone block of `w` is a row block `-I`, so the
//!   slack duplicates the Gram matrices.
//! - Image form: the program is posed as Clarabel's *dual*: `z = w`,
//!   `A = F^T`, `b = c`, `q = -g`. Clarabel's primal is then the moment
//!   problem `c - F^T y in K`, one column per equality and no duplicated
//!   blocks; free entries of `w` become zero-cone rows (whose dual cone is
//!   free). The Gram matrices are read from Clarabel's `z`.

use crate::error::SosError;
use crate::program::SosProgram;
use crate::solution::{SdpSize, Solution, Status};
use crate::standard::StandardForm;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultInfo, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    PSDTriangleConeT, SolverStatus, SupportedConeT, ZeroConeT,
};
use std::panic::AssertUnwindSafe;
use std::time::{Duration, Instant};

/// Which SDP embedding to hand to Clarabel.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum SdpForm {
    /// Gram matrices are Clarabel's variables, coefficient matching its equalities.
    Kernel,
    /// The program is Clarabel's dual problem (moment form); smaller, and the default.
    #[default]
    Image,
}

/// The margin objective: maximise `t` with every Gram matrix `>= t I`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Margin {
    /// Upper bound on `t` (the program is often homogeneous; without a cap
    /// or a normalisation by the caller, `t` is unbounded).
    pub cap: f64,
}

/// What a solve reports while it runs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ProgressEvent {
    /// The SDP is built and about to be handed to Clarabel.
    Started(SdpSize),
    /// Clarabel finished an interior-point iteration.
    Iteration(u32),
}

/// A callback for [`ProgressEvent`]s (for a spinner on a terminal).
#[derive(Clone)]
pub struct Progress(pub std::sync::Arc<dyn Fn(ProgressEvent) + Send + Sync>);

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Progress(..)")
    }
}

impl PartialEq for Progress {
    /// Callbacks do not change the answer, so options compare equal whatever they report to.
    fn eq(&self, _: &Progress) -> bool {
        true
    }
}

/// Options of [`SosProgram::solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct SolveOptions {
    /// SDP embedding.
    pub form: SdpForm,
    /// When set, the objective is replaced by maximising the margin.
    pub margin: Option<Margin>,
    /// Interior-point iteration limit.
    pub max_iter: u32,
    /// Time limit in seconds (infinite for none).
    pub time_limit: f64,
    /// Relative and absolute gap and feasibility tolerance.
    pub tol: f64,
    /// Let Clarabel print its log.
    pub verbose: bool,
    /// Told the SDP's size and each iteration.
    pub progress: Option<Progress>,
    /// Largest Gram matrix side to hand to the solver; larger programs are
    /// refused before anything is built ([`SosError::TooLarge`]).
    pub max_psd_side: Option<usize>,
}

impl Default for SolveOptions {
    fn default() -> SolveOptions {
        SolveOptions {
            form: SdpForm::default(),
            margin: None,
            max_iter: 200,
            time_limit: f64::INFINITY,
            tol: 1e-8,
            verbose: false,
            progress: None,
            max_psd_side: None,
        }
    }
}

fn cones_of(sf: &StandardForm, leading_zero: usize) -> Vec<SupportedConeT<f64>> {
    let lay = &sf.layout;
    let mut cones = Vec::new();
    if leading_zero > 0 {
        cones.push(ZeroConeT(leading_zero));
    }
    if lay.n_nonneg > 0 {
        cones.push(NonnegativeConeT(lay.n_nonneg));
    }
    for &(_, n) in &lay.blocks {
        if n > 0 {
            cones.push(PSDTriangleConeT(n));
        }
    }
    cones
}

struct Embedded {
    p: CscMatrix<f64>,
    q: Vec<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

fn kernel(sf: &StandardForm) -> Embedded {
    let n = sf.layout.dim;
    let m_eq = sf.rows.len();
    let (mut ri, mut ci, mut v) = (Vec::new(), Vec::new(), Vec::new());
    for (r, row) in sf.rows.iter().enumerate() {
        for &(k, a) in row {
            ri.push(r);
            ci.push(k);
            v.push(a);
        }
    }
    // Every entry of w outside the free block is a slack row `-w_k`.
    let first = sf.layout.n_free;
    for k in first..n {
        ri.push(m_eq + k - first);
        ci.push(k);
        v.push(-1.0);
    }
    let m = m_eq + n - first;
    let mut b = sf.rhs.clone();
    b.resize(m, 0.0);
    Embedded {
        p: CscMatrix::zeros((n, n)),
        q: sf.c.clone(),
        a: CscMatrix::new_from_triplets(m, n, ri, ci, v),
        b,
        cones: cones_of(sf, m_eq),
    }
}

fn image(sf: &StandardForm) -> Embedded {
    let n = sf.rows.len();
    let m = sf.layout.dim;
    let (mut ri, mut ci, mut v) = (Vec::new(), Vec::new(), Vec::new());
    for (r, row) in sf.rows.iter().enumerate() {
        for &(k, a) in row {
            ri.push(k);
            ci.push(r);
            v.push(a);
        }
    }
    Embedded {
        p: CscMatrix::zeros((n, n)),
        q: sf.rhs.iter().map(|g| -g).collect(),
        a: CscMatrix::new_from_triplets(m, n, ri, ci, v),
        b: sf.c.clone(),
        cones: cones_of(sf, sf.layout.n_free),
    }
}

/// Our status from Clarabel's, where `swap` says Clarabel's primal is our dual.
fn status_of(s: SolverStatus, swap: bool) -> Status {
    let infeas = |ours_primal: bool, reduced_accuracy: bool| {
        if ours_primal != swap {
            Status::PrimalInfeasible { reduced_accuracy }
        } else {
            Status::DualInfeasible { reduced_accuracy }
        }
    };
    match s {
        SolverStatus::Solved => Status::Solved,
        SolverStatus::AlmostSolved => Status::AlmostSolved,
        SolverStatus::PrimalInfeasible => infeas(true, false),
        SolverStatus::AlmostPrimalInfeasible => infeas(true, true),
        SolverStatus::DualInfeasible => infeas(false, false),
        SolverStatus::AlmostDualInfeasible => infeas(false, true),
        SolverStatus::MaxIterations => Status::MaxIterations,
        SolverStatus::MaxTime => Status::MaxTime,
        SolverStatus::InsufficientProgress => Status::InsufficientProgress,
        SolverStatus::Unsolved
        | SolverStatus::NumericalError
        | SolverStatus::CallbackTerminated => Status::NumericalError,
    }
}

impl SosProgram {
    /// Solves the program numerically with Clarabel.
    pub fn solve(&self, opts: &SolveOptions) -> Result<Solution, SosError> {
        if let Some(limit) = opts.max_psd_side
            && let Some((name, side)) = self
                .basis_sizes()
                .into_iter()
                .max_by_key(|&(_, n)| n)
                .filter(|&(_, n)| n > limit)
        {
            return Err(SosError::TooLarge { name, side, limit });
        }
        let start = Instant::now();
        let cap = opts.margin.map(|m| m.cap);
        let sf = StandardForm::build(self, cap)?;
        // The image form needs at least one equality to have any column.
        let form = if sf.rows.is_empty() {
            SdpForm::Kernel
        } else {
            opts.form
        };
        let size = SdpSize {
            form,
            clarabel_columns: match form {
                SdpForm::Kernel => sf.layout.dim,
                SdpForm::Image => sf.rows.len(),
            },
            clarabel_rows: match form {
                SdpForm::Kernel => sf.rows.len() + sf.layout.dim - sf.layout.n_free,
                SdpForm::Image => sf.layout.dim,
            },
            psd_sides: sf.layout.blocks.iter().map(|&(_, n)| n).collect(),
        };
        if let Some(why) = &sf.trivially_infeasible {
            return Ok(Solution::not_run(
                self,
                Status::PrimalInfeasible {
                    reduced_accuracy: false,
                },
                format!("not run: {why}"),
                size,
                start.elapsed(),
            ));
        }
        let emb = match form {
            SdpForm::Kernel => kernel(&sf),
            SdpForm::Image => image(&sf),
        };
        // Clarabel indexes out of bounds on an empty problem; decide it here.
        if emb.a.m == 0 || emb.a.n == 0 {
            let unbounded = sf.c.iter().any(|&x| x != 0.0);
            let status = if unbounded {
                Status::DualInfeasible {
                    reduced_accuracy: false,
                }
            } else {
                Status::Solved
            };
            let w = vec![0.0; sf.layout.dim];
            let why = "not run: no constraints".to_string();
            let elapsed = start.elapsed();
            return Ok(Solution::from_w(
                self,
                &sf,
                &w,
                status,
                why,
                0,
                size,
                elapsed,
                Duration::ZERO,
            ));
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(opts.verbose)
            .max_iter(opts.max_iter)
            .time_limit(opts.time_limit)
            .tol_gap_abs(opts.tol)
            .tol_gap_rel(opts.tol)
            .tol_feas(opts.tol)
            .build()
            .map_err(|e| SosError::Solver(e.to_string()))?;
        if let Some(p) = &opts.progress {
            (p.0)(ProgressEvent::Started(size.clone()));
        }
        let failed = |what: String| SosError::SolverFailed {
            size: size.clone(),
            what,
        };
        // A panic inside the solver must not take the caller down with it.
        let run = std::panic::catch_unwind(AssertUnwindSafe(|| {
            let mut solver =
                DefaultSolver::new(&emb.p, &emb.q, &emb.a, &emb.b, &emb.cones, settings)
                    .map_err(|e| failed(e.to_string()))?;
            if let Some(p) = opts.progress.clone() {
                solver.set_termination_callback(move |info: &DefaultInfo<f64>| {
                    (p.0)(ProgressEvent::Iteration(info.iterations));
                    false
                });
            }
            let setup_time = start.elapsed();
            let t0 = Instant::now();
            solver.solve();
            Ok::<_, SosError>((solver, setup_time, t0.elapsed()))
        }));
        let (solver, setup_time, solve_time) = match run {
            Ok(r) => r?,
            Err(panic) => {
                let what = panic
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| panic.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "no message".into());
                return Err(failed(format!("Clarabel panicked ({what})")));
            }
        };
        let sol = &solver.solution;
        let w: Vec<f64> = match form {
            SdpForm::Kernel => sol.x.clone(),
            SdpForm::Image => sol.z.clone(),
        };
        let status = status_of(sol.status, form == SdpForm::Image);
        Ok(Solution::from_w(
            self,
            &sf,
            &w,
            status,
            format!("{:?}", sol.status),
            sol.iterations,
            size,
            setup_time,
            solve_time,
        ))
    }
}
