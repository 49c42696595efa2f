//! Nonnegativity on a basic semialgebraic set `{g_i >= 0, h_j = 0}`: the
//! S-procedure (Putinar's form), with products of the `g_i` (Schmüdgen's
//! form, up to a chosen number of factors) and free polynomial multipliers
//! of the equalities.
//!
//! `p - sum_I s_I g_I - sum_j l_j h_j` SOS, with `g_I` the product of the
//! `g_i` for `i` in `I`, every `s_I` SOS and every `l_j` an arbitrary
//! polynomial, proves `p >= 0` on the set: each subtracted term is
//! nonnegative (or zero) there.

use crate::error::SosError;
use crate::expr::LinPoly;
use crate::program::{PolyVar, SosId, SosProgram, SosVar};
use rasp_poly::{Poly, monomials};

/// The set `{x : g_i(x) >= 0 for all i, h_j(x) = 0 for all j}`.
#[derive(Clone, Debug, Default)]
pub struct Domain {
    /// The inequalities `g_i >= 0`.
    pub ineqs: Vec<Poly>,
    /// The equalities `h_j = 0`.
    pub eqs: Vec<Poly>,
}

/// Degrees and products of [`SosProgram::add_nonneg_on_domain`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct DomainOptions {
    /// Largest degree of any term `s_I g_I` or `l_j h_j` (SOS multipliers
    /// get the largest even degree that fits).
    pub degree: u32,
    /// Largest number of inequalities multiplied together (1: Putinar).
    pub products: usize,
}

/// What the S-procedure helpers added.
#[derive(Clone, Debug)]
pub struct SProcedure {
    /// The SOS constraint `p - sum s_I g_I - sum l_j h_j`.
    pub sos: SosId,
    /// The SOS multipliers `s_I`, one per product in [`SProcedure::factors`].
    pub multipliers: Vec<SosVar>,
    /// Per SOS multiplier, the indices `I` of the inequalities it multiplies.
    pub factors: Vec<Vec<usize>>,
    /// The free multipliers `l_j`, one per equality.
    pub eq_multipliers: Vec<PolyVar>,
}

/// Every subset of `0..n` with 1 to `k` elements, smaller sets first.
fn subsets(n: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut layer: Vec<Vec<usize>> = vec![Vec::new()];
    for _ in 0..k.min(n) {
        let next: Vec<Vec<usize>> = layer
            .iter()
            .flat_map(|s| {
                let from = s.last().map_or(0, |&l| l + 1);
                (from..n).map(move |i| {
                    let mut t = s.clone();
                    t.push(i);
                    t
                })
            })
            .collect();
        out.extend(next.iter().cloned());
        layer = next;
    }
    out
}

impl SosProgram {
    /// The S-procedure: `p >= 0` wherever every `g_i >= 0`, by SOS
    /// multipliers `s_i` of degree at most `mult_degree` and
    /// `p - sum s_i g_i` SOS.
    pub fn add_nonneg_on(
        &mut self,
        name: &str,
        p: LinPoly,
        gs: &[Poly],
        mult_degree: u32,
    ) -> Result<SProcedure, SosError> {
        self.check_linpoly(&p)?;
        self.check_polys(gs)?;
        let mut rest = p;
        let mut multipliers = Vec::with_capacity(gs.len());
        for (k, g) in gs.iter().enumerate() {
            let s = self.new_sos_deg(&format!("{name}.s{k}"), mult_degree);
            rest -= s.poly.mul_poly(g);
            multipliers.push(s);
        }
        let sos = self.add_sos(name, rest)?;
        Ok(SProcedure {
            sos,
            multipliers,
            factors: (0..gs.len()).map(|k| vec![k]).collect(),
            eq_multipliers: Vec::new(),
        })
    }

    /// `p >= 0` on `domain`: SOS multipliers of every product of up to
    /// `opts.products` inequalities and free multipliers of the equalities,
    /// each term of degree at most `opts.degree` (a product whose own degree
    /// exceeds it is left out).
    pub fn add_nonneg_on_domain(
        &mut self,
        name: &str,
        p: LinPoly,
        domain: &Domain,
        opts: &DomainOptions,
    ) -> Result<SProcedure, SosError> {
        self.check_linpoly(&p)?;
        self.check_polys(&domain.ineqs)?;
        self.check_polys(&domain.eqs)?;
        let n = self.nvars;
        let mut rest = p;
        let (mut multipliers, mut factors) = (Vec::new(), Vec::new());
        for set in subsets(domain.ineqs.len(), opts.products) {
            let g = set
                .iter()
                .fold(Poly::one(n), |acc, &i| &acc * &domain.ineqs[i]);
            let Some(room) = g.degree().and_then(|d| opts.degree.checked_sub(d)) else {
                continue;
            };
            let tag: Vec<String> = set.iter().map(|i| i.to_string()).collect();
            let s = self.new_sos_deg(&format!("{name}.s{}", tag.join("*")), room / 2 * 2);
            rest -= s.poly.mul_poly(&g);
            multipliers.push(s);
            factors.push(set);
        }
        let mut eq_multipliers = Vec::new();
        for (j, h) in domain.eqs.iter().enumerate() {
            let Some(room) = h.degree().and_then(|d| opts.degree.checked_sub(d)) else {
                continue;
            };
            let l = self.push_poly(&format!("{name}.l{j}"), &monomials(n, 0, room));
            rest -= l.poly.mul_poly(h);
            eq_multipliers.push(l);
        }
        let sos = self.add_sos(name, rest)?;
        Ok(SProcedure {
            sos,
            multipliers,
            factors,
            eq_multipliers,
        })
    }

    fn check_polys(&self, ps: &[Poly]) -> Result<(), SosError> {
        match ps.iter().find(|g| g.nvars() != self.nvars) {
            Some(g) => Err(SosError::WrongNvars {
                expected: self.nvars,
                found: g.nvars(),
            }),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::subsets;

    #[test]
    fn subsets_up_to_two_of_three() {
        let s = subsets(3, 2);
        assert_eq!(
            s,
            vec![
                vec![0],
                vec![1],
                vec![2],
                vec![0, 1],
                vec![0, 2],
                vec![1, 2]
            ]
        );
        assert_eq!(subsets(2, 5).len(), 3);
        assert!(subsets(0, 2).is_empty());
    }
}
