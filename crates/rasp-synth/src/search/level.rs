//! The guide family `g = psi - eps - h` with `h >= 0` (SOS, or nonnegative
//! on the domain): containment holds with `s_c = 1` by construction, and
//! `{g > 0}` is the part of the safe set where `h < psi - eps`. The search
//! starts from a level `h = c` just above the obstructions' values of `psi`
//! (so `{psi > c}` already avoids every critical point) and lowers `h` on
//! the samples of the safe set, alternating with the guidance multipliers.
//! Where `h` has to stay high is the cut (near the racetrack's saddle, on
//! the arm's band around the degenerate point).

use super::Scaled;
use super::steps::{
    self, Degrees, StepSettings, add_strict_sos, guidance_of_unknown_guide, maximize_capped_mean,
    poly_of, q, value_at,
};
use rasp_poly::Poly;
use rasp_sos::{LinExpr, LinPoly, SosError, SosProgram};

/// What the cut step optimises over.
pub(crate) struct CutStep<'a> {
    pub guidance: &'a steps::Guidance,
    /// Share of the guidance margin the new guide must keep.
    pub keep: f64,
    /// Gram margin of `h` (keeps it strictly SOS, hence certifiable).
    pub h_margin: f64,
    /// Sample points of the safe set (scaled coordinates), each with its
    /// weight's divisor (`psi` there, or a floor).
    pub samples: &'a [(Vec<f64>, f64)],
    /// Each sample's reward is `min(g(z) / psi(z), cap)`.
    pub cap: f64,
    /// Bound on the coefficients of `h`.
    pub coeff_bound: f64,
}

/// `psi - eps - h`.
pub(crate) fn guide_of(sets: &Scaled, eps: f64, h: &Poly) -> Poly {
    let m = sets.psi.nvars();
    sets.psi.clone() - Poly::constant(m, q(eps)) - h.clone()
}

/// With `k`, `s0` fixed: the `h` (degree `deg.guide`) that keeps the
/// guidance condition with margin and lowers itself relative to `psi` on
/// the samples. `None` when the solver fails.
pub(crate) fn cut_step(
    sets: &Scaled,
    deg: &Degrees,
    st: &StepSettings,
    cs: &CutStep,
) -> Result<Option<(Poly, f64)>, SosError> {
    let m = sets.psi.nvars();
    let mut prog = SosProgram::new(m);
    let h = prog.new_poly_deg("h", 0, deg.guide);
    for (_, v) in &h.coeffs {
        prog.add_bound(*v, q(cs.coeff_bound))?;
    }
    // h >= 0 wherever the domain holds.
    let mut h_pos = h.poly.clone();
    for (r, d) in sets.domain.iter().enumerate() {
        let s = prog.new_sos_deg(&format!("s_hdomain{}", r + 1), Degrees::mult(deg.guide, d));
        h_pos -= s.poly.mul_poly(d);
    }
    add_strict_sos(&mut prog, "h", h_pos, cs.h_margin)?;

    let g = LinPoly::known(sets.psi.clone() - Poly::constant(m, q(st.eps))) - h.poly.clone();
    let sigma = guidance_of_unknown_guide(
        &mut prog,
        &g,
        (&cs.guidance.k, &cs.guidance.s0),
        sets,
        deg,
        st.lambda,
    );
    add_strict_sos(&mut prog, "sigma", sigma, cs.keep * cs.guidance.margin)?;

    // r <= g(z) / psi(z): every part of the safe set counts alike, however
    // thin (down to the floor).
    let rewards = cs.samples.iter().map(|(z, p)| {
        LinExpr::constant(q((sets.psi.eval_f64(z) - st.eps) / p))
            - value_at(&h.coeffs, z).scale(&q(1.0 / p))
    });
    maximize_capped_mean(&mut prog, rewards, cs.cap)?;
    let sol = steps::solve(&prog, st.form)?;
    if !sol.status.is_solved() {
        return Ok(None);
    }
    Ok(Some((
        poly_of(&sol, &h.poly, m),
        sol.objective.unwrap_or(f64::NAN),
    )))
}
