//! The bound problem of a certified synthesis: its law and certificate as
//! `rasp-bound` needs them, for level sets, input bounds and clearance.

use rasp_bound::{BoundError, LawData, Problem};

use crate::Synthesis;

/// The bound problem of a synthesis with a controller; `None` without one.
pub fn bound_problem(s: &mut Synthesis) -> Option<Result<Problem, BoundError>> {
    let (backstep, design) = (s.backstep.as_ref()?, s.design.as_ref()?);
    Some(Problem::new(LawData {
        cas: &mut s.cas,
        system: &s.analysis.system,
        backstep,
        mu: &design.mu,
        lambda: &design.lambda,
        psi: &s.guiding,
        phi: &s.analysis.phi,
        domain: &s.analysis.domain,
    }))
}
