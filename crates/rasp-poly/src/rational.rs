//! Small helpers for exact rationals: parsing, printing, rounding from f64.

use crate::Q;
use num_bigint::BigInt;
use num_traits::{FromPrimitive, Zero};

/// The integer `k` as a rational.
pub fn q_int(k: i64) -> Q {
    Q::from_integer(BigInt::from(k))
}

/// `p/q` (or `p`) as a string, the form used in every JSON file of rasp.
pub fn q_to_string(q: &Q) -> String {
    if q.is_integer() {
        q.numer().to_string()
    } else {
        format!("{}/{}", q.numer(), q.denom())
    }
}

/// Parses `p/q`, `p` or a decimal like `-1.25e-3` exactly; `None` if malformed.
pub fn q_parse(s: &str) -> Option<Q> {
    let s = s.trim();
    if let Some((n, d)) = s.split_once('/') {
        let n: BigInt = n.trim().parse().ok()?;
        let d: BigInt = d.trim().parse().ok()?;
        if d.is_zero() {
            return None;
        }
        return Some(Q::new(n, d));
    }
    let (mant, exp) = match s.find(['e', 'E']) {
        Some(k) => (&s[..k], s[k + 1..].parse::<i32>().ok()?),
        None => (s, 0),
    };
    let (neg, mant) = match mant.strip_prefix('-') {
        Some(m) => (true, m),
        None => (false, mant.strip_prefix('+').unwrap_or(mant)),
    };
    let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
    if int.is_empty() && frac.is_empty() {
        return None;
    }
    if !int.chars().chain(frac.chars()).all(|c| c.is_ascii_digit()) || exp.unsigned_abs() > 10_000 {
        return None;
    }
    let digits: BigInt = format!("0{int}{frac}").parse().ok()?;
    let scale = exp - frac.len() as i32;
    let ten = BigInt::from(10);
    let mut q = if scale >= 0 {
        Q::from_integer(digits * num_traits::pow(ten, scale as usize))
    } else {
        Q::new(digits, num_traits::pow(ten, (-scale) as usize))
    };
    if neg {
        q = -q;
    }
    Some(q)
}

/// Rounds `x` to the nearest multiple of `1/denominator`; `None` for non-finite `x`.
pub fn q_from_f64_rounded(x: f64, denominator: u64) -> Option<Q> {
    if !x.is_finite() {
        return None;
    }
    let scaled = (x * denominator as f64).round();
    let n = BigInt::from_f64(scaled)?;
    Some(Q::new(n, BigInt::from(denominator)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_print() {
        for (text, want) in [
            ("9.81", "981/100"),
            ("-3/7", "-3/7"),
            ("1/3", "1/3"),
            ("2", "2"),
            ("1e-3", "1/1000"),
            ("-.5", "-1/2"),
            ("6/4", "3/2"),
        ] {
            assert_eq!(q_to_string(&q_parse(text).unwrap()), want, "{text}");
        }
        for bad in ["", "1/0", "a", "1.2.3", "--1", "."] {
            assert!(q_parse(bad).is_none(), "{bad}");
        }
        assert_eq!(
            q_to_string(&q_from_f64_rounded(0.123456, 1000).unwrap()),
            "123/1000"
        );
        assert!(q_from_f64_rounded(f64::NAN, 10).is_none());
    }
}
