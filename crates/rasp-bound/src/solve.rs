//! Interval Gaussian elimination for the small square systems `A u = b`.

use crate::interval::Interval;
use std::ops::{Div, Mul, Neg, Sub};

/// Encloses the solutions `u` of `A u = b` for every `A`, `b` in the boxes
/// (`a` row-major, `n` by `n`) and the determinant; `None` when a pivot
/// may be zero.
pub fn solve(a: &[Interval], b: &[Interval], n: usize) -> Option<(Vec<Interval>, Interval)> {
    let mut m: Vec<Vec<Interval>> = (0..n)
        .map(|i| {
            let mut row = a[i * n..(i + 1) * n].to_vec();
            row.push(b[i]);
            row
        })
        .collect();
    let mut det = Interval::point(1.0);
    for col in 0..n {
        // The pivot furthest from zero.
        let p = (col..n).max_by(|&i, &j| m[i][col].mig().total_cmp(&m[j][col].mig()))?;
        if m[p][col].contains_zero() {
            return None;
        }
        if p != col {
            m.swap(p, col);
            det = det.neg();
        }
        let piv = m[col][col];
        det = det.mul(piv);
        let (top, rest) = m.split_at_mut(col + 1);
        let prow = &top[col];
        for row in rest {
            let f = row[col].div(piv);
            for (x, p) in row[col + 1..].iter_mut().zip(&prow[col + 1..]) {
                *x = x.sub(f.mul(*p));
            }
        }
    }
    let mut u = vec![Interval::point(0.0); n];
    for i in (0..n).rev() {
        let mut s = m[i][n];
        for k in i + 1..n {
            s = s.sub(m[i][k].mul(u[k]));
        }
        u[i] = s.div(m[i][i]);
    }
    Some((u, det))
}

/// `A u = b` in doubles with partial pivoting, and the determinant; `None`
/// for a zero pivot (no rigour: for sampled states).
pub fn solve_f64(a: &[f64], b: &[f64], n: usize) -> Option<(Vec<f64>, f64)> {
    let mut m: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row = a[i * n..(i + 1) * n].to_vec();
            row.push(b[i]);
            row
        })
        .collect();
    let mut det = 1.0;
    for col in 0..n {
        let p = (col..n).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[p][col] == 0.0 {
            return None;
        }
        if p != col {
            m.swap(p, col);
            det = -det;
        }
        let piv = m[col][col];
        det *= piv;
        let (top, rest) = m.split_at_mut(col + 1);
        let prow = &top[col];
        for row in rest {
            let f = row[col] / piv;
            for (x, p) in row[col + 1..].iter_mut().zip(&prow[col + 1..]) {
                *x -= f * p;
            }
        }
    }
    let mut u = vec![0.0; n];
    for i in (0..n).rev() {
        let mut s = m[i][n];
        for k in i + 1..n {
            s -= m[i][k] * u[k];
        }
        u[i] = s / m[i][i];
    }
    Some((u, det))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_system_is_solved_within_rounding() {
        let a: Vec<Interval> = [2.0, 1.0, 1.0, 3.0].map(Interval::point).to_vec();
        let b: Vec<Interval> = [3.0, 5.0].map(Interval::point).to_vec();
        let (u, det) = solve(&a, &b, 2).unwrap();
        // u = (0.8, 1.4), det = 5
        assert!(u[0].lo <= 0.8 && 0.8 <= u[0].hi && u[0].width() < 1e-14);
        assert!(u[1].lo <= 1.4 && 1.4 <= u[1].hi);
        assert!(det.lo <= 5.0 && 5.0 <= det.hi);
        let (v, d) = solve_f64(&[2.0, 1.0, 1.0, 3.0], &[3.0, 5.0], 2).unwrap();
        assert!((v[0] - 0.8).abs() < 1e-15 && (d - 5.0).abs() < 1e-14);
    }

    #[test]
    fn a_matrix_that_may_be_singular_is_refused() {
        let a = vec![
            Interval::new(-1.0, 1.0),
            Interval::point(0.0),
            Interval::point(0.0),
            Interval::point(1.0),
        ];
        let b = vec![Interval::point(1.0); 2];
        assert!(solve(&a, &b, 2).is_none());
    }
}
