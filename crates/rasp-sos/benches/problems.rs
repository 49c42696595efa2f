//! The benchmark family, shared by `benches/sos.rs` and `examples/sos_table.rs`:
//! lower bounds of random dense polynomials `sum_k q_k^2 + r`, `q_k` random
//! of degree `d/2` (or on the monomials of a box, [`Case::Box`]), `r` random
//! of degree below `d/2`, seeded.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_poly::{Poly, Q, monomials, q_from_f64_rounded, q_int};
use rasp_sos::{
    CertifyOptions, DirectSolver, LinExpr, LinPoly, Margin, SdpForm, SolveOptions, SosProgram, Var,
};
use std::time::{Duration, Instant};

/// One problem of the family.
#[derive(Copy, Clone, Debug)]
pub enum Case {
    /// `q_k` dense of degree `degree / 2` in `nvars` variables.
    Dense {
        /// Variables.
        nvars: usize,
        /// Degree of the polynomial.
        degree: u32,
    },
    /// `q_k` on the monomials with every exponent at most `max_exp`.
    Box {
        /// Variables.
        nvars: usize,
        /// Largest exponent of a variable in `q_k`.
        max_exp: u32,
    },
}

impl Case {
    /// Variables.
    pub fn nvars(self) -> usize {
        match self {
            Case::Dense { nvars, .. } | Case::Box { nvars, .. } => nvars,
        }
    }

    /// Total degree of the polynomial.
    pub fn degree(self) -> u32 {
        match self {
            Case::Dense { degree, .. } => degree,
            Case::Box { nvars, max_exp } => 2 * max_exp * nvars as u32,
        }
    }

    /// The monomials of the `q_k`.
    pub fn half(self) -> Vec<Vec<u32>> {
        match self {
            Case::Dense { nvars, degree } => monomials(nvars, 0, degree / 2),
            Case::Box { nvars, max_exp } => monomials(nvars, 0, max_exp * nvars as u32)
                .into_iter()
                .filter(|m| m.iter().all(|&e| e <= max_exp))
                .collect(),
        }
    }

    /// The random polynomial of this case.
    pub fn poly(self, seed: u64) -> Poly {
        let lin = match self {
            Case::Dense { degree, .. } => (degree / 2).saturating_sub(1).max(1),
            Case::Box { .. } => 1,
        };
        random_poly_on(self.nvars(), &self.half(), lin, seed)
    }

    /// Short label.
    pub fn label(self) -> String {
        match self {
            Case::Dense { nvars, degree } => format!("n{nvars}_d{degree}"),
            Case::Box { nvars, max_exp } => format!("n{nvars}_box{max_exp}"),
        }
    }
}

/// A random polynomial of the family, bounded below.
pub fn random_poly(nvars: usize, degree: u32, seed: u64) -> Poly {
    Case::Dense { nvars, degree }.poly(seed)
}

/// `sum_k q_k^2 + r`, `q_k` random on `half` (as many as `half` has
/// monomials), `r` random of degree `1..=lin`.
pub fn random_poly_on(nvars: usize, half: &[Vec<u32>], lin: u32, seed: u64) -> Poly {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut p = Poly::zero(nvars);
    for _ in 0..half.len() {
        let q = Poly::from_terms(
            nvars,
            half.iter()
                .map(|m| (m.clone(), q_int(rng.gen_range(-3..=3)))),
        );
        p += &q * &q;
    }
    for m in monomials(nvars, 1, lin) {
        p += Poly::monomial(q_int(rng.gen_range(-5..=5)), &m);
    }
    p
}

/// `maximise gamma` with `p - gamma` SOS.
pub fn bound_program(p: &Poly) -> (SosProgram, Var) {
    let mut prog = SosProgram::new(p.nvars());
    let gamma = prog.new_scalar("gamma");
    let f = LinPoly::known(p.clone()) - gamma * &Poly::one(p.nvars());
    let _ = prog.add_sos("p - gamma", f);
    let _ = prog.maximize(gamma);
    (prog, gamma)
}

/// `p - gamma` SOS with `gamma` fixed, for the margin solve.
pub fn fixed_program(p: &Poly, gamma: Q) -> SosProgram {
    let (mut prog, g) = bound_program(p);
    let _ = prog.add_eq(g, LinExpr::constant(gamma));
    prog
}

/// A bound a little below the numerical optimum, on a 1/10^4 grid.
pub fn slack_bound(opt: f64) -> Q {
    let below = opt - 1e-3 * opt.abs().max(1.0);
    q_from_f64_rounded((below * 1e4).floor() / 1e4, 10_000).unwrap_or_else(|| q_int(0))
}

/// Set-up, solve, iterations and bound of one solve.
pub type Measured = (Duration, Duration, u32, f64);

/// One line of the table.
pub struct Row {
    /// The case.
    pub case: Case,
    /// Newton basis size of the Gram matrix.
    pub basis: usize,
    /// Equality rows (monomials of `p - gamma`).
    pub rows: usize,
    /// Building the program (Newton basis included).
    pub build: Duration,
    /// Per (form, solver) measured: set-up, solve, iterations, bound.
    pub solves: Vec<(SdpForm, DirectSolver, Option<Measured>)>,
    /// Set-up and solve of the margin program at a slightly lower bound (default options).
    pub margin_solve: Duration,
    /// Rounding, projection and exact verification.
    pub certify: Duration,
    /// Outcome of the certification.
    pub certified: String,
}

/// Builds, solves with each (form, solver) in `plan` (no retries) and
/// certifies one case.
pub fn measure(case: Case, seed: u64, plan: &[(SdpForm, DirectSolver)]) -> Row {
    let p = case.poly(seed);
    let t0 = Instant::now();
    let (prog, gamma) = bound_program(&p);
    let build = t0.elapsed();
    let basis = prog.basis_sizes()[0].1;
    let mut rows = 0;
    let mut solves = Vec::new();
    let mut opt = f64::NAN;
    for &(form, solver) in plan {
        let opts = SolveOptions {
            form,
            solver,
            retry: false,
            ..SolveOptions::default()
        };
        match prog.solve(&opts) {
            Ok(sol) if sol.status.is_solved() => {
                opt = sol.value(gamma);
                if form == SdpForm::Image {
                    rows = sol.size.clarabel_columns;
                }
                solves.push((
                    form,
                    solver,
                    Some((sol.setup_time, sol.solve_time, sol.iterations, opt)),
                ));
            }
            _ => solves.push((form, solver, None)),
        }
    }
    let fixed = fixed_program(&p, slack_bound(opt));
    let opts = SolveOptions {
        margin: Some(Margin { cap: 1.0 }),
        ..SolveOptions::default()
    };
    let (mut margin_solve, mut certify, mut certified) =
        (Duration::ZERO, Duration::ZERO, "solve failed".to_string());
    if let Ok(sol) = fixed.solve(&opts) {
        margin_solve = sol.setup_time + sol.solve_time;
        let t = Instant::now();
        let res = fixed.certify(&sol, &CertifyOptions::default());
        certify = t.elapsed();
        certified = match res {
            Ok(c) => format!("yes (N={})", c.denominator),
            Err(_) => "numerical only".to_string(),
        };
    }
    Row {
        case,
        basis,
        rows,
        build,
        solves,
        margin_solve,
        certify,
        certified,
    }
}

/// Cases of the table: degree 4 in 2 to 6 variables, degree 6 in 2 to
/// `max_deg6_vars` variables (5 variables: the 56-monomial basis, 462
/// rows), then the 81-monomial basis of the box `{0,1,2}^4` (625 rows) when
/// `big` is set.
pub fn cases(max_deg6_vars: usize, big: bool) -> Vec<Case> {
    let mut v: Vec<Case> = (2..=6)
        .map(|nvars| Case::Dense { nvars, degree: 4 })
        .collect();
    v.extend((2..=max_deg6_vars).map(|nvars| Case::Dense { nvars, degree: 6 }));
    if big {
        v.push(Case::Box {
            nvars: 4,
            max_exp: 2,
        });
    }
    v
}
