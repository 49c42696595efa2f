//! Closed intervals of doubles with outward rounding.
//!
//! Every operation computes its endpoints in round-to-nearest and then moves
//! each one ulp outwards. A correctly rounded result is within half an ulp
//! of the exact one, so the widened interval holds every exact result. The
//! elementary functions come from the platform's libm, which is not correctly
//! rounded: their endpoints are widened by a further margin well above the
//! documented error of glibc (at most one ulp for sin, cos, exp and log).
//!
//! (A crate such as `inari` does this with hardware rounding modes, but it
//! needs a Haswell target configuration and GMP/MPFR, a system build, for
//! its elementary functions; rasp's default build needs no system packages.)

use std::ops::{Add, Div, Mul, Neg, Sub};

use rasp_poly::Q;

/// A closed interval `[lo, hi]`; infinite endpoints allowed, never NaN.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower endpoint.
    pub lo: f64,
    /// Upper endpoint.
    pub hi: f64,
}

#[inline]
fn down(x: f64) -> f64 {
    if x.is_nan() {
        f64::NEG_INFINITY
    } else {
        x.next_down()
    }
}

#[inline]
fn up(x: f64) -> f64 {
    if x.is_nan() {
        f64::INFINITY
    } else {
        x.next_up()
    }
}

/// The sum and its rounding error (TwoSum: `a + b = s + err` exactly when
/// `err` is finite).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// The sum rounded down: an exact sum (TwoSum finds a zero rounding error)
/// is not widened, so a derivative that is exactly zero stays zero.
#[inline]
fn sum_down(a: f64, b: f64) -> f64 {
    let (s, err) = two_sum(a, b);
    // A NaN error (an overflow, or an infinite operand) widens too. Only
    // this side's test: the pair of both cost 6% more of an arm search.
    if err >= 0.0 { s } else { down(s) }
}

/// The sum rounded up; see [`sum_down`].
#[inline]
fn sum_up(a: f64, b: f64) -> f64 {
    let (s, err) = two_sum(a, b);
    if err <= 0.0 { s } else { up(s) }
}

/// The product rounded down; an exact zero when a factor is zero (also
/// for an infinite other factor, as in set-based interval arithmetic).
#[inline]
fn pd(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        0.0
    } else {
        down(a * b)
    }
}

/// The product rounded up; see [`pd`].
#[inline]
fn pu(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 { 0.0 } else { up(a * b) }
}

/// Absolute slack on the angles of [`Interval::atan2`] (far above the
/// few ulps of `2 pi` that libm and the shift can be off by).
const ANGLE_SLACK: f64 = 64.0 * f64::EPSILON;

/// Absolute slack on the values of libm's sine and cosine (four ulps of 1).
const TRIG_SLACK: f64 = 4.0 * f64::EPSILON;

impl Interval {
    /// The whole real line.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// `[lo, hi]`; an interval with a NaN endpoint becomes the whole line.
    pub fn new(lo: f64, hi: f64) -> Interval {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            Interval::ENTIRE
        } else {
            Interval { lo, hi }
        }
    }

    /// The single point `x` (exact).
    pub fn point(x: f64) -> Interval {
        Interval::new(x, x)
    }

    /// An interval that holds the rational `q`.
    pub fn from_q(q: &Q) -> Interval {
        let x = num_traits::ToPrimitive::to_f64(q).unwrap_or(f64::NAN);
        if x.is_nan() {
            return Interval::ENTIRE;
        }
        if q.is_integer() && x.abs() < 9.0e15 {
            return Interval::point(x);
        }
        Interval::new(down(x), up(x))
    }

    /// An interval that holds pi.
    pub fn pi() -> Interval {
        // f64 PI is the double just below pi.
        Interval::new(std::f64::consts::PI, up(std::f64::consts::PI))
    }

    /// Midpoint (finite for finite endpoints).
    pub fn mid(self) -> f64 {
        if self.lo.is_finite() && self.hi.is_finite() {
            0.5 * self.lo + 0.5 * self.hi
        } else if self.lo.is_finite() {
            self.lo
        } else if self.hi.is_finite() {
            self.hi
        } else {
            0.0
        }
    }

    /// `hi - lo`.
    pub fn width(self) -> f64 {
        self.hi - self.lo
    }

    /// Largest absolute value.
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// Smallest absolute value.
    pub fn mig(self) -> f64 {
        if self.contains_zero() {
            0.0
        } else {
            self.lo.abs().min(self.hi.abs())
        }
    }

    /// Whether `0` lies in the interval.
    pub fn contains_zero(self) -> bool {
        self.lo <= 0.0 && 0.0 <= self.hi
    }

    /// Whether both endpoints are finite.
    pub fn is_bounded(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    /// The smallest interval holding both.
    pub fn hull(self, o: Interval) -> Interval {
        Interval::new(self.lo.min(o.lo), self.hi.max(o.hi))
    }

    /// The intersection, `None` when empty.
    pub fn meet(self, o: Interval) -> Option<Interval> {
        let (lo, hi) = (self.lo.max(o.lo), self.hi.min(o.hi));
        (lo <= hi).then_some(Interval { lo, hi })
    }

    /// The two halves at the midpoint.
    pub fn split(self) -> (Interval, Interval) {
        let m = self.mid();
        (Interval::new(self.lo, m), Interval::new(m, self.hi))
    }

    /// `self^2`, nonnegative.
    pub fn sqr(self) -> Interval {
        let (a, b) = (self.mig(), self.mag());
        Interval::new(down(a * a).max(0.0), up(b * b))
    }

    /// `self^k` for an integer `k` (negative: the reciprocal power).
    pub fn powi(self, k: i64) -> Interval {
        if k < 0 {
            return Interval::point(1.0).div(self.powi(-k));
        }
        if k == 0 {
            return Interval::point(1.0);
        }
        // Square-and-multiply on intervals; even powers of a sign-changing
        // interval go through `sqr`, which keeps them nonnegative.
        let half = self.powi(k / 2).sqr();
        if k % 2 == 0 { half } else { half.mul(self) }
    }

    /// `sqrt(self)`; the whole line where the argument may be negative.
    pub fn sqrt(self) -> Interval {
        if self.lo < 0.0 {
            return Interval::ENTIRE;
        }
        Interval::new(down(self.lo.sqrt()).max(0.0), up(self.hi.sqrt()))
    }

    /// An angle of every point `(x, y)` of the box `x × self` as one
    /// interval, in `[-pi, pi]` where the box lies off the negative `x`
    /// axis, else shifted by `2 pi` into `[0, 2 pi]` (a value modulo `2 pi`,
    /// for periodic functions of it); `[-pi, pi]` when the box holds the
    /// origin. A convex set off the origin sees its angles at its corners.
    pub fn atan2(self, x: Interval) -> Interval {
        let y = self;
        let pi = Interval::pi().hi;
        if !(y.is_bounded() && x.is_bounded()) || (x.contains_zero() && y.contains_zero()) {
            return Interval::new(-pi, pi);
        }
        // Across the cut at angle pi: angles from [0, 2 pi) instead.
        let wrap = x.hi < 0.0 && y.contains_zero();
        let corners = [(y.lo, x.lo), (y.lo, x.hi), (y.hi, x.lo), (y.hi, x.hi)];
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (b, a) in corners {
            let mut t = b.atan2(a);
            if wrap && t < 0.0 {
                t += 2.0 * std::f64::consts::PI;
            }
            lo = lo.min(t);
            hi = hi.max(t);
        }
        // libm's atan2 is within a few ulps; the shift adds one rounding.
        Interval::new(lo - ANGLE_SLACK, hi + ANGLE_SLACK)
    }

    /// `exp(self)`.
    pub fn exp(self) -> Interval {
        Interval::new(down(down(self.lo.exp())).max(0.0), up(up(self.hi.exp())))
    }

    /// `log(self)`; the whole line where the argument may be nonpositive.
    pub fn log(self) -> Interval {
        if self.lo <= 0.0 {
            return Interval::ENTIRE;
        }
        Interval::new(down(down(self.lo.ln())), up(up(self.hi.ln())))
    }

    /// `sin(self)`.
    pub fn sin(self) -> Interval {
        // sin has its maxima at pi/2 + 2k pi and minima at -pi/2 + 2k pi.
        self.trig(f64::sin, std::f64::consts::FRAC_PI_2)
    }

    /// `cos(self)`.
    pub fn cos(self) -> Interval {
        self.trig(f64::cos, 0.0)
    }

    /// A sinusoid `f` with maxima at `peak + 2k pi` and minima half a
    /// period later.
    fn trig(self, f: fn(f64) -> f64, peak: f64) -> Interval {
        let two_pi = 2.0 * std::f64::consts::PI;
        if !self.is_bounded() || self.mag() > 1.0e6 || self.width() >= two_pi {
            return Interval::new(-1.0, 1.0);
        }
        // The extremum test errs towards including an extremum: its
        // arithmetic is off by far less than the slack.
        let slack = 1.0e-9 * (1.0 + self.mag());
        let hits = |p: f64| {
            let k = ((self.lo - slack - p) / two_pi).ceil();
            p + k * two_pi <= self.hi + slack
        };
        let (a, b) = (f(self.lo), f(self.hi));
        let mut lo = a.min(b) - TRIG_SLACK;
        let mut hi = a.max(b) + TRIG_SLACK;
        if hits(peak) {
            hi = 1.0;
        }
        if hits(peak + std::f64::consts::PI) {
            lo = -1.0;
        }
        Interval::new(lo.max(-1.0), hi.min(1.0))
    }
}

/// `self + o`.
impl Add for Interval {
    type Output = Interval;
    #[inline]
    fn add(self, o: Interval) -> Interval {
        if o.lo == 0.0 && o.hi == 0.0 {
            return self;
        }
        if self.lo == 0.0 && self.hi == 0.0 {
            return o;
        }
        Interval::new(sum_down(self.lo, o.lo), sum_up(self.hi, o.hi))
    }
}

/// `self - o`.
impl Sub for Interval {
    type Output = Interval;
    #[inline]
    fn sub(self, o: Interval) -> Interval {
        Interval::new(sum_down(self.lo, -o.hi), sum_up(self.hi, -o.lo))
    }
}

/// `-self` (exact).
impl Neg for Interval {
    type Output = Interval;
    #[inline]
    fn neg(self) -> Interval {
        Interval::new(-self.hi, -self.lo)
    }
}

/// `self * o`, by the signs of the operands (two products in most cases).
impl Mul for Interval {
    type Output = Interval;
    #[inline]
    fn mul(self, o: Interval) -> Interval {
        let (a, b) = (self, o);
        if (a.lo == 0.0 && a.hi == 0.0) || (b.lo == 0.0 && b.hi == 0.0) {
            return Interval::point(0.0);
        }
        let (lo, hi) = if a.lo >= 0.0 {
            if b.lo >= 0.0 {
                (pd(a.lo, b.lo), pu(a.hi, b.hi))
            } else if b.hi <= 0.0 {
                (pd(a.hi, b.lo), pu(a.lo, b.hi))
            } else {
                (pd(a.hi, b.lo), pu(a.hi, b.hi))
            }
        } else if a.hi <= 0.0 {
            if b.lo >= 0.0 {
                (pd(a.lo, b.hi), pu(a.hi, b.lo))
            } else if b.hi <= 0.0 {
                (pd(a.hi, b.hi), pu(a.lo, b.lo))
            } else {
                (pd(a.lo, b.hi), pu(a.lo, b.lo))
            }
        } else if b.lo >= 0.0 {
            (pd(a.lo, b.hi), pu(a.hi, b.hi))
        } else if b.hi <= 0.0 {
            (pd(a.hi, b.lo), pu(a.lo, b.lo))
        } else {
            (
                pd(a.lo, b.hi).min(pd(a.hi, b.lo)),
                pu(a.lo, b.lo).max(pu(a.hi, b.hi)),
            )
        };
        Interval::new(lo, hi)
    }
}

/// `self / o`; the whole line when `o` holds zero.
impl Div for Interval {
    type Output = Interval;
    fn div(self, o: Interval) -> Interval {
        if o.contains_zero() {
            return Interval::ENTIRE;
        }
        let q = [
            self.lo / o.lo,
            self.lo / o.hi,
            self.hi / o.lo,
            self.hi / o.hi,
        ];
        if q.iter().any(|v| v.is_nan()) {
            return Interval::ENTIRE;
        }
        let lo = q.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval::new(down(lo), up(hi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn iv(lo: f64, hi: f64) -> Interval {
        Interval::new(lo.min(hi), lo.max(hi))
    }

    fn holds(i: Interval, x: f64) -> bool {
        i.lo <= x && x <= i.hi
    }

    proptest! {
        #[test]
        fn arithmetic_holds_every_point(a in -1e3f64..1e3, b in -1e3f64..1e3,
                                        c in -1e3f64..1e3, d in -1e3f64..1e3,
                                        s in 0.0f64..1.0, t in 0.0f64..1.0) {
            let (x, y) = (iv(a, b), iv(c, d));
            let px = x.lo + s * (x.hi - x.lo);
            let py = y.lo + t * (y.hi - y.lo);
            prop_assert!(holds(x.add(y), px + py));
            prop_assert!(holds(x.sub(y), px - py));
            prop_assert!(holds(x.mul(y), px * py));
            if !y.contains_zero() {
                prop_assert!(holds(x.div(y), px / py));
            }
            prop_assert!(holds(x.sqr(), px * px));
            prop_assert!(holds(x.powi(3), px.powi(3)));
            prop_assert!(holds(x.powi(4), px.powi(4)));
            prop_assert!(holds(x.sin(), px.sin()));
            prop_assert!(holds(x.cos(), px.cos()));
        }

        /// The angle of every point of a box, modulo `2 pi`, and so the
        /// direction: `cos` and `sin` of the angle interval hold it, also
        /// for boxes across the negative `x` axis or holding the origin.
        #[test]
        fn angles_hold_every_point_of_the_box(a in -3f64..3.0, b in -3f64..3.0,
                                              c in -3f64..3.0, d in -3f64..3.0,
                                              s in 0.0f64..1.0, t in 0.0f64..1.0) {
            let (x, y) = (iv(a, b), iv(c, d));
            let (px, py) = (x.lo + s * (x.hi - x.lo), y.lo + t * (y.hi - y.lo));
            let th = y.atan2(x);
            let p = py.atan2(px);
            let two_pi = 2.0 * std::f64::consts::PI;
            prop_assert!(holds(th, p) || holds(th, p + two_pi), "{th:?} {p}");
            // The direction itself, within the rounding of px / r.
            let r = px.hypot(py);
            let near = |i: Interval, v: f64| i.lo - 1e-12 <= v && v <= i.hi + 1e-12;
            if r > 1e-9 {
                prop_assert!(near(th.cos(), px / r), "{th:?} {px} {py}");
                prop_assert!(near(th.sin(), py / r), "{th:?} {px} {py}");
            }
        }
    }

    #[test]
    fn the_angles_of_a_box_off_the_origin_are_tight_and_wrap_across_pi() {
        let right = iv(1.0, 2.0).atan2(iv(1.0, 2.0));
        let (lo, hi) = (0.5f64.atan(), 2.0f64.atan());
        assert!(right.lo <= lo && lo - right.lo < 1e-13, "{right:?}");
        assert!(right.hi >= hi && right.hi - hi < 1e-13, "{right:?}");
        // Across the cut at pi: near pi, not the whole circle.
        let left = iv(-0.1, 0.1).atan2(iv(-2.0, -1.0));
        let pi = std::f64::consts::PI;
        assert!(left.lo > pi - 0.11 && left.hi < pi + 0.11, "{left:?}");
        assert!(left.width() < 0.21);
        // Holding the origin: every angle.
        let all = iv(-1.0, 1.0).atan2(iv(-1.0, 1.0));
        assert!(all.lo <= -pi && all.hi >= pi);
    }

    #[test]
    fn sine_reaches_its_extrema_only_where_the_interval_holds_them() {
        let s = iv(1.0, 2.0).sin();
        assert_eq!(s.hi, 1.0);
        assert!(s.lo < 1.0_f64.sin() && s.lo > 0.84);
        let c = iv(0.5, 1.0).cos();
        assert!(c.hi < 0.88 && c.lo > 0.54);
        assert_eq!(iv(3.0, 3.3).cos().lo, -1.0);
    }

    #[test]
    fn even_powers_of_a_sign_changing_interval_are_nonnegative() {
        let p = iv(-2.0, 1.0).powi(2);
        assert_eq!(p.lo, 0.0);
        assert!(p.hi >= 4.0 && p.hi < 4.0 + 1e-12);
        assert!(iv(-2.0, 1.0).powi(3).lo <= -8.0);
    }

    #[test]
    fn rationals_are_enclosed() {
        let q = Q::new(1.into(), 3.into());
        let i = Interval::from_q(&q);
        assert!(i.lo < 1.0 / 3.0 + 1e-16 && i.hi > 1.0 / 3.0 - 1e-16 && i.lo < i.hi);
        let p = Interval::pi();
        assert!(p.lo < p.hi);
    }

    #[test]
    fn zero_times_infinity_is_zero() {
        let z = Interval::point(0.0).mul(Interval::ENTIRE);
        assert!(z.lo <= 0.0 && z.hi >= 0.0 && z.is_bounded());
        // Exact sums stay points, so zero derivatives stay zero.
        let zero = Interval::point(0.0).add(Interval::point(0.0));
        assert_eq!(zero.mul(Interval::ENTIRE), Interval::point(0.0));
        let s = Interval::point(0.1).add(Interval::point(0.2));
        assert!(s.lo <= 0.3 && 0.3 <= s.hi && s.lo < s.hi);
    }
}
