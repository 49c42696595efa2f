//! What a certificate promises on a level set of `Psi`, as the generated
//! code states it and checks it (status 3, "outside the certified set").

use rasp_poly::Q;

use crate::precision::Precision;
use crate::round::{f64_to_q, q_to_f32, q_to_f64};

/// What a certificate promises on its level set, stated in the generated code.
#[derive(Clone, Debug, PartialEq)]
pub struct Deployment {
    /// The level `c`: the certified set is `Psi(x) >= c` (exact).
    pub level: rasp_poly::Q,
    /// Proven bound on the time to reach the target from the certified set, in model time units.
    pub reach_time_bound: f64,
    /// One entry per input, in input order.
    pub input_bounds: Vec<InputBound>,
    /// Proven clearance from the singular set, as text for the header (e.g. "|det A(x)| >= 0.031").
    pub clearance: Option<String>,
    /// The proven lower bound `d` of `|det A(x)|` on the certified set; the
    /// solve then counts `|det A(x)| <= d / 2` as singular.
    pub det_lower: Option<f64>,
    /// Further statements about the certified set, one sentence each (the
    /// certified disturbance tolerance, the simulated sampling period).
    pub notes: Vec<String>,
}

/// A proven bound on one input over the certified set.
#[derive(Clone, Debug, PartialEq)]
pub struct InputBound {
    /// Input name.
    pub input: String,
    /// The declared limit `[lo, hi]`, if the model has one.
    pub limit: Option<(f64, f64)>,
    /// Proven bound on `|u_i|` over the certified set.
    pub bound: f64,
}

impl Deployment {
    /// The level rounded down to a double: the check `Psi(x) < level_f64()` then implies that the computed `Psi(x)` is below the exact `c`.
    pub fn level_f64(&self) -> f64 {
        q_to_f64_down(&self.level)
    }

    /// The level rounded down to `precision` (a float for single), as an `f64`.
    pub fn level_in(&self, precision: Precision) -> f64 {
        match precision {
            Precision::Double => self.level_f64(),
            Precision::Single => f64::from(q_to_f32_down(&self.level)),
        }
    }
}

/// The largest `f32` at most `q` (`-inf` below the finite range).
pub fn q_to_f32_down(q: &Q) -> f32 {
    let r = q_to_f32(q);
    if r == f32::INFINITY {
        return f32::MAX;
    }
    match f64_to_q(f64::from(r)) {
        Some(exact) if &exact > q => r.next_down(),
        _ => r,
    }
}

/// The largest double at most `q` (`-inf` below the finite range).
pub fn q_to_f64_down(q: &Q) -> f64 {
    let r = q_to_f64(q);
    if r == f64::INFINITY {
        return f64::MAX;
    }
    match f64_to_q(r) {
        Some(exact) if &exact > q => r.next_down(),
        _ => r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_bigint::BigInt;

    fn q(n: i64, d: i64) -> Q {
        Q::new(BigInt::from(n), BigInt::from(d))
    }

    #[test]
    fn rounding_down_never_exceeds_the_exact_value() {
        for (n, d) in [
            (1, 3),
            (2, 3),
            (-1, 3),
            (-2, 3),
            (1, 10),
            (-1, 10),
            (1, 2),
            (0, 1),
            (7, 1),
        ] {
            let v = q(n, d);
            let r = q_to_f64_down(&v);
            let exact = f64_to_q(r).expect("finite");
            assert!(exact <= v, "{v}: {r:e}");
            // And it is the largest such double.
            let up = f64_to_q(r.next_up()).expect("finite");
            assert!(up > v, "{v}: {r:e} is not the largest double below");
        }
        for (n, d) in [(1, 3), (-1, 3), (1, 10), (-7, 10), (7, 1)] {
            let v = q(n, d);
            let r = q_to_f32_down(&v);
            assert!(f64_to_q(f64::from(r)).expect("finite") <= v, "{v}");
            assert!(f64_to_q(f64::from(r.next_up())).expect("finite") > v, "{v}");
        }
        let huge = Q::from_integer(BigInt::from(10).pow(400u32));
        assert_eq!(q_to_f64_down(&huge), f64::MAX);
        assert_eq!(q_to_f64_down(&-huge), f64::NEG_INFINITY);
    }
}
