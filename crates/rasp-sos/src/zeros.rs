//! Exact kernel vectors of Gram matrices from exact zeros.
//!
//! With `d` the largest basis degree, `p = m^T Q m` homogenises to
//! `p_h = m_h^T Q m_h` in `(x, w)`, `m_h(x, w) = w^(d - |a|) x^a`. At a
//! real zero `z` of `p_h` (an affine zero `(x*, 1)` or a zero at infinity
//! `(r, 0)`), `m_h(z)^T Q m_h(z) = 0`, so every PSD `Q` has `Q m_h(z) = 0`;
//! then `D_t^2 p_h (z) = 2 (D_t m_h(z))^T Q D_t m_h(z)`, so every `t` in the
//! kernel of the Hessian of `p_h` at `z` adds `D_t m_h(z)`. Both facts hold
//! for every Gram matrix of `p`, so the face they give is exact.

use num_traits::{One, ToPrimitive, Zero};
use rasp_poly::{Poly, Q};

/// `p` homogenised to degree `2 d` with `w` as the last variable.
fn homogenise(p: &Poly, d: u32) -> Option<Poly> {
    let n = p.nvars();
    let mut terms = Vec::with_capacity(p.len());
    for (e, c) in p.terms() {
        let k: u32 = e.iter().sum();
        let mut h = e.to_vec();
        h.push((2 * d).checked_sub(k)?);
        terms.push((h, c.clone()));
    }
    Some(Poly::from_terms(n + 1, terms))
}

fn powq(x: &Q, e: u32) -> Q {
    num_traits::pow(x.clone(), e as usize)
}

/// `m_h(z)` and, for direction `t`, `D_t m_h(z)`.
fn mono_vectors(basis: &[Vec<u32>], d: u32, z: &[Q], t: Option<&[Q]>) -> Vec<Q> {
    basis
        .iter()
        .map(|a| {
            let mut e = a.clone();
            e.push(d - a.iter().sum::<u32>());
            match t {
                None => e.iter().zip(z).fold(Q::one(), |s, (&k, x)| s * powq(x, k)),
                Some(t) => (0..e.len())
                    .filter(|&j| e[j] > 0 && !t[j].is_zero())
                    .map(|j| {
                        let rest = e
                            .iter()
                            .zip(z)
                            .enumerate()
                            .fold(Q::one(), |s, (i, (&k, x))| {
                                s * powq(x, if i == j { k - 1 } else { k })
                            });
                        &t[j] * Q::from_integer(e[j].into()) * rest
                    })
                    .fold(Q::zero(), |s, x| s + x),
            }
        })
        .collect()
}

/// Exact kernel vectors (rows) of every Gram matrix of `p` over `basis`
/// from the given projective points `(x, w)`; points that are not exact
/// zeros of `p_h` are skipped.
pub(crate) fn zero_kernel(p: &Poly, basis: &[Vec<u32>], points: &[Vec<Q>]) -> Vec<Vec<Q>> {
    let d = basis
        .iter()
        .map(|a| a.iter().sum::<u32>())
        .max()
        .unwrap_or(0);
    let Some(ph) = homogenise(p, d) else {
        return Vec::new();
    };
    let n1 = ph.nvars();
    let grad = ph.gradient();
    let hess: Vec<Vec<Poly>> = grad
        .iter()
        .map(|g| (0..n1).map(|j| g.deriv(j)).collect())
        .collect();
    let mut rows = Vec::new();
    for z in points {
        if z.len() != n1 || !ph.eval(z).is_zero() {
            continue;
        }
        rows.push(mono_vectors(basis, d, z, None));
        let h: Vec<Vec<Q>> = hess
            .iter()
            .map(|r| r.iter().map(|q| q.eval(z)).collect())
            .collect();
        for t in crate::face::null_space_cols(h, n1) {
            rows.push(mono_vectors(basis, d, z, Some(&t)));
        }
    }
    rows
}

/// Real zeros at infinity `(r, 0)` of a polynomial in two variables:
/// rational roots of its top-degree form, found exactly from the
/// square-free part (simple roots, located by sign changes, then
/// confirmed by exact evaluation).
pub(crate) fn zeros_at_infinity(p: &Poly) -> Vec<Vec<Q>> {
    if p.nvars() != 2 {
        return Vec::new();
    }
    let Some(top) = p.degree() else {
        return Vec::new();
    };
    // f(t) = p_top(t, 1), coefficients by power of t.
    let mut f = vec![Q::zero(); top as usize + 1];
    for (e, c) in p.terms() {
        if e[0] + e[1] == top {
            f[e[0] as usize] += c;
        }
    }
    let mut out = Vec::new();
    // The point (1, 0, 0): the coefficient of x^top.
    if f[top as usize].is_zero() {
        out.push(vec![Q::one(), Q::zero(), Q::zero()]);
    }
    let sf = square_free(&f);
    for r in simple_real_roots(&sf) {
        if eval_uni(&f, &r).is_zero() {
            out.push(vec![r, Q::one(), Q::zero()]);
        }
    }
    out
}

fn trim(mut a: Vec<Q>) -> Vec<Q> {
    while a.last().is_some_and(|c| c.is_zero()) {
        a.pop();
    }
    a
}

fn eval_uni(f: &[Q], t: &Q) -> Q {
    f.iter().rev().fold(Q::zero(), |s, c| s * t + c)
}

fn rem_uni(a: &[Q], b: &[Q]) -> Vec<Q> {
    let mut r = trim(a.to_vec());
    let b = trim(b.to_vec());
    let Some(lead) = b.last().cloned() else {
        return r;
    };
    while r.len() >= b.len() && !r.is_empty() {
        let f = r[r.len() - 1].clone() / &lead;
        let shift = r.len() - b.len();
        for (i, c) in b.iter().enumerate() {
            r[shift + i] -= &f * c;
        }
        r = trim(r);
    }
    r
}

fn div_uni(a: &[Q], b: &[Q]) -> Vec<Q> {
    let mut r = trim(a.to_vec());
    let b = trim(b.to_vec());
    let Some(lead) = b.last().cloned() else {
        return r;
    };
    let mut q = vec![Q::zero(); r.len().saturating_sub(b.len()) + 1];
    while r.len() >= b.len() && !r.is_empty() {
        let f = r[r.len() - 1].clone() / &lead;
        let shift = r.len() - b.len();
        for (i, c) in b.iter().enumerate() {
            r[shift + i] -= &f * c;
        }
        q[shift] = f;
        r = trim(r);
    }
    trim(q)
}

/// `f / gcd(f, f')`: the same roots, each simple.
fn square_free(f: &[Q]) -> Vec<Q> {
    let f = trim(f.to_vec());
    if f.len() <= 2 {
        return f;
    }
    let df: Vec<Q> = (1..f.len())
        .map(|i| &f[i] * Q::from_integer((i as i64).into()))
        .collect();
    let (mut a, mut b) = (f.clone(), trim(df));
    while !b.is_empty() {
        let r = rem_uni(&a, &b);
        a = b;
        b = r;
    }
    div_uni(&f, &a)
}

/// Rational candidates for the real roots of a square-free polynomial:
/// sign changes on a fine grid of `[-R, R]` (Cauchy's bound), bisection,
/// then the nearest small-denominator rational.
fn simple_real_roots(f: &[Q]) -> Vec<Q> {
    let Some(lead) = f.last().and_then(|c| c.to_f64()) else {
        return Vec::new();
    };
    if f.len() < 2 || lead == 0.0 {
        return Vec::new();
    }
    let fl: Vec<f64> = f.iter().map(|c| c.to_f64().unwrap_or(0.0)).collect();
    let bound = 1.0
        + fl[..fl.len() - 1]
            .iter()
            .map(|c| (c / lead).abs())
            .fold(0.0, f64::max);
    let ev = |t: f64| fl.iter().rev().fold(0.0, |s, c| s * t + c);
    let steps = 200_000;
    let mut out = Vec::new();
    let mut prev = (-bound, ev(-bound));
    for k in 1..=steps {
        let t = -bound + 2.0 * bound * k as f64 / steps as f64;
        let v = ev(t);
        let hit = v == 0.0 || (v < 0.0) != (prev.1 < 0.0);
        if hit {
            let (mut lo, mut hi) = (prev.0, t);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if (ev(mid) < 0.0) == (ev(lo) < 0.0) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            if let Some(r) = crate::face::rationalize(0.5 * (lo + hi), 100_000, 1e-9)
                && !out.contains(&r)
            {
                out.push(r);
            }
        }
        prev = (t, v);
    }
    out
}

/// Affine points `(x, 1)` read from a numerical moment matrix's column of
/// `1`, rationalised; used only as candidates (zeros are checked exactly).
pub(crate) fn affine_candidate(x: &[f64]) -> Option<Vec<Q>> {
    let mut z: Vec<Q> = x
        .iter()
        .map(|&v| crate::face::rationalize(v, 1000, 1e-5))
        .collect::<Option<_>>()?;
    z.push(Q::one());
    Some(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn goldstein_price_top_form_zeros() {
        // 9 (x + y)^4 (2x - 3y)^4 has zeros at (-1, 1) and (3/2, 1).
        let x = Poly::var(2, 0);
        let y = Poly::var(2, 1);
        let a = &x + &y;
        let b = &x.scale(&Q::from_integer(2.into())) - &y.scale(&Q::from_integer(3.into()));
        let p = (&a.pow(4) * &b.pow(4)).scale(&Q::from_integer(9.into()));
        let z = zeros_at_infinity(&p);
        assert_eq!(z.len(), 2, "{z:?}");
        assert!(z.contains(&vec![Q::from_integer((-1).into()), Q::one(), Q::zero()]));
        assert!(z.contains(&vec![Q::new(3.into(), 2.into()), Q::one(), Q::zero()]));
    }

    #[test]
    fn kernel_of_a_square_at_its_zero() {
        // (x - 1)^2 over the basis (1, x): kernel (1, 1) = m(1); Hessian of
        // (x - w)^2 at (1, 1) has kernel (1, 1), whose D_t m_h = (1, 1) again.
        let x = Poly::var(1, 0);
        let p = (&x - &Poly::one(1)).pow(2);
        let rows = zero_kernel(&p, &[vec![0], vec![1]], &[vec![Q::one(), Q::one()]]);
        assert!(!rows.is_empty());
        for r in rows {
            assert_eq!(r[0], r[1]);
        }
    }
}
