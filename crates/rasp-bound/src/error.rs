//! Why a level set cannot be bounded.

/// Why rasp cannot prove bounds on a level set.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BoundError {
    /// The certificate does not have the form `psi - sum e^2 / (2 mu)`.
    #[error("the certificate has an unexpected form: {0}")]
    Structure(String),
    /// A state does not enter the chain coordinates and is not an angle.
    #[error(
        "state {state} does not enter the chain coordinates and is not an angle, so the level set does not confine it"
    )]
    OutsideChains {
        /// The state.
        state: String,
    },
    /// States the chain map does not determine on the level set.
    #[error("cannot confine {} on the level set: {why}", states.join(", "))]
    NotSolvable {
        /// The states.
        states: Vec<String>,
        /// Why.
        why: String,
    },
    /// Neither `psi` nor a domain fact bounds the outputs.
    #[error(
        "the level set is not bounded in the outputs: neither psi nor a domain fact has a negative definite leading form"
    )]
    Unbounded,
    /// The level set outside the target is empty.
    #[error("the level set lies inside the target")]
    EmptyLevel,
    /// No level makes `A(x)` provably nonsingular.
    #[error("no level of the certificate is proven clear of the singular set of A(x)")]
    NoClearLevel,
}
