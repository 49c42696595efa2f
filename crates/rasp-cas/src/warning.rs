//! Non-fatal findings of the analysis, each with the source span it is about.

use std::fmt;

use rasp_dsl::Span;

/// A non-fatal finding of the analysis.
#[derive(Clone, Debug, PartialEq)]
pub enum CasWarning {
    /// `det A(x)` is not identically zero but vanishes somewhere.
    Singular {
        /// The equation of the singular set, `... = 0`.
        equation: String,
        /// The outputs, whose choice gives this `A(x)`.
        span: Option<Span>,
    },
    /// `det A(x)` is not constant, and rasp could not tell where it vanishes.
    MaybeSingular {
        /// DAG size of `det A`.
        dag_nodes: usize,
        /// Whether `det A` itself was printed (it is then not "too large to print").
        printed: bool,
        /// The outputs.
        span: Option<Span>,
    },
    /// `sum gamma < n`: internal dynamics the controller does not steer.
    InternalDynamics {
        /// Their dimension `n - sum gamma`.
        dim: usize,
        /// States that no chain coordinate depends on.
        outside: Vec<String>,
        /// The equation of the first state outside the chains (else the outputs).
        span: Option<Span>,
    },
    /// A denominator of the dynamics vanishes at a state inside the safe set.
    Pole {
        /// `der(x1)`.
        what: String,
        /// The denominator, as text.
        denominator: String,
        /// The state where it vanishes, as text (`x1 = 0, x2 = 1/2`).
        at: String,
        /// The equation's right-hand side.
        span: Option<Span>,
    },
    /// No point with `phi < 0` was found (or `phi >= 0` was proven).
    EmptyTarget {
        /// Whether `phi >= 0` everywhere was proven exactly.
        proven: bool,
        /// Where rasp looked, when it only sampled.
        region: String,
        /// The target.
        span: Option<Span>,
    },
    /// The target has points, but none of them in the safe set.
    TargetDisjoint {
        /// Where rasp looked.
        region: String,
        /// The least distance in the outputs between a sampled safe point
        /// and a sampled target point (an estimate from above).
        distance: Option<f64>,
        /// The target.
        span: Option<Span>,
    },
    /// The target meets the safe set, but not inside the plot box.
    TargetOutsidePlot {
        /// The target.
        span: Option<Span>,
    },
}

impl CasWarning {
    /// The source span the warning is about, when known.
    pub fn span(&self) -> Option<Span> {
        match self {
            CasWarning::Singular { span, .. }
            | CasWarning::MaybeSingular { span, .. }
            | CasWarning::InternalDynamics { span, .. }
            | CasWarning::Pole { span, .. }
            | CasWarning::EmptyTarget { span, .. }
            | CasWarning::TargetDisjoint { span, .. }
            | CasWarning::TargetOutsidePlot { span } => *span,
        }
    }
}

impl fmt::Display for CasWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CasWarning::Singular { equation, .. } => write!(
                f,
                "the decoupling matrix A(x) is singular where {equation}; the controller is not defined there"
            ),
            CasWarning::MaybeSingular {
                dag_nodes,
                printed: false,
                ..
            } => write!(
                f,
                "det A(x) is not constant and may vanish somewhere (an expression of {dag_nodes} DAG nodes, too large to print)"
            ),
            CasWarning::MaybeSingular { printed: true, .. } => write!(
                f,
                "det A(x) is not constant and may vanish somewhere (rasp could not simplify it to say where)"
            ),
            CasWarning::InternalDynamics { dim, outside, .. } => {
                write!(
                    f,
                    "the relative degrees sum to less than the number of states: {dim}-dimensional internal (zero) dynamics are not steered by the controller"
                )?;
                match outside.len() {
                    0 => write!(
                        f,
                        "; every state enters some chain coordinate, so they are a combination of states"
                    ),
                    1 => write!(
                        f,
                        "; the state {} is outside the chains: its range along trajectories is not controlled",
                        outside[0]
                    ),
                    _ => write!(
                        f,
                        "; the states {} are outside the chains: their range along trajectories is not controlled",
                        outside.join(", ")
                    ),
                }
            }
            CasWarning::Pole {
                what,
                denominator,
                at,
                ..
            } => write!(
                f,
                "{what} has a pole inside the safe set: its denominator {denominator} vanishes at {at}"
            ),
            CasWarning::EmptyTarget { proven: true, .. } => write!(
                f,
                "the target set is empty: phi > 0 everywhere (proven exactly), so no trajectory can reach it"
            ),
            CasWarning::EmptyTarget {
                proven: false,
                region,
                ..
            } => write!(
                f,
                "the target set looks empty: phi < 0 at none of the points sampled in {region}"
            ),
            CasWarning::TargetDisjoint {
                region, distance, ..
            } => {
                write!(
                    f,
                    "the target set does not meet the safe set: psi > 0 and phi < 0 at none of the points sampled in {region}"
                )?;
                if let Some(d) = distance {
                    write!(
                        f,
                        " (the nearest sampled points of the two sets are {d:.4} apart in the outputs)"
                    )?;
                }
                write!(
                    f,
                    ", so no controller can bring a safe state to the target without leaving the safe set, and no guide can help: move the target into the safe set or enlarge the safe set"
                )
            }
            CasWarning::TargetOutsidePlot { .. } => write!(
                f,
                "the part of the target inside the safe set lies outside the plot box: the plots will not show it"
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn too_large_to_print_only_when_it_was_not_printed() {
        let w = |printed| {
            CasWarning::MaybeSingular {
                dag_nodes: 9000,
                printed,
                span: None,
            }
            .to_string()
        };
        assert!(w(false).contains("too large to print"), "{}", w(false));
        assert!(!w(true).contains("too large to print"), "{}", w(true));
        assert!(w(true).contains("could not simplify"), "{}", w(true));
    }
}
