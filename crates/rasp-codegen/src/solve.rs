//! The `m x m` solve of the control law, in the exact operation order the
//! generated C and Rust use (the printers write this same algorithm).

/// Default relative pivot threshold: a pivot no larger than this times the
/// largest entry of `A(x)` makes the matrix singular for the controller.
pub const PIVOT_TOLERANCE: f64 = 1e-12;

use crate::precision::Precision;

/// Solves `a w = b` in place (`a` row-major `m x m`) by Gaussian
/// elimination with partial pivoting; `false` when a pivot is at most
/// `tol * max |a_ij|`. Entries must be finite (checked by the caller).
/// Every operation is rounded to `precision`, as the generated code's.
pub(crate) fn solve(
    a: &mut [f64],
    b: &mut [f64],
    m: usize,
    tol: f64,
    w: &mut [f64],
    precision: Precision,
) -> bool {
    let r = |x: f64| precision.round(x);
    let tol = r(tol);
    let mut scale = 0.0f64;
    for e in a.iter() {
        let e = e.abs();
        if e > scale {
            scale = e;
        }
    }
    for k in 0..m {
        let mut p = k;
        let mut best = a[k * m + k].abs();
        for i in k + 1..m {
            let e = a[i * m + k].abs();
            if e > best {
                best = e;
                p = i;
            }
        }
        if best <= r(tol * scale) {
            return false;
        }
        if p != k {
            for j in 0..m {
                a.swap(k * m + j, p * m + j);
            }
            b.swap(k, p);
        }
        for i in k + 1..m {
            let f = r(a[i * m + k] / a[k * m + k]);
            for j in k + 1..m {
                a[i * m + j] = r(a[i * m + j] - r(f * a[k * m + j]));
            }
            b[i] = r(b[i] - r(f * b[k]));
        }
    }
    for k in (0..m).rev() {
        let mut s = b[k];
        for j in k + 1..m {
            s = r(s - r(a[k * m + j] * w[j]));
        }
        w[k] = r(s / a[k * m + k]);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Solves and compares with `want` (`None`: singular).
    fn check(a: &[f64], b: &[f64], want: Option<&[f64]>) {
        let m = b.len();
        let (mut a2, mut b2, mut w) = (a.to_vec(), b.to_vec(), vec![0.0; m]);
        let ok = solve(
            &mut a2,
            &mut b2,
            m,
            PIVOT_TOLERANCE,
            &mut w,
            Precision::Double,
        );
        match want {
            None => assert!(!ok, "{a:?} should be singular, got {w:?}"),
            Some(want) => {
                assert!(ok, "{a:?} is not singular");
                for (g, e) in w.iter().zip(want) {
                    assert!(
                        (g - e).abs() <= 1e-14 * e.abs().max(1.0),
                        "{w:?} vs {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn small_systems() {
        check(&[2.0], &[3.0], Some(&[1.5]));
        check(&[0.0], &[3.0], None);
        // Needs a row swap: the first pivot is zero.
        check(&[0.0, 1.0, 1.0, 0.0], &[2.0, 3.0], Some(&[3.0, 2.0]));
        check(&[1.0, 2.0, 2.0, 4.0], &[1.0, 2.0], None);
        // Near-singular beyond the threshold: second pivot 1e-14 of the scale.
        check(&[1.0, 1.0, 1.0, 1.0 + 1e-14], &[1.0, 2.0], None);
        // A badly scaled but regular matrix is fine.
        check(&[1e-3, 0.0, 0.0, 1e3], &[1.0, 1.0], Some(&[1e3, 1e-3]));
        check(
            &[4.0, -2.0, 1.0, -2.0, 4.0, -2.0, 1.0, -2.0, 4.0],
            &[11.0, -16.0, 17.0],
            Some(&[1.0, -2.0, 3.0]),
        );
        check(&[0.0; 4], &[0.0; 2], None);
    }
}
