//! Every exact constant of a law must survive the conversion to `f64`: a
//! coefficient that rounds to infinity (or a nonzero one that rounds to
//! zero) would make the generated code compute something other than the
//! certified law, so lowering refuses it and names it.

use num_traits::Zero;
use rasp_cas::{Id, Node};
use rasp_poly::{Poly, Q, q_to_string};

use crate::error::CodegenError;
use crate::law::ControlLaw;
use crate::precision::Precision;

/// Checks every constant of `law`'s expressions and polynomials.
pub fn check_constants(law: &ControlLaw, precision: Precision) -> Result<(), CodegenError> {
    let a: Vec<Id> = law.a.iter().flatten().copied().collect();
    for (part, ids) in [
        ("the chain coordinates eta(x)", &law.eta[..]),
        ("the decoupling matrix A(x)", &a[..]),
        ("the drift alpha(x)", &law.alpha[..]),
    ] {
        for id in law.cas.reachable(ids) {
            let constants: Vec<&Q> = match law.cas.node(id) {
                Node::Const(q) => vec![q],
                Node::Sum { constant, terms } => std::iter::once(constant)
                    .chain(terms.iter().map(|(c, _)| c))
                    .collect(),
                Node::Prod { coeff, .. } => vec![coeff],
                _ => Vec::new(),
            };
            for q in constants {
                fits(part, q, precision)?;
            }
        }
    }
    for (i, v) in law.v.iter().enumerate() {
        poly_fits(&format!("the top value v{}", i + 1), v, precision)?;
    }
    poly_fits("the certificate Psi", &law.certificate, precision)
}

fn poly_fits(part: &str, p: &Poly, precision: Precision) -> Result<(), CodegenError> {
    p.terms().try_for_each(|(_, c)| fits(part, c, precision))
}

fn fits(part: &str, q: &Q, precision: Precision) -> Result<(), CodegenError> {
    let x = precision.of_q(q);
    if x.is_finite() && (x != 0.0 || q.is_zero()) {
        return Ok(());
    }
    Err(CodegenError::ConstantOutOfRange {
        format: precision.c_type(),
        part: part.to_string(),
        value: short_text(q),
        rounds_to: if x.is_finite() { "0" } else { "infinity" },
    })
}

/// The rational as written when short, else its order of magnitude.
fn short_text(q: &Q) -> String {
    let exact = q_to_string(q);
    if exact.len() <= 40 {
        return exact;
    }
    let bits = q.numer().bits() as f64 - q.denom().bits() as f64;
    let sign = if q.numer() < &Zero::zero() { "-" } else { "" };
    format!("{sign}about 10^{:.0}", bits * std::f64::consts::LOG10_2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rasp_poly::q_parse;

    #[test]
    fn huge_and_tiny_constants_are_named() {
        let big = q_parse(&format!("1{}", "0".repeat(1000))).unwrap();
        let err = fits("the drift alpha(x)", &big, Precision::Double).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("about 10^1000"), "{text}");
        assert!(text.contains("the drift alpha(x)"), "{text}");
        assert!(text.contains("infinity"), "{text}");
        let tiny = q_parse(&format!("1/1{}", "0".repeat(400))).unwrap();
        let err = fits("v1", &tiny, Precision::Double).unwrap_err();
        assert!(err.to_string().contains("rounds to 0"), "{err}");
        assert!(fits("x", &q_parse("-3/7").unwrap(), Precision::Double).is_ok());
        assert!(fits("x", &Q::zero(), Precision::Double).is_ok());
        // 1e39 fits a double but not a float.
        let e39 = q_parse("1e39").unwrap();
        assert!(fits("x", &e39, Precision::Double).is_ok());
        let err = fits("x", &e39, Precision::Single).unwrap_err();
        assert!(err.to_string().contains("does not fit a float"), "{err}");
    }
}
