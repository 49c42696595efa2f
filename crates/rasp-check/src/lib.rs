//! rasp-check: a small checker of the exact SOS certificates rasp writes
//! (format `rasp-sos certificate v1`), sharing no code with rasp-poly,
//! rasp-sos or rasp-cas.
//!
//! **Trusted:** serde_json (reading the JSON text into a tree), num-bigint
//! and num-rational (exact integer and rational arithmetic), the Rust
//! compiler and its standard library. Nothing else: polynomials, the Gram
//! products and the LDL^T are written out below.
//!
//! **Checked:** the format tag; every rational (`p` or `p/q`, `q != 0`);
//! every index (variables, Gram entries) in range; every monomial of the
//! right length, its exponents at most [`MAX_EXPONENT`] (so no sum of two
//! wraps around); no duplicate monomial in a basis or a polynomial; every
//! Gram matrix square, of the basis's size, symmetric and positive
//! semidefinite by an exact LDL^T (a zero pivot needs a zero row); each SOS
//! constraint's affine polynomial `known + sum value(var) * poly`, evaluated
//! exactly, equal to `m^T Q m` coefficient by coefficient; each polynomial
//! equality identically zero; each scalar constraint `>= 0` or `== 0`.
//!
//! **Not checked here:** what the constraints mean. That each polynomial is
//! the one a model asks for is `rasp verify`'s job; this crate only proves
//! that the stated algebra holds.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{Signed, Zero};
use serde_json::Value;
use std::collections::btree_map::Entry;
use std::collections::{BTreeMap, HashSet};
use std::fmt;

/// An exact rational.
pub type Q = BigRational;
/// A sparse polynomial: exponent vector to nonzero coefficient.
pub type Poly = BTreeMap<Vec<u32>, Q>;

/// The format tag this checker reads.
pub const FORMAT: &str = "rasp-sos certificate v1";

/// Why a certificate is rejected; each renders as one sentence.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CheckError {
    /// The JSON is not a well-formed certificate (`at` is a path into it).
    Malformed {
        /// Where, as `a.b[3].c`.
        at: String,
        /// What is wrong.
        why: String,
    },
    /// A Gram matrix is not positive semidefinite.
    NotPsd {
        /// Which SOS variable or constraint.
        what: String,
        /// Row of the failing pivot.
        row: usize,
        /// The failure.
        why: String,
    },
    /// An SOS constraint's polynomial differs from `m^T Q m`.
    Identity {
        /// Which SOS constraint.
        what: String,
        /// The monomial where they differ.
        monomial: Vec<u32>,
        /// Polynomial coefficient minus Gram coefficient.
        residual: Q,
    },
    /// A polynomial equality does not hold.
    Equality {
        /// Which equality.
        what: String,
        /// A monomial with a nonzero coefficient.
        monomial: Vec<u32>,
        /// The coefficient.
        value: Q,
    },
    /// A scalar constraint does not hold.
    Scalar {
        /// Position in the list.
        index: usize,
        /// The value of its expression.
        value: Q,
        /// `>=0` or `==0`.
        kind: String,
    },
}

impl fmt::Display for CheckError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CheckError::Malformed { at, why } => write!(f, "malformed certificate at {at}: {why}"),
            CheckError::NotPsd { what, row, why } => write!(
                f,
                "the Gram matrix of {what} is not positive semidefinite ({why} at row {row})"
            ),
            CheckError::Identity {
                what,
                monomial,
                residual,
            } => write!(
                f,
                "SOS constraint {what} is not m^T Q m: the coefficient of {monomial:?} differs by {residual}"
            ),
            CheckError::Equality {
                what,
                monomial,
                value,
            } => write!(
                f,
                "polynomial equality {what} fails: the coefficient of {monomial:?} is {value}"
            ),
            CheckError::Scalar { index, value, kind } => {
                write!(
                    f,
                    "scalar constraint #{index} ({kind}) evaluates to {value}"
                )
            }
        }
    }
}

impl std::error::Error for CheckError {}

/// What a certificate that checks contains.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Summary {
    /// Number of polynomial variables.
    pub nvars: usize,
    /// SOS variables (multipliers), each proved PSD.
    pub sos_variables: usize,
    /// SOS constraints, each an identity with a PSD Gram matrix.
    pub sos_constraints: usize,
    /// Polynomial equalities.
    pub poly_equalities: usize,
    /// Scalar constraints.
    pub scalar_constraints: usize,
}

fn bad(at: &str, why: impl Into<String>) -> CheckError {
    CheckError::Malformed {
        at: at.to_string(),
        why: why.into(),
    }
}

fn get<'a>(v: &'a Value, at: &str, key: &str) -> Result<&'a Value, CheckError> {
    v.get(key)
        .ok_or_else(|| bad(at, format!("missing field {key:?}")))
}

fn array<'a>(v: &'a Value, at: &str) -> Result<&'a [Value], CheckError> {
    v.as_array()
        .map(Vec::as_slice)
        .ok_or_else(|| bad(at, "expected an array"))
}

fn index(v: &Value, at: &str) -> Result<usize, CheckError> {
    v.as_u64()
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(|| bad(at, "expected a nonnegative integer"))
}

fn text<'a>(v: &'a Value, at: &str) -> Result<&'a str, CheckError> {
    v.as_str().ok_or_else(|| bad(at, "expected a string"))
}

/// Parses `p` or `p/q` (`q != 0`) exactly.
pub fn rational(v: &Value, at: &str) -> Result<Q, CheckError> {
    let s = text(v, at)?;
    let int = |t: &str| {
        t.parse::<BigInt>()
            .map_err(|_| bad(at, format!("not a rational number: {s:?}")))
    };
    match s.split_once('/') {
        None => Ok(Q::from_integer(int(s)?)),
        Some((n, d)) => {
            let d = int(d)?;
            if d.is_zero() {
                return Err(bad(at, format!("zero denominator in {s:?}")));
            }
            Ok(Q::new(int(n)?, d))
        }
    }
}

/// The largest exponent read: sums of two never overflow `u32`, so the
/// product of two basis monomials is never computed wrong.
pub const MAX_EXPONENT: u32 = 1 << 20;

fn monomial(v: &Value, nvars: usize, at: &str) -> Result<Vec<u32>, CheckError> {
    let e = array(v, at)?
        .iter()
        .map(|x| {
            x.as_u64()
                .and_then(|n| u32::try_from(n).ok())
                .filter(|n| *n <= MAX_EXPONENT)
                .ok_or_else(|| {
                    bad(
                        at,
                        format!("exponent is not an integer from 0 to {MAX_EXPONENT}"),
                    )
                })
        })
        .collect::<Result<Vec<u32>, _>>()?;
    if e.len() != nvars {
        return Err(bad(
            at,
            format!("monomial of length {}, expected {nvars}", e.len()),
        ));
    }
    Ok(e)
}

fn basis(v: &Value, nvars: usize, at: &str) -> Result<Vec<Vec<u32>>, CheckError> {
    let mut seen = HashSet::new();
    let mut out = Vec::new();
    for (k, m) in array(v, at)?.iter().enumerate() {
        let e = monomial(m, nvars, &format!("{at}[{k}]"))?;
        if !seen.insert(e.clone()) {
            return Err(bad(at, format!("duplicate basis monomial {e:?}")));
        }
        out.push(e);
    }
    Ok(out)
}

fn matrix(v: &Value, side: usize, at: &str) -> Result<Vec<Vec<Q>>, CheckError> {
    let rows = array(v, at)?;
    if rows.len() != side {
        return Err(bad(at, format!("{} rows, expected {side}", rows.len())));
    }
    rows.iter()
        .enumerate()
        .map(|(i, r)| {
            let r = array(r, &format!("{at}[{i}]"))?;
            if r.len() != side {
                return Err(bad(
                    at,
                    format!("row {i} has {} entries, not {side}", r.len()),
                ));
            }
            r.iter()
                .enumerate()
                .map(|(j, x)| rational(x, &format!("{at}[{i}][{j}]")))
                .collect()
        })
        .collect()
}

fn add_term(p: &mut Poly, e: Vec<u32>, c: &Q) {
    match p.entry(e) {
        Entry::Vacant(v) if !c.is_zero() => {
            v.insert(c.clone());
        }
        Entry::Vacant(_) => {}
        Entry::Occupied(mut o) => {
            *o.get_mut() += c;
            if o.get().is_zero() {
                o.remove();
            }
        }
    }
}

fn poly(v: &Value, nvars: usize, at: &str) -> Result<Poly, CheckError> {
    if index(get(v, at, "nvars")?, at)? != nvars {
        return Err(bad(at, format!("polynomial not in {nvars} variables")));
    }
    let mut p = Poly::new();
    for (k, t) in array(get(v, at, "terms")?, at)?.iter().enumerate() {
        let at = format!("{at}.terms[{k}]");
        let pair = array(t, &at)?;
        if pair.len() != 2 {
            return Err(bad(&at, "a term is [monomial, coefficient]"));
        }
        let e = monomial(&pair[0], nvars, &at)?;
        if p.contains_key(&e) {
            return Err(bad(&at, format!("monomial {e:?} appears twice")));
        }
        let c = rational(&pair[1], &at)?;
        if !c.is_zero() {
            p.insert(e, c);
        }
    }
    Ok(p)
}

/// `known + sum values[var] * poly`, exactly.
fn affine_poly(v: &Value, nvars: usize, values: &[Q], at: &str) -> Result<Poly, CheckError> {
    let mut p = poly(get(v, at, "known")?, nvars, &format!("{at}.known"))?;
    for (k, t) in array(get(v, at, "terms")?, at)?.iter().enumerate() {
        let at = format!("{at}.terms[{k}]");
        let pair = array(t, &at)?;
        if pair.len() != 2 {
            return Err(bad(&at, "a term is [variable, polynomial]"));
        }
        let x = values
            .get(index(&pair[0], &at)?)
            .ok_or_else(|| bad(&at, "variable index out of range"))?;
        for (e, c) in poly(&pair[1], nvars, &at)? {
            add_term(&mut p, e, &(c * x));
        }
    }
    Ok(p)
}

/// `m^T Q m`, exactly.
pub fn gram_poly(basis: &[Vec<u32>], q: &[Vec<Q>]) -> Poly {
    let mut p = Poly::new();
    for (i, mi) in basis.iter().enumerate() {
        for (j, mj) in basis.iter().enumerate() {
            if !q[i][j].is_zero() {
                let e = mi.iter().zip(mj).map(|(a, b)| a + b).collect();
                add_term(&mut p, e, &q[i][j]);
            }
        }
    }
    p
}

/// Proves `q` symmetric positive semidefinite by LDL^T without pivoting:
/// the Schur complements of a PSD matrix are PSD, and a PSD matrix with a
/// zero diagonal entry has a zero row there. Returns `(row, why)` on failure.
pub fn check_psd(q: &[Vec<Q>]) -> Result<(), (usize, String)> {
    let n = q.len();
    if let Some(i) = q.iter().position(|r| r.len() != n) {
        return Err((i, "the matrix is not square".into()));
    }
    for (i, row) in q.iter().enumerate() {
        if let Some(j) = (i + 1..n).find(|&j| row[j] != q[j][i]) {
            return Err((i, format!("entry ({i}, {j}) differs from ({j}, {i})")));
        }
    }
    let mut a: Vec<Vec<Q>> = q.to_vec();
    for k in 0..n {
        let d = a[k][k].clone();
        if d.is_negative() {
            return Err((k, format!("negative pivot {d}")));
        }
        if d.is_zero() {
            if let Some(j) = (k + 1..n).find(|&j| !a[k][j].is_zero()) {
                return Err((k, format!("zero pivot with nonzero entry in column {j}")));
            }
            continue;
        }
        // Row i of the Schur complement: a[i] -= (a[i][k] / d) a[k], columns > k.
        let (done, rest) = a.split_at_mut(k + 1);
        let pivot_row = &done[k];
        for row in rest {
            if row[k].is_zero() {
                continue;
            }
            let f = &row[k] / &d;
            for (x, p) in row.iter_mut().zip(pivot_row).skip(k + 1) {
                *x -= &f * p;
            }
        }
    }
    Ok(())
}

struct Gram {
    basis: Vec<Vec<u32>>,
    q: Vec<Vec<Q>>,
}

fn gram(v: &Value, nvars: usize, at: &str) -> Result<(String, Gram), CheckError> {
    let name = text(get(v, at, "name")?, at)?.to_string();
    let basis = basis(get(v, at, "basis")?, nvars, &format!("{at}.basis"))?;
    let q = matrix(get(v, at, "gram")?, basis.len(), &format!("{at}.gram"))?;
    Ok((name, Gram { basis, q }))
}

fn psd(name: &str, g: &Gram) -> Result<(), CheckError> {
    check_psd(&g.q).map_err(|(row, why)| CheckError::NotPsd {
        what: name.to_string(),
        row,
        why,
    })
}

fn values(v: &Value, grams: &[Gram]) -> Result<Vec<Q>, CheckError> {
    let list = array(get(v, "", "variables")?, "variables")?;
    let mut out = Vec::with_capacity(list.len());
    for (k, var) in list.iter().enumerate() {
        let at = format!("variables[{k}]");
        let value = get(var, &at, "value")?;
        let x = if let Some(f) = value.get("free") {
            rational(f, &format!("{at}.value.free"))?
        } else if let Some(g) = value.get("gram") {
            let at = format!("{at}.value.gram");
            let (s, i, j) = (
                index(get(g, &at, "gram")?, &at)?,
                index(get(g, &at, "i")?, &at)?,
                index(get(g, &at, "j")?, &at)?,
            );
            grams
                .get(s)
                .and_then(|g| g.q.get(i))
                .and_then(|r| r.get(j))
                .cloned()
                .ok_or_else(|| bad(&at, format!("no Gram entry ({s}, {i}, {j})")))?
        } else {
            return Err(bad(&at, "value is neither free nor a Gram entry"));
        };
        out.push(x);
    }
    Ok(out)
}

/// Checks one certificate object (already parsed JSON).
pub fn check_value(cert: &Value) -> Result<Summary, CheckError> {
    if get(cert, "", "format")?.as_str() != Some(FORMAT) {
        return Err(bad("format", format!("not {FORMAT:?}")));
    }
    let nvars = index(get(cert, "", "nvars")?, "nvars")?;
    let mut grams = Vec::new();
    for (k, g) in array(get(cert, "", "sos_variables")?, "sos_variables")?
        .iter()
        .enumerate()
    {
        let (name, g) = gram(g, nvars, &format!("sos_variables[{k}]"))?;
        psd(&format!("SOS variable {name}"), &g)?;
        grams.push(g);
    }
    let values = values(cert, &grams)?;
    let sos = array(get(cert, "", "sos_constraints")?, "sos_constraints")?;
    for (k, c) in sos.iter().enumerate() {
        let at = format!("sos_constraints[{k}]");
        let (name, g) = gram(c, nvars, &at)?;
        let what = format!("SOS constraint {name}");
        let mut diff = affine_poly(get(c, &at, "p")?, nvars, &values, &format!("{at}.p"))?;
        for (e, c) in gram_poly(&g.basis, &g.q) {
            add_term(&mut diff, e, &-c);
        }
        if let Some((e, r)) = diff.into_iter().next() {
            return Err(CheckError::Identity {
                what: name,
                monomial: e,
                residual: r,
            });
        }
        psd(&what, &g)?;
    }
    let eqs = array(get(cert, "", "poly_equalities")?, "poly_equalities")?;
    for (k, c) in eqs.iter().enumerate() {
        let at = format!("poly_equalities[{k}]");
        let name = text(get(c, &at, "name")?, &at)?.to_string();
        let p = affine_poly(get(c, &at, "p")?, nvars, &values, &format!("{at}.p"))?;
        if let Some((e, value)) = p.into_iter().next() {
            return Err(CheckError::Equality {
                what: name,
                monomial: e,
                value,
            });
        }
    }
    let scalars = array(get(cert, "", "scalar_constraints")?, "scalar_constraints")?;
    for (index_, s) in scalars.iter().enumerate() {
        let at = format!("scalar_constraints[{index_}]");
        let expr = get(s, &at, "expr")?;
        let mut value = rational(get(expr, &at, "constant")?, &format!("{at}.expr.constant"))?;
        for (k, t) in array(get(expr, &at, "terms")?, &at)?.iter().enumerate() {
            let at = format!("{at}.expr.terms[{k}]");
            let x = values
                .get(index(get(t, &at, "var")?, &at)?)
                .ok_or_else(|| bad(&at, "variable index out of range"))?;
            value += rational(get(t, &at, "coeff")?, &at)? * x;
        }
        let kind = text(get(s, &at, "kind")?, &at)?;
        let holds = match kind {
            ">=0" => !value.is_negative(),
            "==0" => value.is_zero(),
            other => return Err(bad(&at, format!("unknown kind {other:?}"))),
        };
        if !holds {
            return Err(CheckError::Scalar {
                index: index_,
                value,
                kind: kind.to_string(),
            });
        }
    }
    Ok(Summary {
        nvars,
        sos_variables: grams.len(),
        sos_constraints: sos.len(),
        poly_equalities: eqs.len(),
        scalar_constraints: scalars.len(),
    })
}

/// Checks a certificate given as JSON text.
pub fn check_str(json: &str) -> Result<Summary, CheckError> {
    let v: Value = serde_json::from_str(json).map_err(|e| bad("", format!("not JSON: {e}")))?;
    check_value(&v)
}

#[cfg(test)]
mod tests;
