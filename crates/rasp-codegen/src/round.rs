//! Correctly rounded conversion of exact rationals to `f64`.
//!
//! `num`'s `to_f64` divides two rounded floats for large numerators and
//! denominators, which can be off by an ulp (or overflow to NaN for huge
//! ones). The generated code must hold the nearest double to every exact
//! coefficient, so the quotient is computed in integers here.

use num_bigint::{BigInt, BigUint, Sign};
use num_integer::Integer;
use num_traits::{One, ToPrimitive, Zero};
use rasp_poly::Q;

/// Bits of an `f64` significand, counting the implicit leading one.
const MANTISSA_BITS: i64 = 53;
/// Exponent of the smallest normal double, `2^-1022`.
const MIN_NORMAL_EXP: i64 = -1022;
/// Exponent of the largest finite double's leading bit.
const MAX_EXP: i64 = 1023;

/// The double nearest to `q` (ties to even), `±inf` beyond the finite range.
pub fn q_to_f64(q: &Q) -> f64 {
    q_round(q, &DOUBLE)
}

/// The `f32` nearest to `q` (ties to even, rounded once from the exact
/// value, not through `f64`), `±inf` beyond the finite range.
pub fn q_to_f32(q: &Q) -> f32 {
    // The value has at most 24 significant bits and a float exponent, so
    // it is exact in f64 and the cast does not round.
    q_round(q, &SINGLE) as f32
}

/// A binary floating-point format.
struct Format {
    /// Bits of the significand, counting the implicit leading one.
    mantissa_bits: i64,
    /// Exponent of the smallest normal number.
    min_normal_exp: i64,
    /// Exponent of the largest finite number's leading bit.
    max_exp: i64,
    /// The largest finite number.
    max: f64,
}

const DOUBLE: Format = Format {
    mantissa_bits: MANTISSA_BITS,
    min_normal_exp: MIN_NORMAL_EXP,
    max_exp: MAX_EXP,
    max: f64::MAX,
};

const SINGLE: Format = Format {
    mantissa_bits: 24,
    min_normal_exp: -126,
    max_exp: 127,
    max: f32::MAX as f64,
};

fn q_round(q: &Q, format: &Format) -> f64 {
    let negative = q.numer().sign() == Sign::Minus;
    let n = q.numer().magnitude();
    let d = q.denom().magnitude();
    let magnitude = if n.is_zero() || d.is_zero() {
        // A zero denominator cannot occur in a normalised rational; treat it
        // like zero rather than dividing by it.
        0.0
    } else {
        round_quotient(n, d, format)
    };
    if negative { -magnitude } else { magnitude }
}

/// `n / d` for positive integers, correctly rounded to `format`.
fn round_quotient(n: &BigUint, d: &BigUint, format: &Format) -> f64 {
    // n/d lies in [2^(k-1), 2^(k+1)); scaling by 2^(55-k) gives an integer
    // quotient of at least 55 bits: 53 kept, one rounding bit, one spare.
    let k = n.bits() as i64 - d.bits() as i64;
    let s = 55 - k;
    let (num, den) = if s >= 0 {
        (n << (s as u64), d.clone())
    } else {
        (n.clone(), d << ((-s) as u64))
    };
    let (quot, rem) = num.div_rem(&den);
    let bits = quot.bits() as i64;
    // The value is in [2^top, 2^(top+1)).
    let top = bits - 1 - s;
    if top > format.max_exp {
        return f64::INFINITY;
    }
    let keep = if top >= format.min_normal_exp {
        format.mantissa_bits
    } else {
        // Subnormal: the last kept bit has the weight of the smallest one.
        format.mantissa_bits - (format.min_normal_exp - top)
    };
    let drop = bits - keep;
    // drop >= 2 here: bits >= 55 and keep <= 53.
    let mut mantissa: BigUint = &quot >> (drop as u64);
    let half = drop - 1 < bits && quot.bit((drop - 1) as u64);
    let below_half = !rem.is_zero() || low_bits_nonzero(&quot, drop - 1);
    if half && (below_half || mantissa.bit(0)) {
        mantissa += BigUint::one();
    }
    let m = mantissa.to_u64().unwrap_or(u64::MAX) as f64;
    let value = scale_pow2(m, drop - s);
    // Rounding up can carry into the exponent beyond the largest number.
    if value.is_finite() && value <= format.max {
        value
    } else {
        f64::INFINITY
    }
}

/// Whether any of the lowest `count` bits of `x` is set.
fn low_bits_nonzero(x: &BigUint, count: i64) -> bool {
    if count <= 0 {
        return false;
    }
    match x.trailing_zeros() {
        Some(tz) => (tz as i64) < count,
        None => false,
    }
}

/// `m * 2^e` for an exactly representable result, in two steps so that
/// neither power of two leaves the normal range.
fn scale_pow2(m: f64, e: i64) -> f64 {
    let first = e / 2;
    let second = e - first;
    m * pow2(first) * pow2(second)
}

/// `2^e` for `e` in the normal exponent range (clamped outside it).
fn pow2(e: i64) -> f64 {
    let e = e.clamp(MIN_NORMAL_EXP, MAX_EXP);
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// The exact rational value of a finite double (`None` for NaN and infinities).
pub fn f64_to_q(x: f64) -> Option<Q> {
    if !x.is_finite() {
        return None;
    }
    let bits = x.to_bits();
    let negative = bits >> 63 == 1;
    let exp_field = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if exp_field == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), exp_field - 1075)
    };
    let m = BigInt::from(m);
    let q = if e >= 0 {
        Q::from_integer(m << (e as u64))
    } else {
        Q::new(m, BigInt::one() << ((-e) as u64))
    };
    Some(if negative { -q } else { q })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rasp_poly::q_parse;

    /// Rounds the exact value of a decimal string and compares with the
    /// standard library's correctly rounded decimal parser.
    fn check(decimal: &str) {
        let q = q_parse(decimal).expect("test input parses");
        let want: f64 = decimal.parse().expect("std parses");
        let got = q_to_f64(&q);
        assert_eq!(
            got.to_bits(),
            want.to_bits(),
            "{decimal}: got {got:e}, want {want:e}"
        );
    }

    #[test]
    fn decimal_corner_cases() {
        for s in [
            "0",
            "1",
            "-1",
            "0.1",
            "-0.3",
            "9.81",
            "1e308",
            "1.7976931348623157e308",
            "1.7976931348623158e308",
            "1.7976931348623159e308",
            "2e308",
            "-2e308",
            "2.2250738585072014e-308",
            "2.2250738585072011e-308",
            "4.9406564584124654e-324",
            "2.4703282292062328e-324",
            "2.4703282292062327e-324",
            "1e-400",
            "9007199254740993",
            "9007199254740995",
            "123456789012345678901234567890123456789",
            "0.000000000000000000000000000000000012345678901234567890123",
        ] {
            check(s);
        }
    }

    #[test]
    fn random_long_decimals() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..2000 {
            let digits: String = (0..rng.gen_range(1..40))
                .map(|_| char::from(b'0' + rng.gen_range(0..10u8)))
                .collect();
            let exp = rng.gen_range(-340..320);
            check(&format!("{digits}e{exp}"));
        }
    }

    #[test]
    fn doubles_round_trip() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..2000 {
            let x = f64::from_bits(rng.r#gen::<u64>());
            if let Some(q) = f64_to_q(x) {
                assert_eq!(q_to_f64(&q).to_bits(), x.to_bits(), "{x:e}");
            }
        }
    }

    /// Single precision against the standard library's correctly rounded
    /// decimal-to-f32 parser.
    #[test]
    fn single_precision_rounds_once() {
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let mut cases: Vec<String> = [
            "0.1",
            "-0.3",
            "9.81",
            "3.4028235e38",
            "3.4028236e38",
            "1e39",
            "1.1754944e-38",
            "1e-45",
            "7e-46",
            "1e-50",
            "16777217",
            "16777219",
            "0.000000059604645",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for _ in 0..2000 {
            let digits: String = (0..rng.gen_range(1..30))
                .map(|_| char::from(b'0' + rng.gen_range(0..10u8)))
                .collect();
            cases.push(format!("{digits}e{}", rng.gen_range(-60..40)));
        }
        for decimal in cases {
            let q = q_parse(&decimal).expect("test input parses");
            let want: f32 = decimal.parse().expect("std parses");
            let got = q_to_f32(&q);
            assert_eq!(
                got.to_bits(),
                want.to_bits(),
                "{decimal}: got {got:e}, want {want:e}"
            );
        }
        // 1 + 2^-24 + 2^-60 is just above the halfway point between two
        // floats; through f64 it would first round to the halfway point and
        // then to even (1).
        let q = Q::one()
            + Q::new(BigInt::one(), BigInt::one() << 24u32)
            + Q::new(BigInt::one(), BigInt::one() << 60u32);
        assert_eq!(q_to_f32(&q), 1.0 + f32::EPSILON);
        assert_eq!(q_to_f64(&q) as f32, 1.0);
    }

    #[test]
    fn ties_go_to_even() {
        // 1 + 2^-53 is halfway between 1 and the next double: even is 1.
        let one = Q::one();
        let tiny = Q::new(BigInt::one(), BigInt::one() << 53u32);
        assert_eq!(q_to_f64(&(&one + &tiny)), 1.0);
        // 1 + 3 * 2^-53 is halfway between 1 + 2^-52 and 1 + 2^-51: even is the latter.
        let three = Q::from_integer(BigInt::from(3)) * &tiny;
        assert_eq!(q_to_f64(&(&one + &three)), 1.0 + 2.0 * f64::EPSILON);
        // Just above the halfway point rounds up.
        let above = &tiny + Q::new(BigInt::one(), BigInt::one() << 200u32);
        assert_eq!(q_to_f64(&(&one + &above)), 1.0 + f64::EPSILON);
    }

    #[test]
    fn huge_denominators_are_not_nan() {
        // Both parts overflow f64, the quotient is 1/3.
        let big = BigInt::from(10).pow(400u32);
        let q = Q::new(&big * BigInt::from(1), &big * BigInt::from(3));
        assert_eq!(q_to_f64(&q), 1.0 / 3.0);
        let q = Q::new(BigInt::one() + &big, BigInt::from(3) * &big);
        assert_eq!(q_to_f64(&q), 1.0 / 3.0);
    }
}
