//! The `m x m` solve of the control law, in the exact operation order the
//! generated C and Rust use (the printers write this same algorithm).
//!
//! For `m = 2` (every shipped example but one) the solve is Cramer's rule,
//! straight-line: the determinant and both numerators are independent
//! products, and the one division (the reciprocal of the determinant) can
//! start before the right-hand side is known, with no data-dependent
//! branch. Gaussian elimination with partial pivoting needs three
//! dependent divisions and a pivot comparison that the processor
//! mispredicts on about half of all states; measured on poly4 it cost more
//! than the rest of the law. For a 2x2 matrix `|det| / max|a_ij|^2` is
//! within a factor 2 of `1 / cond(A)`, so the relative test on the
//! determinant is the same kind of test as the relative pivot test.

/// Default relative pivot threshold: a pivot no larger than this times the
/// largest entry of `A(x)` makes the matrix singular for the controller.
pub const PIVOT_TOLERANCE: f64 = 1e-12;

/// Default absolute threshold on `|det A(x)|`: a determinant no larger is
/// singular for the controller whatever the scale of `A(x)`. The relative
/// test alone lets `A(x) -> 0` along a ray (poly4 towards its singular
/// plane) pass with `|u|` growing like `1 / |x|`, up to 1e296; `1e-12` is
/// the relative threshold applied as if the entries of `A(x)` were of
/// order one, which is how rasp's examples are scaled. A law with a proven
/// clearance uses half of it instead ([`crate::Deployment::det_lower`]).
pub const DET_TOLERANCE: f64 = 1e-12;

use crate::precision::Precision;

/// What the solve found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Solved {
    /// `w` holds the solution (possibly non-finite, checked by the caller).
    Ok,
    /// The matrix is singular within the tolerance.
    Singular,
    /// The determinant of a 2x2 matrix overflowed.
    NonFinite,
}

/// Solves `a w = b` (`a` row-major `m x m`): for `m = 2` by Cramer's rule
/// ([`solve2`]), else by [`solve_lu`]. Entries must be finite (checked by
/// the caller). Every operation is rounded to `precision`, as the
/// generated code's.
pub(crate) fn solve(
    a: &mut [f64],
    b: &mut [f64],
    m: usize,
    (tol, det_min): (f64, f64),
    w: &mut [f64],
    precision: Precision,
) -> Solved {
    if m == 2 {
        return solve2(a, b, (tol, det_min), w, precision);
    }
    if solve_lu(a, b, m, (tol, det_min), w, precision) {
        Solved::Ok
    } else {
        Solved::Singular
    }
}

/// Cramer's rule for `m = 2`: singular when `|det| <= (tol * s) * s` with
/// `s = max |a_ij|`, or `|det| <= det_min`; a non-finite determinant is
/// reported as such.
pub(crate) fn solve2(
    a: &[f64],
    b: &[f64],
    (tol, det_min): (f64, f64),
    w: &mut [f64],
    precision: Precision,
) -> Solved {
    let r = |x: f64| precision.round(x);
    let tol = r(tol);
    let mut scale = a[0].abs();
    for e in &a[1..4] {
        let e = e.abs();
        if e > scale {
            scale = e;
        }
    }
    let det = r(r(a[0] * a[3]) - r(a[1] * a[2]));
    if !det.is_finite() {
        return Solved::NonFinite;
    }
    if det.abs() <= r(r(tol * scale) * scale) || det.abs() <= r(det_min) {
        return Solved::Singular;
    }
    // One division, which can start as soon as A(x) is known, while the
    // right-hand side is still being computed.
    let inv = r(1.0 / det);
    w[0] = r(r(r(a[3] * b[0]) - r(a[1] * b[1])) * inv);
    w[1] = r(r(r(a[0] * b[1]) - r(a[2] * b[0])) * inv);
    Solved::Ok
}

/// Gaussian elimination with partial pivoting, in place; `false` when a
/// pivot is at most `tol * max |a_ij|` or the product of the pivots (the
/// determinant up to its sign) is at most `det_min` in magnitude.
pub(crate) fn solve_lu(
    a: &mut [f64],
    b: &mut [f64],
    m: usize,
    (tol, det_min): (f64, f64),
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
    let mut det = 1.0f64;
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
        det = r(det * a[k * m + k]);
        for i in k + 1..m {
            let f = r(a[i * m + k] / a[k * m + k]);
            for j in k + 1..m {
                a[i * m + j] = r(a[i * m + j] - r(f * a[k * m + j]));
            }
            b[i] = r(b[i] - r(f * b[k]));
        }
    }
    if det.abs() <= r(det_min) {
        return false;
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
            (PIVOT_TOLERANCE, DET_TOLERANCE),
            &mut w,
            Precision::Double,
        ) == Solved::Ok;
        // Elimination solves every size, 2x2 included.
        let (mut a3, mut b3, mut w3) = (a.to_vec(), b.to_vec(), vec![0.0; m]);
        let lu = solve_lu(
            &mut a3,
            &mut b3,
            m,
            (PIVOT_TOLERANCE, DET_TOLERANCE),
            &mut w3,
            Precision::Double,
        );
        assert_eq!(
            ok, lu,
            "{a:?}: Cramer and elimination disagree on singularity"
        );
        if ok {
            for (g, e) in w.iter().zip(&w3) {
                assert!((g - e).abs() <= 1e-14 * e.abs().max(1.0), "{w:?} vs {w3:?}");
            }
        }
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
        // A determinant beyond the double range is non-finite, not singular.
        let mut w = [0.0; 2];
        let big = [1e200, 0.0, 0.0, 1e200];
        assert_eq!(
            solve(
                &mut big.clone(),
                &mut [1.0, 1.0],
                2,
                (PIVOT_TOLERANCE, DET_TOLERANCE),
                &mut w,
                Precision::Double
            ),
            Solved::NonFinite
        );
    }

    /// A well-conditioned matrix scaled towards zero passes the relative
    /// test at every scale; the absolute threshold on `|det|` stops it, for
    /// Cramer and for elimination alike.
    #[test]
    fn tiny_matrices_are_singular_by_the_absolute_threshold() {
        let base3 = [4.0, -2.0, 1.0, -2.0, 4.0, -2.0, 1.0, -2.0, 4.0];
        let base2 = [2.0, 1.0, 1.0, 3.0];
        for (base, m) in [(&base3[..], 3), (&base2[..], 2)] {
            for (scale, singular) in [(1.0, false), (1e-3, false), (1e-7, true), (1e-100, true)] {
                let a: Vec<f64> = base.iter().map(|v| v * scale).collect();
                let run = |det_min: f64| {
                    let (mut a, mut b, mut w) = (a.clone(), vec![1.0; m], vec![0.0; m]);
                    solve(
                        &mut a,
                        &mut b,
                        m,
                        (PIVOT_TOLERANCE, det_min),
                        &mut w,
                        Precision::Double,
                    )
                };
                assert_eq!(
                    run(0.0),
                    Solved::Ok,
                    "relative test alone, {m}x{m} at {scale:e}"
                );
                let want = if singular {
                    Solved::Singular
                } else {
                    Solved::Ok
                };
                assert_eq!(run(DET_TOLERANCE), want, "{m}x{m} at {scale:e}");
            }
        }
    }
}
