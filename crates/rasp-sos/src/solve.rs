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
use crate::solution::{Attempt, SdpSize, Solution, Status};
use crate::standard::StandardForm;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultInfo, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    SupportedConeT, ZeroConeT,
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

/// Which sparse LDL^T factorisation Clarabel uses for its KKT systems.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum DirectSolver {
    /// Chosen per program by [`DirectSolver::resolve`] (a measured rule, recorded in CHANGELOG.md).
    #[default]
    Auto,
    /// Clarabel's QDLDL (simplicial, single-threaded).
    Qdldl,
    /// faer's supernodal LDL^T (multithreaded dense kernels).
    Faer,
}

/// Largest Gram side from which [`DirectSolver::Auto`] picks faer; measured
/// on the `sos_table` problems (CHANGELOG.md, "SOS library").
pub const FAER_FROM_SIDE: usize = 24;

impl DirectSolver {
    /// The concrete solver for a program whose largest PSD block has side `side`.
    pub fn resolve(self, side: usize) -> DirectSolver {
        match self {
            DirectSolver::Auto if side >= FAER_FROM_SIDE => DirectSolver::Faer,
            DirectSolver::Auto => DirectSolver::Qdldl,
            s => s,
        }
    }

    /// The other concrete solver (a retry's choice).
    pub fn other(self) -> DirectSolver {
        match self {
            DirectSolver::Faer => DirectSolver::Qdldl,
            _ => DirectSolver::Faer,
        }
    }

    fn clarabel_name(self) -> &'static str {
        match self {
            DirectSolver::Faer => "faer",
            DirectSolver::Qdldl => "qdldl",
            DirectSolver::Auto => "auto",
        }
    }
}

impl SdpForm {
    /// The other embedding.
    pub fn other(self) -> SdpForm {
        match self {
            SdpForm::Image => SdpForm::Kernel,
            SdpForm::Kernel => SdpForm::Image,
        }
    }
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
    /// SDP embedding of the first attempt.
    pub form: SdpForm,
    /// Direct solver of the first attempt.
    pub solver: DirectSolver,
    /// On numerical trouble (numerical error, insufficient progress, the
    /// iteration limit, a solver panic) solve again in the other form and
    /// with the other direct solver ([`Solution::attempts`]).
    pub retry: bool,
    /// Also retry after an answer to Clarabel's reduced accuracy
    /// (`AlmostSolved`, reduced-accuracy infeasibility); off by default, as
    /// such an answer is kept and an exact certificate is checked anyway.
    pub retry_reduced_accuracy: bool,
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
    /// Threads of the faer factorisation (0: faer's choice).
    pub threads: u32,
}

impl Default for SolveOptions {
    fn default() -> SolveOptions {
        SolveOptions {
            form: SdpForm::default(),
            solver: DirectSolver::default(),
            retry: true,
            retry_reduced_accuracy: false,
            margin: None,
            max_iter: 200,
            time_limit: f64::INFINITY,
            tol: 1e-8,
            verbose: false,
            progress: None,
            max_psd_side: None,
            threads: 0,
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
    for blk in &lay.blocks {
        blk.shape.cones(blk.side, &mut cones);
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

/// What one Clarabel run returned.
struct RunOutput {
    w: Vec<f64>,
    /// Multipliers of the equalities `F w = g` (our dual: `c - F^T y` in the dual cone).
    y: Vec<f64>,
    status: Status,
    clarabel_status: String,
    iterations: u32,
    setup_time: Duration,
    solve_time: Duration,
}

fn sdp_size(sf: &StandardForm, form: SdpForm) -> SdpSize {
    SdpSize {
        form,
        clarabel_columns: match form {
            SdpForm::Kernel => sf.layout.dim,
            SdpForm::Image => sf.rows.len(),
        },
        clarabel_rows: match form {
            SdpForm::Kernel => sf.rows.len() + sf.layout.dim - sf.layout.n_free,
            SdpForm::Image => sf.layout.dim,
        },
        psd_sides: sf.layout.blocks.iter().map(|b| b.side).collect(),
    }
}

/// A status another attempt may improve on (reduced-accuracy answers only
/// when `reduced` is set).
fn needs_retry(s: Status, reduced: bool) -> bool {
    match s {
        Status::NumericalError | Status::InsufficientProgress | Status::MaxIterations => true,
        Status::AlmostSolved
        | Status::PrimalInfeasible {
            reduced_accuracy: true,
        }
        | Status::DualInfeasible {
            reduced_accuracy: true,
        } => reduced,
        _ => false,
    }
}

/// How much an answer with this status says (higher is better).
fn rank(s: Status) -> u8 {
    match s {
        Status::Solved
        | Status::PrimalInfeasible {
            reduced_accuracy: false,
        }
        | Status::DualInfeasible {
            reduced_accuracy: false,
        } => 5,
        Status::AlmostSolved | Status::NoStrictSolution => 4,
        Status::PrimalInfeasible { .. } | Status::DualInfeasible { .. } => 3,
        Status::MaxIterations => 2,
        Status::InsufficientProgress | Status::NumericalError => 1,
        Status::MaxTime => 0,
    }
}

fn panic_text(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "no message".into())
}

/// One Clarabel run of the standard form in one embedding with one solver.
fn run_clarabel(
    sf: &StandardForm,
    form: SdpForm,
    solver: DirectSolver,
    opts: &SolveOptions,
    time_limit: f64,
) -> Result<RunOutput, SosError> {
    let start = Instant::now();
    let size = sdp_size(sf, form);
    let emb = match form {
        SdpForm::Kernel => kernel(sf),
        SdpForm::Image => image(sf),
    };
    let settings = DefaultSettingsBuilder::default()
        .verbose(opts.verbose)
        .max_iter(opts.max_iter)
        .time_limit(time_limit)
        .tol_gap_abs(opts.tol)
        .tol_gap_rel(opts.tol)
        .tol_feas(opts.tol)
        .direct_solve_method(solver.clarabel_name().to_string())
        .max_threads(opts.threads)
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
        let mut clarabel = DefaultSolver::new(&emb.p, &emb.q, &emb.a, &emb.b, &emb.cones, settings)
            .map_err(|e| failed(e.to_string()))?;
        if let Some(p) = opts.progress.clone() {
            clarabel.set_termination_callback(move |info: &DefaultInfo<f64>| {
                (p.0)(ProgressEvent::Iteration(info.iterations));
                false
            });
        }
        let setup_time = start.elapsed();
        let t0 = Instant::now();
        clarabel.solve();
        Ok::<_, SosError>((clarabel, setup_time, t0.elapsed()))
    }));
    let (clarabel, setup_time, solve_time) = match run {
        Ok(r) => r?,
        Err(panic) => {
            return Err(failed(format!(
                "Clarabel panicked ({})",
                panic_text(panic.as_ref())
            )));
        }
    };
    let sol = &clarabel.solution;
    Ok(RunOutput {
        w: match form {
            SdpForm::Kernel => sol.x.clone(),
            SdpForm::Image => sol.z.clone(),
        },
        y: match form {
            SdpForm::Kernel => sol.z[..sf.rows.len()].iter().map(|z| -z).collect(),
            SdpForm::Image => sol.x.clone(),
        },
        status: status_of(sol.status, form == SdpForm::Image),
        clarabel_status: format!("{:?}", sol.status),
        iterations: sol.iterations,
        setup_time,
        solve_time,
    })
}

impl SosProgram {
    /// Solves the program numerically with Clarabel, retrying on numerical
    /// trouble as [`SolveOptions::retry`] says.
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
        let size = sdp_size(&sf, form);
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
        // Clarabel indexes out of bounds on an empty problem; decide it here.
        if size.clarabel_rows == 0 || size.clarabel_columns == 0 {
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
                &vec![f64::NAN; sf.rows.len()],
                status,
                why,
                0,
                size,
                elapsed,
                Duration::ZERO,
            ));
        }
        let side = sf
            .layout
            .blocks
            .iter()
            .map(|b| b.shape.psd_side(b.side))
            .max()
            .unwrap_or(0);
        let solver = opts.solver.resolve(side);
        let mut plan = vec![(form, solver)];
        if opts.retry {
            if !sf.rows.is_empty() {
                plan.push((form.other(), solver));
            }
            plan.push((form, solver.other()));
            if !sf.rows.is_empty() {
                plan.push((form.other(), solver.other()));
            }
        }
        let build_time = start.elapsed();
        let mut attempts: Vec<Attempt> = Vec::new();
        let mut best: Option<(usize, RunOutput)> = None;
        let mut first_error = None;
        for (form, solver) in plan {
            let remaining = opts.time_limit - start.elapsed().as_secs_f64();
            if remaining <= 0.0 {
                break;
            }
            match run_clarabel(&sf, form, solver, opts, remaining) {
                Ok(out) => {
                    attempts.push(Attempt {
                        form,
                        solver,
                        status: Some(out.status),
                        clarabel_status: out.clarabel_status.clone(),
                        iterations: out.iterations,
                        setup_time: out.setup_time,
                        solve_time: out.solve_time,
                    });
                    let done = !needs_retry(out.status, opts.retry_reduced_accuracy);
                    if best
                        .as_ref()
                        .is_none_or(|(_, b)| rank(out.status) > rank(b.status))
                    {
                        best = Some((attempts.len() - 1, out));
                    }
                    if done {
                        break;
                    }
                }
                Err(e) => {
                    attempts.push(Attempt {
                        form,
                        solver,
                        status: None,
                        clarabel_status: e.to_string(),
                        iterations: 0,
                        setup_time: Duration::ZERO,
                        solve_time: Duration::ZERO,
                    });
                    first_error.get_or_insert(e);
                }
            }
        }
        let Some((k, out)) = best else {
            return Err(first_error.unwrap_or_else(|| SosError::SolverFailed {
                size,
                what: "the time limit ran out before Clarabel was run".into(),
            }));
        };
        let setup_time = build_time + attempts.iter().map(|a| a.setup_time).sum::<Duration>();
        let solve_time = attempts.iter().map(|a| a.solve_time).sum::<Duration>();
        let iterations = attempts.iter().map(|a| a.iterations).sum();
        let mut status = out.status;
        if status.is_solved()
            && let Some(t) = sf.layout.t_slot.map(|t| out.w[t])
            && (t.is_nan() || t <= 0.0)
        {
            status = Status::NoStrictSolution;
        }
        let mut sol = Solution::from_w(
            self,
            &sf,
            &out.w,
            &out.y,
            status,
            out.clarabel_status,
            iterations,
            sdp_size(&sf, attempts[k].form),
            setup_time,
            solve_time,
        );
        sol.attempts = attempts;
        sol.answered_by = Some(k);
        Ok(sol)
    }
}
