//! Syntax tree to validated model: names, shapes, contexts, exact constants.
//!
//! One pass in source order (names are declared before use), collecting every
//! error instead of stopping at the first. Each statement is lowered into
//! scalar expressions; each use is then checked against its context
//! (dynamics, outputs, sets, constants) through the dependencies the scalars
//! carry, so an error points at the very subexpression that breaks the rule.

use std::collections::HashMap;
use std::rc::Rc;

use num_rational::BigRational;

use crate::ast::*;
use crate::diagnostic::Diagnostic;
use crate::matrix::{self, MAX_SIDE, MatrixError};
use crate::model::{self, Expr, Func, OutputFn, Param, Span, Symbol};
use crate::number::{self, MAX_POWER};
use crate::synthesis::SynthesisBuilder;
use crate::value::{self, FoldError, Info, Origin, Scalar, Slots, Value};

mod arithmetic;
mod contexts;
mod declarations;
mod expressions;
mod lists;
mod text;

pub(crate) use text::{did_you_mean, short_number};
use text::{entries_text, file_stem, keyword_span, plural, symbol};

/// Functions of one scalar.
const SCALAR_FUNCTIONS: [(&str, Func); 6] = [
    ("sin", Func::Sin),
    ("cos", Func::Cos),
    ("tan", Func::Tan),
    ("exp", Func::Exp),
    ("log", Func::Log),
    ("sqrt", Func::Sqrt),
];
/// Functions of a matrix.
const MATRIX_FUNCTIONS: [&str; 3] = ["inv", "det", "transpose"];

/// A name in scope.
#[derive(Clone, Debug)]
pub(crate) enum Entity {
    State(usize),
    Input(usize),
    Disturbance(usize),
    Output(usize),
    Param(usize),
    Let(Rc<Value>),
    /// A parameter or let whose definition had errors: uses stay silent.
    Failed,
}

impl Entity {
    pub fn kind(&self) -> &'static str {
        match self {
            Entity::State(_) => "a state",
            Entity::Input(_) => "an input",
            Entity::Disturbance(_) => "a disturbance",
            Entity::Output(_) => "an output",
            Entity::Param(_) => "a parameter",
            Entity::Let(_) => "a let binding",
            Entity::Failed => "a name with errors",
        }
    }
}

/// Where an expression is used, which decides what it may depend on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Context {
    /// `der(x) = ...`: states, inputs, lets; no outputs.
    Dynamics,
    /// `output y = ...`: states and lets; no inputs, no outputs.
    OutputDef,
    /// Sets and domain facts: polynomials in the outputs.
    OutputFn,
}

pub(crate) struct Lowerer<'s> {
    pub source: &'s str,
    pub diags: Vec<Diagnostic>,
    pub scope: HashMap<String, (Entity, Span)>,
    /// First declaration of every name anywhere in the file, for "declared later" hints.
    declared_anywhere: HashMap<String, Span>,
    pub slots: Slots,
    pub states: Vec<Symbol>,
    pub inputs: Vec<Symbol>,
    /// Limits `[lo, hi]` per input, in input order.
    input_limits: Vec<Option<(BigRational, BigRational)>>,
    pub disturbances: Vec<Symbol>,
    /// The bound `D` of `w in [-D, D]` per disturbance.
    disturbance_bounds: Vec<Option<BigRational>>,
    pub params: Vec<Param>,
    pub outputs: Vec<(Symbol, Expr)>,
    /// Where each output's expression is written, in output order.
    output_spans: Vec<Span>,
    output_decl_span: Option<Span>,
    /// Per state: the `der` statement, its right-hand side and the equation.
    ders: Vec<Option<(Span, Span, Expr)>>,
    /// States whose equation was written, even if it had errors (so that a
    /// broken equation is not also reported as missing).
    der_written: Vec<bool>,
    sets: [Option<OutputFn>; 3],
    set_written: [bool; 3],
    domain: Vec<OutputFn>,
    fn_names: HashMap<String, Span>,
    model_name: Option<Name>,
    synthesis: Option<(SynthesisBuilder, Span)>,
}

impl<'s> Lowerer<'s> {
    pub fn new(source: &'s str) -> Self {
        Self {
            source,
            diags: Vec::new(),
            scope: HashMap::new(),
            declared_anywhere: HashMap::new(),
            slots: Slots::default(),
            states: Vec::new(),
            inputs: Vec::new(),
            input_limits: Vec::new(),
            disturbances: Vec::new(),
            disturbance_bounds: Vec::new(),
            params: Vec::new(),
            outputs: Vec::new(),
            output_spans: Vec::new(),
            output_decl_span: None,
            ders: Vec::new(),
            der_written: Vec::new(),
            sets: [None, None, None],
            set_written: [false; 3],
            domain: Vec::new(),
            fn_names: HashMap::new(),
            model_name: None,
            synthesis: None,
        }
    }

    pub fn error(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    // ------------------------------------------------------------ statements

    pub fn run(&mut self, statements: &[Statement]) {
        self.collect_declarations(statements);
        for statement in statements {
            self.statement(statement);
        }
    }

    fn collect_declarations(&mut self, statements: &[Statement]) {
        let mut note = |name: &Name| {
            self.declared_anywhere
                .entry(name.text.clone())
                .or_insert(name.span);
        };
        for statement in statements {
            match statement {
                Statement::State(names) => names.iter().for_each(&mut note),
                Statement::Input(items) | Statement::Disturbance(items) => {
                    items.iter().for_each(|i| note(&i.name))
                }
                Statement::Param(bs) | Statement::Let(bs) | Statement::Output(bs) => {
                    bs.iter().for_each(|b| note(&b.name))
                }
                _ => {}
            }
        }
    }

    fn statement(&mut self, statement: &Statement) {
        match statement {
            Statement::Model(name) => {
                if let Some(first) = &self.model_name {
                    let first = first.span;
                    self.error(
                        Diagnostic::new(name.span, "the model is named twice")
                            .with_label(first, "first named here"),
                    );
                } else {
                    self.model_name = Some(name.clone());
                }
            }
            Statement::State(names) => {
                for name in names {
                    let index = self.states.len();
                    if self.declare(name, Entity::State(index)) {
                        self.states.push(symbol(name));
                        self.ders.push(None);
                        self.der_written.push(false);
                    }
                }
            }
            Statement::Input(items) => items.iter().for_each(|i| self.input(i)),
            Statement::Disturbance(items) => items.iter().for_each(|i| self.disturbance(i)),
            Statement::Param(bindings) => bindings.iter().for_each(|b| self.param(b)),
            Statement::Let(bindings) => bindings.iter().for_each(|b| self.let_binding(b)),
            Statement::Der(target, rhs, span) => self.der(target, rhs, *span),
            Statement::Output(bindings) => {
                let span = bindings.first().map(|b| b.span).unwrap_or_default();
                self.output_decl_span.get_or_insert(span);
                bindings.iter().for_each(|b| self.output(b));
            }
            Statement::Set(kind, binding) => self.set(*kind, binding),
            Statement::Domain(name, lhs, cmp, rhs, span) => {
                self.domain(name, lhs, *cmp, rhs, *span)
            }
            Statement::Synthesis(items, span) => {
                if let Some((_, first)) = &self.synthesis {
                    let first = *first;
                    self.error(
                        Diagnostic::new(
                            keyword_span(*span, "synthesis"),
                            "a second synthesis block",
                        )
                        .with_label(first, "the first one is here")
                        .with_help("merge the settings into one `synthesis { ... }`"),
                    );
                } else {
                    let builder = SynthesisBuilder::lower(self, items);
                    self.synthesis = Some((builder, *span));
                }
            }
        }
    }

    /// Declares a name; reports duplicates and reserved names.
    fn declare(&mut self, name: &Name, entity: Entity) -> bool {
        if name.text == "pi"
            || SCALAR_FUNCTIONS.iter().any(|(f, _)| *f == name.text)
            || MATRIX_FUNCTIONS.contains(&name.text.as_str())
        {
            self.error(
                Diagnostic::new(name.span, format!("`{}` is a built-in name", name.text))
                    .with_primary("reserved")
                    .with_help("choose another name"),
            );
            return false;
        }
        if let Some((existing, first)) = self.scope.get(&name.text) {
            let (kind, first) = (existing.kind(), *first);
            self.error(
                Diagnostic::new(name.span, format!("`{}` is declared twice", name.text))
                    .with_primary("declared again here")
                    .with_label(first, format!("first declared here, as {kind}")),
            );
            return false;
        }
        self.scope.insert(name.text.clone(), (entity, name.span));
        true
    }

    // ------------------------------------------------------------ the model

    pub fn finish(mut self, path: &str) -> Result<model::Model, Vec<Diagnostic>> {
        // "Missing" errors point at the last character of the text.
        let trimmed = self.source.trim_end();
        let last = trimmed.chars().next_back().map_or(0, char::len_utf8);
        let end = Span {
            start: trimmed.len() - last,
            end: trimmed.len(),
        };
        if self.states.is_empty() {
            self.error(
                Diagnostic::new(end, "the model declares no state")
                    .with_primary("the model ends here")
                    .with_help("declare states with `state x1, x2`"),
            );
        }
        if self.inputs.is_empty() {
            self.error(
                Diagnostic::new(end, "the model declares no input")
                    .with_primary("the model ends here")
                    .with_help("declare inputs with `input u1, u2`"),
            );
        }
        if !self.inputs.is_empty() && self.outputs.len() != self.inputs.len() {
            let (n, m) = (self.inputs.len(), self.outputs.len());
            let at = self.output_decl_span.unwrap_or(end);
            let first_input = self.inputs[0].span;
            self.error(
                Diagnostic::new(
                    at,
                    format!(
                        "{n} input{} but {m} output{}: rasp needs as many outputs as inputs",
                        plural(n),
                        plural(m)
                    ),
                )
                .with_primary("outputs declared here")
                .with_label(first_input, "inputs declared here")
                .with_help("each output is steered by its own chain of the control law"),
            );
        }
        for (slot, what, example) in [
            (0, "safe set", "safe psi = ..."),
            (1, "target set", "target phi = ..."),
        ] {
            if !self.set_written[slot] {
                self.error(
                    Diagnostic::new(end, format!("the model has no {what}"))
                        .with_primary("the model ends here")
                        .with_help(format!("add `{example}`, a polynomial in the outputs")),
                );
            }
        }
        let mut dynamics = Vec::with_capacity(self.states.len());
        let mut dynamics_spans = Vec::with_capacity(self.states.len());
        let mut missing = Vec::new();
        for (i, der) in self.ders.iter().enumerate() {
            match der {
                Some((_, rhs, e)) => {
                    dynamics.push(e.clone());
                    dynamics_spans.push(*rhs);
                }
                None if !self.der_written[i] => missing.push(i),
                None => {}
            }
        }
        for i in missing {
            let state = &self.states[i];
            let d = Diagnostic::new(
                state.span,
                format!("the state `{}` has no equation", state.name),
            )
            .with_primary("declared here")
            .with_help(format!("add `der({}) = ...`", state.name));
            self.diags.push(d);
        }
        let synthesis = match self.synthesis.take() {
            Some((builder, _)) => builder.finish(&mut self),
            None => model::Synthesis::default(),
        };
        if !self.diags.is_empty() {
            return Err(self.diags);
        }
        let [safe, target, guide] = self.sets;
        let (Some(safe), Some(target)) = (safe, target) else {
            return Err(vec![Diagnostic::new(
                end,
                "the model has no safe or target set",
            )]);
        };
        let name = self.model_name.map_or_else(|| file_stem(path), |n| n.text);
        Ok(model::Model {
            name,
            states: self.states,
            inputs: self.inputs,
            input_limits: self.input_limits,
            disturbances: self.disturbances,
            disturbance_bounds: self.disturbance_bounds,
            params: self.params,
            lets: self.slots.lets,
            dynamics,
            outputs: self.outputs,
            safe,
            target,
            guide,
            domain: self.domain,
            synthesis,
            spans: model::SourceSpans {
                dynamics: dynamics_spans,
                outputs: self.output_spans,
            },
        })
    }
}
