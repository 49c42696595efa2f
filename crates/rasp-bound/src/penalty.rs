//! Upper bounds of a function over a box intersected with `{h >= 0}`, by
//! weak duality with one multiplier per box.
//!
//! On `B ∩ {h >= 0}`, `g <= g + lambda h` for every `lambda >= 0`, so the
//! mean-value bound of `g + lambda h` over `B` bounds `g` there. A box
//! that straddles the boundary of `S_c` has most of its excess where
//! `Psi < c`, which the multiplier pushes down; and near a maximiser on the
//! boundary, where `grad g = -lambda* grad h`, the combination is stationary,
//! so its bound exceeds the maximum by the square of the box's width
//! instead of by the width.

use std::ops::{Add, Mul, Sub};

use crate::interval::Interval;

/// Mean-value data of one function over a box: its value at the box's
/// midpoint and enclosures of its partial derivatives over the box.
#[derive(Clone, Copy)]
pub(crate) struct MeanValue<'a> {
    /// Enclosure of the value at the midpoint.
    pub(crate) value: Interval,
    /// Enclosures of the partial derivatives over the box.
    pub(crate) grad: &'a [Interval],
}

/// An upper bound of `sign g` over `B ∩ {h >= 0}` (`sign` is 1 or -1),
/// with the mean-value data of `g` and `h` over the box `b` taken at its
/// midpoint: the mean-value bound of `sign g + lambda h` at the multiplier
/// `lambda > 0` that looks best, or infinity when none beats `lambda = 0`
/// (the caller's own enclosure of `g` is at least as good then).
pub(crate) fn penalised_upper(g: MeanValue, sign: f64, h: MeanValue, b: &[Interval]) -> f64 {
    let signed = |i: &Interval| {
        if sign > 0.0 {
            (i.lo, i.hi)
        } else {
            (-i.hi, -i.lo)
        }
    };
    // Over the symmetric offsets `B_j - m_j` the bound is convex and
    // piecewise linear in lambda, with a kink where the midpoint of one
    // partial's enclosure of `sign g + lambda h` is zero, so its least
    // value is at zero or at one of those. They are compared in plain
    // doubles (any lambda gives a valid bound); only the best is bounded
    // rigorously.
    let estimate = |lambda: f64| -> f64 {
        let mut acc = sign * g.value.mid() + lambda * h.value.mid();
        for ((dg, dh), i) in g.grad.iter().zip(h.grad).zip(b) {
            let (lo, hi) = signed(dg);
            let (lo, hi) = (lo + lambda * dh.lo, hi + lambda * dh.hi);
            acc += 0.5 * i.width() * hi.max(-lo);
        }
        acc
    };
    let (mut best, mut at) = (estimate(0.0), 0.0);
    for (dg, dh) in g.grad.iter().zip(h.grad) {
        let lambda = -sign * dg.mid() / dh.mid();
        if lambda > 0.0 && lambda.is_finite() {
            let e = estimate(lambda);
            if e < best {
                (best, at) = (e, lambda);
            }
        }
    }
    if at == 0.0 {
        return f64::INFINITY;
    }
    let (s, l) = (Interval::point(sign), Interval::point(at));
    let mut acc = s.mul(g.value).add(l.mul(h.value));
    for ((dg, dh), i) in g.grad.iter().zip(h.grad).zip(b) {
        let offset = i.sub(Interval::point(i.mid()));
        acc = acc.add(s.mul(*dg).add(l.mul(*dh)).mul(offset));
    }
    acc.hi
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `g = x + y` on the unit disc `h = 1 - x^2 - y^2 >= 0`, over the box
    /// `[0.6, 0.8]^2` which straddles the circle: the true maximum is
    /// `sqrt 2 = 1.41421`, the plain mean-value bound is `1.6`, and the
    /// multiplier `1 / 1.4` brings it down to `1.443`.
    #[test]
    fn the_multiplier_tightens_a_box_across_the_boundary() {
        let b = [Interval::new(0.6, 0.8), Interval::new(0.6, 0.8)];
        let gg = [Interval::point(1.0), Interval::point(1.0)];
        let g = MeanValue {
            value: Interval::point(1.4),
            grad: &gg,
        };
        // h = 1 - x^2 - y^2: value 0.02 at the midpoint, partials -2x.
        let hg = [Interval::new(-1.6, -1.2), Interval::new(-1.6, -1.2)];
        let h = MeanValue {
            value: Interval::point(0.02),
            grad: &hg,
        };
        let flat = MeanValue {
            value: h.value,
            grad: &[Interval::point(0.0); 2],
        };
        assert_eq!(penalised_upper(g, 1.0, flat, &b), f64::INFINITY);
        let tight = penalised_upper(g, 1.0, h, &b);
        assert!(tight >= 2f64.sqrt(), "{tight} below the maximum");
        assert!(tight < 1.5, "{tight}");
        // The minimum is at the corner (0.6, 0.6), inside the disc, where
        // no positive multiplier helps.
        assert_eq!(penalised_upper(g, -1.0, h, &b), f64::INFINITY);
    }
}
