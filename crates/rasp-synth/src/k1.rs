//! Step one: the SOS program for the single-integrator controller `k1(y)`
//! (method spec, section 3).
//!
//! In scaled coordinates `z` (see [`crate::scaling`]) we look for `k_z`,
//! SOS multipliers `s0`, `s1` (and one `s_r` per domain fact `d_r >= 0`) with
//!
//! ```text
//! sigma = grad psi . k_z - lambda psi - s0 psi - s1 phi - sum_r s_r d_r   SOS.
//! ```
//!
//! The certifiable form runs in two phases: maximise `lambda` with bounded
//! coefficients of `k_z` (the program is homogeneous in `(k_z, lambda, s)`,
//! so the bound is the normalisation), then fix a rational `lambda` below the
//! optimum and maximise the margin `t` (every Gram matrix `>= t I`), which
//! leaves room to round into an exact certificate. The paper's form
//! minimises `delta` with `sigma + delta` SOS and `lambda >= eps`.

use crate::scaling::{Scaling, normalise};
use num_traits::{One, ToPrimitive, Zero};
use rasp_poly::{Poly, Q, q_from_f64_rounded};
use rasp_sos::{
    Certificate, CertifyOptions, LinExpr, LinPoly, Margin, NumericalOnly, PolyVar, Progress,
    SdpForm, SolveOptions, SosError, SosProgram, Status,
};
use std::time::{Duration, Instant};

/// Which SOS program to solve for `k1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum K1Form {
    /// Two phases (best `lambda`, then margin) and exact rounding.
    Margin,
    /// The paper's: minimise `delta` with `lambda >= eps`; never certifies.
    Paper,
}

/// The data of step one, in output coordinates.
#[derive(Clone, Debug)]
pub struct K1Problem {
    /// The guiding function (the safe set's `psi`, or a guide).
    pub psi: Poly,
    /// The target's `phi`.
    pub phi: Poly,
    /// Domain facts `d_r(y) >= 0`.
    pub domain: Vec<Poly>,
    /// The change of variables to the unit box.
    pub scaling: Scaling,
    /// Degree of `k1`.
    pub k1_degree: u32,
    /// Degree of the multipliers (`None`: match the degree of `grad psi . k1`).
    pub multiplier_degree: Option<u32>,
}

/// Settings of step one.
#[derive(Clone, Debug)]
pub struct K1Options {
    /// Which program.
    pub form: K1Form,
    /// A fixed rate; `None` picks a round number below half the best rate.
    pub lambda: Option<Q>,
    /// Bound on the coefficients of `k_z` (the normalisation).
    pub coeff_bound: Q,
    /// `eps` of the paper's form (lower bound on `lambda`).
    pub paper_eps: Q,
    /// SDP form handed to Clarabel.
    pub sdp_form: SdpForm,
    /// Told the SDP's size and the solver's iterations.
    pub progress: Option<Progress>,
}

/// Largest Gram matrix side rasp hands to the solver (documented in
/// docs/method.md): a side-66 block with about 3000 free coefficients already takes
/// minutes on 2 cores, and memory grows with the fourth power of the side.
pub const MAX_GRAM_SIDE: usize = 120;

impl Default for K1Options {
    fn default() -> K1Options {
        K1Options {
            form: K1Form::Margin,
            lambda: None,
            coeff_bound: Q::from_integer(1.into()),
            paper_eps: Q::new(1.into(), 1000.into()),
            sdp_form: SdpForm::default(),
            progress: None,
        }
    }
}

/// Outcome of step one.
#[derive(Clone, Debug)]
pub enum K1Verdict {
    /// Exactly certified: the certificate verifies with rational arithmetic.
    Certified(Box<Certificate>),
    /// A numerical solution that could not be certified, and why.
    NumericalOnly(String),
    /// The program has no solution (or the solver failed), with advice.
    Infeasible {
        /// What the solver said.
        status: String,
        /// What to try.
        suggestion: String,
    },
}

impl K1Verdict {
    /// One sentence on why step one did not certify; `None` when it did.
    pub fn failure(&self) -> Option<String> {
        match self {
            K1Verdict::Certified(_) => None,
            K1Verdict::NumericalOnly(why) => Some(format!("k1 is numerical only: {why}")),
            K1Verdict::Infeasible { status, suggestion } => Some(format!(
                "the SOS program for k1 is infeasible ({status}): {suggestion}"
            )),
        }
    }
}

/// Timing, sizes and numbers of step one.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct K1Stats {
    /// Building the SDPs.
    pub setup: Duration,
    /// Inside Clarabel.
    pub solve: Duration,
    /// Rounding and exact checking.
    pub certify: Duration,
    /// Gram matrix sizes of the final program (name, side).
    pub basis_sizes: Vec<(String, usize)>,
    /// Best `lambda` found in phase one (margin form).
    pub lambda_max: Option<f64>,
    /// Margin `t` of phase two.
    pub margin: Option<f64>,
    /// `delta` of the paper's form.
    pub delta: Option<f64>,
    /// Interior-point iterations, all solves.
    pub iterations: u32,
    /// Degree of `k1`.
    pub k1_degree: u32,
}

/// The result of step one.
#[derive(Clone, Debug)]
pub struct K1Result {
    /// The rate used.
    pub lambda: Q,
    /// `k1(y)`, exact (the rounded values that the certificate proves, when certified).
    pub k1: Vec<Poly>,
    /// Certified, numerical only, or infeasible.
    pub verdict: K1Verdict,
    /// Numbers for the report.
    pub stats: K1Stats,
    /// The scaled `psi` and `phi` that the certificate speaks about, with
    /// the factors they were divided by.
    pub scaled: ScaledSets,
}

/// The sets in scaled coordinates, as the certificate states them.
#[derive(Clone, Debug)]
pub struct ScaledSets {
    /// `psi(c + D z) / psi_factor`.
    pub psi: Poly,
    /// `phi(c + D z) / phi_factor`.
    pub phi: Poly,
    /// Domain facts, likewise normalised.
    pub domain: Vec<Poly>,
    /// Factor `psi` was divided by.
    pub psi_factor: Q,
    /// Factor `phi` was divided by.
    pub phi_factor: Q,
}

struct Built {
    prog: SosProgram,
    kz: Vec<PolyVar>,
}

enum Rate {
    Fixed(Q),
    Variable,
}

/// The largest even number at most `d` (and at least 0): a multiplier degree.
pub(crate) fn even_at_most(d: i64) -> u32 {
    let d = d.max(0) as u32;
    d - d % 2
}

/// The S-procedure multipliers of the k1 program: name, the polynomial it
/// multiplies, and its degree.
pub(crate) fn multipliers(
    sets: &ScaledSets,
    k1_degree: u32,
    multiplier_degree: Option<u32>,
) -> Vec<(String, &Poly, u32)> {
    // The degree of sigma: that of grad psi . k1, or of s0 psi when the model
    // asks for a larger multiplier. Every multiplier gets the largest even
    // degree that keeps s g within it: a larger one would put s g's leading
    // form, of the wrong sign, into sigma and force its Gram to be singular.
    let psi_deg = sets.psi.degree().unwrap_or(0) as i64;
    let natural =
        (psi_deg - 1 + k1_degree as i64).max(multiplier_degree.map_or(0, |d| d as i64 + psi_deg));
    let mult_deg = |g: &Poly| even_at_most(natural - g.degree().unwrap_or(0) as i64);
    let mut out = vec![
        ("s0".to_string(), &sets.psi, mult_deg(&sets.psi)),
        ("s1".to_string(), &sets.phi, mult_deg(&sets.phi)),
    ];
    for (r, d) in sets.domain.iter().enumerate() {
        out.push((format!("s_domain{}", r + 1), d, mult_deg(d)));
    }
    out
}

fn build(
    sets: &ScaledSets,
    p: &K1Problem,
    rate: &Rate,
    opts: &K1Options,
    with_delta: bool,
) -> Result<(Built, Option<rasp_sos::Var>, Option<rasp_sos::Var>), SosError> {
    let m = sets.psi.nvars();
    let mut prog = SosProgram::new(m);
    let grad = sets.psi.gradient();
    let mut sigma = LinPoly::zero(m);
    let mut kz = Vec::with_capacity(m);
    for (i, g) in grad.iter().enumerate() {
        let k = prog.new_poly_deg(&format!("k{}", i + 1), 0, p.k1_degree);
        sigma += k.poly.mul_poly(g);
        kz.push(k);
    }
    let lambda_var = match rate {
        Rate::Fixed(l) => {
            sigma -= LinPoly::known(sets.psi.scale(l));
            None
        }
        Rate::Variable => {
            let v = prog.new_scalar("lambda");
            sigma -= LinPoly::term(v, sets.psi.clone());
            Some(v)
        }
    };
    for (name, g, degree) in multipliers(sets, p.k1_degree, p.multiplier_degree) {
        let s = prog.new_sos_deg(&name, degree);
        sigma -= s.poly.mul_poly(g);
    }
    let delta = if with_delta {
        let d = prog.new_scalar("delta");
        sigma += LinPoly::term(d, Poly::one(m));
        prog.add_ge(d, LinExpr::constant(Q::zero()))?;
        Some(d)
    } else {
        None
    };
    prog.add_sos("sigma", sigma)?;
    if !with_delta {
        for k in &kz {
            for (_, v) in &k.coeffs {
                prog.add_bound(*v, opts.coeff_bound.clone())?;
            }
        }
    }
    Ok((Built { prog, kz }, lambda_var, delta))
}

/// A round number in `(x/20, x/2]`: one significant digit of half the best rate.
pub(crate) fn round_rate_below(x: f64) -> Option<Q> {
    let half = x / 2.0;
    if !(half.is_finite() && half > 0.0) {
        return None;
    }
    let k = half.log10().floor() as i32;
    let unit = 10f64.powi(k);
    let digit = (half / unit).floor().clamp(1.0, 9.0) as i64;
    let ten = Q::from_integer(10.into());
    let unit_q = if k >= 0 {
        num_traits::pow(ten, k as usize)
    } else {
        Q::one() / num_traits::pow(ten, (-k) as usize)
    };
    Some(unit_q * Q::from_integer(digit.into()))
}

/// `psi`, `phi` and the domain facts in scaled coordinates, each normalised.
pub(crate) fn scale_sets(p: &K1Problem) -> ScaledSets {
    let (psi, psi_factor) = normalise(&p.scaling.to_scaled(&p.psi));
    let (phi, phi_factor) = normalise(&p.scaling.to_scaled(&p.phi));
    let domain = p
        .domain
        .iter()
        .map(|d| normalise(&p.scaling.to_scaled(d)).0)
        .collect();
    ScaledSets {
        psi,
        phi,
        domain,
        psi_factor,
        phi_factor,
    }
}

fn solve_options(opts: &K1Options, margin: Option<Margin>) -> SolveOptions {
    SolveOptions {
        form: opts.sdp_form,
        margin,
        progress: opts.progress.clone(),
        max_psd_side: Some(MAX_GRAM_SIDE),
        ..SolveOptions::default()
    }
}

/// Solves; on numerical trouble (not a verdict of infeasibility)
/// `rasp_sos` itself solves again in the other SDP form and with the other
/// direct solver ([`rasp_sos::Solution::attempts`]).
pub(crate) fn solve_robust(
    prog: &SosProgram,
    opts: &SolveOptions,
) -> Result<rasp_sos::Solution, SosError> {
    prog.solve(opts)
}

fn infeasible(status: Status, p: &K1Problem) -> K1Verdict {
    K1Verdict::Infeasible {
        status: status.to_string(),
        suggestion: format!(
            "raise k1_degree (now {}) or multiplier_degree{}, lower lambda, or check that psi can guide (a critical point of psi outside the target makes every degree infeasible)",
            p.k1_degree,
            p.multiplier_degree
                .map(|d| format!(" (now {d})"))
                .unwrap_or_default()
        ),
    }
}

/// Reads the exact `k_z` out of a certificate, or rounds the numerical values.
fn field_values(built: &Built, values: &dyn Fn(rasp_sos::Var) -> Q, m: usize) -> Vec<Poly> {
    built
        .kz
        .iter()
        .map(|k| Poly::from_terms(m, k.coeffs.iter().map(|(e, v)| (e.clone(), values(*v)))))
        .collect()
}

/// Solves step one.
pub fn solve_k1(p: &K1Problem, opts: &K1Options) -> Result<K1Result, SosError> {
    let sets = scale_sets(p);
    let m = sets.psi.nvars();
    let mut stats = K1Stats {
        k1_degree: p.k1_degree,
        ..K1Stats::default()
    };
    let zero_field = vec![Poly::zero(m); m];
    match opts.form {
        K1Form::Paper => {
            let t0 = Instant::now();
            let (built, lambda, delta) = build(&sets, p, &Rate::Variable, opts, true)?;
            let (lambda, delta) = (lambda.expect("variable rate"), delta.expect("delta"));
            let mut prog = built.prog.clone();
            prog.add_ge(lambda, LinExpr::constant(opts.paper_eps.clone()))?;
            prog.minimize(delta)?;
            stats.setup += t0.elapsed();
            stats.basis_sizes = prog.basis_sizes();
            let sol = solve_robust(&prog, &solve_options(opts, None))?;
            stats.setup += sol.setup_time;
            stats.solve += sol.solve_time;
            stats.iterations += sol.iterations;
            if !sol.status.is_solved() {
                return Ok(K1Result {
                    lambda: opts.paper_eps.clone(),
                    k1: zero_field,
                    verdict: infeasible(sol.status, p),
                    stats,
                    scaled: sets,
                });
            }
            stats.delta = Some(sol.value(delta));
            let lam = q_from_f64_rounded(sol.value(lambda), 1_000_000)
                .unwrap_or_else(|| opts.paper_eps.clone());
            let kz = field_values(
                &built,
                &|v| q_from_f64_rounded(sol.value(v), 1_000_000).unwrap_or_else(Q::zero),
                m,
            );
            let reason = format!(
                "the paper's form minimises delta = {:.3e}; a small delta is not a proof (it equals eps * psi at a critical point of psi when one exists)",
                sol.value(delta)
            );
            Ok(K1Result {
                lambda: lam,
                k1: p.scaling.field_from_scaled(&kz),
                verdict: K1Verdict::NumericalOnly(reason),
                stats,
                scaled: sets,
            })
        }
        K1Form::Margin => {
            // Phase one: the best rate under the coefficient bound.
            let t0 = Instant::now();
            let (built, lambda_var, _) = build(&sets, p, &Rate::Variable, opts, false)?;
            let lambda_var = lambda_var.expect("variable rate");
            let mut prog = built.prog;
            prog.add_ge(LinExpr::constant(Q::from_integer(100.into())), lambda_var)?;
            prog.maximize(lambda_var)?;
            stats.setup += t0.elapsed();
            let sol = solve_robust(&prog, &solve_options(opts, None))?;
            stats.setup += sol.setup_time;
            stats.solve += sol.solve_time;
            stats.iterations += sol.iterations;
            let best = sol.value(lambda_var);
            stats.lambda_max = Some(best);
            let Some(auto) = sol
                .status
                .is_solved()
                .then(|| round_rate_below(best))
                .flatten()
            else {
                let status = if sol.status.is_solved() {
                    Status::PrimalInfeasible {
                        reduced_accuracy: false,
                    }
                } else {
                    sol.status
                };
                return Ok(K1Result {
                    lambda: Q::zero(),
                    k1: zero_field,
                    verdict: infeasible(status, p),
                    stats,
                    scaled: sets,
                });
            };
            // The program is homogeneous in (k_z, lambda, s): a larger rate
            // than phase one's needs proportionally larger coefficients.
            let (lambda, bound) = match &opts.lambda {
                Some(l) => {
                    let need = 2.0 * lambda_f64(l) / best;
                    let factor = if need > 1.0 {
                        q_from_f64_rounded(need.ceil(), 1).unwrap_or_else(Q::one)
                    } else {
                        Q::one()
                    };
                    (l.clone(), &opts.coeff_bound * factor)
                }
                None => (auto, opts.coeff_bound.clone()),
            };
            let opts = &K1Options {
                coeff_bound: bound,
                ..opts.clone()
            };
            let t0 = Instant::now();
            let (built, _, _) = build(&sets, p, &Rate::Fixed(lambda.clone()), opts, false)?;
            stats.setup += t0.elapsed();
            stats.basis_sizes = built.prog.basis_sizes();
            let sol = solve_robust(&built.prog, &solve_options(opts, Some(Margin { cap: 1.0 })))?;
            stats.setup += sol.setup_time;
            stats.solve += sol.solve_time;
            stats.iterations += sol.iterations;
            stats.margin = sol.margin;
            if !sol.status.is_solved() || sol.margin.is_none_or(|t| t <= 0.0) {
                let status = if sol.status.is_solved() {
                    Status::PrimalInfeasible {
                        reduced_accuracy: false,
                    }
                } else {
                    sol.status
                };
                let mut verdict = infeasible(status, p);
                if let (K1Verdict::Infeasible { suggestion, .. }, Some(t)) =
                    (&mut verdict, sol.margin)
                {
                    suggestion.push_str(&format!("; the best margin was {t:.3e}, not positive"));
                }
                return Ok(K1Result {
                    lambda,
                    k1: zero_field,
                    verdict,
                    stats,
                    scaled: sets,
                });
            }
            let t1 = Instant::now();
            let outcome = built.prog.certify(&sol, &CertifyOptions::default());
            stats.certify += t1.elapsed();
            let (kz, verdict) = match outcome {
                Ok(cert) => {
                    let names: Vec<(rasp_sos::Var, Q)> = built
                        .kz
                        .iter()
                        .flat_map(|k| k.coeffs.iter().map(|(_, v)| *v))
                        .map(|v| {
                            let name = built.prog.var_name(v).unwrap_or_default();
                            (v, cert.value_of(name).cloned().unwrap_or_else(Q::zero))
                        })
                        .collect();
                    let lookup = |v: rasp_sos::Var| {
                        names
                            .iter()
                            .find(|(w, _)| *w == v)
                            .map(|(_, q)| q.clone())
                            .unwrap_or_else(Q::zero)
                    };
                    (
                        field_values(&built, &lookup, m),
                        K1Verdict::Certified(Box::new(cert)),
                    )
                }
                Err(e) => {
                    let kz = field_values(
                        &built,
                        &|v| q_from_f64_rounded(sol.value(v), 1_000_000).unwrap_or_else(Q::zero),
                        m,
                    );
                    (kz, K1Verdict::NumericalOnly(describe(&e)))
                }
            };
            Ok(K1Result {
                lambda,
                k1: p.scaling.field_from_scaled(&kz),
                verdict,
                stats,
                scaled: sets,
            })
        }
    }
}

fn describe(e: &NumericalOnly) -> String {
    let text = e.to_string();
    if text.len() > 600 {
        format!("{}...", &text[..600])
    } else {
        text
    }
}

/// `lambda` as f64.
pub fn lambda_f64(l: &Q) -> f64 {
    l.to_f64().unwrap_or(f64::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rasp_poly::q_to_string;

    #[test]
    fn rate_rounding_picks_one_digit_below_half() {
        let text = |x| round_rate_below(x).map(|q| q_to_string(&q));
        assert_eq!(text(0.0037).as_deref(), Some("1/1000"));
        assert_eq!(text(0.9).as_deref(), Some("2/5"));
        assert_eq!(text(25.0).as_deref(), Some("10"));
        assert_eq!(text(-1.0), None);
        assert_eq!(text(f64::NAN), None);
        assert!(Q::zero().is_zero());
    }
}
