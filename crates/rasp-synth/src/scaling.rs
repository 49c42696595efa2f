//! The exact change of variables `y = c + D z` that maps the output box to
//! `[-1, 1]^m`, under which the SOS program is far better conditioned.
//!
//! With `psi_s(z) = psi(c + D z) / s` and `k_z(z) = D^{-1} k1(c + D z)`,
//! `grad_z psi_s . k_z = (grad_y psi . k1) / s`, so the condition
//! `grad psi . k1 >= lambda psi` holds with the same `lambda` in both
//! coordinates. All maps here are exact.

use num_traits::{One, Signed, Zero};
use rasp_poly::{Poly, Q};

/// The affine map between output coordinates `y` and scaled coordinates `z`.
#[derive(Clone, Debug, PartialEq)]
pub struct Scaling {
    /// Box centre `c`.
    pub centre: Vec<Q>,
    /// Half-widths `D` (positive).
    pub half: Vec<Q>,
}

impl Scaling {
    /// The map sending the box `lo..hi` to `[-1, 1]^m`; degenerate sides get width 2.
    pub fn from_box(lo: &[Q], hi: &[Q]) -> Scaling {
        let two = Q::from_integer(2.into());
        let centre = lo.iter().zip(hi).map(|(l, h)| (l + h) / &two).collect();
        let half = lo
            .iter()
            .zip(hi)
            .map(|(l, h)| {
                let w = (h - l) / &two;
                if w.is_positive() { w } else { Q::one() }
            })
            .collect();
        Scaling { centre, half }
    }

    /// The identity map in `m` variables.
    pub fn identity(m: usize) -> Scaling {
        Scaling {
            centre: vec![Q::zero(); m],
            half: vec![Q::one(); m],
        }
    }

    fn dim(&self) -> usize {
        self.centre.len()
    }

    /// `p(c + D z)`: a polynomial in `y` written in `z`.
    pub fn to_scaled(&self, p: &Poly) -> Poly {
        let m = self.dim();
        let subs: Vec<Poly> = (0..m)
            .map(|i| {
                Poly::constant(m, self.centre[i].clone()) + Poly::var(m, i).scale(&self.half[i])
            })
            .collect();
        p.compose(&subs)
    }

    /// `p((y - c) / D)`: a polynomial in `z` written in `y`.
    pub fn from_scaled(&self, p: &Poly) -> Poly {
        let m = self.dim();
        let subs: Vec<Poly> = (0..m)
            .map(|i| {
                (Poly::var(m, i) - Poly::constant(m, self.centre[i].clone()))
                    .scale(&(Q::one() / &self.half[i]))
            })
            .collect();
        p.compose(&subs)
    }

    /// `k_z = D^{-1} k1(c + D z)`.
    pub fn field_to_scaled(&self, k1: &[Poly]) -> Vec<Poly> {
        k1.iter()
            .zip(&self.half)
            .map(|(k, d)| self.to_scaled(k).scale(&(Q::one() / d)))
            .collect()
    }

    /// `k1(y) = D k_z((y - c) / D)`.
    pub fn field_from_scaled(&self, kz: &[Poly]) -> Vec<Poly> {
        kz.iter()
            .zip(&self.half)
            .map(|(k, d)| self.from_scaled(k).scale(d))
            .collect()
    }
}

/// Divides `p` by its largest absolute coefficient (a power of two would be
/// cheaper, but this keeps printed certificates readable); returns the factor.
pub fn normalise(p: &Poly) -> (Poly, Q) {
    let s = p.max_abs_coeff();
    if s.is_zero() {
        return (p.clone(), Q::one());
    }
    (p.scale(&(Q::one() / &s)), s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rasp_poly::q_parse;

    fn q(s: &str) -> Q {
        q_parse(s).unwrap()
    }

    #[test]
    fn round_trips_and_keeps_the_lie_derivative() {
        let s = Scaling::from_box(&[q("-2"), q("1")], &[q("4"), q("3/2")]);
        let y = |i| Poly::var(2, i);
        let psi = Poly::one(2) - y(0).pow(2) + (&y(0) * &y(1)).scale(&q("3")) - y(1).pow(3);
        assert_eq!(s.from_scaled(&s.to_scaled(&psi)), psi);
        let k1 = vec![-y(0) + y(1).pow(2), (&y(0) * &y(1)).scale(&q("-1/2"))];
        let kz = s.field_to_scaled(&k1);
        assert_eq!(s.field_from_scaled(&kz), k1);
        let lie_y: Poly = psi
            .gradient()
            .iter()
            .zip(&k1)
            .fold(Poly::zero(2), |a, (g, k)| a + g * k);
        let psi_z = s.to_scaled(&psi);
        let lie_z: Poly = psi_z
            .gradient()
            .iter()
            .zip(&kz)
            .fold(Poly::zero(2), |a, (g, k)| a + g * k);
        assert_eq!(s.to_scaled(&lie_y), lie_z);
    }
}
