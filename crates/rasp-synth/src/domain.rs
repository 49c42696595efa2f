//! Where the model and the law are defined, on the certified set.
//!
//! Every `sqrt`, `log` and division of the dynamics, the outputs and the
//! law's chain coordinates, `A(x)` and `alpha(x)` needs its argument
//! nonnegative, positive or nonzero. A condition is met when it is proven
//! exactly at every state (in the CAS), or proven on a set that holds the
//! certified set (interval branch and bound in rasp-bound). Otherwise the
//! certificate is withdrawn: the identity it rests on is formal, and says
//! nothing where the expressions are undefined. Seeded states of the
//! certified set then look for a witness, so the reason can name a state.
//!
//! The singular set of `A(x)` is not among these: the generated code
//! solves `A u = v - alpha` itself and reports a singular matrix as its
//! own status, and the deployment proves the clearance from it.

use num_traits::ToPrimitive;
use rand::{Rng, SeedableRng};
use rasp_bound::domain::{DOMAIN_BUDGET, DomainProof, DomainSets, prove_on_safe_set};
use rasp_cas::{Analysis, Cas, Id, PartialOp, Source, operations_with};
use rasp_dsl::Model;
use rasp_poly::Poly;

/// States drawn when looking for a witness.
const WITNESS_DRAWS: usize = 20_000;
/// Seed of that draw.
const WITNESS_SEED: u64 = 0x5EED_D03A;

/// How one condition fared.
#[derive(Clone, Debug, PartialEq)]
pub enum DomainVerdict {
    /// Proven exactly at every state.
    Everywhere(String),
    /// Proven on a set that holds the certified set.
    OnCertifiedSet {
        /// Boxes of the interval proof.
        boxes: usize,
    },
    /// Not proven.
    Unproven {
        /// Why the proof failed.
        why: String,
        /// A state of the certified set where the condition fails, with
        /// `Psi` and the argument there (doubles).
        witness: Option<Witness>,
    },
}

/// A sampled state of the certified set where a condition fails.
#[derive(Clone, Debug, PartialEq)]
pub struct Witness {
    /// The state.
    pub x: Vec<f64>,
    /// `Psi(x)`, positive.
    pub psi: f64,
    /// The argument of the operation there.
    pub value: f64,
}

/// One partial operation and its verdict.
#[derive(Clone, Debug)]
pub struct DomainCondition {
    /// The operation, its argument and where it is.
    pub op: PartialOp,
    /// Proven, and how; or not.
    pub verdict: DomainVerdict,
}

impl DomainCondition {
    /// Whether the condition holds on the certified set.
    pub fn proven(&self) -> bool {
        !matches!(self.verdict, DomainVerdict::Unproven { .. })
    }
}

/// The partial operations of the model and of the law, each decided on the
/// certified set `{certificate > 0}` (`guiding` is the function that guides).
pub fn check_domain(
    cas: &mut Cas,
    model: &Model,
    analysis: &Analysis,
    guiding: &Poly,
    certificate: Id,
) -> Vec<DomainCondition> {
    let sys = &analysis.system;
    let mut law: Vec<Id> = sys.eta.iter().flatten().copied().collect();
    law.extend(sys.a.iter().flatten());
    law.extend(&sys.alpha);
    let site = "the control law";
    let sources: Vec<Source<'_>> = law
        .iter()
        .map(|&root| Source {
            root,
            site,
            span: None,
        })
        .collect();
    // The law's derivatives of `sqrt(a)` divide by it: merged with the
    // model's `sqrt`, the operation then needs `a > 0`.
    let ops = operations_with(cas, model, analysis, &sources);
    let sets = DomainSets {
        cas,
        states: &sys.states,
        h: &sys.h,
        psi: guiding,
        domain: &analysis.domain,
    };
    let mut out: Vec<DomainCondition> = ops
        .into_iter()
        .map(|op| {
            let verdict = match &op.everywhere {
                Some(how) => DomainVerdict::Everywhere(how.clone()),
                None => {
                    match prove_on_safe_set(&sets, op.argument, op.requirement, DOMAIN_BUDGET) {
                        DomainProof::Proven { boxes } => DomainVerdict::OnCertifiedSet { boxes },
                        DomainProof::Unproven { why } => {
                            DomainVerdict::Unproven { why, witness: None }
                        }
                    }
                }
            };
            DomainCondition { op, verdict }
        })
        .collect();
    if out.iter().any(|c| !c.proven()) {
        find_witnesses(cas, model, analysis, certificate, &mut out);
    }
    out
}

/// Seeded states of the simulation box (else `[-10, 10]^n`) in the
/// certified set outside the target, where an unproven condition fails.
fn find_witnesses(
    cas: &Cas,
    model: &Model,
    analysis: &Analysis,
    certificate: Id,
    conds: &mut [DomainCondition],
) {
    let sys = &analysis.system;
    let bounds: Vec<(f64, f64)> = match &model.synthesis.simulation.initial_box {
        Some(b) if b.len() == sys.states.len() => {
            let f = |q: &rasp_poly::Q| q.to_f64().unwrap_or(0.0);
            b.iter().map(|(lo, hi)| (f(lo), f(hi))).collect()
        }
        _ => vec![(-10.0, 10.0); sys.states.len()],
    };
    let phi = analysis.phi.to_f64_poly();
    let mut roots = vec![certificate];
    roots.extend(&sys.h);
    let first_arg = roots.len();
    roots.extend(conds.iter().map(|c| c.op.argument));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(WITNESS_SEED);
    for _ in 0..WITNESS_DRAWS {
        let x: Vec<f64> = bounds
            .iter()
            .map(|&(lo, hi)| rng.gen_range(lo..=hi))
            .collect();
        let point: Vec<(Id, f64)> = sys.states.iter().copied().zip(x.iter().copied()).collect();
        let v = cas.eval_f64(&roots, &point);
        let (psi, y) = (v[0], &v[1..first_arg]);
        // NaN compares false: a state where Psi or phi is undefined is no witness.
        let in_set = psi > 0.0 && phi.eval(y) >= 0.0;
        if !in_set {
            continue;
        }
        for (c, &value) in conds.iter_mut().zip(&v[first_arg..]) {
            if let DomainVerdict::Unproven {
                witness: w @ None, ..
            } = &mut c.verdict
                && !c.op.requirement.holds(value)
            {
                *w = Some(Witness {
                    x: x.clone(),
                    psi,
                    value,
                });
            }
        }
    }
}

/// The first unproven condition as the reason the certificate is withdrawn.
pub fn failure(
    conds: &[DomainCondition],
    cas: &Cas,
    states: &[Id],
    guided: bool,
) -> Option<String> {
    let c = conds.iter().find(|c| !c.proven())?;
    let DomainVerdict::Unproven { why, witness } = &c.verdict else {
        return None;
    };
    let op = &c.op;
    let mut s = format!(
        "{} in {} needs {} {}, and rasp cannot show that it holds on the certified set",
        op.operation,
        op.site,
        op.text,
        op.requirement.relation()
    );
    match witness {
        Some(w) => {
            let at: Vec<String> = states
                .iter()
                .zip(&w.x)
                .map(|(&s, v)| format!("{} = {v:.4}", cas.symbol_name(s).unwrap_or("?")))
                .collect();
            s.push_str(&format!(
                ": at {} (Psi = {:.4} > 0, inside the certified set) it is {:.4e}, so the model is undefined there",
                at.join(", "),
                w.psi,
                w.value
            ));
        }
        None => s.push_str(&format!(" ({why})")),
    }
    s.push_str(if guided {
        "; shrink the guide (or the safe set) to where the expression is defined"
    } else {
        "; shrink the safe set to where the expression is defined (psi <= 0 wherever it is not), or add a guide inside that part"
    });
    Some(s)
}
