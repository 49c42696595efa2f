//! The numerical answer of a solve.

use crate::expr::{LinPoly, Var};
use crate::program::{GramId, SosId, SosProgram};
use crate::solve::{DirectSolver, SdpForm};
use crate::standard::StandardForm;
use std::time::Duration;

/// Outcome of the interior-point solve, in terms of the SOS program as
/// posed (whichever embedding Clarabel saw).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Status {
    /// Solved to the requested tolerance.
    Solved,
    /// Solved to Clarabel's reduced tolerance.
    AlmostSolved,
    /// The SOS program has no solution (Clarabel found a certificate).
    PrimalInfeasible {
        /// The certificate only meets Clarabel's reduced tolerance.
        reduced_accuracy: bool,
    },
    /// The SOS program is unbounded (its dual is infeasible).
    DualInfeasible {
        /// The certificate only meets Clarabel's reduced tolerance.
        reduced_accuracy: bool,
    },
    /// Iteration limit reached.
    MaxIterations,
    /// Time limit reached.
    MaxTime,
    /// Clarabel stopped making progress.
    InsufficientProgress,
    /// Clarabel reported a numerical error.
    NumericalError,
    /// A margin solve finished, but its best margin is not positive: no
    /// strictly feasible point (the program may be infeasible or only
    /// feasible on the boundary).
    NoStrictSolution,
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let reduced = |r: bool| if r { " (to reduced accuracy)" } else { "" };
        match *self {
            Status::Solved => write!(f, "solved"),
            Status::AlmostSolved => write!(f, "solved to reduced accuracy"),
            Status::PrimalInfeasible { reduced_accuracy } => {
                write!(
                    f,
                    "infeasible, with a certificate{}",
                    reduced(reduced_accuracy)
                )
            }
            Status::DualInfeasible { reduced_accuracy } => write!(
                f,
                "unbounded (dual infeasible){}",
                reduced(reduced_accuracy)
            ),
            Status::MaxIterations => write!(f, "iteration limit reached"),
            Status::MaxTime => write!(f, "time limit reached"),
            Status::InsufficientProgress => write!(f, "the solver stopped making progress"),
            Status::NumericalError => write!(f, "the solver reported a numerical error"),
            Status::NoStrictSolution => write!(
                f,
                "no strictly feasible solution (the best margin is not positive)"
            ),
        }
    }
}

impl Status {
    /// Solved, to full or reduced accuracy.
    pub fn is_solved(self) -> bool {
        matches!(self, Status::Solved | Status::AlmostSolved)
    }
}

/// Size of the SDP handed to Clarabel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SdpSize {
    /// Embedding used.
    pub form: SdpForm,
    /// Number of Clarabel variables.
    pub clarabel_columns: usize,
    /// Number of Clarabel constraint rows.
    pub clarabel_rows: usize,
    /// Side of every PSD block: SOS variables first, then SOS constraints.
    pub psd_sides: Vec<usize>,
}

impl std::fmt::Display for SdpSize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sides: Vec<String> = self.psd_sides.iter().map(|n| n.to_string()).collect();
        write!(
            f,
            "an SDP with {} PSD block{} of side {}, {} variables and {} constraint rows ({:?} form)",
            self.psd_sides.len(),
            if self.psd_sides.len() == 1 { "" } else { "s" },
            sides.join(", "),
            self.clarabel_columns,
            self.clarabel_rows,
            self.form
        )
    }
}

/// One Clarabel run of a solve.
#[derive(Clone, Debug, PartialEq)]
pub struct Attempt {
    /// Embedding handed to Clarabel.
    pub form: SdpForm,
    /// Direct solver used (never [`DirectSolver::Auto`]).
    pub solver: DirectSolver,
    /// What Clarabel concluded; `None` when it failed (panicked or rejected the data).
    pub status: Option<Status>,
    /// Clarabel's own status, or its error.
    pub clarabel_status: String,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Clarabel's set-up (embedding and factorisation set-up).
    pub setup_time: Duration,
    /// Clarabel's iterations.
    pub solve_time: Duration,
}

/// Values and diagnostics of a solve.
#[derive(Clone, Debug)]
pub struct Solution {
    /// What the solve concluded (from the attempt [`Solution::answered_by`]).
    pub status: Status,
    /// Every Clarabel run, in order (retries after numerical trouble included).
    pub attempts: Vec<Attempt>,
    /// Index in [`Solution::attempts`] of the run whose answer this is
    /// (`None` when Clarabel was not run).
    pub answered_by: Option<usize>,
    /// Clarabel's own status, or why it was not run.
    pub clarabel_status: String,
    /// Interior-point iterations, over all attempts.
    pub iterations: u32,
    /// Value of every decision variable, indexed by [`Var::index`].
    pub values: Vec<f64>,
    /// Value of the caller's objective at `values`, when one was set and the
    /// status is solved ([`Status::is_solved`]); never set otherwise.
    pub objective: Option<f64>,
    /// The best margin `t` when the margin objective was used (also when it
    /// is not positive, [`Status::NoStrictSolution`]).
    pub margin: Option<f64>,
    /// Gram matrix of every SOS constraint, in [`SosId`] order.
    pub sos_grams: Vec<Vec<Vec<f64>>>,
    /// Gram matrix of every SOS variable, in [`GramId`] order.
    pub var_grams: Vec<Vec<Vec<f64>>>,
    /// Per SOS constraint: largest coefficient of `p - m^T G m`.
    pub residuals: Vec<f64>,
    /// Per SOS constraint: the dual moment matrix `M_ij = y(m_i m_j)`, where
    /// `y(a)` is the multiplier of the coefficient of `a` (NaN when not solved).
    pub moment_matrices: Vec<Vec<Vec<f64>>>,
    /// Per SOS constraint restricted to a face `Q = V W V^T`, the matrix `W`.
    pub face_grams: Vec<Option<Vec<Vec<f64>>>>,
    /// Building the SDP and Clarabel's set-up, over all attempts.
    pub setup_time: Duration,
    /// Clarabel's iterations, over all attempts.
    pub solve_time: Duration,
    /// Size of the SDP of the answering attempt.
    pub size: SdpSize,
}

impl Solution {
    pub(crate) fn not_run(
        prog: &SosProgram,
        status: Status,
        why: String,
        size: SdpSize,
        setup_time: Duration,
    ) -> Solution {
        Solution {
            status,
            attempts: Vec::new(),
            answered_by: None,
            clarabel_status: why,
            iterations: 0,
            values: vec![f64::NAN; prog.vars.len()],
            objective: None,
            margin: None,
            sos_grams: prog.sos.iter().map(|c| nan_matrix(c.basis.len())).collect(),
            var_grams: prog
                .grams
                .iter()
                .map(|g| nan_matrix(g.basis.len()))
                .collect(),
            residuals: vec![f64::NAN; prog.sos.len()],
            moment_matrices: prog.sos.iter().map(|c| nan_matrix(c.basis.len())).collect(),
            face_grams: vec![None; prog.sos.len()],
            setup_time,
            solve_time: Duration::ZERO,
            size,
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(crate) fn from_w(
        prog: &SosProgram,
        sf: &StandardForm,
        w: &[f64],
        y: &[f64],
        status: Status,
        clarabel_status: String,
        iterations: u32,
        size: SdpSize,
        setup_time: Duration,
        solve_time: Duration,
    ) -> Solution {
        let lay = &sf.layout;
        let values: Vec<f64> = (0..prog.vars.len())
            .map(|k| lay.var_value(prog, Var(k), w))
            .collect();
        let var_grams: Vec<_> = (0..prog.grams.len())
            .map(|b| lay.block_matrix(b, w))
            .collect();
        let sos_grams: Vec<_> = (0..prog.sos.len())
            .map(|k| lay.block_matrix(prog.grams.len() + k, w))
            .collect();
        let residuals = prog
            .sos
            .iter()
            .zip(&sos_grams)
            .map(|(c, g)| gram_residual(&c.p, &c.basis, g, &values))
            .collect();
        let moment_matrices = prog
            .sos
            .iter()
            .zip(&sf.sos_rows)
            .map(|(c, rows)| {
                let n = c.basis.len();
                let mut m = nan_matrix(n);
                for (i, j) in crate::psd::packed_entries(n) {
                    let e: Vec<u32> = c.basis[i]
                        .iter()
                        .zip(&c.basis[j])
                        .map(|(a, b)| a + b)
                        .collect();
                    let x = rows
                        .get(&e)
                        .and_then(|&r| y.get(r))
                        .copied()
                        .unwrap_or(f64::NAN);
                    m[i][j] = x;
                    m[j][i] = x;
                }
                m
            })
            .collect();
        let face_grams = (0..prog.sos.len())
            .map(|k| lay.face_matrix(prog.grams.len() + k, w))
            .collect();
        let objective = prog
            .objective
            .as_ref()
            .filter(|_| status.is_solved())
            .map(|(_, e)| e.eval_f64(&values));
        Solution {
            status,
            attempts: Vec::new(),
            answered_by: None,
            clarabel_status,
            iterations,
            objective,
            margin: lay.t_slot.map(|t| w[t]),
            values,
            sos_grams,
            var_grams,
            residuals,
            moment_matrices,
            face_grams,
            setup_time,
            solve_time,
            size,
        }
    }

    /// The attempt whose answer this is.
    pub fn answer(&self) -> Option<&Attempt> {
        self.answered_by.and_then(|k| self.attempts.get(k))
    }

    /// Value of one decision variable (NaN for a foreign one).
    pub fn value(&self, v: Var) -> f64 {
        self.values.get(v.0).copied().unwrap_or(f64::NAN)
    }

    /// Gram matrix of an SOS constraint.
    pub fn gram(&self, id: SosId) -> Option<&[Vec<f64>]> {
        self.sos_grams.get(id.0).map(|g| g.as_slice())
    }

    /// Gram matrix of an SOS variable.
    pub fn var_gram(&self, id: GramId) -> Option<&[Vec<f64>]> {
        self.var_grams.get(id.0).map(|g| g.as_slice())
    }

    /// Coefficients of an affine polynomial at the solution.
    pub fn poly_value(&self, p: &LinPoly) -> Vec<(Vec<u32>, f64)> {
        p.eval_f64(&self.values).into_iter().collect()
    }
}

fn nan_matrix(n: usize) -> Vec<Vec<f64>> {
    vec![vec![f64::NAN; n]; n]
}

/// Largest coefficient of `p(values) - m^T G m`.
pub(crate) fn gram_residual(
    p: &LinPoly,
    basis: &[Vec<u32>],
    g: &[Vec<f64>],
    values: &[f64],
) -> f64 {
    let mut coeffs = p.eval_f64(values);
    for (i, mi) in basis.iter().enumerate() {
        for (j, mj) in basis.iter().enumerate() {
            let e: Vec<u32> = mi.iter().zip(mj).map(|(a, b)| a + b).collect();
            *coeffs.entry(e).or_insert(0.0) -= g[i][j];
        }
    }
    coeffs.values().fold(0.0, |m, x| m.max(x.abs()))
}
