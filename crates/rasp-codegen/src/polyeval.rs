//! Lowering polynomials in the chain coordinates: multivariate Horner, or a
//! monomial table shared by all polynomials of one program.
//!
//! Horner has the fewest operations for one dense polynomial, but one long
//! chain of dependent operations; the table computes every monomial once
//! (one multiplication each, from a monomial already in the table) and sums
//! the terms pairwise, which shares work between `v_1 .. v_m` and leaves
//! the processor independent operations to overlap.

use std::collections::BTreeMap;

use num_traits::Zero;
use rasp_poly::{Poly, Q};

use crate::builder::Builder;
use crate::lower::{Signed1, power, scaled, signed_sum};
use crate::program::Reg;

/// How polynomials in eta are lowered.
///
/// Measured against CasADi on the same law (`scripts/casadi_bench.py`,
/// alternating in one process, both `gcc -O2`, one core): the law is
/// bound by the latency of its longest chain, not by its operation count
/// (CasADi's code does two to three times the floating-point work, packed
/// in pairs, and is still slower). Estrin shortens the chains: dubins-guided
/// went from 0.72 to 0.67 of CasADi's time with Horner, poly4 and
/// arm2-searched stayed the same (0.65), for 2% more operations. So
/// Estrin is the default.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum PolyStrategy {
    /// Multivariate Horner, variables in order, one polynomial at a time.
    Horner,
    /// A monomial table shared by all polynomials of the program.
    Table,
    /// Multivariate Estrin: like Horner, variable by variable, but the
    /// powers of each variable are combined as `lo(x) + x^h hi(x)` with
    /// shared `x^2, x^4, ...`, so the dependency chains grow with the log
    /// of the degree instead of the degree.
    #[default]
    Estrin,
    /// Whichever of Horner and the table gives fewer instructions.
    Fewest,
}

/// Lowers `polys` over the registers `vars` (variable `k` is `vars[k]`).
pub(crate) fn lower_polys(
    b: &mut Builder,
    polys: &[&Poly],
    vars: &[Reg],
    strategy: PolyStrategy,
) -> Vec<Reg> {
    match strategy {
        PolyStrategy::Horner => {
            let order = latest_first(b, vars);
            polys.iter().map(|p| horner(b, p, vars, &order)).collect()
        }
        PolyStrategy::Estrin => {
            let order = latest_first(b, vars);
            polys
                .iter()
                .map(|p| {
                    let terms: Terms = p.terms().collect();
                    estrin_terms(b, &terms, vars, &order)
                })
                .collect()
        }
        PolyStrategy::Table => {
            let mut table = MonomialTable::new(vars);
            polys.iter().map(|p| table.poly(b, p)).collect()
        }
        PolyStrategy::Fewest => {
            let mut hb = b.clone();
            let h = lower_polys(&mut hb, polys, vars, PolyStrategy::Horner);
            let mut tb = b.clone();
            let t = lower_polys(&mut tb, polys, vars, PolyStrategy::Table);
            let h_ops = hb.finish(&h).op_count();
            let t_ops = tb.finish(&t).op_count();
            if h_ops < t_ops {
                *b = hb;
                h
            } else {
                *b = tb;
                t
            }
        }
    }
}

/// Monomials computed so far, by exponent vector.
struct MonomialTable<'v> {
    vars: &'v [Reg],
    known: BTreeMap<Vec<u32>, Reg>,
}

impl<'v> MonomialTable<'v> {
    fn new(vars: &'v [Reg]) -> MonomialTable<'v> {
        MonomialTable {
            vars,
            known: BTreeMap::new(),
        }
    }

    /// The register of `x^exps` (not the constant monomial).
    fn monomial(&mut self, b: &mut Builder, exps: &[u32]) -> Reg {
        if let Some(&r) = self.known.get(exps) {
            return r;
        }
        let degree: u32 = exps.iter().sum();
        let r = if degree == 1 {
            let k = exps.iter().position(|&e| e == 1).unwrap_or(0);
            self.vars[k]
        } else {
            // One multiplication by a variable from a monomial already
            // known, if there is one; else through the lowest variable.
            let divisors: Vec<usize> = (0..exps.len()).filter(|&k| exps[k] > 0).collect();
            let pick = divisors
                .iter()
                .copied()
                .find(|&k| {
                    let mut d = exps.to_vec();
                    d[k] -= 1;
                    self.known.contains_key(&d)
                })
                .unwrap_or(divisors[0]);
            let mut d = exps.to_vec();
            d[pick] -= 1;
            let rest = self.monomial(b, &d);
            b.mul(rest, self.vars[pick])
        };
        self.known.insert(exps.to_vec(), r);
        r
    }

    fn poly(&mut self, b: &mut Builder, p: &Poly) -> Reg {
        let mut items: Vec<Signed1> = Vec::with_capacity(p.len());
        let mut constant: Option<&Q> = None;
        // Terms come in graded order, so lower monomials enter the table
        // before the monomials built from them.
        for (exps, c) in p.terms() {
            if exps.iter().all(|&e| e == 0) {
                constant = Some(c);
                continue;
            }
            let m = self.monomial(b, exps);
            items.push(scaled(b, c, m));
        }
        if let Some(c) = constant {
            let neg = c < &Q::zero();
            let k = b.constant_q(&if neg { -c } else { c.clone() });
            items.push(Signed1 {
                negative: neg,
                reg: k,
            });
        }
        signed_sum(b, &items)
    }
}

/// A polynomial as a list of (exponents, coefficient) terms.
type Terms<'p> = Vec<(&'p [u32], &'p Q)>;

/// The variables ordered for Horner, the one whose value is ready last
/// first (ties in index order): the outermost variable of a Horner form
/// enters only its last chain of multiply-adds, while every inner
/// polynomial can be computed before it is known, so a chain coordinate
/// behind a `sin` or a division no longer delays the whole nest.
fn latest_first(b: &Builder, vars: &[Reg]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..vars.len()).collect();
    order.sort_by_key(|&k| std::cmp::Reverse(b.depth(vars[k])));
    order
}

/// Multivariate Horner: `p = sum_k x_0^k q_k(x_1, ...)`, Horner in `x_0`
/// with the `q_k` done the same way in the remaining variables, the
/// variables taken in `order`.
fn horner(b: &mut Builder, p: &Poly, vars: &[Reg], order: &[usize]) -> Reg {
    let terms: Terms = p.terms().collect();
    horner_terms(b, &terms, vars, order)
}

fn horner_terms(b: &mut Builder, terms: &Terms, vars: &[Reg], order: &[usize]) -> Reg {
    if terms.is_empty() {
        return b.constant(0.0);
    }
    let Some((&var, rest)) = order.split_first() else {
        // Only the constant term is left.
        let c: Q = terms.iter().map(|t| t.1.clone()).sum();
        return b.constant_q(&c);
    };
    let mut groups: BTreeMap<u32, Terms> = BTreeMap::new();
    for &(e, c) in terms {
        groups.entry(e[var]).or_default().push((e, c));
    }
    let x = vars[var];
    // From the highest power down: acc = acc * x^(gap) + q_k.
    let mut acc: Option<(Reg, u32)> = None;
    for (&k, group) in groups.iter().rev() {
        let q = horner_terms(b, group, vars, rest);
        acc = Some(match acc {
            None => (q, k),
            Some((a, prev)) => {
                let xp = power(b, x, u64::from(prev - k));
                let t = b.mul(a, xp);
                (b.add(t, q), k)
            }
        });
    }
    match acc {
        Some((a, 0)) => a,
        Some((a, k)) => {
            let xp = power(b, x, u64::from(k));
            b.mul(a, xp)
        }
        None => b.constant(0.0),
    }
}

/// Multivariate Estrin over the variables from `var` on.
fn estrin_terms(b: &mut Builder, terms: &Terms, vars: &[Reg], order: &[usize]) -> Reg {
    if terms.is_empty() {
        return b.constant(0.0);
    }
    let Some((&var, rest)) = order.split_first() else {
        let c: Q = terms.iter().map(|t| t.1.clone()).sum();
        return b.constant_q(&c);
    };
    let mut groups: BTreeMap<u32, Terms> = BTreeMap::new();
    for &(e, c) in terms {
        groups.entry(e[var]).or_default().push((e, c));
    }
    let items: Vec<(u32, Reg)> = groups
        .iter()
        .map(|(&k, group)| (k, estrin_terms(b, group, vars, rest)))
        .collect();
    estrin_combine(b, &items, vars[var])
}

/// `sum q_k x^k` over `items` (powers ascending, at least one): the lowest
/// power factored out, then `lo(x) + x^h hi(x)` with `h` the largest power
/// of two not above the highest power.
fn estrin_combine(b: &mut Builder, items: &[(u32, Reg)], x: Reg) -> Reg {
    let low = items[0].0;
    if low > 0 {
        let shifted: Vec<(u32, Reg)> = items.iter().map(|&(k, q)| (k - low, q)).collect();
        let r = estrin_combine(b, &shifted, x);
        let xp = power(b, x, u64::from(low));
        return b.mul(r, xp);
    }
    if items.len() == 1 {
        return items[0].1;
    }
    let high = items[items.len() - 1].0;
    let h = 1u32 << (31 - high.leading_zeros());
    let split = items.partition_point(|&(k, _)| k < h);
    let lo = estrin_combine(b, &items[..split], x);
    let hi: Vec<(u32, Reg)> = items[split..].iter().map(|&(k, q)| (k - h, q)).collect();
    let hi = estrin_combine(b, &hi, x);
    let xh = power(b, x, u64::from(h));
    let t = b.mul(xh, hi);
    b.add(lo, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64, d: i64) -> Q {
        Q::new(n.into(), d.into())
    }

    /// Lowers `polys` with `strategy` and compares with `Poly::eval_f64`.
    fn check(polys: &[Poly], strategy: PolyStrategy, ops: usize) {
        let n = polys[0].nvars();
        let mut b = Builder::new(n);
        let vars: Vec<Reg> = (0..n).map(|k| b.input(k)).collect();
        let refs: Vec<&Poly> = polys.iter().collect();
        let regs = lower_polys(&mut b, &refs, &vars, strategy);
        let prog = b.finish(&regs);
        assert_eq!(prog.op_count(), ops, "{strategy:?}: {prog:?}");
        for x in [[0.5, -1.25, 2.0], [1.5, 0.75, -0.3]] {
            let x = &x[..n];
            let mut out = vec![0.0; polys.len()];
            prog.eval(x, &mut out, &mut Vec::new()).expect("arity");
            for (p, got) in polys.iter().zip(&out) {
                let want = p.eval_f64(x);
                assert!(
                    (got - want).abs() <= 1e-13 * want.abs().max(1.0),
                    "{got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn both_strategies_agree_with_eval() {
        // p = 3 x^2 y - x y + 1/2 y^3 - 7,  r = x^2 y + y
        let p = Poly::from_terms(
            2,
            [
                (vec![2, 1], q(3, 1)),
                (vec![1, 1], q(-1, 1)),
                (vec![0, 3], q(1, 2)),
                (vec![0, 0], q(-7, 1)),
            ],
        );
        let r = Poly::from_terms(2, [(vec![2, 1], q(1, 1)), (vec![0, 1], q(1, 1))]);
        // Horner: p = ((3y) x - y) x + (y^3/2 - 7) with y^3 = y^2 y: 9
        // operations; r = y x^2 + y: 3 more (x^2 is not in p's Horner form).
        check(&[p.clone(), r.clone()], PolyStrategy::Horner, 12);
        // Table: xy, y^2, y^3, x^2 y = (xy) x: 4; p: two scalings (-xy
        // needs none) and 3 sums; r: one sum, its monomials are known.
        check(&[p.clone(), r.clone()], PolyStrategy::Table, 10);
        check(&[p.clone(), r.clone()], PolyStrategy::Fewest, 10);
        check(&[p, r], PolyStrategy::Estrin, 12);
    }

    #[test]
    fn estrin_splits_at_powers_of_two() {
        // 1 + 2x + 3x^2 + 4x^3 + 5x^4 + 6x^5 + 7x^6: Horner's chain is 12
        // operations long; Estrin's (x^2, x^4 shared) is 5, for 14 operations
        // instead of 12.
        let p = Poly::from_terms(1, (0..7u32).map(|k| (vec![k], q(i64::from(k) + 1, 1))));
        let mut b = Builder::new(1);
        let x = b.input(0);
        let r = lower_polys(&mut b, &[&p], &[x], PolyStrategy::Estrin);
        let prog = b.finish(&r);
        assert_eq!(prog.critical_path(), 5);
        check(std::slice::from_ref(&p), PolyStrategy::Estrin, 14);
        let mut b = Builder::new(1);
        let x = b.input(0);
        let r = lower_polys(&mut b, &[&p], &[x], PolyStrategy::Horner);
        assert_eq!(b.finish(&r).critical_path(), 12);
    }

    #[test]
    fn constants_and_zero() {
        check(&[Poly::zero(2)], PolyStrategy::Horner, 0);
        check(&[Poly::zero(2)], PolyStrategy::Table, 0);
        check(&[Poly::constant(2, q(-5, 3))], PolyStrategy::Table, 0);
        check(&[Poly::constant(2, q(-5, 3))], PolyStrategy::Horner, 0);
        check(&[Poly::zero(2)], PolyStrategy::Estrin, 0);
        check(&[Poly::constant(2, q(-5, 3))], PolyStrategy::Estrin, 0);
    }
}
