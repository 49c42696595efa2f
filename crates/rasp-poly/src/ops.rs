//! Ring operations on [`Poly`].

use crate::{Poly, Q, graded_cmp};
use num_traits::Zero;
use std::cmp::Ordering;
use std::collections::HashMap;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

impl Poly {
    /// `self + sign * other` by merging the two sorted term lists.
    fn merge(&self, other: &Poly, negate_other: bool) -> Poly {
        assert_eq!(
            self.nvars, other.nvars,
            "polynomials in different numbers of variables"
        );
        let n = self.nvars;
        let mut out = Poly::zero(n);
        out.coeffs.reserve(self.len() + other.len());
        let (mut i, mut j) = (0, 0);
        let sign = |c: &Q| if negate_other { -c } else { c.clone() };
        while i < self.len() || j < other.len() {
            let ord = if i == self.len() {
                Ordering::Greater
            } else if j == other.len() {
                Ordering::Less
            } else {
                graded_cmp(self.exps_of(i), other.exps_of(j))
            };
            let (e, c) = match ord {
                Ordering::Less => {
                    i += 1;
                    (self.exps_of(i - 1), self.coeffs[i - 1].clone())
                }
                Ordering::Greater => {
                    j += 1;
                    (other.exps_of(j - 1), sign(&other.coeffs[j - 1]))
                }
                Ordering::Equal => {
                    i += 1;
                    j += 1;
                    (
                        self.exps_of(i - 1),
                        &self.coeffs[i - 1] + sign(&other.coeffs[j - 1]),
                    )
                }
            };
            if !c.is_zero() {
                out.exps.extend_from_slice(e);
                out.coeffs.push(c);
            }
        }
        out
    }

    fn product(&self, other: &Poly) -> Poly {
        assert_eq!(
            self.nvars, other.nvars,
            "polynomials in different numbers of variables"
        );
        let n = self.nvars;
        let mut acc: HashMap<Vec<u32>, Q> = HashMap::with_capacity(self.len() * other.len());
        let mut e = vec![0u32; n];
        for (ea, ca) in self.terms() {
            for (eb, cb) in other.terms() {
                for k in 0..n {
                    e[k] = ea[k] + eb[k];
                }
                let prod = ca * cb;
                match acc.get_mut(&e) {
                    Some(c) => *c += prod,
                    None => {
                        acc.insert(e.clone(), prod);
                    }
                }
            }
        }
        let mut terms: Vec<(Vec<u32>, Q)> = acc.into_iter().filter(|(_, c)| !c.is_zero()).collect();
        terms.sort_by(|a, b| graded_cmp(&a.0, &b.0));
        let mut out = Poly::zero(n);
        for (e, c) in terms {
            out.exps.extend_from_slice(&e);
            out.coeffs.push(c);
        }
        out
    }
}

macro_rules! binop {
    ($trait:ident, $method:ident, $body:expr) => {
        impl $trait<&Poly> for &Poly {
            type Output = Poly;
            fn $method(self, rhs: &Poly) -> Poly {
                $body(self, rhs)
            }
        }
        impl $trait<Poly> for &Poly {
            type Output = Poly;
            fn $method(self, rhs: Poly) -> Poly {
                $body(self, &rhs)
            }
        }
        impl $trait<&Poly> for Poly {
            type Output = Poly;
            fn $method(self, rhs: &Poly) -> Poly {
                $body(&self, rhs)
            }
        }
        impl $trait<Poly> for Poly {
            type Output = Poly;
            fn $method(self, rhs: Poly) -> Poly {
                $body(&self, &rhs)
            }
        }
    };
}

binop!(Add, add, |a: &Poly, b: &Poly| a.merge(b, false));
binop!(Sub, sub, |a: &Poly, b: &Poly| a.merge(b, true));
binop!(Mul, mul, |a: &Poly, b: &Poly| a.product(b));

impl AddAssign<&Poly> for Poly {
    fn add_assign(&mut self, rhs: &Poly) {
        *self = self.merge(rhs, false);
    }
}

impl AddAssign<Poly> for Poly {
    fn add_assign(&mut self, rhs: Poly) {
        *self = self.merge(&rhs, false);
    }
}

impl SubAssign<&Poly> for Poly {
    fn sub_assign(&mut self, rhs: &Poly) {
        *self = self.merge(rhs, true);
    }
}

impl SubAssign<Poly> for Poly {
    fn sub_assign(&mut self, rhs: Poly) {
        *self = self.merge(&rhs, true);
    }
}

impl Neg for &Poly {
    type Output = Poly;
    fn neg(self) -> Poly {
        Poly {
            nvars: self.nvars,
            exps: self.exps.clone(),
            coeffs: self.coeffs.iter().map(|c| -c).collect(),
        }
    }
}

impl Neg for Poly {
    type Output = Poly;
    fn neg(self) -> Poly {
        -&self
    }
}

impl Mul<&Q> for &Poly {
    type Output = Poly;
    fn mul(self, rhs: &Q) -> Poly {
        self.scale(rhs)
    }
}

impl Mul<&Q> for Poly {
    type Output = Poly;
    fn mul(self, rhs: &Q) -> Poly {
        self.scale(rhs)
    }
}
