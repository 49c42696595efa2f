//! Matrix algebra on lowered values: products, transpose, indexing, `det`
//! and `inv` by cofactors, all entry by entry into scalar expressions.
//!
//! An entry that a product or an inverse reads more than once is first moved
//! into a let-slot (see `Slots::share`), so nothing is ever copied into a
//! larger tree: `inv(M) * w` reads the slots of `inv(M)` and of `w`.

use num_rational::BigRational;
use num_traits::Zero;

use crate::model::Span;
use crate::value::{FoldError, Scalar, Slots, Value, sum};

/// Largest matrix side accepted.
pub const MAX_SIDE: usize = 32;
/// Largest matrix `det` and `inv` accept.
pub const MAX_INVERSE_SIDE: usize = 4;

/// Why a matrix operation failed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MatrixError {
    /// Operand shapes do not fit; the message names both.
    #[error("{0}")]
    Shape(String),
    /// The determinant is identically zero.
    #[error("the matrix is singular (its determinant is 0)")]
    Singular,
    /// Scalar arithmetic failed.
    #[error(transparent)]
    Fold(#[from] FoldError),
}

type Result<T> = std::result::Result<T, MatrixError>;

/// Name of entry `(i, j)` (0-based) of a value labelled `label`, 1-based.
pub fn entry_name(label: &str, rows: usize, cols: usize, i: usize, j: usize) -> String {
    if cols == 1 {
        format!("{label}[{}]", i + 1)
    } else if rows == 1 {
        format!("{label}[{}]", j + 1)
    } else {
        format!("{label}[{},{}]", i + 1, j + 1)
    }
}

/// Shares every entry of a matrix (each is about to be read several times).
fn share_all(
    slots: &mut Slots,
    rows: usize,
    cols: usize,
    entries: Vec<Scalar>,
    label: &str,
    span: Span,
) -> Vec<Scalar> {
    entries
        .into_iter()
        .enumerate()
        .map(|(k, s)| {
            slots.share(
                s,
                || entry_name(label, rows, cols, k / cols, k % cols),
                span,
            )
        })
        .collect()
}

/// Elementwise `a + b` or `a - b`.
pub fn add(a: Value, b: Value, minus: bool) -> Result<Value> {
    let op = |x: Scalar, y: Scalar| if minus { x.sub(y) } else { x.add(y) };
    match (a, b) {
        (Value::Scalar(x), Value::Scalar(y)) => Ok(Value::Scalar(op(x, y)?)),
        (
            Value::Matrix {
                rows,
                cols,
                entries: ea,
            },
            Value::Matrix {
                rows: r2,
                cols: c2,
                entries: eb,
            },
        ) if rows == r2 && cols == c2 => {
            let entries = ea
                .into_iter()
                .zip(eb)
                .map(|(x, y)| op(x, y))
                .collect::<std::result::Result<Vec<_>, _>>()?;
            Ok(Value::Matrix {
                rows,
                cols,
                entries,
            })
        }
        (a, b) => Err(MatrixError::Shape(format!(
            "cannot {} {} and {}: the shapes differ",
            if minus { "subtract" } else { "add" },
            a.shape(),
            b.shape()
        ))),
    }
}

/// `-a`.
pub fn neg(a: Value) -> Result<Value> {
    map(a, Scalar::neg)
}

fn map(a: Value, f: impl Fn(Scalar) -> std::result::Result<Scalar, FoldError>) -> Result<Value> {
    Ok(match a {
        Value::Scalar(s) => Value::Scalar(f(s)?),
        Value::Matrix {
            rows,
            cols,
            entries,
        } => Value::Matrix {
            rows,
            cols,
            entries: entries
                .into_iter()
                .map(f)
                .collect::<std::result::Result<Vec<_>, _>>()?,
        },
    })
}

/// `a * b`: scalar or matrix product.
pub fn mul(
    a: Value,
    b: Value,
    slots: &mut Slots,
    labels: (&str, &str),
    span: Span,
) -> Result<Value> {
    match (a, b) {
        (Value::Scalar(x), Value::Scalar(y)) => Ok(Value::Scalar(x.mul(y)?)),
        (Value::Scalar(x), m @ Value::Matrix { .. }) => {
            let x = slots.share(x, || labels.0.to_string(), span);
            map(m, |e| x.clone().mul(e))
        }
        (m @ Value::Matrix { .. }, Value::Scalar(y)) => {
            let y = slots.share(y, || labels.1.to_string(), span);
            map(m, |e| e.mul(y.clone()))
        }
        (
            Value::Matrix {
                rows: r1,
                cols: c1,
                entries: ea,
            },
            Value::Matrix {
                rows: r2,
                cols: c2,
                entries: eb,
            },
        ) => {
            if c1 != r2 {
                let a = Value::Matrix {
                    rows: r1,
                    cols: c1,
                    entries: Vec::new(),
                };
                let b = Value::Matrix {
                    rows: r2,
                    cols: c2,
                    entries: Vec::new(),
                };
                return Err(MatrixError::Shape(format!(
                    "cannot multiply {} by {}: {c1} columns against {r2} rows",
                    a.shape(),
                    b.shape()
                )));
            }
            // Each entry of `a` is read c2 times, each entry of `b` r1 times.
            let ea = if c2 > 1 {
                share_all(slots, r1, c1, ea, labels.0, span)
            } else {
                ea
            };
            let eb = if r1 > 1 {
                share_all(slots, r2, c2, eb, labels.1, span)
            } else {
                eb
            };
            let mut entries = Vec::with_capacity(r1 * c2);
            for i in 0..r1 {
                for j in 0..c2 {
                    let terms = (0..c1)
                        .map(|k| Ok((false, ea[i * c1 + k].clone().mul(eb[k * c2 + j].clone())?)))
                        .collect::<std::result::Result<Vec<_>, FoldError>>()?;
                    entries.push(sum(terms)?);
                }
            }
            Ok(collapse(r1, c2, entries))
        }
    }
}

/// A 1x1 product (a row times a column) is a scalar.
fn collapse(rows: usize, cols: usize, mut entries: Vec<Scalar>) -> Value {
    if rows == 1
        && cols == 1
        && let Some(s) = entries.pop()
    {
        return Value::Scalar(s);
    }
    Value::Matrix {
        rows,
        cols,
        entries,
    }
}

/// `a / b` where `b` must be a scalar.
pub fn div(a: Value, b: Value, slots: &mut Slots, label: &str, span: Span) -> Result<Value> {
    let Value::Scalar(y) = b else {
        return Err(MatrixError::Shape(format!(
            "cannot divide {} by {}; multiply by inv(...) instead",
            a.shape(),
            b.shape()
        )));
    };
    match a {
        Value::Scalar(x) => Ok(Value::Scalar(x.div(y, span)?)),
        m => {
            let y = slots.share(y, || label.to_string(), span);
            map(m, |e| e.div(y.clone(), span))
        }
    }
}

/// `a'`.
pub fn transpose(a: Value) -> Value {
    match a {
        Value::Scalar(s) => Value::Scalar(s),
        Value::Matrix {
            rows,
            cols,
            entries,
        } => {
            let mut slots: Vec<Option<Scalar>> = entries.into_iter().map(Some).collect();
            let mut out = Vec::with_capacity(rows * cols);
            for j in 0..cols {
                for i in 0..rows {
                    if let Some(s) = slots[i * cols + j].take() {
                        out.push(s);
                    }
                }
            }
            Value::Matrix {
                rows: cols,
                cols: rows,
                entries: out,
            }
        }
    }
}

/// `a[i]` or `a[i, j]` with 1-based indices.
pub fn index(a: Value, indices: &[i64]) -> Result<Value> {
    let Value::Matrix {
        rows,
        cols,
        entries,
    } = a
    else {
        return Err(MatrixError::Shape("cannot index a scalar".to_string()));
    };
    let shape = Value::Matrix {
        rows,
        cols,
        entries: Vec::new(),
    }
    .shape();
    let check = |i: i64, n: usize, what: &str| -> Result<usize> {
        if i >= 1 && (i as u64) <= n as u64 {
            Ok(i as usize - 1)
        } else {
            let plural = match what {
                "index" => "indices",
                "row" => "rows",
                _ => "columns",
            };
            Err(MatrixError::Shape(format!(
                "{what} {i} is out of range for {shape} ({plural} run from 1 to {n})"
            )))
        }
    };
    let k = match indices {
        [i] if cols == 1 => check(*i, rows, "index")?,
        [j] if rows == 1 => check(*j, cols, "index")?,
        [_] => {
            return Err(MatrixError::Shape(format!(
                "{shape} needs two indices, as in `M[1, 2]`"
            )));
        }
        [i, j] => check(*i, rows, "row")? * cols + check(*j, cols, "column")?,
        _ => {
            return Err(MatrixError::Shape(
                "one or two indices expected".to_string(),
            ));
        }
    };
    Ok(entries.into_iter().nth(k).map_or_else(
        || Value::Scalar(Scalar::constant(BigRational::zero())),
        Value::Scalar,
    ))
}

fn square(a: Value, what: &str) -> Result<(usize, Vec<Scalar>)> {
    match a {
        Value::Matrix {
            rows,
            cols,
            entries,
        } if rows == cols => {
            if rows > MAX_INVERSE_SIDE {
                Err(MatrixError::Shape(format!(
                    "`{what}` supports matrices up to {MAX_INVERSE_SIDE}x{MAX_INVERSE_SIDE}, not {rows}x{rows}"
                )))
            } else {
                Ok((rows, entries))
            }
        }
        Value::Scalar(s) => Ok((1, vec![s])),
        other => Err(MatrixError::Shape(format!(
            "`{what}` needs a square matrix, not {}",
            other.shape()
        ))),
    }
}

/// Determinant of the submatrix on `rows` x `cols` by expansion along its
/// first row (sides are at most 4, so this stays tiny).
fn minor_det(
    m: &[Scalar],
    n: usize,
    rows: &[usize],
    cols: &[usize],
) -> std::result::Result<Scalar, FoldError> {
    if rows.len() == 1 {
        return Ok(m[rows[0] * n + cols[0]].clone());
    }
    let mut terms = Vec::with_capacity(cols.len());
    for (k, &c) in cols.iter().enumerate() {
        let rest_cols: Vec<usize> = cols.iter().copied().filter(|&x| x != c).collect();
        let sub = minor_det(m, n, &rows[1..], &rest_cols)?;
        let term = m[rows[0] * n + c].clone().mul(sub)?;
        terms.push((k % 2 == 1, term));
    }
    sum(terms)
}

/// `det(a)`.
pub fn det(a: Value, slots: &mut Slots, label: &str, span: Span) -> Result<Scalar> {
    let (n, entries) = square(a, "det")?;
    let entries = if n > 1 {
        share_all(slots, n, n, entries, label, span)
    } else {
        entries
    };
    let all: Vec<usize> = (0..n).collect();
    Ok(minor_det(&entries, n, &all, &all)?)
}

/// `inv(a)`: adjugate over a shared determinant slot.
pub fn inv(a: Value, slots: &mut Slots, label: &str, span: Span) -> Result<Value> {
    let scalar_input = matches!(a, Value::Scalar(_));
    let (n, entries) = square(a, "inv")?;
    let entries = if n > 1 {
        share_all(slots, n, n, entries, label, span)
    } else {
        entries
    };
    let all: Vec<usize> = (0..n).collect();
    let d = minor_det(&entries, n, &all, &all)?;
    if d.as_const().is_some_and(Zero::is_zero) {
        return Err(MatrixError::Singular);
    }
    let d = slots.share(d, || format!("det({label})"), span);
    let mut out = Vec::with_capacity(n * n);
    for i in 0..n {
        for j in 0..n {
            // adj(M)[i][j] = (-1)^(i+j) * det(M without row j and column i)
            let cofactor = if n == 1 {
                Scalar::constant(BigRational::from_integer(1.into()))
            } else {
                let rows: Vec<usize> = (0..n).filter(|&r| r != j).collect();
                let cols: Vec<usize> = (0..n).filter(|&c| c != i).collect();
                let c = minor_det(&entries, n, &rows, &cols)?;
                if (i + j) % 2 == 1 { c.neg()? } else { c }
            };
            let value = cofactor.div(d.clone(), span)?;
            out.push(slots.share(value, || format!("inv({label})[{},{}]", i + 1, j + 1), span));
        }
    }
    if scalar_input && let Some(s) = out.pop() {
        return Ok(Value::Scalar(s));
    }
    Ok(Value::Matrix {
        rows: n,
        cols: n,
        entries: out,
    })
}
