//! Location of events on the dense output of one step.

/// Finds, by bisection, a time in `(a, b]` where `hit` turns true, given that
/// it is false at `a` and true at `b`; the result is within `tol` of the
/// switch and is always a time where `hit` holds.
pub(crate) fn locate(mut a: f64, mut b: f64, tol: f64, mut hit: impl FnMut(f64) -> bool) -> f64 {
    // 200 halvings exhaust any f64 interval, so the loop ends even for tol = 0.
    for _ in 0..200 {
        if b - a <= tol {
            break;
        }
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if hit(m) {
            b = m;
        } else {
            a = m;
        }
    }
    b
}

#[cfg(test)]
mod tests {
    use super::locate;

    fn check(a: f64, b: f64, tol: f64, root: f64) {
        let t = locate(a, b, tol, |t| t >= root);
        assert!(t >= root, "located {t} before the switch {root}");
        assert!(t - root <= tol, "located {t}, switch at {root}, tol {tol}");
    }

    #[test]
    fn bisection_brackets_the_switch() {
        check(0.0, 1.0, 1e-12, std::f64::consts::LN_2);
        check(0.0, 1.0, 1e-3, 0.999);
        check(5.0, 5.5, 0.0, 5.25);
        check(-1.0, 0.0, 1e-9, -1e-12);
    }
}
