//! Exact certificates: the program's constraints as affine data, rational
//! values of every decision variable and every Gram matrix, and a verifier
//! that re-derives everything from those.

use crate::ldl::{LdlError, check_psd};
use crate::program::ScalarKind;
use num_traits::{Signed, Zero};
use rasp_poly::{Poly, Q, q_parse, q_to_string};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::HashMap;
use thiserror::Error;

/// Serde of rationals as strings `"-3/7"`.
mod q_str {
    use super::*;
    pub fn serialize<S: Serializer>(q: &Q, s: S) -> Result<S::Ok, S::Error> {
        q_to_string(q).serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Q, D::Error> {
        let t = String::deserialize(d)?;
        q_parse(&t).ok_or_else(|| serde::de::Error::custom(format!("not a rational number: {t:?}")))
    }
}

/// Serde of rational matrices as rows of strings.
mod q_mat {
    use super::*;
    pub fn serialize<S: Serializer>(m: &[Vec<Q>], s: S) -> Result<S::Ok, S::Error> {
        let rows: Vec<Vec<String>> = m
            .iter()
            .map(|r| r.iter().map(q_to_string).collect())
            .collect();
        rows.serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Vec<Q>>, D::Error> {
        let rows = Vec::<Vec<String>>::deserialize(d)?;
        rows.into_iter()
            .map(|r| {
                r.into_iter()
                    .map(|t| {
                        q_parse(&t).ok_or_else(|| {
                            serde::de::Error::custom(format!("not a rational number: {t:?}"))
                        })
                    })
                    .collect()
            })
            .collect()
    }
}

/// How a decision variable gets its value.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CertValue {
    /// A free scalar with its rational value.
    Free(#[serde(with = "q_str")] Q),
    /// Entry `(i, j)` of the Gram matrix of SOS variable `gram`.
    Gram {
        /// Index into [`Certificate::sos_variables`].
        gram: usize,
        /// Row.
        i: usize,
        /// Column.
        j: usize,
    },
}

/// One decision variable.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CertVar {
    /// Name given when it was created.
    pub name: String,
    /// Its value.
    pub value: CertValue,
}

/// An SOS variable: a basis and a Gram matrix that must be PSD.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CertGram {
    /// Name given when it was created.
    pub name: String,
    /// Monomial basis.
    pub basis: Vec<Vec<u32>>,
    /// The full symmetric Gram matrix.
    #[serde(with = "q_mat")]
    pub gram: Vec<Vec<Q>>,
}

/// One term `coeff * var` of a scalar affine expression.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CertTerm {
    /// Index into [`Certificate::variables`].
    pub var: usize,
    /// Coefficient.
    #[serde(with = "q_str")]
    pub coeff: Q,
}

/// A scalar affine expression.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CertExpr {
    /// Constant part.
    #[serde(with = "q_str")]
    pub constant: Q,
    /// Variable terms.
    pub terms: Vec<CertTerm>,
}

/// An affine polynomial `known + sum var * poly`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CertLinPoly {
    /// The known part.
    pub known: Poly,
    /// `(index into variables, polynomial)` pairs.
    pub terms: Vec<(usize, Poly)>,
}

/// "`p` is SOS", proved by `p == m^T Q m` with `Q` PSD.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CertSos {
    /// Name given to the constraint.
    pub name: String,
    /// The constrained polynomial.
    pub p: CertLinPoly,
    /// Monomial basis `m`.
    pub basis: Vec<Vec<u32>>,
    /// The full symmetric Gram matrix `Q`.
    #[serde(with = "q_mat")]
    pub gram: Vec<Vec<Q>>,
}

/// "`p == 0`" coefficientwise.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CertPolyEq {
    /// Name given to the constraint.
    pub name: String,
    /// The polynomial that must vanish.
    pub p: CertLinPoly,
}

/// "`expr >= 0`" or "`expr == 0`".
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CertScalar {
    /// The expression.
    pub expr: CertExpr,
    /// Which comparison with zero.
    pub kind: ScalarKind,
}

/// An exact, self-contained certificate of an SOS program's feasibility.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Certificate {
    /// Format tag.
    pub format: String,
    /// Number of polynomial variables.
    pub nvars: usize,
    /// The rounding denominator that produced it (information only).
    pub denominator: u64,
    /// Every decision variable.
    pub variables: Vec<CertVar>,
    /// SOS variables (Gram matrices used inside other constraints).
    pub sos_variables: Vec<CertGram>,
    /// SOS constraints.
    pub sos_constraints: Vec<CertSos>,
    /// Polynomial equalities.
    pub poly_equalities: Vec<CertPolyEq>,
    /// Scalar constraints.
    pub scalar_constraints: Vec<CertScalar>,
}

/// The format tag of this version.
pub const FORMAT: &str = "rasp-sos certificate v1";

/// Why a certificate does not check.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum VerifyError {
    /// Structure is inconsistent (sizes, indices, tags).
    #[error("malformed certificate: {0}")]
    Malformed(String),
    /// A Gram matrix is not positive semidefinite.
    #[error("Gram matrix of {what} is not PSD: {error}")]
    NotPsd {
        /// Which SOS variable or constraint.
        what: String,
        /// The failing pivot.
        error: LdlError,
    },
    /// `m^T Q m` differs from the polynomial at a monomial.
    #[error("{what}: coefficient of {monomial:?} misses the Gram matrix's by {residual}")]
    Mismatch {
        /// Which SOS constraint.
        what: String,
        /// The monomial.
        monomial: Vec<u32>,
        /// Coefficient of the constrained polynomial minus that of `m^T Q m`.
        residual: Q,
    },
    /// A polynomial equality does not hold.
    #[error("{what}: coefficient of {monomial:?} is {value}, not 0")]
    PolyEquality {
        /// Which equality.
        what: String,
        /// The monomial.
        monomial: Vec<u32>,
        /// Its coefficient.
        value: Q,
    },
    /// A scalar constraint does not hold.
    #[error("scalar constraint #{index} ({kind:?}) evaluates to {value}")]
    Scalar {
        /// Position in the list.
        index: usize,
        /// Which comparison.
        kind: ScalarKind,
        /// Value of the expression.
        value: Q,
    },
}

/// Error reading a certificate.
#[derive(Debug, Error)]
#[error("certificate JSON: {0}")]
pub struct JsonError(#[from] serde_json::Error);

impl Certificate {
    /// Pretty JSON text.
    pub fn to_json_string(&self) -> String {
        // Serialising plain data with string keys cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Parses JSON text (no checking beyond the structure; see [`verify`]).
    pub fn from_json_str(s: &str) -> Result<Certificate, JsonError> {
        Ok(serde_json::from_str(s)?)
    }

    /// Value of a variable by name, if it is a free scalar.
    pub fn value_of(&self, name: &str) -> Option<&Q> {
        self.variables
            .iter()
            .find(|v| v.name == name)
            .and_then(|v| match &v.value {
                CertValue::Free(q) => Some(q),
                CertValue::Gram { .. } => None,
            })
    }
}

fn malformed(s: impl Into<String>) -> VerifyError {
    VerifyError::Malformed(s.into())
}

fn check_matrix(
    what: &str,
    nvars: usize,
    basis: &[Vec<u32>],
    q: &[Vec<Q>],
) -> Result<(), VerifyError> {
    if basis.iter().any(|m| m.len() != nvars) {
        return Err(malformed(format!("{what}: basis monomial of wrong length")));
    }
    if q.len() != basis.len() || q.iter().any(|r| r.len() != basis.len()) {
        return Err(malformed(format!(
            "{what}: Gram matrix is not {0} by {0}",
            basis.len()
        )));
    }
    Ok(())
}

fn eval_linpoly(
    what: &str,
    nvars: usize,
    p: &CertLinPoly,
    values: &[Q],
) -> Result<Poly, VerifyError> {
    if p.known.nvars() != nvars {
        return Err(malformed(format!(
            "{what}: polynomial in wrong number of variables"
        )));
    }
    let mut out = p.known.clone();
    for (v, q) in &p.terms {
        let x = values
            .get(*v)
            .ok_or_else(|| malformed(format!("{what}: unknown variable #{v}")))?;
        if q.nvars() != nvars {
            return Err(malformed(format!(
                "{what}: polynomial in wrong number of variables"
            )));
        }
        out += q.scale(x);
    }
    Ok(out)
}

/// `m^T Q m` exactly.
pub(crate) fn gram_poly(nvars: usize, basis: &[Vec<u32>], q: &[Vec<Q>]) -> Poly {
    let mut acc: HashMap<Vec<u32>, Q> = HashMap::new();
    for (i, mi) in basis.iter().enumerate() {
        for (j, mj) in basis.iter().enumerate() {
            if q[i][j].is_zero() {
                continue;
            }
            let e: Vec<u32> = mi.iter().zip(mj).map(|(a, b)| a + b).collect();
            *acc.entry(e).or_insert_with(Q::zero) += &q[i][j];
        }
    }
    Poly::from_terms(nvars, acc)
}

/// Re-checks a certificate from scratch, in exact arithmetic.
pub fn verify(cert: &Certificate) -> Result<(), VerifyError> {
    if cert.format != FORMAT {
        return Err(malformed(format!("unknown format {:?}", cert.format)));
    }
    let n = cert.nvars;
    for g in &cert.sos_variables {
        check_matrix(&g.name, n, &g.basis, &g.gram)?;
    }
    let mut values = Vec::with_capacity(cert.variables.len());
    for v in &cert.variables {
        values.push(match &v.value {
            CertValue::Free(q) => q.clone(),
            CertValue::Gram { gram, i, j } => cert
                .sos_variables
                .get(*gram)
                .and_then(|g| g.gram.get(*i))
                .and_then(|r| r.get(*j))
                .cloned()
                .ok_or_else(|| malformed(format!("variable {}: no such Gram entry", v.name)))?,
        });
    }
    for g in &cert.sos_variables {
        check_psd(&g.gram).map_err(|error| VerifyError::NotPsd {
            what: format!("SOS variable {}", g.name),
            error,
        })?;
    }
    for c in &cert.sos_constraints {
        let what = format!("SOS constraint {}", c.name);
        check_matrix(&what, n, &c.basis, &c.gram)?;
        let p = eval_linpoly(&what, n, &c.p, &values)?;
        let diff = &p - &gram_poly(n, &c.basis, &c.gram);
        if let Some((e, r)) = diff.terms().next() {
            return Err(VerifyError::Mismatch {
                what,
                monomial: e.to_vec(),
                residual: r.clone(),
            });
        }
        check_psd(&c.gram).map_err(|error| VerifyError::NotPsd { what, error })?;
    }
    for c in &cert.poly_equalities {
        let what = format!("polynomial equality {}", c.name);
        let p = eval_linpoly(&what, n, &c.p, &values)?;
        if let Some((e, v)) = p.terms().next() {
            return Err(VerifyError::PolyEquality {
                what,
                monomial: e.to_vec(),
                value: v.clone(),
            });
        }
    }
    for (index, s) in cert.scalar_constraints.iter().enumerate() {
        let mut value = s.expr.constant.clone();
        for t in &s.expr.terms {
            let x = values.get(t.var).ok_or_else(|| {
                malformed(format!(
                    "scalar constraint #{index}: unknown variable #{}",
                    t.var
                ))
            })?;
            value += &t.coeff * x;
        }
        let ok = match s.kind {
            ScalarKind::NonNeg => !value.is_negative(),
            ScalarKind::Zero => value.is_zero(),
        };
        if !ok {
            return Err(VerifyError::Scalar {
                index,
                kind: s.kind,
                value,
            });
        }
    }
    Ok(())
}
