//! Poles of the dynamics inside the safe set: a denominator of `xdot` that
//! vanishes at a state whose outputs satisfy `psi > 0`.
//!
//! Denominators proven nonzero are skipped. For the others, states are
//! sampled (in the simulate box, else in `[-10, 10]^n`), the safe ones kept,
//! and a sign change of the denominator between two safe states is bisected
//! to a state where it vanishes; the warning is given only if that state is
//! itself safe, so a shipped model whose denominators stay positive (the
//! arm's `det M`) gets none.

use rasp_dsl::Model;
use rasp_poly::F64Poly;

use crate::analysis::{Analysis, CasWarning};
use crate::cas::Cas;
use crate::node::{Id, Node};
use crate::nonsingular::prove_nonzero;
use crate::sampling::{box_points, default_box, short, state_box};

/// Sampled states per model.
const SAMPLES: usize = 2_000;
/// Sign changes bisected per denominator.
const MAX_CROSSINGS: usize = 20;
/// Bisection steps per crossing.
const BISECTIONS: usize = 60;
/// Distinct denominators examined per model (each costs a few thousand evaluations).
const MAX_DENOMINATORS: usize = 8;
/// Denominators larger than this (DAG nodes) are not examined.
const MAX_DENOMINATOR_NODES: usize = 2_000;
/// Denominators printed in full up to this tree size.
const SHOWN_TREE: u64 = 200;

/// One warning per pole inside the safe set, at the first equation that has it.
pub(crate) fn pole_warnings(
    cas: &mut Cas,
    model: &Model,
    analysis: &Analysis,
    xdot: &[Id],
) -> Vec<CasWarning> {
    let states = analysis.system.states.clone();
    let bounds = state_box(model).unwrap_or_else(|| default_box(states.len()));
    let psi = analysis.psi.to_f64_poly();
    let h = analysis.system.h.clone();
    let mut warnings = Vec::new();
    let mut seen: Vec<Id> = Vec::new();
    for (i, &e) in xdot.iter().enumerate() {
        for base in denominators(cas, e) {
            if seen.contains(&base)
                || seen.len() >= MAX_DENOMINATORS
                || cas.dag_size(&[base]) > MAX_DENOMINATOR_NODES
            {
                continue;
            }
            seen.push(base);
            if prove_nonzero(cas, base, &states).is_some() {
                continue;
            }
            let probe = Probe {
                cas,
                states: &states,
                h: &h,
                psi: &psi,
                base,
            };
            let Some(at) = probe.safe_zero(&bounds) else {
                continue;
            };
            let names: Vec<String> = states
                .iter()
                .zip(&at)
                .map(|(&s, v)| format!("{} = {}", cas.symbol_name(s).unwrap_or("?"), short(*v)))
                .collect();
            let denominator = if cas.tree_size(&[base]) <= SHOWN_TREE {
                cas.to_text(base)
            } else {
                "(a large expression)".to_string()
            };
            warnings.push(CasWarning::Pole {
                what: format!("der({})", model.states[i].name),
                denominator,
                at: format!("approximately {}", names.join(", ")),
                span: model.spans.dynamics.get(i).copied(),
            });
            break;
        }
    }
    warnings
}

/// Bases of negative powers reachable from `e` that are not constants.
fn denominators(cas: &Cas, e: Id) -> Vec<Id> {
    let mut out = Vec::new();
    for id in cas.reachable(&[e]) {
        if let Node::Prod { factors, .. } = cas.node(id) {
            for &(b, k) in factors.iter() {
                if k < 0 && cas.as_const(b).is_none() && !out.contains(&b) {
                    out.push(b);
                }
            }
        }
    }
    out
}

/// Evaluates one denominator and the safe set at states.
struct Probe<'a> {
    cas: &'a Cas,
    states: &'a [Id],
    h: &'a [Id],
    psi: &'a F64Poly,
    base: Id,
}

impl Probe<'_> {
    /// `(denominator, psi(h(x)))` at a state.
    fn at(&self, x: &[f64]) -> (f64, f64) {
        let point: Vec<(Id, f64)> = self.states.iter().copied().zip(x.iter().copied()).collect();
        let mut roots = vec![self.base];
        roots.extend_from_slice(self.h);
        let v = self.cas.eval_f64(&roots, &point);
        let psi = if v[1..].iter().all(|y| y.is_finite()) {
            self.psi.eval(&v[1..])
        } else {
            f64::NAN
        };
        (v[0], psi)
    }

    /// A safe state where the denominator vanishes, if sampling finds one.
    fn safe_zero(&self, bounds: &[(f64, f64)]) -> Option<Vec<f64>> {
        let mut positive: Vec<Vec<f64>> = Vec::new();
        let mut negative: Vec<Vec<f64>> = Vec::new();
        for x in box_points(bounds, 0x5EED_F913, SAMPLES) {
            let (d, psi) = self.at(&x);
            if psi.is_nan() || psi <= 0.0 || !d.is_finite() {
                continue;
            }
            if d == 0.0 {
                return Some(x);
            }
            let side = if d > 0.0 {
                &mut positive
            } else {
                &mut negative
            };
            if side.len() < MAX_CROSSINGS {
                side.push(x);
            }
        }
        for (p, n) in positive.iter().zip(&negative) {
            if let Some(x) = self.bisect(p, n) {
                return Some(x);
            }
        }
        None
    }

    /// The zero of the denominator between a positive and a negative state,
    /// when it is a zero (not a jump through infinity) and lies in the safe set.
    fn bisect(&self, p: &[f64], n: &[f64]) -> Option<Vec<f64>> {
        let (mut a, mut b) = (p.to_vec(), n.to_vec());
        let scale = self.at(p).0.abs().max(self.at(n).0.abs()).max(1e-300);
        for _ in 0..BISECTIONS {
            let m: Vec<f64> = a.iter().zip(&b).map(|(x, y)| (x + y) / 2.0).collect();
            let (d, _) = self.at(&m);
            if !d.is_finite() {
                return None;
            }
            if d > 0.0 { a = m } else { b = m }
        }
        let (d, psi) = self.at(&a);
        (psi > 0.0 && d.abs() <= 1e-6 * scale).then_some(a)
    }
}
