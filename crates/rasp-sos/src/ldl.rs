//! Exact positive-semidefiniteness proofs: symmetric LDL^T over Q with
//! diagonal pivoting.
//!
//! The elimination runs fraction-free (Bareiss) on the integer matrix
//! `L * Q`, `L` the common denominator, so no gcd is taken inside the
//! O(n^3) loop; every intermediate is an exact multiple of the rational
//! Schur complement, which keeps signs and zeros. A zero pivot is allowed
//! only with a zero row, which is exactly semidefiniteness.

use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, Zero};
use rasp_poly::Q;
use thiserror::Error;

/// Why a matrix is not proved positive semidefinite.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum LdlError {
    /// Rows of different lengths, or not as many rows as columns.
    #[error("matrix is not square")]
    NotSquare,
    /// An entry differs from its mirror image.
    #[error("matrix is not symmetric at ({i}, {j})")]
    NotSymmetric {
        /// Row of the entry.
        i: usize,
        /// Column of the entry.
        j: usize,
    },
    /// A negative pivot: the matrix has a negative direction.
    #[error("negative pivot {value} at row {index}")]
    NegativePivot {
        /// Original row index of the pivot.
        index: usize,
        /// The pivot, an entry of a Schur complement.
        value: Q,
    },
    /// A zero pivot whose row is not zero, so the matrix is indefinite.
    #[error("zero pivot at row {index} with nonzero entry in column {other}")]
    ZeroPivotNonzeroRow {
        /// Original row index of the zero pivot.
        index: usize,
        /// Original column index of a nonzero entry in its row.
        other: usize,
    },
}

/// An exact factorisation `Q[perm[a]][perm[b]] = sum_k l[a][k] d[k] l[b][k]`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Ldl {
    /// Pivot order: `perm[k]` is the original index eliminated at step `k`.
    pub perm: Vec<usize>,
    /// Unit lower-triangular factor in pivot order.
    pub l: Vec<Vec<Q>>,
    /// Nonnegative diagonal factor in pivot order.
    pub d: Vec<Q>,
}

impl Ldl {
    /// Number of positive pivots.
    pub fn rank(&self) -> usize {
        self.d.iter().filter(|x| x.is_positive()).count()
    }
}

/// Proves `q` positive semidefinite, returning its rank.
pub fn check_psd(q: &[Vec<Q>]) -> Result<usize, LdlError> {
    eliminate(q, false).map(|(rank, _)| rank)
}

/// Factors a positive semidefinite `q` exactly.
pub fn ldl(q: &[Vec<Q>]) -> Result<Ldl, LdlError> {
    eliminate(q, true).map(|(_, f)| {
        f.unwrap_or_else(|| Ldl {
            perm: vec![],
            l: vec![],
            d: vec![],
        })
    })
}

fn eliminate(q: &[Vec<Q>], factors: bool) -> Result<(usize, Option<Ldl>), LdlError> {
    let n = q.len();
    if q.iter().any(|row| row.len() != n) {
        return Err(LdlError::NotSquare);
    }
    for (i, row) in q.iter().enumerate() {
        if let Some(j) = (i + 1..n).find(|&j| row[j] != q[j][i]) {
            return Err(LdlError::NotSymmetric { i, j });
        }
    }
    let mut den = BigInt::one();
    for row in q {
        for x in row {
            den = den.lcm(x.denom());
        }
    }
    // Upper triangle only (m[i][j] for i <= j), as integers.
    let mut m: Vec<Vec<BigInt>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    if j < i {
                        BigInt::zero()
                    } else {
                        q[i][j].numer() * (&den / q[i][j].denom())
                    }
                })
                .collect()
        })
        .collect();
    let get = |m: &Vec<Vec<BigInt>>, i: usize, j: usize| -> BigInt {
        if i <= j {
            m[i][j].clone()
        } else {
            m[j][i].clone()
        }
    };
    let mut active: Vec<usize> = (0..n).collect();
    let mut prev = BigInt::one();
    let mut perm = Vec::with_capacity(n);
    // Per step: (pivot value scaled, column of multipliers as (row, numerator over pivot)).
    let mut d_scaled: Vec<(BigInt, BigInt)> = Vec::new();
    let mut lcols: Vec<Vec<(usize, BigInt, BigInt)>> = Vec::new();
    let mut rank = 0;
    while !active.is_empty() {
        // Retire zero rows; a zero diagonal with a nonzero entry is indefinite.
        let mut k = 0;
        while k < active.len() {
            let i = active[k];
            if m[i][i].is_zero() {
                if let Some(&j) = active.iter().find(|&&j| j != i && !get(&m, i, j).is_zero()) {
                    return Err(LdlError::ZeroPivotNonzeroRow { index: i, other: j });
                }
                active.remove(k);
                perm.push(i);
                d_scaled.push((BigInt::zero(), BigInt::one()));
                lcols.push(Vec::new());
            } else if m[i][i].is_negative() {
                return Err(LdlError::NegativePivot {
                    index: i,
                    value: Q::new(m[i][i].clone(), &prev * &den),
                });
            } else {
                k += 1;
            }
        }
        if active.is_empty() {
            break;
        }
        let p = active.remove(0);
        let piv = m[p][p].clone();
        perm.push(p);
        rank += 1;
        if factors {
            d_scaled.push((piv.clone(), &prev * &den));
            lcols.push(
                active
                    .iter()
                    .map(|&i| (i, get(&m, i, p), piv.clone()))
                    .collect(),
            );
        }
        for a in 0..active.len() {
            let i = active[a];
            let mip = get(&m, i, p);
            for &j in &active[a..] {
                let mjp = get(&m, j, p);
                let (r, c) = if i <= j { (i, j) } else { (j, i) };
                let num = &piv * &m[r][c] - &mip * &mjp;
                // Bareiss: the division is exact by Sylvester's identity.
                m[r][c] = num / &prev;
            }
        }
        prev = piv;
    }
    if !factors {
        return Ok((rank, None));
    }
    let pos: Vec<usize> = {
        let mut pos = vec![0; n];
        for (k, &i) in perm.iter().enumerate() {
            pos[i] = k;
        }
        pos
    };
    let mut l = vec![vec![Q::zero(); n]; n];
    for (k, col) in lcols.iter().enumerate() {
        l[k][k] = Q::one();
        for (i, num, piv) in col {
            l[pos[*i]][k] = Q::new(num.clone(), piv.clone());
        }
    }
    let d = d_scaled.into_iter().map(|(a, b)| Q::new(a, b)).collect();
    Ok((rank, Some(Ldl { perm, l, d })))
}
