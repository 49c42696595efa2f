//! The fields the zero test evaluates in: integers modulo the Mersenne
//! prime 2^61 - 1, its quadratic extension (where every constant has a
//! square root), and exact rationals.

use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, ToPrimitive, Zero};
use rand::Rng;
use rasp_poly::Q;

/// The prime modulus `2^61 - 1`.
pub const P61: u64 = (1u64 << 61) - 1;

/// A field the formal evaluation can run in.
pub(crate) trait Field: Clone + PartialEq + std::fmt::Debug {
    /// The image of a rational constant, `None` if its denominator vanishes.
    fn from_q(q: &Q) -> Option<Self>;
    fn zero() -> Self;
    fn one() -> Self;
    fn add(&self, o: &Self) -> Self;
    fn sub(&self, o: &Self) -> Self;
    fn mul(&self, o: &Self) -> Self;
    fn inv(&self) -> Option<Self>;
    fn is_zero(&self) -> bool;
    /// A square root, `None` when there is none in the field.
    fn sqrt(&self) -> Option<Self>;
    /// A uniform sample from the field (or from the sampling set for Q).
    fn random(rng: &mut impl Rng) -> Self;
    /// Size of the set `random` samples from, for the Schwartz-Zippel bound.
    fn sample_set_size() -> f64;

    fn neg(&self) -> Self {
        Self::zero().sub(self)
    }
    fn pow(&self, e: i64) -> Option<Self> {
        let mut base = if e < 0 { self.inv()? } else { self.clone() };
        let mut k = e.unsigned_abs();
        let mut acc = Self::one();
        while k > 0 {
            if k & 1 == 1 {
                acc = acc.mul(&base);
            }
            base = base.mul(&base);
            k >>= 1;
        }
        Some(acc)
    }
}

/// An element of `Z / (2^61 - 1)`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) struct Fp(pub u64);

impl Fp {
    fn reduce(x: u128) -> u64 {
        // 2^61 = 1 (mod p): fold the high bits down twice.
        let lo = (x as u64) & P61;
        let hi = (x >> 61) as u64;
        let s = lo + (hi & P61) + ((hi >> 61) & P61);
        let s = (s & P61) + (s >> 61);
        if s >= P61 { s - P61 } else { s }
    }
    fn of_bigint(b: &BigInt) -> u64 {
        let m = b.mod_floor(&BigInt::from(P61));
        m.to_u64().unwrap_or(0)
    }
}

impl Field for Fp {
    fn from_q(q: &Q) -> Option<Self> {
        let n = Fp(Fp::of_bigint(q.numer()));
        let d = Fp(Fp::of_bigint(q.denom()));
        Some(n.mul(&d.inv()?))
    }
    fn zero() -> Self {
        Fp(0)
    }
    fn one() -> Self {
        Fp(1)
    }
    fn add(&self, o: &Self) -> Self {
        let s = self.0 + o.0;
        Fp(if s >= P61 { s - P61 } else { s })
    }
    fn sub(&self, o: &Self) -> Self {
        Fp(if self.0 >= o.0 {
            self.0 - o.0
        } else {
            self.0 + P61 - o.0
        })
    }
    fn mul(&self, o: &Self) -> Self {
        Fp(Fp::reduce(self.0 as u128 * o.0 as u128))
    }
    fn inv(&self) -> Option<Self> {
        if self.0 == 0 {
            return None;
        }
        // Fermat: a^(p-2).
        let mut base = *self;
        let mut k = P61 - 2;
        let mut acc = Fp(1);
        while k > 0 {
            if k & 1 == 1 {
                acc = acc.mul(&base);
            }
            base = base.mul(&base);
            k >>= 1;
        }
        Some(acc)
    }
    fn is_zero(&self) -> bool {
        self.0 == 0
    }
    fn sqrt(&self) -> Option<Self> {
        // p = 3 (mod 4): a^((p+1)/4) is a square root when one exists.
        let r = self.pow(((P61 + 1) / 4) as i64)?;
        (r.mul(&r) == *self).then_some(r)
    }
    fn random(rng: &mut impl Rng) -> Self {
        Fp(rng.gen_range(0..P61))
    }
    fn sample_set_size() -> f64 {
        P61 as f64
    }
}

/// An element `re + im i` of `F_p[i] / (i^2 + 1)`, a field because `-1` is
/// not a square modulo `p = 3 (mod 4)`. Every element of `F_p` has a square
/// root here, so `sqrt(3)` (3 is not a square modulo `p`) can be evaluated.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) struct Fp2 {
    re: Fp,
    im: Fp,
}

impl Field for Fp2 {
    fn from_q(q: &Q) -> Option<Self> {
        Some(Fp2 {
            re: Fp::from_q(q)?,
            im: Fp(0),
        })
    }
    fn zero() -> Self {
        Fp2 {
            re: Fp(0),
            im: Fp(0),
        }
    }
    fn one() -> Self {
        Fp2 {
            re: Fp(1),
            im: Fp(0),
        }
    }
    fn add(&self, o: &Self) -> Self {
        Fp2 {
            re: self.re.add(&o.re),
            im: self.im.add(&o.im),
        }
    }
    fn sub(&self, o: &Self) -> Self {
        Fp2 {
            re: self.re.sub(&o.re),
            im: self.im.sub(&o.im),
        }
    }
    fn mul(&self, o: &Self) -> Self {
        Fp2 {
            re: self.re.mul(&o.re).sub(&self.im.mul(&o.im)),
            im: self.re.mul(&o.im).add(&self.im.mul(&o.re)),
        }
    }
    fn inv(&self) -> Option<Self> {
        // 1 / (a + b i) = (a - b i) / (a^2 + b^2); the norm vanishes only at 0.
        let n = self.re.mul(&self.re).add(&self.im.mul(&self.im)).inv()?;
        Some(Fp2 {
            re: self.re.mul(&n),
            im: self.im.neg().mul(&n),
        })
    }
    fn is_zero(&self) -> bool {
        self.re.is_zero() && self.im.is_zero()
    }
    fn sqrt(&self) -> Option<Self> {
        // Only roots of the prime field's elements are needed: a, or i t with t^2 = -a.
        if !self.im.is_zero() {
            return None;
        }
        match self.re.sqrt() {
            Some(r) => Some(Fp2 { re: r, im: Fp(0) }),
            None => Some(Fp2 {
                re: Fp(0),
                im: self.re.neg().sqrt()?,
            }),
        }
    }
    fn random(rng: &mut impl Rng) -> Self {
        Fp2 {
            re: Fp::random(rng),
            im: Fp(0),
        }
    }
    fn sample_set_size() -> f64 {
        P61 as f64
    }
}

/// Half-width of the integer range the exact trials sample from.
const Q_RANGE: i64 = 1 << 31;

impl Field for Q {
    fn from_q(q: &Q) -> Option<Self> {
        Some(q.clone())
    }
    fn zero() -> Self {
        <Q as Zero>::zero()
    }
    fn one() -> Self {
        <Q as One>::one()
    }
    fn add(&self, o: &Self) -> Self {
        self + o
    }
    fn sub(&self, o: &Self) -> Self {
        self - o
    }
    fn mul(&self, o: &Self) -> Self {
        self * o
    }
    fn inv(&self) -> Option<Self> {
        (!Zero::is_zero(self)).then(|| self.recip())
    }
    fn is_zero(&self) -> bool {
        Zero::is_zero(self)
    }
    fn sqrt(&self) -> Option<Self> {
        if num_traits::Signed::is_negative(self) {
            return None;
        }
        let (n, d) = (self.numer().sqrt(), self.denom().sqrt());
        (&(&n * &n) == self.numer() && &(&d * &d) == self.denom()).then(|| Q::new(n, d))
    }
    fn random(rng: &mut impl Rng) -> Self {
        Q::from_integer(BigInt::from(rng.gen_range(-Q_RANGE..Q_RANGE)))
    }
    fn sample_set_size() -> f64 {
        2.0 * Q_RANGE as f64
    }
}
