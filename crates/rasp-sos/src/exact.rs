//! Exact linear algebra over Q shared by the rounding repairs: the
//! least-norm solution of an underdetermined system.

use num_traits::Zero;
use rasp_poly::Q;
use std::collections::BTreeMap;

/// A sparse row: column index to coefficient.
pub(crate) type Row = BTreeMap<usize, Q>;

/// The least-norm `d` with `A d = b` for the sparse rows `A`, as the
/// multipliers `y` of `d = A^T y` (from the normal equations `A A^T y = b`,
/// by Gauss-Jordan over Q). `None` when the system is inconsistent.
pub(crate) fn least_norm_multipliers(rows: &[Row], b: &[Q]) -> Option<Vec<Q>> {
    let k = rows.len();
    let dot = |a: &Row, c: &Row| -> Q {
        let mut s = Q::zero();
        for (v, x) in a {
            if let Some(y) = c.get(v) {
                s += x * y;
            }
        }
        s
    };
    let mut m: Vec<Vec<Q>> = (0..k)
        .map(|i| {
            let mut line: Vec<Q> = (0..k).map(|j| dot(&rows[i], &rows[j])).collect();
            line.push(b[i].clone());
            line
        })
        .collect();
    let mut pivots = Vec::new();
    let mut top = 0;
    for col in 0..k {
        let Some(p) = (top..k).find(|&i| !m[i][col].is_zero()) else {
            continue;
        };
        m.swap(top, p);
        let piv = m[top][col].clone();
        for x in m[top].iter_mut() {
            *x /= &piv;
        }
        let pivot_row = m[top].clone();
        for (i, row) in m.iter_mut().enumerate() {
            if i != top && !row[col].is_zero() {
                let f = row[col].clone();
                for (x, y) in row.iter_mut().zip(&pivot_row) {
                    *x -= &f * y;
                }
            }
        }
        pivots.push((top, col));
        top += 1;
    }
    if m[top..].iter().any(|row| !row[k].is_zero()) {
        return None;
    }
    let mut y = vec![Q::zero(); k];
    for (r, col) in pivots {
        y[col] = m[r][k].clone();
    }
    Some(y)
}

/// The least-norm correction `d` (dense, `ncols` long) with `A d = b`.
pub(crate) fn least_norm(rows: &[Row], b: &[Q], ncols: usize) -> Option<Vec<Q>> {
    let y = least_norm_multipliers(rows, b)?;
    let mut d = vec![Q::zero(); ncols];
    for (row, yi) in rows.iter().zip(&y) {
        if yi.is_zero() {
            continue;
        }
        for (c, a) in row {
            d[*c] += a * yi;
        }
    }
    Some(d)
}
