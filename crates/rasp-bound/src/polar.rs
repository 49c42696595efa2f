//! A heading and a speed read by the chain map only as a velocity: `eta_a
//! = s cos(theta)` and `eta_b = s sin(theta)`, as for a unicycle or a car.
//!
//! Over the states, the level set is a thin tube about `v = k1(y)` that
//! winds through the heading and the speed, and the searches spent most of
//! their boxes on its boundary (the deployable racetrack: 62,000 of 200,000
//! boxes proven outside it, against 28,000 proven within the limits). Over
//! the outputs and the errors the tube is a ball per output, which
//! `contract_errors` trims exactly; the states come back from the velocity
//! `w = (eta_a, eta_b)` as `s = |w|` and `theta` its angle, enclosed from
//! a box's corners (`Interval::atan2`).
//!
//! That is one branch of the chain map: `(theta + pi, -s)` has the same
//! velocity. Where the law is symmetric under that mirror (checked in the
//! CAS: the drift unchanged, each column of `A(x)` unchanged or negated),
//! the mirror branch has the same `Psi`, `phi`, `|det A|` and `|u_i|`, and
//! each input of a negated column changes sign: the searches cover the
//! branch `s >= 0` and the mirror holds the rest.

use std::ops::Neg;

use rasp_cas::{Cas, Fun, Id, Node, SystemAnalysis};

use crate::interval::Interval;
use crate::problem::{Problem, StateKind};

/// Largest probability the CAS's zero test may leave that a symmetry it
/// accepts is false (Schwartz-Zippel over the prime `2^61 - 1`).
const ZERO_ERROR: f64 = 1e-20;

/// An angle-speed pair and the law's mirror symmetry.
#[derive(Clone, Debug)]
pub(crate) struct Polar {
    /// The heading's state.
    pub angle: usize,
    /// The speed's state.
    pub speed: usize,
    /// The chain coordinate `s cos(theta)`.
    pub cos_row: usize,
    /// The chain coordinate `s sin(theta)`.
    pub sin_row: usize,
    /// Per input: whether it changes sign on the mirror branch.
    pub flips: Vec<bool>,
}

impl Polar {
    /// The state on the other branch with the same velocity: `(theta + pi,
    /// -s)`, the heading kept within `(-pi, pi]`.
    pub fn mirror(&self, x: &mut [f64]) {
        let pi = std::f64::consts::PI;
        let t = x[self.angle] + pi;
        x[self.angle] = if t > pi { t - 2.0 * pi } else { t };
        x[self.speed] = -x[self.speed];
    }
}

impl Problem {
    /// The range of input `i` over both branches of a velocity, from its
    /// range on the searched one: negated on the mirror
    /// where `A`'s column is.
    pub(crate) fn both_branches(&self, i: usize, range: Interval) -> Interval {
        match &self.polar {
            Some(p) if p.flips[i] => range.hull(range.neg()),
            _ => range,
        }
    }

    /// What limits must hold on the searched branch of a velocity for
    /// `limits` to hold on both: an input that changes sign on the mirror
    /// keeps within the limit and its reflection (an interval that nothing
    /// lies in when they do not meet).
    pub(crate) fn on_both_branches(&self, limits: &[Option<Interval>]) -> Vec<Option<Interval>> {
        limits
            .iter()
            .enumerate()
            .map(|(i, l)| match (&self.polar, l) {
                (Some(p), Some(l)) if p.flips[i] => {
                    let core = l.meet(l.neg()).unwrap_or(Interval {
                        lo: f64::INFINITY,
                        hi: f64::NEG_INFINITY,
                    });
                    Some(core)
                }
                _ => *l,
            })
            .collect()
    }
}

/// The angle-speed pair of a model whose other states are all chain
/// coordinates and whose law is mirror symmetric; `None` otherwise (the
/// searches then run over the states).
pub(crate) fn detect(
    cas: &mut Cas,
    sys: &SystemAnalysis,
    eta: &[Id],
    kinds: &[StateKind],
) -> Option<Polar> {
    // A disturbance's effect on Psi is not covered by the symmetry check.
    if !sys.p.is_empty() {
        return None;
    }
    let of = |want: &StateKind| {
        let mut it = kinds.iter().enumerate().filter(|(_, k)| *k == want);
        let first = it.next()?.0;
        it.next().is_none().then_some(first)
    };
    let (angle, speed) = (of(&StateKind::Angle)?, of(&StateKind::Solved)?);
    let chains = kinds
        .iter()
        .filter(|k| matches!(k, StateKind::Chain(_)))
        .count();
    if chains + 2 != kinds.len() || eta.len() != kinds.len() {
        return None;
    }
    let (th, s) = (sys.states[angle], sys.states[speed]);
    let (cos, sin) = (cas.cos(th), cas.sin(th));
    let mut roots: Vec<Id> = eta.to_vec();
    roots.extend(sys.a.iter().flatten());
    roots.extend(&sys.alpha);
    // The heading only as sin(theta) and cos(theta): then the mirror is the
    // substitution below, exactly.
    let bare = roots.contains(&th)
        || cas.reachable(&roots).into_iter().any(|id| {
            !matches!(cas.node(id), Node::Func(Fun::Sin | Fun::Cos, a) if *a == th)
                && cas.node(id).children().any(|c| c == th)
        });
    if bare {
        return None;
    }
    let same = |cas: &mut Cas, a: Id, b: Id| match cas.equal(a, b) {
        rasp_cas::ZeroVerdict::Zero { error_bound } => error_bound <= ZERO_ERROR,
        _ => false,
    };
    let free: Vec<usize> = (0..eta.len())
        .filter(|j| !kinds.contains(&StateKind::Chain(*j)))
        .collect();
    let [p, q] = free[..] else {
        return None;
    };
    let (sc, ss) = (cas.mul(s, cos), cas.mul(s, sin));
    let (cos_row, sin_row) = if same(cas, eta[p], sc) && same(cas, eta[q], ss) {
        (p, q)
    } else if same(cas, eta[q], sc) && same(cas, eta[p], ss) {
        (q, p)
    } else {
        return None;
    };
    let (ncos, nsin, ns) = (cas.neg(cos), cas.neg(sin), cas.neg(s));
    let map = [(cos, ncos), (sin, nsin), (s, ns)];
    let mirror = |cas: &mut Cas, e: Id| cas.subst1(e, &map);
    for &e in eta.iter().chain(&sys.alpha) {
        let m = mirror(cas, e);
        if !same(cas, m, e) {
            return None;
        }
    }
    let nu = sys.inputs.len();
    let mut flips = Vec::with_capacity(nu);
    for j in 0..nu {
        let column: Vec<Id> = sys.a.iter().map(|row| row[j]).collect();
        let mirrored: Vec<Id> = column.iter().map(|&e| mirror(cas, e)).collect();
        let kept = column.iter().zip(&mirrored).all(|(&e, &m)| same(cas, m, e));
        let negated = !kept
            && column.iter().zip(&mirrored).all(|(&e, &m)| {
                let n = cas.neg(e);
                same(cas, m, n)
            });
        if !kept && !negated {
            return None;
        }
        flips.push(negated);
    }
    Some(Polar {
        angle,
        speed,
        cos_row,
        sin_row,
        flips,
    })
}
