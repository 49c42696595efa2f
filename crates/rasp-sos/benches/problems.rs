//! The benchmark family, shared by `benches/sos.rs` and `examples/sos_table.rs`:
//! lower bounds of random dense polynomials `sum_k q_k^2 + r`, `q_k` random
//! of degree `d/2`, `r` random of degree below `d/2`, seeded.
#![allow(dead_code)]

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_poly::{Poly, Q, monomials, q_from_f64_rounded, q_int};
use rasp_sos::{CertifyOptions, LinExpr, LinPoly, Margin, SdpForm, SolveOptions, SosProgram, Var};
use std::time::{Duration, Instant};

/// A random polynomial of the family, bounded below.
pub fn random_poly(nvars: usize, degree: u32, seed: u64) -> Poly {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let half = monomials(nvars, 0, degree / 2);
    let mut p = Poly::zero(nvars);
    for _ in 0..half.len() {
        let q = Poly::from_terms(
            nvars,
            half.iter()
                .map(|m| (m.clone(), q_int(rng.gen_range(-3..=3)))),
        );
        p += &q * &q;
    }
    for m in monomials(nvars, 1, (degree / 2).saturating_sub(1).max(1)) {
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

/// One line of the table.
pub struct Row {
    /// Polynomial variables.
    pub nvars: usize,
    /// Degree of the polynomial.
    pub degree: u32,
    /// Newton basis size of the Gram matrix.
    pub basis: usize,
    /// Building the program (Newton basis included).
    pub build: Duration,
    /// (set-up, solve, iterations, bound) per form: kernel, image.
    pub forms: Vec<(Duration, Duration, u32, f64)>,
    /// Set-up and solve of the margin program at a slightly lower bound.
    pub margin_solve: Duration,
    /// Rounding, projection and exact verification.
    pub certify: Duration,
    /// Outcome of the certification.
    pub certified: String,
}

/// Builds, solves in both forms and certifies one case.
pub fn measure(nvars: usize, degree: u32, seed: u64) -> Row {
    let p = random_poly(nvars, degree, seed);
    let t0 = Instant::now();
    let (prog, gamma) = bound_program(&p);
    let build = t0.elapsed();
    let basis = prog.basis_sizes()[0].1;
    let mut forms = Vec::new();
    let mut opt = f64::NAN;
    for form in [SdpForm::Kernel, SdpForm::Image] {
        let opts = SolveOptions {
            form,
            ..SolveOptions::default()
        };
        match prog.solve(&opts) {
            Ok(sol) => {
                opt = sol.value(gamma);
                forms.push((sol.setup_time, sol.solve_time, sol.iterations, opt));
            }
            Err(_) => forms.push((Duration::ZERO, Duration::ZERO, 0, f64::NAN)),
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
        nvars,
        degree,
        basis,
        build,
        forms,
        margin_solve,
        certify,
        certified,
    }
}

/// Cases of the table: degree 4 in 2 to 6 variables, degree 6 in 2 to
/// `max_deg6_vars` (6 variables at degree 6 is an 84 by 84 Gram matrix, a
/// dense 3570-row block that Clarabel's sparse LDL takes minutes on).
pub fn cases(max_deg6_vars: usize) -> Vec<(usize, u32)> {
    let mut v: Vec<(usize, u32)> = (2..=6).map(|n| (n, 4)).collect();
    v.extend((2..=max_deg6_vars).map(|n| (n, 6)));
    v
}
