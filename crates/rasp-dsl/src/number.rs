//! Exact numbers: decimal literals to rationals, and constant arithmetic
//! with size limits so that folding can neither hang nor exhaust memory.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};

/// Most digits accepted in one literal.
pub const MAX_LITERAL_DIGITS: usize = 1000;
/// Largest `|e|` accepted in a literal's `e` exponent.
pub const MAX_LITERAL_EXPONENT: i64 = 1000;
/// Largest `|n|` accepted in a power `x^n`.
pub const MAX_POWER: i64 = 10_000;
/// Largest constant (bits of numerator plus denominator) folding may build.
pub const MAX_CONSTANT_BITS: u64 = 100_000;

/// Why a constant computation was refused.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NumberError {
    /// The literal has too many digits or too large an exponent.
    #[error(
        "number literal too large (at most {MAX_LITERAL_DIGITS} digits and exponent {MAX_LITERAL_EXPONENT})"
    )]
    LiteralTooLarge,
    /// The text is not a decimal literal.
    #[error("malformed number `{0}`")]
    Malformed(String),
    /// A result would exceed [`MAX_CONSTANT_BITS`].
    #[error("constant too large: the result would need more than {MAX_CONSTANT_BITS} bits")]
    TooLarge,
    /// Division by zero (including `0^-n`).
    #[error("division by zero")]
    DivisionByZero,
}

/// Converts a decimal literal (`9.81`, `.5`, `1e-3`) to an exact rational.
pub fn parse_decimal(text: &str) -> Result<BigRational, NumberError> {
    let (mantissa, exponent) = match text.find(['e', 'E']) {
        Some(i) => (&text[..i], Some(&text[i + 1..])),
        None => (text, None),
    };
    let (int_part, frac_part) = match mantissa.find('.') {
        Some(i) => (&mantissa[..i], &mantissa[i + 1..]),
        None => (mantissa, ""),
    };
    let digits = int_part.len() + frac_part.len();
    if digits == 0
        || !int_part.bytes().all(|b| b.is_ascii_digit())
        || !frac_part.bytes().all(|b| b.is_ascii_digit())
    {
        return Err(NumberError::Malformed(text.to_string()));
    }
    if digits > MAX_LITERAL_DIGITS {
        return Err(NumberError::LiteralTooLarge);
    }
    let mut exp10: i64 = -(frac_part.len() as i64);
    if let Some(e) = exponent {
        let (negative, body) = match e.as_bytes().first() {
            Some(b'-') => (true, &e[1..]),
            Some(b'+') => (false, &e[1..]),
            _ => (false, e),
        };
        if body.is_empty() || !body.bytes().all(|b| b.is_ascii_digit()) {
            return Err(NumberError::Malformed(text.to_string()));
        }
        let trimmed = body.trim_start_matches('0');
        if trimmed.len() > 6 {
            return Err(NumberError::LiteralTooLarge);
        }
        let value: i64 = trimmed.parse().unwrap_or(0);
        if value > MAX_LITERAL_EXPONENT {
            return Err(NumberError::LiteralTooLarge);
        }
        exp10 += if negative { -value } else { value };
    }
    let all_digits = format!("{int_part}{frac_part}");
    let mantissa: BigInt = all_digits
        .parse()
        .map_err(|_| NumberError::Malformed(text.to_string()))?;
    let ten_power = num_traits::pow(BigInt::from(10u32), exp10.unsigned_abs() as usize);
    Ok(if exp10 >= 0 {
        BigRational::from_integer(mantissa * ten_power)
    } else {
        BigRational::new(mantissa, ten_power)
    })
}

/// Bits of numerator plus denominator.
pub fn bits(q: &BigRational) -> u64 {
    q.numer().bits() + q.denom().bits()
}

fn checked(q: BigRational) -> Result<BigRational, NumberError> {
    if bits(&q) > MAX_CONSTANT_BITS {
        Err(NumberError::TooLarge)
    } else {
        Ok(q)
    }
}

/// `a + b` within the size limit.
pub fn add(a: &BigRational, b: &BigRational) -> Result<BigRational, NumberError> {
    checked(a + b)
}

/// `a - b` within the size limit.
pub fn sub(a: &BigRational, b: &BigRational) -> Result<BigRational, NumberError> {
    checked(a - b)
}

/// `a * b` within the size limit, refused before the work when it cannot fit.
pub fn mul(a: &BigRational, b: &BigRational) -> Result<BigRational, NumberError> {
    if bits(a) + bits(b) > 2 * MAX_CONSTANT_BITS + 4 {
        return Err(NumberError::TooLarge);
    }
    checked(a * b)
}

/// `a / b` within the size limit.
pub fn div(a: &BigRational, b: &BigRational) -> Result<BigRational, NumberError> {
    if b.is_zero() {
        return Err(NumberError::DivisionByZero);
    }
    if bits(a) + bits(b) > 2 * MAX_CONSTANT_BITS + 4 {
        return Err(NumberError::TooLarge);
    }
    checked(a / b)
}

/// `a^n` within the size limit (the caller has capped `|n|`).
pub fn pow(a: &BigRational, n: i64) -> Result<BigRational, NumberError> {
    if n < 0 && a.is_zero() {
        return Err(NumberError::DivisionByZero);
    }
    // |0|, |1| stay small whatever n is; otherwise the result has about
    // bits(a) * |n| bits, which we refuse before computing.
    let trivial = a.is_zero() || a.abs().is_one();
    if !trivial && (bits(a).saturating_sub(1)).saturating_mul(n.unsigned_abs()) > MAX_CONSTANT_BITS
    {
        return Err(NumberError::TooLarge);
    }
    let e = n.unsigned_abs() as usize;
    let value = BigRational::new(
        num_traits::pow(a.numer().clone(), e),
        num_traits::pow(a.denom().clone(), e),
    );
    checked(if n < 0 { value.recip() } else { value })
}

/// The value as an `i64` when it is an integer that fits.
pub fn to_integer(q: &BigRational) -> Option<i64> {
    if q.is_integer() {
        q.numer().to_i64()
    } else {
        None
    }
}

/// Text of a rational: `3`, `-1/2`.
pub fn format_rational(q: &BigRational) -> String {
    if q.denom().is_one() {
        q.numer().to_string()
    } else {
        format!("{}/{}", q.numer(), q.denom())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64, d: i64) -> BigRational {
        BigRational::new(n.into(), d.into())
    }

    fn check(text: &str, expect: Result<BigRational, NumberError>) {
        assert_eq!(parse_decimal(text), expect, "literal {text}");
    }

    #[test]
    fn decimals_are_exact() {
        check("9.81", Ok(q(981, 100)));
        check("0.02", Ok(q(1, 50)));
        check(".5", Ok(q(1, 2)));
        check("4.", Ok(q(4, 1)));
        check("1e-3", Ok(q(1, 1000)));
        check("2.5E+2", Ok(q(250, 1)));
        check("007", Ok(q(7, 1)));
        check("1e0000000000000000001", Ok(q(10, 1)));
        check(&"9".repeat(1001), Err(NumberError::LiteralTooLarge));
        check("1e1001", Err(NumberError::LiteralTooLarge));
        check("1e99999999999999999999", Err(NumberError::LiteralTooLarge));
        check("1e", Err(NumberError::Malformed("1e".into())));
    }

    #[test]
    fn powers_are_bounded() {
        assert_eq!(pow(&q(2, 3), -2), Ok(q(9, 4)));
        assert_eq!(pow(&q(-1, 1), 10_000), Ok(q(1, 1)));
        assert_eq!(pow(&q(0, 1), -1), Err(NumberError::DivisionByZero));
        assert_eq!(pow(&q(1 << 20, 1), 10_000), Err(NumberError::TooLarge));
        assert_eq!(pow(&q(3, 1 << 20), -10_000), Err(NumberError::TooLarge));
        assert_eq!(pow(&q(2, 1), 1000).map(|v| bits(&v)), Ok(1002));
    }
}
