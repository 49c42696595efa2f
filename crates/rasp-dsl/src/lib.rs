//! The rasp text language: grammar, parser, validator and the typed model.
//!
//! [`parse_model`] reads a `.rasp` file into a validated [`Model`] or returns
//! every error found, each with a span; [`Diagnostics::render`] shows them
//! with the source lines underlined.

mod ast;
pub mod diagnostic;
pub mod display;
pub mod limits;
mod lower;
mod matrix;
pub mod model;
pub mod number;
mod syntax;
mod synthesis;
mod value;

pub use diagnostic::{Diagnostic, Diagnostics, Label, line_col};
pub use display::{Names, format_expr, render_model};
pub use model::*;

use lower::{Entity, Lowerer};

/// Parses and validates a model; `path` names it in messages and gives the
/// model its name when the file has no `model NAME` line.
pub fn parse_model(source: &str, path: &str) -> Result<Model, Diagnostics> {
    let statements = syntax::parse_file(source).map_err(Diagnostics::from_vec)?;
    let mut lowerer = Lowerer::new(source);
    lowerer.run(&statements);
    lowerer.finish(path).map_err(Diagnostics::from_vec)
}

/// Parses a polynomial over the given output names (for example `k1` read
/// back from a file): `Expr::Output(i)` refers to `outputs[i]`.
pub fn parse_output_poly(text: &str, outputs: &[&str]) -> Result<Expr, Diagnostics> {
    let ast = syntax::parse_expression(text).map_err(Diagnostics::from_vec)?;
    let mut lowerer = Lowerer::new(text);
    for (i, name) in outputs.iter().enumerate() {
        lowerer
            .scope
            .entry((*name).to_string())
            .or_insert((Entity::Output(i), Span::default()));
    }
    let result = lowerer.output_function(&ast, "the polynomial");
    match result {
        Some(s) if lowerer.diags.is_empty() => Ok(s.expr),
        _ => Err(Diagnostics::from_vec(lowerer.diags)),
    }
}
