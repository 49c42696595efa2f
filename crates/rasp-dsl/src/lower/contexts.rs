//! Contexts: what an expression may depend on where it is used, and exact constants.

use super::*;

impl<'s> Lowerer<'s> {
    // ------------------------------------------------------------ contexts

    /// Checks a scalar against a context, reporting the first violation.
    pub fn check(&mut self, s: &Scalar, context: Context, subject: &str) -> bool {
        let info = &s.info;
        let (origin, message, help) = match context {
            Context::Dynamics => match &info.output {
                Some(o) => (
                    o.clone(),
                    format!(
                        "{subject} uses {}: dynamics are written in states and inputs",
                        o.describe()
                    ),
                    Some(
                        "outputs may appear only in `safe`, `target`, `guide` and `domain`"
                            .to_string(),
                    ),
                ),
                None => return true,
            },
            Context::OutputDef => {
                if let Some(o) = &info.output {
                    (
                        o.clone(),
                        format!(
                            "{subject} uses {}: outputs are defined in the states",
                            o.describe()
                        ),
                        Some("write the other output's expression instead".to_string()),
                    )
                } else if let Some(o) = &info.input {
                    (
                        o.clone(),
                        format!(
                            "{subject} uses {}: outputs must not depend on {}",
                            o.describe(),
                            if o.what.starts_with("the disturbance") {
                                "disturbances"
                            } else {
                                "inputs"
                            }
                        ),
                        Some("an output is a function y = h(x) of the states".to_string()),
                    )
                } else {
                    return true;
                }
            }
            Context::OutputFn => {
                if let Some(o) = info.state.as_ref().or(info.input.as_ref()) {
                    let help = self.output_hint(o);
                    (
                        o.clone(),
                        format!(
                            "{subject} uses {}: it must be written in the outputs",
                            o.describe()
                        ),
                        Some(help),
                    )
                } else if let Some(o) = &info.nonpoly {
                    (
                        o.clone(),
                        format!("{subject} is not a polynomial in the outputs: it uses {}", o.describe()),
                        Some(
                            "sets and domain facts are polynomials with rational coefficients: \
                             only + - *, division by constants and powers with integer exponents >= 0"
                                .to_string(),
                        ),
                    )
                } else {
                    return true;
                }
            }
        };
        let label = match &origin.via {
            Some(_) => origin.describe(),
            None => origin.what.clone(),
        };
        let mut d = Diagnostic::new(origin.span, message).with_primary(label);
        if let Some(help) = help {
            d = d.with_help(help);
        }
        self.error(d);
        false
    }

    /// "use the output `y1`, defined as `x1`" when an output is exactly that state.
    pub(super) fn output_hint(&self, origin: &Origin) -> String {
        let name = origin.what.split('`').nth(1).unwrap_or("");
        let state = self.states.iter().position(|s| s.name == name);
        let matching = state.and_then(|i| {
            self.outputs
                .iter()
                .find(|(_, e)| *e == Expr::State(i))
                .map(|(sym, _)| sym.name.clone())
        });
        let names: Vec<&str> = self.outputs.iter().map(|(s, _)| s.name.as_str()).collect();
        match matching {
            Some(output) => format!("`{output}` is defined as `{name}`: write `{output}` instead"),
            None if names.is_empty() => {
                "declare outputs with `output y1 = ...` before the sets".to_string()
            }
            None => format!("the outputs are {}", names.join(", ")),
        }
    }

    /// Lowers a constant: an exact rational scalar (parameters allowed).
    pub fn constant(&mut self, ast: &Ast, subject: &str) -> Option<BigRational> {
        self.slots.enabled = false;
        let value = self.lower(ast)?;
        let s = match value {
            Value::Scalar(s) => s,
            other => {
                self.error(
                    Diagnostic::new(
                        ast.span,
                        format!("{subject} must be a number, found {}", other.shape()),
                    )
                    .with_help("use `let` for vectors and matrices"),
                );
                return None;
            }
        };
        if let Some(q) = s.as_const() {
            return Some(q.clone());
        }
        let info = &s.info;
        let d = if let Some(o) = info
            .state
            .as_ref()
            .or(info.input.as_ref())
            .or(info.output.as_ref())
        {
            Diagnostic::new(
                o.span,
                format!("{subject} must be a constant, but it uses {}", o.describe()),
            )
            .with_primary("not a constant")
        } else if let Some(o) = &info.nonpoly {
            Diagnostic::new(
                o.span,
                format!(
                    "{subject} must be an exact rational, but it uses {}",
                    o.describe()
                ),
            )
            .with_primary("not rational")
            .with_help("write a decimal or a fraction, as in `3.1416` or `355/113`")
        } else {
            Diagnostic::new(ast.span, format!("{subject} must be a constant"))
        };
        self.error(d);
        None
    }
}
