//! The two convex halves of the bilinear guide problem, in scaled coordinates.
//!
//! With the guide `g` fixed, the multipliers step finds `k`, `s0` (guidance)
//! and `s_c` (containment) with the largest margins; with those fixed, the
//! guide step finds a new `g` that stays strictly feasible and covers more
//! sample points of the safe set.

use super::Scaled;
use num_traits::{One, Zero};
use rasp_poly::{Poly, Q, q_from_f64_rounded};
use rasp_sos::{
    LinExpr, LinPoly, PolyVar, SdpForm, SolveOptions, SosError, SosProgram, SosVar, Var,
};

/// Degrees shared by both steps, fixed by the guide's declared degree so
/// that the multipliers found with one guide fit the next.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Degrees {
    pub guide: u32,
    pub k1: u32,
    /// Degree of `sigma`.
    pub sigma: u32,
    /// Degree of the containment polynomial.
    pub containment: u32,
}

impl Degrees {
    pub fn new(guide: u32, k1: u32, multiplier: Option<u32>, psi_degree: u32) -> Degrees {
        let sigma = (guide + k1)
            .saturating_sub(1)
            .max(multiplier.map_or(0, |d| d + guide));
        Degrees {
            guide,
            k1,
            sigma,
            containment: psi_degree.max(guide),
        }
    }

    pub(crate) fn mult(total: u32, g: &Poly) -> u32 {
        even_at_most(total as i64 - g.degree().unwrap_or(0) as i64)
    }

    fn mult_of_guide(total: u32, guide: u32) -> u32 {
        even_at_most(total as i64 - guide as i64)
    }
}

fn even_at_most(d: i64) -> u32 {
    let d = d.max(0) as u32;
    d - d % 2
}

/// Settings of one SDP.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepSettings {
    pub lambda: f64,
    pub eps: f64,
    pub k_bound: f64,
    pub margin_cap: f64,
    pub form: SdpForm,
}

pub(crate) fn q(x: f64) -> Q {
    q_from_f64_rounded(x, 1_000_000_000_000).unwrap_or_else(Q::zero)
}

pub(crate) fn poly_of(sol: &rasp_sos::Solution, p: &LinPoly, m: usize) -> Poly {
    Poly::from_terms(m, sol.poly_value(p).into_iter().map(|(e, v)| (e, q(v))))
}

/// Solves in `form`, retrying in the other form on numerical trouble.
pub(crate) fn solve(prog: &SosProgram, form: SdpForm) -> Result<rasp_sos::Solution, SosError> {
    crate::k1::solve_robust(
        prog,
        &SolveOptions {
            form,
            ..SolveOptions::default()
        },
    )
}

/// `p(z)` as a linear expression in the unknown coefficients of `p`.
pub(crate) fn value_at(coeffs: &[(Vec<u32>, Var)], z: &[f64]) -> LinExpr {
    let mut e = LinExpr::constant(Q::zero());
    for (mono, v) in coeffs {
        let x: f64 = mono
            .iter()
            .zip(z)
            .map(|(&p, &zi)| zi.powi(p as i32))
            .product();
        e += LinExpr::term(q(x), *v);
    }
    e
}

/// Sets the objective to the mean of `min(value, cap)` over `values`, one
/// epigraph scalar each, so that no single sample can dominate the push.
pub(crate) fn maximize_capped_mean(
    prog: &mut SosProgram,
    values: impl ExactSizeIterator<Item = LinExpr>,
    cap: f64,
) -> Result<(), SosError> {
    let weight = q(1.0 / values.len().max(1) as f64);
    let mut objective = LinExpr::constant(Q::zero());
    for (i, value) in values.enumerate() {
        let t = prog.new_scalar(&format!("reward{i}"));
        prog.add_ge(value, t)?;
        prog.add_ge(LinExpr::constant(q(cap)), t)?;
        objective += LinExpr::term(weight.clone(), t);
    }
    prog.maximize(objective)
}

/// The guidance polynomial `grad g . k - (s0 + lambda) g + rest` of a guide
/// `g` with unknown coefficients, the multipliers `k`, `s0` being fixed.
pub(crate) fn guidance_of_unknown_guide(
    prog: &mut SosProgram,
    g: &LinPoly,
    (k, s0): (&[Poly], &Poly),
    sets: &Scaled,
    deg: &Degrees,
    lambda: f64,
) -> LinPoly {
    let m = sets.psi.nvars();
    let mut sigma = LinPoly::zero(m);
    for (i, ki) in k.iter().enumerate() {
        sigma += g.deriv(i).mul_poly(ki);
    }
    let rate = s0 + &Poly::constant(m, q(lambda));
    sigma -= g.mul_poly(&rate);
    sigma + guidance_rest(prog, sets, deg)
}

/// Multipliers found with the guide fixed.
#[derive(Clone, Debug)]
pub(crate) struct Multipliers {
    pub k: Vec<Poly>,
    pub s0: Poly,
    pub s_c: Poly,
    /// Margin of the guidance program (every Gram `>= t I`).
    pub guidance_margin: f64,
    /// Margin of the containment program.
    pub containment_margin: f64,
}

/// `p - t * sum_b b^2` over the Newton basis of `p`: SOS over that basis
/// exactly when `p`'s Gram matrix can be chosen `>= t I`.
pub(crate) fn add_strict_sos(
    prog: &mut SosProgram,
    name: &str,
    p: LinPoly,
    t: f64,
) -> Result<(), SosError> {
    let m = prog.nvars();
    let basis = rasp_sos::newton::newton_basis(m, &p.support());
    let p = p - &identity_form(m, &basis).scale(&q(t));
    prog.add_sos_with_basis(name, p, &basis)?;
    Ok(())
}

/// Requires `p` SOS with its Gram matrix `>= t I` for a new scalar `t <= cap`,
/// and maximises `t`: only this constraint's margin, not the multipliers',
/// whose own margins would inflate them for nothing.
fn add_margin_sos(
    prog: &mut SosProgram,
    name: &str,
    p: LinPoly,
    cap: f64,
) -> Result<Var, SosError> {
    let m = prog.nvars();
    let basis = rasp_sos::newton::newton_basis(m, &p.support());
    let t = prog.new_scalar(&format!("{name}.margin"));
    let p = p - LinPoly::term(t, identity_form(m, &basis));
    prog.add_sos_with_basis(name, p, &basis)?;
    prog.add_ge(LinExpr::constant(q(cap)), t)?;
    prog.maximize(t)?;
    Ok(t)
}

fn identity_form(m: usize, basis: &[Vec<u32>]) -> Poly {
    let mut shift = Poly::zero(m);
    for b in basis {
        let sq: Vec<u32> = b.iter().map(|e| 2 * e).collect();
        shift += Poly::monomial(Q::one(), &sq);
    }
    shift
}

/// The guidance polynomial `grad g . k - lambda g - s0 g - s1 phi - sum s_r d_r`
/// with its free multipliers `s1`, `s_r` added to `prog`.
pub(crate) fn guidance_rest(prog: &mut SosProgram, sets: &Scaled, deg: &Degrees) -> LinPoly {
    let mut rest = LinPoly::zero(prog.nvars());
    let s1 = prog.new_sos_deg("s1", Degrees::mult(deg.sigma, &sets.phi));
    rest -= s1.poly.mul_poly(&sets.phi);
    for (r, d) in sets.domain.iter().enumerate() {
        let s = prog.new_sos_deg(&format!("s_domain{}", r + 1), Degrees::mult(deg.sigma, d));
        rest -= s.poly.mul_poly(d);
    }
    rest
}

/// `psi - eps - sum s_r d_r`, the part of the containment polynomial without `s_c g`.
fn containment_rest(prog: &mut SosProgram, sets: &Scaled, deg: &Degrees, eps: f64) -> LinPoly {
    let m = prog.nvars();
    let mut rest = LinPoly::known(sets.psi.clone() - Poly::constant(m, q(eps)));
    for (r, d) in sets.domain.iter().enumerate() {
        let s = prog.new_sos_deg(
            &format!("s_cdomain{}", r + 1),
            Degrees::mult(deg.containment, d),
        );
        rest -= s.poly.mul_poly(d);
    }
    rest
}

/// The guidance multipliers found with the guide fixed: `k`, `s0`, and the margin.
pub(crate) struct Guidance {
    pub k: Vec<Poly>,
    pub s0: Poly,
    pub margin: f64,
}

/// With `g` fixed: the `k`, `s0` with the largest guidance margin (capped).
/// `None` when the program has no strictly feasible point.
pub(crate) fn guidance(
    g: &Poly,
    sets: &Scaled,
    deg: &Degrees,
    st: &StepSettings,
) -> Result<Option<Guidance>, SosError> {
    let m = g.nvars();
    let mut prog = SosProgram::new(m);
    let grad = g.gradient();
    let mut sigma = LinPoly::known(g.scale(&q(-st.lambda)));
    let mut ks: Vec<PolyVar> = Vec::with_capacity(m);
    for (i, gi) in grad.iter().enumerate() {
        let k = prog.new_poly_deg(&format!("k{}", i + 1), 0, deg.k1);
        sigma += k.poly.mul_poly(gi);
        for (_, v) in &k.coeffs {
            prog.add_bound(*v, q(st.k_bound))?;
        }
        ks.push(k);
    }
    let s0 = prog.new_sos_deg("s0", Degrees::mult_of_guide(deg.sigma, deg.guide));
    sigma -= s0.poly.mul_poly(g);
    sigma += guidance_rest(&mut prog, sets, deg);
    let t = add_margin_sos(&mut prog, "sigma", sigma, st.margin_cap)?;
    let sol = solve(&prog, st.form)?;
    let tg = sol.value(t);
    if !(sol.status.is_solved() && tg > 0.0) {
        return Ok(None);
    }
    Ok(Some(Guidance {
        k: ks.iter().map(|k| poly_of(&sol, &k.poly, m)).collect(),
        s0: poly_of(&sol, &s0.poly, m),
        margin: tg,
    }))
}

/// With `g` fixed: the best-margin `k`, `s0` and, separately, `s_c`. `None`
/// when either program has no strictly feasible point.
pub(crate) fn multipliers(
    g: &Poly,
    sets: &Scaled,
    deg: &Degrees,
    st: &StepSettings,
) -> Result<Option<Multipliers>, SosError> {
    let m = g.nvars();
    let Some(Guidance { k, s0, margin: tg }) = guidance(g, sets, deg, st)? else {
        return Ok(None);
    };

    let mut prog = SosProgram::new(m);
    let s_c: SosVar = prog.new_sos_deg("s_c", Degrees::mult_of_guide(deg.containment, deg.guide));
    let cont = containment_rest(&mut prog, sets, deg, st.eps) - s_c.poly.mul_poly(g);
    let t = add_margin_sos(&mut prog, "containment", cont, st.margin_cap)?;
    let sol = solve(&prog, st.form)?;
    let tc = sol.value(t);
    if !(sol.status.is_solved() && tc > 0.0) {
        return Ok(None);
    }
    Ok(Some(Multipliers {
        k,
        s0,
        s_c: poly_of(&sol, &s_c.poly, m),
        guidance_margin: tg,
        containment_margin: tc,
    }))
}

/// What the guide step optimises over.
pub(crate) struct GuideStep<'a> {
    pub mult: &'a Multipliers,
    /// Share of each multipliers-step margin the new guide must keep.
    pub keep: f64,
    /// Sample points of the safe set (scaled coordinates).
    pub samples: &'a [Vec<f64>],
    /// Each sample's reward is `min(g(z), cap)`.
    pub cap: f64,
    /// The centre of the starting ball, and the value `g` keeps there.
    pub anchor: (&'a [f64], f64),
    /// Bound on the guide's coefficients.
    pub coeff_bound: f64,
}

/// With `k`, `s0`, `s_c` fixed: a guide that keeps both conditions with
/// margin and maximises the capped mean of `g` over the samples. `None` when
/// the solver fails.
pub(crate) fn guide_step(
    sets: &Scaled,
    deg: &Degrees,
    st: &StepSettings,
    gs: &GuideStep,
) -> Result<Option<(Poly, f64)>, SosError> {
    let m = sets.psi.nvars();
    let mut prog = SosProgram::new(m);
    let g = prog.new_poly_deg("g", 0, deg.guide);
    for (_, v) in &g.coeffs {
        prog.add_bound(*v, q(gs.coeff_bound))?;
    }
    let sigma = guidance_of_unknown_guide(
        &mut prog,
        &g.poly,
        (&gs.mult.k, &gs.mult.s0),
        sets,
        deg,
        st.lambda,
    );
    add_strict_sos(&mut prog, "sigma", sigma, gs.keep * gs.mult.guidance_margin)?;
    let cont = containment_rest(&mut prog, sets, deg, st.eps) - g.poly.mul_poly(&gs.mult.s_c);
    add_strict_sos(
        &mut prog,
        "containment",
        cont,
        gs.keep * gs.mult.containment_margin,
    )?;

    prog.add_eq(
        value_at(&g.coeffs, gs.anchor.0),
        LinExpr::constant(q(gs.anchor.1)),
    )?;
    let rewards = gs.samples.iter().map(|z| value_at(&g.coeffs, z));
    maximize_capped_mean(&mut prog, rewards, gs.cap)?;
    let sol = solve(&prog, st.form)?;
    if !sol.status.is_solved() {
        return Ok(None);
    }
    Ok(Some((
        poly_of(&sol, &g.poly, m),
        sol.objective.unwrap_or(f64::NAN),
    )))
}
