//! The analysis's errors and warnings as diagnostics pointing into the source.

use rasp_dsl::{Diagnostic, Diagnostics};

use crate::error::CasError;
use crate::warning::CasWarning;

/// The CAS's errors as diagnostics (at the start of the file when an error carries no span).
pub fn error_diagnostics(errors: &[CasError]) -> Diagnostics {
    Diagnostics::from_vec(
        errors
            .iter()
            .map(|e| {
                let d = Diagnostic::new(e.span().unwrap_or_default(), e.to_string());
                match e {
                    CasError::NotAffine { among, .. } if *among != "inputs" => d
                        .with_primary(format!("not affine in the {among}"))
                        .with_help(
                            "write the equation as f(x) + g(x) u + p(x) w: inputs and disturbances appear only linearly, never multiplied together",
                        ),
                    CasError::NotAffine { .. } => {
                        d.with_primary("not affine in the inputs").with_help(
                            "write the equation as f(x) + g(x) u: inputs appear only linearly",
                        )
                    }
                    CasError::Undefined { .. } => d.with_primary("undefined"),
                    CasError::RelativeDegreeNotDefined { .. } => {
                        d.with_primary("these outputs").with_help(
                            "choose outputs whose derivatives are steered by independent inputs, or extend an input by integrators (a dynamic extension: make it a state whose second derivative is the new input, as examples/vtol.rasp does with its thrust)",
                        )
                    }
                    CasError::RelativeDegreeNotReached { .. } => d
                        .with_primary("no input reaches this output")
                        .with_help("choose an output that the inputs influence"),
                    _ => d,
                }
            })
            .collect(),
    )
}

/// The warnings that carry a span, as warning diagnostics.
pub fn warning_diagnostics(warnings: &[CasWarning]) -> Diagnostics {
    Diagnostics::from_vec(
        warnings
            .iter()
            .filter_map(|w| {
                let span = w.span()?;
                let label = match w {
                    CasWarning::Singular { .. } | CasWarning::MaybeSingular { .. } => {
                        "these outputs"
                    }
                    CasWarning::InternalDynamics { .. } => "not steered",
                    CasWarning::Pole { .. } => "pole",
                    CasWarning::EmptyTarget { .. }
                    | CasWarning::TargetDisjoint { .. }
                    | CasWarning::TargetOutsidePlot { .. } => "the target",
                };
                Some(Diagnostic::warning(span, w.to_string()).with_primary(label))
            })
            .collect(),
    )
}
