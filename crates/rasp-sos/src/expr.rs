//! Affine expressions in the decision variables: scalar ([`LinExpr`]) and
//! polynomial ([`LinPoly`]).

use num_traits::{One, Zero};
use rasp_poly::{Poly, Q};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A scalar decision variable of one [`crate::SosProgram`] (free scalar, unknown
/// coefficient or Gram entry), numbered in creation order.
#[derive(Copy, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Debug, Serialize, Deserialize)]
pub struct Var(pub(crate) usize);

impl Var {
    /// Position of the variable in its program (and in [`crate::Solution::values`]).
    pub fn index(self) -> usize {
        self.0
    }
}

/// A scalar affine expression `constant + sum coeff * var`.
#[derive(Clone, PartialEq, Eq, Debug, Default)]
pub struct LinExpr {
    pub(crate) constant: Q,
    pub(crate) terms: BTreeMap<Var, Q>,
}

impl LinExpr {
    /// The constant expression `c`.
    pub fn constant(c: Q) -> LinExpr {
        LinExpr {
            constant: c,
            terms: BTreeMap::new(),
        }
    }

    /// The expression `c * v`.
    pub fn term(c: Q, v: Var) -> LinExpr {
        let mut e = LinExpr::default();
        e.add_term(v, &c);
        e
    }

    /// The constant part.
    pub fn constant_part(&self) -> &Q {
        &self.constant
    }

    /// The variable terms, in variable order, none with a zero coefficient.
    pub fn terms(&self) -> impl Iterator<Item = (Var, &Q)> {
        self.terms.iter().map(|(v, c)| (*v, c))
    }

    fn add_term(&mut self, v: Var, c: &Q) {
        if c.is_zero() {
            return;
        }
        let slot = self.terms.entry(v).or_insert_with(Q::zero);
        *slot += c;
        if slot.is_zero() {
            self.terms.remove(&v);
        }
    }

    /// Value at the given variable values (indexed by [`Var::index`]);
    /// `None` if a variable has no value.
    pub fn eval(&self, values: &[Q]) -> Option<Q> {
        let mut s = self.constant.clone();
        for (v, c) in &self.terms {
            s += c * values.get(v.0)?;
        }
        Some(s)
    }

    /// Value at floating-point variable values (NaN if one is missing).
    pub fn eval_f64(&self, values: &[f64]) -> f64 {
        let mut s = q_to_f64(&self.constant);
        for (v, c) in &self.terms {
            s += q_to_f64(c) * values.get(v.0).copied().unwrap_or(f64::NAN);
        }
        s
    }

    /// `c * self`.
    pub fn scale(&self, c: &Q) -> LinExpr {
        let mut out = LinExpr::constant(&self.constant * c);
        for (v, k) in &self.terms {
            out.add_term(*v, &(k * c));
        }
        out
    }

    fn add_scaled(&mut self, other: &LinExpr, sign: bool) {
        if sign {
            self.constant += &other.constant;
        } else {
            self.constant -= &other.constant;
        }
        for (v, c) in &other.terms {
            if sign {
                self.add_term(*v, c);
            } else {
                self.add_term(*v, &-c);
            }
        }
    }
}

impl From<Var> for LinExpr {
    fn from(v: Var) -> LinExpr {
        LinExpr::term(Q::one(), v)
    }
}

impl From<Q> for LinExpr {
    fn from(c: Q) -> LinExpr {
        LinExpr::constant(c)
    }
}

/// A polynomial affine in the decision variables: `known + sum var * poly_var`.
///
/// All polynomials involved have the same number of variables.
#[derive(Clone, PartialEq, Eq, Debug)]
pub struct LinPoly {
    pub(crate) constant: Poly,
    pub(crate) terms: BTreeMap<Var, Poly>,
}

impl LinPoly {
    /// The zero polynomial in `nvars` variables.
    pub fn zero(nvars: usize) -> LinPoly {
        LinPoly::known(Poly::zero(nvars))
    }

    /// A polynomial without unknowns.
    pub fn known(p: Poly) -> LinPoly {
        LinPoly {
            constant: p,
            terms: BTreeMap::new(),
        }
    }

    /// The polynomial `v * p`.
    pub fn term(v: Var, p: Poly) -> LinPoly {
        let mut out = LinPoly::zero(p.nvars());
        out.add_var_poly(v, &p);
        out
    }

    /// The polynomial `e * p` for a scalar affine expression `e`.
    pub fn from_expr(e: &LinExpr, p: &Poly) -> LinPoly {
        let mut out = LinPoly::known(p.scale(&e.constant));
        for (v, c) in &e.terms {
            out.add_var_poly(*v, &p.scale(c));
        }
        out
    }

    /// Number of polynomial variables.
    pub fn nvars(&self) -> usize {
        self.constant.nvars()
    }

    /// The known part.
    pub fn known_part(&self) -> &Poly {
        &self.constant
    }

    /// The unknown part: each variable with the polynomial it multiplies.
    pub fn terms(&self) -> impl Iterator<Item = (Var, &Poly)> {
        self.terms.iter().map(|(v, p)| (*v, p))
    }

    /// The decision variables that occur.
    pub fn vars(&self) -> impl Iterator<Item = Var> + '_ {
        self.terms.keys().copied()
    }

    /// Every exponent vector this polynomial can have a nonzero coefficient at.
    pub fn support(&self) -> Vec<Vec<u32>> {
        let mut set = std::collections::BTreeSet::new();
        for (e, _) in self.constant.terms() {
            set.insert(e.to_vec());
        }
        for p in self.terms.values() {
            for (e, _) in p.terms() {
                set.insert(e.to_vec());
            }
        }
        let mut out: Vec<Vec<u32>> = set.into_iter().collect();
        out.sort_by(|a, b| rasp_poly::graded_cmp(a, b));
        out
    }

    /// Largest total degree of any monomial it can have, `None` if it is zero.
    pub fn degree(&self) -> Option<u32> {
        std::iter::once(&self.constant)
            .chain(self.terms.values())
            .filter_map(Poly::degree)
            .max()
    }

    /// The coefficient at `exps`, a scalar affine expression in the variables.
    pub fn coeff(&self, exps: &[u32]) -> LinExpr {
        let mut e = LinExpr::constant(self.constant.coeff(exps));
        for (v, p) in &self.terms {
            e.add_term(*v, &p.coeff(exps));
        }
        e
    }

    /// The exact polynomial at the given variable values (indexed by
    /// [`Var::index`]); `None` if a variable has no value.
    pub fn eval(&self, values: &[Q]) -> Option<Poly> {
        let mut out = self.constant.clone();
        for (v, p) in &self.terms {
            out += p.scale(values.get(v.0)?);
        }
        Some(out)
    }

    /// Coefficients (exponents, value) at floating-point variable values
    /// (NaN where a variable is missing).
    pub fn eval_f64(&self, values: &[f64]) -> BTreeMap<Vec<u32>, f64> {
        let mut out = BTreeMap::new();
        for (e, c) in self.constant.terms() {
            *out.entry(e.to_vec()).or_insert(0.0) += q_to_f64(c);
        }
        for (v, p) in &self.terms {
            for (e, c) in p.terms() {
                let x = values.get(v.0).copied().unwrap_or(f64::NAN);
                *out.entry(e.to_vec()).or_insert(0.0) += q_to_f64(c) * x;
            }
        }
        out
    }

    /// `c * self`.
    pub fn scale(&self, c: &Q) -> LinPoly {
        let mut out = LinPoly::known(self.constant.scale(c));
        for (v, p) in &self.terms {
            out.add_var_poly(*v, &p.scale(c));
        }
        out
    }

    /// Partial derivative in polynomial variable `i`.
    pub fn deriv(&self, i: usize) -> LinPoly {
        let mut out = LinPoly::known(self.constant.deriv(i));
        for (v, p) in &self.terms {
            out.add_var_poly(*v, &p.deriv(i));
        }
        out
    }

    /// `self * q` for a known polynomial `q`.
    pub fn mul_poly(&self, q: &Poly) -> LinPoly {
        let mut out = LinPoly::known(&self.constant * q);
        for (v, p) in &self.terms {
            out.add_var_poly(*v, &(p * q));
        }
        out
    }

    fn add_var_poly(&mut self, v: Var, p: &Poly) {
        if p.is_zero() {
            return;
        }
        match self.terms.get_mut(&v) {
            Some(slot) => {
                *slot += p;
                if slot.is_zero() {
                    self.terms.remove(&v);
                }
            }
            None => {
                self.terms.insert(v, p.clone());
            }
        }
    }

    fn add_signed(&mut self, other: &LinPoly, sign: bool) {
        if sign {
            self.constant += &other.constant;
        } else {
            self.constant -= &other.constant;
        }
        for (v, p) in &other.terms {
            if sign {
                self.add_var_poly(*v, p);
            } else {
                self.add_var_poly(*v, &-p);
            }
        }
    }
}

impl From<Poly> for LinPoly {
    fn from(p: Poly) -> LinPoly {
        LinPoly::known(p)
    }
}

/// Nearest f64 of a rational (infinite when out of range, never a panic).
pub(crate) fn q_to_f64(q: &Q) -> f64 {
    use num_traits::ToPrimitive;
    match (q.numer().to_f64(), q.denom().to_f64()) {
        (Some(n), Some(d)) if n.is_finite() && d.is_finite() => n / d,
        _ => q.to_f64().unwrap_or(f64::NAN),
    }
}

// Operator impls: every owned/borrowed combination, generated once.
macro_rules! bin_ops {
    ($t:ty, $add:ident) => {
        impl Add<&$t> for &$t {
            type Output = $t;
            fn add(self, rhs: &$t) -> $t {
                let mut out = self.clone();
                out.$add(rhs, true);
                out
            }
        }
        impl Add<$t> for $t {
            type Output = $t;
            fn add(mut self, rhs: $t) -> $t {
                self.$add(&rhs, true);
                self
            }
        }
        impl Add<&$t> for $t {
            type Output = $t;
            fn add(mut self, rhs: &$t) -> $t {
                self.$add(rhs, true);
                self
            }
        }
        impl Add<$t> for &$t {
            type Output = $t;
            fn add(self, rhs: $t) -> $t {
                let mut out = self.clone();
                out.$add(&rhs, true);
                out
            }
        }
        impl Sub<&$t> for &$t {
            type Output = $t;
            fn sub(self, rhs: &$t) -> $t {
                let mut out = self.clone();
                out.$add(rhs, false);
                out
            }
        }
        impl Sub<$t> for $t {
            type Output = $t;
            fn sub(mut self, rhs: $t) -> $t {
                self.$add(&rhs, false);
                self
            }
        }
        impl Sub<&$t> for $t {
            type Output = $t;
            fn sub(mut self, rhs: &$t) -> $t {
                self.$add(rhs, false);
                self
            }
        }
        impl Sub<$t> for &$t {
            type Output = $t;
            fn sub(self, rhs: $t) -> $t {
                let mut out = self.clone();
                out.$add(&rhs, false);
                out
            }
        }
        impl AddAssign<&$t> for $t {
            fn add_assign(&mut self, rhs: &$t) {
                self.$add(rhs, true);
            }
        }
        impl AddAssign<$t> for $t {
            fn add_assign(&mut self, rhs: $t) {
                self.$add(&rhs, true);
            }
        }
        impl SubAssign<&$t> for $t {
            fn sub_assign(&mut self, rhs: &$t) {
                self.$add(rhs, false);
            }
        }
        impl SubAssign<$t> for $t {
            fn sub_assign(&mut self, rhs: $t) {
                self.$add(&rhs, false);
            }
        }
        impl Neg for &$t {
            type Output = $t;
            fn neg(self) -> $t {
                self.scale(&-Q::one())
            }
        }
        impl Neg for $t {
            type Output = $t;
            fn neg(self) -> $t {
                self.scale(&-Q::one())
            }
        }
        impl Mul<&Q> for &$t {
            type Output = $t;
            fn mul(self, c: &Q) -> $t {
                self.scale(c)
            }
        }
        impl Mul<&Q> for $t {
            type Output = $t;
            fn mul(self, c: &Q) -> $t {
                self.scale(c)
            }
        }
    };
}

bin_ops!(LinExpr, add_scaled);
bin_ops!(LinPoly, add_signed);

impl Mul<&Poly> for &LinPoly {
    type Output = LinPoly;
    fn mul(self, q: &Poly) -> LinPoly {
        self.mul_poly(q)
    }
}

impl Mul<&Poly> for LinPoly {
    type Output = LinPoly;
    fn mul(self, q: &Poly) -> LinPoly {
        self.mul_poly(q)
    }
}

impl Mul<&Poly> for Var {
    type Output = LinPoly;
    fn mul(self, q: &Poly) -> LinPoly {
        LinPoly::term(self, q.clone())
    }
}

impl Mul<&Poly> for &LinExpr {
    type Output = LinPoly;
    fn mul(self, q: &Poly) -> LinPoly {
        LinPoly::from_expr(self, q)
    }
}

impl Add<&Poly> for &LinPoly {
    type Output = LinPoly;
    fn add(self, q: &Poly) -> LinPoly {
        let mut out = self.clone();
        out.constant += q;
        out
    }
}

impl Add<&Poly> for LinPoly {
    type Output = LinPoly;
    fn add(mut self, q: &Poly) -> LinPoly {
        self.constant += q;
        self
    }
}

impl Sub<&Poly> for &LinPoly {
    type Output = LinPoly;
    fn sub(self, q: &Poly) -> LinPoly {
        let mut out = self.clone();
        out.constant -= q;
        out
    }
}

impl Sub<&Poly> for LinPoly {
    type Output = LinPoly;
    fn sub(mut self, q: &Poly) -> LinPoly {
        self.constant -= q;
        self
    }
}
