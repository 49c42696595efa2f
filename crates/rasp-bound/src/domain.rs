//! The condition of a partial operation (`sqrt`, `log`, a division),
//! proven on a set that holds the certified set.
//!
//! The certificate `Psi = psi(y) - sum |e|^2 / (2 mu)` is at most `psi`, so
//! `C_Psi = {Psi > 0}` lies in `{x : psi(h(x)) > 0}` and in the domain
//! facts. The proof runs branch and bound over the states the condition and
//! the outputs read: an angle (every expression reads it through `sin` or
//! `cos` of an integer multiple) over one period, a state that is an output
//! over a box that provably holds `{psi >= 0}`, any other state over the
//! whole line. A box is done when `psi(h(x)) <= 0` or a domain fact is
//! negative on it (no state of `C_Psi` there), or when the condition holds
//! on all of it, all in outward-rounded intervals.

use rasp_cas::{Cas, Id, Requirement};
use rasp_poly::Poly;

use crate::interval::Interval;
use crate::problem::periodic;
use crate::region::coercive_radius;
use crate::tape::{Slot, Tape};

/// What is known about the sets that hold the certified set.
pub struct DomainSets<'a> {
    /// The expression arena.
    pub cas: &'a Cas,
    /// The state symbols, in order.
    pub states: &'a [Id],
    /// The output maps `h(x)`.
    pub h: &'a [Id],
    /// The guiding function over the outputs (`psi`, or the guide).
    pub psi: &'a Poly,
    /// The domain facts `d(y) >= 0`.
    pub domain: &'a [Poly],
}

/// The outcome of one proof.
#[derive(Clone, Debug, PartialEq)]
pub enum DomainProof {
    /// The condition holds on every state of the set.
    Proven {
        /// Boxes examined.
        boxes: usize,
    },
    /// Not proven; why, in words.
    Unproven {
        /// Why.
        why: String,
    },
}

/// Boxes one condition may spend.
pub const DOMAIN_BUDGET: usize = 200_000;

/// Proves `arg` meets `req` at every state `x` with `psi(h(x)) > 0` and
/// every domain fact `d(h(x)) >= 0`.
pub fn prove_on_safe_set(
    sets: &DomainSets<'_>,
    arg: Id,
    req: Requirement,
    budget: usize,
) -> DomainProof {
    let cas = sets.cas;
    let n = sets.states.len();
    let mut tape = Tape::new(n);
    let inputs: Vec<Slot> = (0..n).map(|k| tape.input(k)).collect();
    tape.set_state_slots(inputs);
    let a = tape.cas(cas, arg, sets.states);
    let y: Vec<Slot> = sets
        .h
        .iter()
        .map(|&hi| tape.cas(cas, hi, sets.states))
        .collect();
    let mut outs = vec![a, tape.poly(sets.psi, &y)];
    outs.extend(sets.domain.iter().map(|d| tape.poly(d, &y)));
    tape.set_outputs(&outs);

    let mut roots = vec![arg];
    roots.extend_from_slice(sets.h);
    let radius = std::iter::once(sets.psi)
        .chain(sets.domain)
        .filter_map(|p| coercive_radius(p, 0.0))
        .fold(f64::INFINITY, f64::min);
    let pi = Interval::pi().hi;
    let mut start = Vec::with_capacity(n);
    let mut free: Vec<String> = Vec::new();
    for &s in sets.states {
        let read = cas.depends_on(arg, &[s]) || sets.h.iter().any(|&hi| cas.depends_on(hi, &[s]));
        let range = if !read {
            Interval::ENTIRE
        } else if periodic(cas, &roots, s) {
            Interval::new(-pi, pi)
        } else if radius.is_finite() && sets.h.contains(&s) {
            Interval::new(-radius, radius)
        } else {
            if cas.depends_on(arg, &[s]) {
                free.push(cas.symbol_name(s).unwrap_or("?").to_string());
            }
            Interval::ENTIRE
        };
        start.push(range);
    }

    let mut stack = vec![start];
    let (mut regs, mut out) = (Vec::new(), Vec::new());
    let mut boxes = 0;
    while let Some(b) = stack.pop() {
        boxes += 1;
        if boxes > budget {
            return DomainProof::Unproven {
                why: unbounded(&free).unwrap_or_else(|| format!("not proven in {budget} boxes")),
            };
        }
        tape.eval(&b, &mut regs, &mut out);
        if out[1].hi <= 0.0 || out[2..].iter().any(|d| d.hi < 0.0) {
            continue;
        }
        let v = out[0];
        let holds = match req {
            Requirement::Positive => v.lo > 0.0,
            Requirement::Nonnegative => v.lo >= 0.0,
            Requirement::Nonzero => v.lo > 0.0 || v.hi < 0.0,
        };
        if holds {
            continue;
        }
        let widest = (0..n)
            .filter(|&k| b[k].is_bounded() && b[k].width() > 1e-9 * (1.0 + b[k].mag()))
            .max_by(|&i, &j| b[i].width().total_cmp(&b[j].width()));
        let Some(k) = widest else {
            return DomainProof::Unproven {
                why: unbounded(&free).unwrap_or_else(|| {
                    let near: Vec<String> = sets
                        .states
                        .iter()
                        .zip(&b)
                        .filter(|(_, r)| r.is_bounded())
                        .map(|(&s, r)| format!("{} = {:.4}", cas.symbol_name(s).unwrap_or("?"), r.mid()))
                        .collect();
                    format!(
                        "near {} (where psi > 0 is not excluded) the argument's enclosure fails the condition on boxes as narrow as rounding allows",
                        near.join(", ")
                    )
                }),
            };
        };
        let (lo, hi) = b[k].split();
        let mut left = b.clone();
        left[k] = lo;
        let mut right = b;
        right[k] = hi;
        stack.push(left);
        stack.push(right);
    }
    DomainProof::Proven { boxes }
}

/// Why a proof that reads states of unknown range fails.
fn unbounded(free: &[String]) -> Option<String> {
    (!free.is_empty()).then(|| {
        format!(
            "it depends on {}, which rasp does not bound on the certified set",
            free.join(", ")
        )
    })
}
