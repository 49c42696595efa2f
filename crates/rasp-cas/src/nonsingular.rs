//! Exact proofs that an expression never vanishes: a nonzero constant, a
//! visibly positive numerator, or a polynomial `p = z^T Q z` with `Q`
//! positive definite and `1` among the monomials `z`, so `p > 0` everywhere.
//!
//! The Gram matrix is not searched for with a solver (the CAS sits below
//! `rasp-sos`): each coefficient of `p` is spread over the pairs of basis
//! monomials that multiply to it, by a few fixed rules, and positive
//! definiteness is checked by exact Gaussian elimination over Q. A failure
//! proves nothing; the caller then keeps its warning.

use std::collections::HashMap;

use num_traits::{Signed, Zero};
use rasp_poly::{Poly, Q};

use crate::cas::Cas;
use crate::node::Id;

/// Largest tree (in nodes) expanded into a polynomial for a proof.
const PROOF_TREE_LIMIT: u64 = 20_000;
/// Largest number of terms of a polynomial tried.
const MAX_TERMS: usize = 2_000;
/// Largest Gram basis tried.
const MAX_BASIS: usize = 80;

/// How a coefficient is spread over the pairs of basis monomials giving its monomial.
#[derive(Clone, Copy)]
enum Spread {
    /// On the square when there is one, else equally over the other pairs.
    SquareFirst,
    /// Equally over every pair.
    Even,
    /// All on the pair with the lowest-degree factor (`1 * m` when possible).
    LowestFactor,
}

/// Whether `id` is small enough to expand into a polynomial.
fn is_small(cas: &Cas, id: Id) -> bool {
    cas.tree_size(&[id]) <= PROOF_TREE_LIMIT
}

/// A proof, in words, that `e` (an expression in `vars`, not identically
/// zero) vanishes nowhere.
pub(crate) fn prove_nonzero(cas: &mut Cas, e: Id, vars: &[Id]) -> Option<String> {
    if !is_small(cas, e) {
        return None;
    }
    if cas.as_const(e).is_some_and(|q| !q.is_zero()) {
        return Some("it is a nonzero constant".to_string());
    }
    let s = cas.simplify(e)?;
    if let Some(q) = cas.as_const(s.numerator) {
        return (!q.is_zero()).then(|| "its numerator is a nonzero constant".to_string());
    }
    if s.numerator_never_zero {
        return Some(
            "its numerator has a nonzero constant term and only even powers with coefficients of that sign"
                .to_string(),
        );
    }
    // A numerator free of the variables (`sqrt(3)`, `pi`) is a constant, and
    // the caller has found `e` not identically zero; the value confirms it.
    let reachable = cas.reachable(&[s.numerator]);
    if !vars.iter().any(|v| reachable.contains(v)) {
        let value = cas.eval_f64(&[s.numerator], &[])[0];
        return (value.is_finite() && value.abs() > 1e-9)
            .then(|| "its numerator is a nonzero constant".to_string());
    }
    if !is_small(cas, s.numerator) {
        return None;
    }
    let p = cas.to_poly(s.numerator, vars)?;
    let sign = if p.constant_term().is_negative() {
        -Q::from_integer(1.into())
    } else {
        Q::from_integer(1.into())
    };
    positive_by_gram(&p.scale(&sign)).then(|| {
        let which = if sign.is_negative() { "-" } else { "" };
        format!(
            "exactly: its numerator is {which}z^T Q z, Q positive definite by a rational LDL^T, 1 among the monomials z"
        )
    })
}

/// Whether `p > 0` everywhere is proven by a positive definite Gram matrix
/// over a monomial basis containing `1`.
pub(crate) fn positive_by_gram(p: &Poly) -> bool {
    if p.len() > MAX_TERMS || !p.constant_term().is_positive() {
        return false;
    }
    let terms: HashMap<Vec<u32>, Q> = p.terms().map(|(e, c)| (e.to_vec(), c.clone())).collect();
    // Basis: the halves of the even monomials with a positive coefficient
    // (a diagonal entry of a positive definite Q must be positive).
    let mut basis: Vec<Vec<u32>> = terms
        .iter()
        .filter(|(e, c)| c.is_positive() && e.iter().all(|k| k % 2 == 0))
        .map(|(e, _)| e.iter().map(|k| k / 2).collect())
        .collect();
    basis.sort();
    if basis.len() > MAX_BASIS {
        return false;
    }
    let index: HashMap<&[u32], usize> = basis
        .iter()
        .enumerate()
        .map(|(i, z)| (z.as_slice(), i))
        .collect();
    // Pairs (a, b), a <= b, of basis monomials giving each term.
    let mut pairs: Vec<(Q, Vec<(usize, usize)>)> = Vec::with_capacity(terms.len());
    for (m, c) in &terms {
        let mut found = Vec::new();
        for (a, za) in basis.iter().enumerate() {
            let Some(zb) = m
                .iter()
                .zip(za)
                .map(|(&mk, &ak)| mk.checked_sub(ak))
                .collect::<Option<Vec<u32>>>()
            else {
                continue;
            };
            if let Some(&b) = index.get(zb.as_slice())
                && a <= b
            {
                found.push((a, b));
            }
        }
        if found.is_empty() {
            return false;
        }
        pairs.push((c.clone(), found));
    }
    [Spread::SquareFirst, Spread::Even, Spread::LowestFactor]
        .into_iter()
        .any(|rule| positive_definite(gram(basis.len(), &pairs, rule)))
}

/// The Gram matrix of one spreading rule.
fn gram(n: usize, pairs: &[(Q, Vec<(usize, usize)>)], rule: Spread) -> Vec<Vec<Q>> {
    let mut q = vec![vec![Q::zero(); n]; n];
    let mut put = |a: usize, b: usize, c: Q| {
        if a == b {
            q[a][a] += c;
        } else {
            // z^T Q z counts an off-diagonal pair twice.
            let half = c / Q::from_integer(2.into());
            q[a][b] += half.clone();
            q[b][a] += half;
        }
    };
    for (c, found) in pairs {
        let square = found.iter().find(|(a, b)| a == b);
        let chosen: Vec<(usize, usize)> = match rule {
            Spread::SquareFirst => match square {
                Some(&p) => vec![p],
                None => found.clone(),
            },
            Spread::Even => found.clone(),
            Spread::LowestFactor => found.iter().min().map(|&p| vec![p]).unwrap_or_default(),
        };
        let share = c / Q::from_integer((chosen.len().max(1) as i64).into());
        for (a, b) in chosen {
            put(a, b, share.clone());
        }
    }
    q
}

/// Exact test of positive definiteness: every pivot of Gaussian elimination is positive.
fn positive_definite(mut m: Vec<Vec<Q>>) -> bool {
    let n = m.len();
    for k in 0..n {
        let pivot = m[k][k].clone();
        if !pivot.is_positive() {
            return false;
        }
        let (top, bottom) = m.split_at_mut(k + 1);
        let pivot_row = &top[k];
        for row in bottom.iter_mut() {
            if row[k].is_zero() {
                continue;
            }
            let f = &row[k] / &pivot;
            for (x, y) in row[k..].iter_mut().zip(&pivot_row[k..]) {
                *x -= &f * y;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(terms: &[(&[u32], i64)]) -> Poly {
        let n = terms[0].0.len();
        Poly::from_terms(
            n,
            terms
                .iter()
                .map(|(e, c)| (e.to_vec(), Q::from_integer((*c).into()))),
        )
    }

    #[test]
    fn proves_one_plus_squares_positive() {
        // 1 + x1^2 + (x1 - x2)^2 = 1 + 2 x1^2 - 2 x1 x2 + x2^2
        let p = poly(&[(&[0, 0], 1), (&[2, 0], 2), (&[1, 1], -2), (&[0, 2], 1)]);
        assert!(positive_by_gram(&p));
        // 2 - 2 x^2 + x^4 = 1 + (x^2 - 1)^2 needs the pair (1, x^2).
        assert!(positive_by_gram(&poly(&[(&[0], 2), (&[2], -2), (&[4], 1)])));
    }

    #[test]
    fn refuses_what_vanishes_or_goes_negative() {
        // x^2 vanishes at 0; 1 - x^2 is negative far out; x1 x2 + 1 is indefinite.
        assert!(!positive_by_gram(&poly(&[(&[2], 1)])));
        assert!(!positive_by_gram(&poly(&[(&[0], 1), (&[2], -1)])));
        assert!(!positive_by_gram(&poly(&[(&[0, 0], 1), (&[1, 1], 1)])));
        // (x^2 - 1)^2 = 1 - 2 x^2 + x^4 is zero at x = 1.
        assert!(!positive_by_gram(&poly(&[
            (&[0], 1),
            (&[2], -2),
            (&[4], 1)
        ])));
    }
}
