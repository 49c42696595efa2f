//! Internal dynamics: what the certificate says about the states the
//! controller does not steer, and when rasp can prove them bounded.
//!
//! When the relative degrees sum to less than the number of states, the
//! certificate constrains the chain coordinates only. rasp proves the rest
//! bounded in one case it can decide exactly: the states outside the chains,
//! `z`, evolve as `dz/dt = F z + G(x)` with `F` a constant rational matrix
//! that is Hurwitz (Routh-Hurwitz on its characteristic polynomial, in
//! exact arithmetic), no input enters them, and `G` reads only chain
//! coordinates and angles, which a bounded certified set bounds. Then `z`
//! is input-to-state stable with a bounded input and stays bounded.

use num_traits::{Signed, Zero};
use rasp_cas::{Analysis, Cas, Id, Node};
use rasp_poly::{Poly, Q};

/// The verdict on the internal dynamics of a system with `sum gamma < n`.
#[derive(Clone, Debug, PartialEq)]
pub struct InternalDynamics {
    /// Their dimension, `n - sum gamma`.
    pub dim: usize,
    /// The states outside the chains.
    pub states: Vec<String>,
    /// How they were proven bounded, when they were.
    pub proof: Option<String>,
    /// Why no proof, when there is none.
    pub why: Option<String>,
}

impl InternalDynamics {
    /// Whether the internal states are proven bounded.
    pub fn proven(&self) -> bool {
        self.proof.is_some()
    }

    /// `theta, dtheta` or `the internal dynamics`.
    pub fn named(&self) -> String {
        if self.states.is_empty() {
            format!("{}-dimensional internal dynamics", self.dim)
        } else {
            self.states.join(", ")
        }
    }

    /// One sentence on what the certificate covers.
    pub fn sentence(&self) -> String {
        match &self.proof {
            Some(p) => format!(
                "the internal dynamics ({}) are proven bounded: {p}",
                self.named()
            ),
            None => format!(
                "the certificate covers the outputs' chains only: the internal dynamics ({}) are not certified ({})",
                self.named(),
                self.why.as_deref().unwrap_or("no proof")
            ),
        }
    }
}

/// What the generated code's header says of a certified law.
pub const CERTIFIED_NOTE: &str =
    "exact rational SOS certificate; certificate identity checked exactly";

/// The header note of a certified law: [`CERTIFIED_NOTE`], and what it
/// says of the internal dynamics when there are some.
pub fn certified_note(internal: Option<&InternalDynamics>) -> String {
    match internal {
        Some(i) => format!("{CERTIFIED_NOTE}; {}", i.sentence()),
        None => CERTIFIED_NOTE.to_string(),
    }
}

/// The internal dynamics of an analysed model, `None` when there are none.
/// `guiding` is the function that guides: the certified set is bounded in
/// the chain coordinates when it or a domain fact is coercive.
pub fn internal_dynamics(
    cas: &mut Cas,
    analysis: &Analysis,
    guiding: &Poly,
) -> Option<InternalDynamics> {
    let sys = &analysis.system;
    if sys.internal_dynamics_dim == 0 {
        return None;
    }
    let bounded = std::iter::once(guiding)
        .chain(&analysis.domain)
        .any(|p| rasp_bound::coercive_radius(p, 0.0).is_some());
    let eta: Vec<Id> = sys.eta.iter().flatten().copied().collect();
    let outside: Vec<usize> = (0..sys.states.len())
        .filter(|&k| !eta.iter().any(|&e| cas.depends_on(e, &[sys.states[k]])))
        .collect();
    let names = outside
        .iter()
        .map(|&k| cas.symbol_name(sys.states[k]).unwrap_or("?").to_string())
        .collect();
    let mut out = InternalDynamics {
        dim: sys.internal_dynamics_dim,
        states: names,
        proof: None,
        why: None,
    };
    out.why = Some(
        match prove_bounded(cas, analysis, &outside, &eta, bounded) {
            Ok(proof) => {
                out.proof = Some(proof);
                return Some(out);
            }
            Err(why) => why,
        },
    );
    Some(out)
}

/// The proof, or why there is none.
fn prove_bounded(
    cas: &mut Cas,
    analysis: &Analysis,
    outside: &[usize],
    eta: &[Id],
    bounded: bool,
) -> Result<String, String> {
    let sys = &analysis.system;
    if outside.len() != sys.internal_dynamics_dim {
        return Err("they are not a set of states outside the chains".into());
    }
    if !bounded {
        return Err("the certified set is not proven bounded".into());
    }
    let z: Vec<Id> = outside.iter().map(|&k| sys.states[k]).collect();
    let chain_states: Vec<Id> = sys
        .states
        .iter()
        .copied()
        .filter(|s| eta.contains(s))
        .collect();
    let mut f = Vec::new();
    for &k in outside {
        let name = cas.symbol_name(sys.states[k]).unwrap_or("?").to_string();
        if sys.g.iter().any(|g| !cas.is_zero_const(g[k])) {
            return Err(format!("an input enters der({name})"));
        }
        // dz_k/dt = sum_j F_kj z_j + G_k(x): the coefficients F_kj are the
        // derivatives, which must be constants, and the rest free of z.
        let mut row = Vec::new();
        for &zj in &z {
            let d = cas.deriv(sys.f[k], zj);
            match cas.as_const(d) {
                Some(q) => row.push(q.clone()),
                None => return Err(format!("der({name}) is not linear in the internal states")),
            }
        }
        let lin: Vec<(Q, Id)> = row.iter().cloned().zip(z.iter().copied()).collect();
        let linear = cas.linear(Q::zero(), lin);
        let rest = cas.sub(sys.f[k], linear);
        for s in sys.states.iter().copied() {
            if chain_states.contains(&s) || !cas.depends_on(rest, &[s]) {
                continue;
            }
            let ok = !z.contains(&s) && reads_only_through_trig(cas, rest, s);
            if !ok {
                return Err(format!(
                    "der({name}) reads {} outside a chain coordinate",
                    cas.symbol_name(s).unwrap_or("?")
                ));
            }
        }
        f.push(row);
    }
    let charpoly = characteristic(&f);
    if !routh_hurwitz(&charpoly) {
        return Err(format!(
            "their linear part has the characteristic polynomial {}, which is not Hurwitz",
            charpoly_text(&charpoly)
        ));
    }
    let eqs: Vec<String> = outside
        .iter()
        .map(|&k| {
            format!(
                "der({}) = {}",
                cas.symbol_name(sys.states[k]).unwrap_or("?"),
                cas.to_text(sys.f[k])
            )
        })
        .collect();
    Ok(format!(
        "{} is linear in them with a Hurwitz matrix (characteristic polynomial {}, Routh-Hurwitz in exact arithmetic) and a forcing bounded on the certified set, so they are input-to-state stable",
        eqs.join(", "),
        charpoly_text(&charpoly)
    ))
}

/// Whether `e` reads the state `s` only through `sin` and `cos`.
fn reads_only_through_trig(cas: &Cas, e: Id, s: Id) -> bool {
    let mut bare = std::collections::HashMap::new();
    for id in cas.reachable(&[e]) {
        let b = match cas.node(id) {
            Node::Sym(_) => id == s,
            Node::Func(rasp_cas::Fun::Sin | rasp_cas::Fun::Cos, _) => false,
            n => n.children().any(|c| bare[&c]),
        };
        bare.insert(id, b);
    }
    !bare[&e]
}

/// Coefficients `c_0 .. c_n` (`c_n = 1`) of `det(s I - F)`, by the
/// Faddeev-LeVerrier recursion in exact arithmetic.
fn characteristic(f: &[Vec<Q>]) -> Vec<Q> {
    let n = f.len();
    let mut c = vec![Q::zero(); n + 1];
    c[n] = Q::from_integer(1.into());
    let mut m = vec![vec![Q::zero(); n]; n];
    for k in 1..=n {
        // M_k = F M_{k-1} + c_{n-k+1} I; c_{n-k} = -tr(F M_k) / k.
        let mut next = vec![vec![Q::zero(); n]; n];
        for i in 0..n {
            for j in 0..n {
                let mut s = Q::zero();
                for l in 0..n {
                    s += &f[i][l] * &m[l][j];
                }
                if i == j {
                    s += &c[n - k + 1];
                }
                next[i][j] = s;
            }
        }
        m = next;
        let mut tr = Q::zero();
        for i in 0..n {
            for l in 0..n {
                tr += &f[i][l] * &m[l][i];
            }
        }
        c[n - k] = -tr / Q::from_integer((k as i64).into());
    }
    c
}

/// Whether every root of `c_0 + c_1 s + ... + c_n s^n` (`c_n > 0`) has a
/// negative real part: the first column of the Routh array is positive.
fn routh_hurwitz(c: &[Q]) -> bool {
    let n = c.len() - 1;
    let mut rows: Vec<Vec<Q>> = vec![
        (0..=n).rev().step_by(2).map(|i| c[i].clone()).collect(),
        (0..n).rev().step_by(2).map(|i| c[i].clone()).collect(),
    ];
    while rows.len() < n + 1 {
        let (a, b) = (&rows[rows.len() - 2], &rows[rows.len() - 1]);
        let Some(b0) = b.first().filter(|q| q.is_positive()).cloned() else {
            return false;
        };
        let next: Vec<Q> = (0..a.len().saturating_sub(1))
            .map(|j| {
                let bj = b.get(j + 1).cloned().unwrap_or_else(Q::zero);
                (&b0 * &a[j + 1] - &a[0] * bj) / &b0
            })
            .collect();
        rows.push(next);
    }
    rows.iter()
        .all(|r| r.first().is_some_and(|q| q.is_positive()))
}

fn charpoly_text(c: &[Q]) -> String {
    let p = Poly::from_terms(
        1,
        c.iter()
            .enumerate()
            .filter(|(_, q)| !q.is_zero())
            .map(|(k, q)| (vec![k as u32], q.clone())),
    );
    crate::report::poly_text(&p, &["s".to_string()])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64) -> Q {
        Q::from_integer(n.into())
    }

    #[test]
    fn hurwitz_decisions() {
        // s + 1, s^2 + 3 s + 2, s^3 + s^2 + s + 1 (roots on the axis), s - 1.
        assert!(routh_hurwitz(&[q(1), q(1)]));
        assert!(routh_hurwitz(&[q(2), q(3), q(1)]));
        assert!(!routh_hurwitz(&[q(1), q(1), q(1), q(1)]));
        assert!(routh_hurwitz(&[q(1), q(3), q(3), q(1)]));
        assert!(!routh_hurwitz(&[q(-1), q(1)]));
        assert!(!routh_hurwitz(&[q(1), q(0), q(1)]));
    }

    #[test]
    fn characteristic_polynomial() {
        // F = [[0, 1], [-2, -3]]: s^2 + 3 s + 2.
        let f = vec![vec![q(0), q(1)], vec![q(-2), q(-3)]];
        assert_eq!(characteristic(&f), vec![q(2), q(3), q(1)]);
    }
}
