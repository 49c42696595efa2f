//! Sparse multivariate polynomials over Q.
//!
//! A [`Poly`] has a fixed number of variables, keeps its terms sorted in
//! graded lexicographic order (total degree first, then lexicographic on the
//! exponent vector), stores exponent vectors flat in one `Vec<u32>` and never
//! stores a zero coefficient. Equality of polynomials is therefore equality
//! of their representations, which is what the exact certificate checks rely
//! on.

mod display;
mod float;
mod monomials;
mod ops;
mod rational;
mod serial;

pub use display::PolyDisplay;
pub use float::F64Poly;
pub use monomials::{graded_cmp, monomials};
pub use num_rational::BigRational as Q;
pub use rational::{q_from_f64_rounded, q_int, q_parse, q_to_string};

use num_traits::{One, Signed, ToPrimitive, Zero};

/// A sparse multivariate polynomial with rational coefficients.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub struct Poly {
    nvars: usize,
    /// `exps[k * nvars .. (k + 1) * nvars]` is the exponent vector of term `k`.
    exps: Vec<u32>,
    coeffs: Vec<Q>,
}

impl Poly {
    /// The zero polynomial in `nvars` variables.
    pub fn zero(nvars: usize) -> Poly {
        Poly {
            nvars,
            exps: Vec::new(),
            coeffs: Vec::new(),
        }
    }

    /// The constant one in `nvars` variables.
    pub fn one(nvars: usize) -> Poly {
        Poly::constant(nvars, Q::one())
    }

    /// A constant polynomial.
    pub fn constant(nvars: usize, c: Q) -> Poly {
        if c.is_zero() {
            return Poly::zero(nvars);
        }
        Poly {
            nvars,
            exps: vec![0; nvars],
            coeffs: vec![c],
        }
    }

    /// The variable `x_i`.
    pub fn var(nvars: usize, i: usize) -> Poly {
        assert!(
            i < nvars,
            "variable index {i} out of range for {nvars} variables"
        );
        let mut exps = vec![0; nvars];
        exps[i] = 1;
        Poly {
            nvars,
            exps,
            coeffs: vec![Q::one()],
        }
    }

    /// The single term `c * x^exps`, in `exps.len()` variables.
    pub fn monomial(c: Q, exps: &[u32]) -> Poly {
        if c.is_zero() {
            return Poly::zero(exps.len());
        }
        Poly {
            nvars: exps.len(),
            exps: exps.to_vec(),
            coeffs: vec![c],
        }
    }

    /// Builds a polynomial from terms in any order, combining like terms.
    pub fn from_terms(nvars: usize, terms: impl IntoIterator<Item = (Vec<u32>, Q)>) -> Poly {
        let mut v: Vec<(Vec<u32>, Q)> = terms.into_iter().collect();
        for (e, _) in &v {
            assert_eq!(e.len(), nvars, "exponent vector length differs from nvars");
        }
        v.sort_by(|a, b| graded_cmp(&a.0, &b.0));
        let mut out = Poly::zero(nvars);
        let mut iter = v.into_iter().peekable();
        while let Some((e, mut c)) = iter.next() {
            while let Some((e2, _)) = iter.peek() {
                if *e2 != e {
                    break;
                }
                c += iter.next().map(|t| t.1).unwrap_or_else(Q::zero);
            }
            if !c.is_zero() {
                out.exps.extend_from_slice(&e);
                out.coeffs.push(c);
            }
        }
        out
    }

    /// Number of variables.
    pub fn nvars(&self) -> usize {
        self.nvars
    }

    /// Whether this is the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.coeffs.is_empty()
    }

    /// Number of (nonzero) terms.
    pub fn len(&self) -> usize {
        self.coeffs.len()
    }

    /// Whether the polynomial has no terms (same as `is_zero`).
    pub fn is_empty(&self) -> bool {
        self.coeffs.is_empty()
    }

    /// Total degree; `None` for the zero polynomial.
    pub fn degree(&self) -> Option<u32> {
        // Graded order: the last term has the highest total degree.
        self.terms().last().map(|(e, _)| e.iter().sum())
    }

    /// Largest exponent of variable `i` over all terms.
    pub fn degree_in(&self, i: usize) -> u32 {
        self.terms().map(|(e, _)| e[i]).max().unwrap_or(0)
    }

    /// Terms in graded order (ascending total degree).
    pub fn terms(&self) -> impl DoubleEndedIterator<Item = (&[u32], &Q)> + ExactSizeIterator {
        let n = self.nvars;
        self.coeffs
            .iter()
            .enumerate()
            .map(move |(k, c)| (&self.exps[k * n..(k + 1) * n], c))
    }

    fn exps_of(&self, k: usize) -> &[u32] {
        &self.exps[k * self.nvars..(k + 1) * self.nvars]
    }

    fn find(&self, exps: &[u32]) -> Result<usize, usize> {
        let (mut lo, mut hi) = (0usize, self.coeffs.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            match graded_cmp(self.exps_of(mid), exps) {
                std::cmp::Ordering::Less => lo = mid + 1,
                std::cmp::Ordering::Greater => hi = mid,
                std::cmp::Ordering::Equal => return Ok(mid),
            }
        }
        Err(lo)
    }

    /// The coefficient of `x^exps` (zero if absent).
    pub fn coeff(&self, exps: &[u32]) -> Q {
        match self.find(exps) {
            Ok(k) => self.coeffs[k].clone(),
            Err(_) => Q::zero(),
        }
    }

    /// The constant term.
    pub fn constant_term(&self) -> Q {
        self.coeff(&vec![0; self.nvars])
    }

    /// Multiplies every coefficient by `c`.
    pub fn scale(&self, c: &Q) -> Poly {
        if c.is_zero() {
            return Poly::zero(self.nvars);
        }
        Poly {
            nvars: self.nvars,
            exps: self.exps.clone(),
            coeffs: self.coeffs.iter().map(|a| a * c).collect(),
        }
    }

    /// `self^k` by repeated squaring.
    pub fn pow(&self, k: u32) -> Poly {
        let mut result = Poly::one(self.nvars);
        let mut base = self.clone();
        let mut k = k;
        while k > 0 {
            if k & 1 == 1 {
                result = &result * &base;
            }
            k >>= 1;
            if k > 0 {
                base = &base * &base;
            }
        }
        result
    }

    /// Partial derivative in `x_i`.
    pub fn deriv(&self, i: usize) -> Poly {
        let terms = self.terms().filter(|(e, _)| e[i] > 0).map(|(e, c)| {
            let mut e2 = e.to_vec();
            let k = e2[i];
            e2[i] -= 1;
            (e2, c * Q::from_integer(k.into()))
        });
        // Lowering one exponent can reorder terms, so rebuild.
        Poly::from_terms(self.nvars, terms)
    }

    /// The gradient `(d/dx_0, ..., d/dx_{n-1})`.
    pub fn gradient(&self) -> Vec<Poly> {
        (0..self.nvars).map(|i| self.deriv(i)).collect()
    }

    /// Exact evaluation at a rational point.
    pub fn eval(&self, x: &[Q]) -> Q {
        assert_eq!(x.len(), self.nvars, "point dimension differs from nvars");
        let mut sum = Q::zero();
        for (e, c) in self.terms() {
            let mut t = c.clone();
            for (xi, &k) in x.iter().zip(e) {
                if k > 0 {
                    t *= num_traits::pow(xi.clone(), k as usize);
                }
            }
            sum += t;
        }
        sum
    }

    /// Floating-point evaluation (coefficients rounded to f64).
    pub fn eval_f64(&self, x: &[f64]) -> f64 {
        assert_eq!(x.len(), self.nvars, "point dimension differs from nvars");
        self.terms()
            .map(|(e, c)| {
                let mut t = c.to_f64().unwrap_or(f64::NAN);
                for (xi, &k) in x.iter().zip(e) {
                    if k > 0 {
                        t *= xi.powi(k as i32);
                    }
                }
                t
            })
            .sum()
    }

    /// Substitutes `x_i -> subs[i]`; all `subs` share one number of variables.
    pub fn compose(&self, subs: &[Poly]) -> Poly {
        assert_eq!(
            subs.len(),
            self.nvars,
            "compose needs one substitute per variable"
        );
        let nv = subs.first().map_or(0, |p| p.nvars);
        let mut powers: Vec<Vec<Poly>> = subs
            .iter()
            .map(|s| vec![Poly::one(s.nvars), s.clone()])
            .collect();
        let mut out = Poly::zero(nv);
        for (e, c) in self.terms() {
            let mut t = Poly::constant(nv, c.clone());
            for (i, &k) in e.iter().enumerate() {
                if k == 0 {
                    continue;
                }
                while powers[i].len() <= k as usize {
                    let next = &powers[i][powers[i].len() - 1] * &subs[i];
                    powers[i].push(next);
                }
                t = &t * &powers[i][k as usize];
            }
            out += &t;
        }
        out
    }

    /// Moves variable `i` to variable `map[i]` of a polynomial in `new_nvars` variables.
    pub fn remap(&self, new_nvars: usize, map: &[usize]) -> Poly {
        assert_eq!(map.len(), self.nvars, "remap needs one target per variable");
        Poly::from_terms(
            new_nvars,
            self.terms().map(|(e, c)| {
                let mut e2 = vec![0u32; new_nvars];
                for (i, &k) in e.iter().enumerate() {
                    e2[map[i]] += k;
                }
                (e2, c.clone())
            }),
        )
    }

    /// The largest absolute value of a coefficient (zero for the zero polynomial).
    pub fn max_abs_coeff(&self) -> Q {
        self.coeffs
            .iter()
            .map(|c| c.abs())
            .max()
            .unwrap_or_else(Q::zero)
    }

    /// Terms with coefficients rounded to f64.
    pub fn to_f64_terms(&self) -> Vec<(Vec<u32>, f64)> {
        self.terms()
            .map(|(e, c)| (e.to_vec(), c.to_f64().unwrap_or(f64::NAN)))
            .collect()
    }

    /// Text in the rasp expression syntax, e.g. `3/7*y1^2*y2 - y1 + 1/2`.
    pub fn display<'a>(&'a self, names: &'a [&'a str]) -> PolyDisplay<'a> {
        PolyDisplay::new(self, names)
    }
}
