//! Guide functions: certify that `{psi_g >= 0}` lies inside the safe set and
//! meets the target, and measure how much of the safe set it covers.
//!
//! Containment with margin `eps > 0` is the SOS condition
//! `psi - eps - s_c psi_g - sum_r s_r d_r` SOS with `s_c`, `s_r` SOS
//! (`d_r >= 0` the model's domain facts), so `psi >= eps` wherever
//! `psi_g >= 0` within the domain.

use crate::k1::{even_at_most, round_rate_below};
use crate::scaling::{Scaling, normalise};
use num_traits::Zero;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_poly::{Poly, Q, q_from_f64_rounded, q_to_string};
use rasp_sos::{
    Certificate, CertifyOptions, LinExpr, LinPoly, Margin, SolveOptions, SosError, SosProgram,
};
use std::time::{Duration, Instant};

/// The outcome of certifying a guide.
#[derive(Clone, Debug)]
pub struct GuideCheck {
    /// The exact containment certificate, when it verified.
    pub containment: Option<Box<Certificate>>,
    /// `eps` (in the scaled `psi`'s units) used for containment.
    pub eps: Option<Q>,
    /// Why containment is not certified, if it is not.
    pub containment_failure: Option<String>,
    /// An exact point with `psi_g > 0` and `phi < 0`, if found.
    pub target_point: Option<Vec<Q>>,
    /// Time spent in the SDPs and the exact checks.
    pub time: Duration,
}

impl GuideCheck {
    /// Whether containment is certified and the guide meets the target.
    pub fn ok(&self) -> bool {
        self.containment.is_some() && self.target_point.is_some()
    }

    /// A one-line reason when not ok.
    pub fn failure(&self) -> Option<String> {
        if let Some(f) = &self.containment_failure {
            return Some(format!(
                "containment of the guide in the safe set is not certified: {f}"
            ));
        }
        if self.target_point.is_none() {
            return Some(
                "no point with psi_g > 0 and phi < 0 was found: the guide does not meet the target"
                    .into(),
            );
        }
        None
    }
}

/// The multipliers of the containment program: `s_c` for the guide, one
/// `s_domain<r>` per domain fact; name, the polynomial it multiplies, degree.
pub(crate) fn containment_multipliers<'a>(
    psi_s: &Poly,
    guide_s: &'a Poly,
    domain_s: &'a [Poly],
) -> Vec<(String, &'a Poly, u32)> {
    let deg = psi_s
        .degree()
        .unwrap_or(0)
        .max(guide_s.degree().unwrap_or(0)) as i64;
    let mult_deg = |g: &Poly| even_at_most(deg - g.degree().unwrap_or(0) as i64);
    let mut out = vec![("s_c".to_string(), guide_s, mult_deg(guide_s))];
    for (r, d) in domain_s.iter().enumerate() {
        out.push((format!("s_domain{}", r + 1), d, mult_deg(d)));
    }
    out
}

/// Certifies `{psi_g >= 0} ∩ domain ⊂ {psi >= eps}` and that `{psi_g > 0}`
/// meets `{phi < 0}`, in the coordinates of `scaling`.
pub fn check_guide(
    psi: &Poly,
    guide: &Poly,
    phi: &Poly,
    domain: &[Poly],
    scaling: &Scaling,
    region: (&[f64], &[f64]),
) -> Result<GuideCheck, SosError> {
    let t0 = Instant::now();
    let (psi_s, _) = normalise(&scaling.to_scaled(psi));
    let (g_s, _) = normalise(&scaling.to_scaled(guide));
    let dom_s: Vec<Poly> = domain
        .iter()
        .map(|d| normalise(&scaling.to_scaled(d)).0)
        .collect();
    let m = psi.nvars();
    let build = |eps: Option<&Q>| -> Result<(SosProgram, Option<rasp_sos::Var>), SosError> {
        let mut prog = SosProgram::new(m);
        let mut p = LinPoly::known(psi_s.clone());
        let var = match eps {
            Some(e) => {
                p -= LinPoly::known(Poly::constant(m, e.clone()));
                None
            }
            None => {
                let v = prog.new_scalar("eps");
                p -= LinPoly::term(v, Poly::one(m));
                Some(v)
            }
        };
        for (name, g, degree) in containment_multipliers(&psi_s, &g_s, &dom_s) {
            let s = prog.new_sos_deg(&name, degree);
            p -= s.poly.mul_poly(g);
        }
        prog.add_sos("containment", p)?;
        Ok((prog, var))
    };
    let (mut prog, eps_var) = build(None)?;
    let eps_var = eps_var.expect("variable eps");
    prog.add_ge(LinExpr::constant(Q::from_integer(1.into())), eps_var)?;
    prog.maximize(eps_var)?;
    let sol = crate::k1::solve_robust(&prog, &SolveOptions::default())?;
    let target_point = target_point(guide, phi, region);
    let best = sol.value(eps_var);
    let Some(eps) = (sol.status.is_solved() && best > 0.0)
        .then(|| round_rate_below(best))
        .flatten()
    else {
        let why = format!(
            "no margin eps > 0 was found (best {best:.3e}, solver: {}); {}",
            sol.status,
            exit_note(psi, guide, domain, region)
        );
        return Ok(GuideCheck {
            containment: None,
            eps: None,
            containment_failure: Some(why),
            target_point,
            time: t0.elapsed(),
        });
    };
    let (prog, _) = build(Some(&eps))?;
    let sol = crate::k1::solve_robust(
        &prog,
        &SolveOptions {
            margin: Some(Margin { cap: 1.0 }),
            ..SolveOptions::default()
        },
    )?;
    let (containment, failure) = match prog.certify(&sol, &CertifyOptions::default()) {
        Ok(c) => (Some(Box::new(c)), None),
        Err(e) => (
            None,
            Some(format!("{e}; {}", exit_note(psi, guide, domain, region))),
        ),
    };
    Ok(GuideCheck {
        containment,
        eps: Some(eps),
        containment_failure: failure,
        target_point,
        time: t0.elapsed(),
    })
}

/// What is known about the guide's set leaving the safe set: "leaves" only
/// with an exact witness point; otherwise the sets may only touch.
fn exit_note(psi: &Poly, guide: &Poly, domain: &[Poly], region: (&[f64], &[f64])) -> String {
    match exit_witness(psi, guide, domain, region) {
        Some(p) => format!(
            "the guide's set leaves the safe set at y = ({}): psi_g = {} >= 0 and psi = {} < 0 (exact)",
            p.iter().map(q_to_string).collect::<Vec<_>>().join(", "),
            q_to_string(&guide.eval(&p)),
            q_to_string(&psi.eval(&p)),
        ),
        None => "no point of the guide's set outside the safe set was found on a grid of the region: the sets may touch (containment without margin), which the certificate cannot use".into(),
    }
}

/// A rational point of the region inside the domain with `guide >= 0` and
/// `psi < 0`, checked exactly: a grid search for the least `psi` on the
/// guide's set.
fn exit_witness(
    psi: &Poly,
    guide: &Poly,
    domain: &[Poly],
    (lo, hi): (&[f64], &[f64]),
) -> Option<Vec<Q>> {
    let m = guide.nvars();
    let (psi_f, guide_f) = (psi.to_f64_poly(), guide.to_f64_poly());
    let dom_f: Vec<_> = domain.iter().map(Poly::to_f64_poly).collect();
    let per: u64 = match m {
        1 => 2000,
        2 => 200,
        3 => 40,
        _ => 12,
    };
    let mut best: Option<(f64, Vec<f64>)> = None;
    for k in 0..per.pow(m as u32) {
        let mut rest = k;
        let y: Vec<f64> = (0..m)
            .map(|i| {
                let j = rest % per;
                rest /= per;
                lo[i] + (j as f64 + 0.5) / per as f64 * (hi[i] - lo[i])
            })
            .collect();
        if guide_f.eval(&y) >= 0.0 && dom_f.iter().all(|d| d.eval(&y) >= 0.0) {
            let v = psi_f.eval(&y);
            if v < 0.0 && best.as_ref().is_none_or(|b| v < b.0) {
                best = Some((v, y));
            }
        }
    }
    let (_, y) = best?;
    let q: Vec<Q> = y
        .iter()
        .map(|v| q_from_f64_rounded(*v, 1000))
        .collect::<Option<_>>()?;
    let inside = guide.eval(&q) >= Q::zero() && domain.iter().all(|d| d.eval(&q) >= Q::zero());
    (inside && psi.eval(&q) < Q::zero()).then_some(q)
}

/// A rational point of the region with `guide > 0` and `phi < 0`, checked exactly.
fn target_point(guide: &Poly, phi: &Poly, (lo, hi): (&[f64], &[f64])) -> Option<Vec<Q>> {
    let m = guide.nvars();
    let (guide_f, phi_f) = (guide.to_f64_poly(), phi.to_f64_poly());
    let per = match m {
        1 => 2000,
        2 => 200,
        3 => 40,
        _ => 12,
    };
    let mut best: Option<(f64, Vec<f64>)> = None;
    let total = (per as u64).pow(m as u32);
    for k in 0..total {
        let mut rest = k;
        let y: Vec<f64> = (0..m)
            .map(|i| {
                let j = rest % per as u64;
                rest /= per as u64;
                lo[i] + (j as f64 + 0.5) / per as f64 * (hi[i] - lo[i])
            })
            .collect();
        if phi_f.eval(&y) < 0.0 {
            let g = guide_f.eval(&y);
            if best.as_ref().is_none_or(|b| g > b.0) {
                best = Some((g, y));
            }
        }
    }
    let (_, y) = best?;
    let q: Vec<Q> = y
        .iter()
        .map(|v| q_from_f64_rounded(*v, 1000))
        .collect::<Option<_>>()?;
    (guide.eval(&q) > Q::zero() && phi.eval(&q) < Q::zero()).then_some(q)
}

/// Share of the safe set (within the domain and the region) where `guide > 0`,
/// by Monte Carlo with `samples` seeded uniform points; `None` if no sample
/// lands in the safe set.
pub fn coverage(
    psi: &Poly,
    guide: &Poly,
    domain: &[Poly],
    (lo, hi): (&[f64], &[f64]),
    samples: usize,
    seed: u64,
) -> Option<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (psi, guide) = (psi.to_f64_poly(), guide.to_f64_poly());
    let domain: Vec<_> = domain.iter().map(Poly::to_f64_poly).collect();
    let (mut safe, mut covered) = (0usize, 0usize);
    for _ in 0..samples {
        let y: Vec<f64> = lo
            .iter()
            .zip(hi)
            .map(|(l, h)| rng.gen_range(*l..=*h))
            .collect();
        if psi.eval(&y) > 0.0 && domain.iter().all(|d| d.eval(&y) >= 0.0) {
            safe += 1;
            if guide.eval(&y) > 0.0 {
                covered += 1;
            }
        }
    }
    (safe > 0).then(|| covered as f64 / safe as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(terms: &[(i64, [u32; 2])]) -> Poly {
        Poly::from_terms(
            2,
            terms
                .iter()
                .map(|(c, e)| (e.to_vec(), Q::from_integer((*c).into()))),
        )
    }

    #[test]
    fn a_witness_only_where_the_guide_leaves_the_safe_set() {
        // psi = 1 - y1^2 - y2^2 (unit disk).
        let psi = poly(&[(1, [0, 0]), (-1, [2, 0]), (-1, [0, 2])]);
        let region: (&[f64], &[f64]) = (&[-2.0, -2.0], &[2.0, 2.0]);
        // A guide with the disk of radius sqrt 2: leaves it, with a witness.
        let wide = poly(&[(2, [0, 0]), (-1, [2, 0]), (-1, [0, 2])]);
        let p = exit_witness(&psi, &wide, &[], region).expect("a witness");
        assert!(wide.eval(&p) >= Q::zero() && psi.eval(&p) < Q::zero());
        // The disk itself touches the boundary but never leaves it: no witness.
        assert_eq!(exit_witness(&psi, &psi, &[], region), None);
    }

    #[test]
    fn touching_guide_is_not_reported_as_leaving() {
        // psi - psi_g = (3 y1 + 4 y2 + 5)^4 / 10^4: the guide's set lies in
        // the closed disk and touches its boundary at (-3/5, -4/5), so no
        // margin exists, yet nothing leaves the safe set.
        let psi = poly(&[(1, [0, 0]), (-1, [2, 0]), (-1, [0, 2])]);
        let q = poly(&[(3, [1, 0]), (4, [0, 1]), (5, [0, 0])]);
        let guide = &psi - &q.pow(4).scale(&Q::new(1.into(), 10_000.into()));
        let phi =
            &poly(&[(1, [2, 0]), (1, [0, 2])]) - &Poly::constant(2, Q::new(1.into(), 4.into()));
        let region: (&[f64], &[f64]) = (&[-1.0, -1.0], &[1.0, 1.0]);
        let check = check_guide(&psi, &guide, &phi, &[], &Scaling::identity(2), region).unwrap();
        let why = check.failure().expect("no margin, not certified");
        assert!(why.contains("not certified"), "{why}");
        assert!(!why.contains("leaves"), "{why}");
        assert!(why.contains("may touch"), "{why}");
    }
}
