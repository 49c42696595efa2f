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
    pub params: Vec<Param>,
    pub outputs: Vec<(Symbol, Expr)>,
    output_decl_span: Option<Span>,
    ders: Vec<Option<(Span, Expr)>>,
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
            params: Vec::new(),
            outputs: Vec::new(),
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

    /// Source text of a span, whitespace collapsed, for helper slot names.
    pub fn snippet(&self, span: Span) -> String {
        let text = self.source.get(span.start..span.end).unwrap_or("?");
        let mut out = String::new();
        for word in text.split_whitespace() {
            if !out.is_empty() {
                out.push(' ');
            }
            out.push_str(word);
        }
        if out.chars().count() > 48 {
            let cut: String = out.chars().take(45).collect();
            out = format!("{cut}...");
        }
        out
    }

    /// A snippet usable before `[i]`: parenthesised unless it is one word or call.
    fn label(&self, span: Span) -> String {
        let text = self.snippet(span);
        let simple = text.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            || (text.ends_with(')')
                && text.find('(').is_some_and(|i| {
                    i > 0
                        && text[..i]
                            .chars()
                            .all(|c| c.is_ascii_alphanumeric() || c == '_')
                        && balanced_inside(&text[i..])
                }));
        if simple { text } else { format!("({text})") }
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
                Statement::State(names) | Statement::Input(names) => {
                    names.iter().for_each(&mut note)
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
            Statement::Input(names) => {
                for name in names {
                    let index = self.inputs.len();
                    if self.declare(name, Entity::Input(index)) {
                        self.inputs.push(symbol(name));
                    }
                }
            }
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

    fn param(&mut self, b: &Binding) {
        let Some(value) = self.constant(&b.value, &format!("the parameter `{}`", b.name.text))
        else {
            self.declare(&b.name, Entity::Failed);
            return;
        };
        let index = self.params.len();
        if self.declare(&b.name, Entity::Param(index)) {
            self.params.push(Param {
                name: b.name.text.clone(),
                value,
                span: b.name.span,
            });
        }
    }

    fn let_binding(&mut self, b: &Binding) {
        match self.let_value(b) {
            Some(value) => self.declare(&b.name, Entity::Let(Rc::new(value))),
            None => self.declare(&b.name, Entity::Failed),
        };
    }

    fn let_value(&mut self, b: &Binding) -> Option<Value> {
        self.slots.enabled = true;
        let value = self.lower(&b.value)?;
        let mixed = value.scalars().into_iter().find_map(|s| {
            let other = s.info.state.as_ref().or(s.info.input.as_ref())?;
            Some((s.info.output.clone()?, other.clone()))
        });
        if let Some((output, other)) = mixed {
            self.error(
                Diagnostic::new(
                    b.value.span,
                    format!(
                        "`{}` mixes outputs and states: it uses {} and {}",
                        b.name.text,
                        output.describe(),
                        other.describe()
                    ),
                )
                .with_label(output.span, "output used here")
                .with_label(other.span, "state or input used here")
                .with_help(
                    "a let is either a function of the states (and inputs) or of the outputs",
                ),
            );
            return None;
        }
        let name = &b.name.text;
        let value = match value {
            Value::Scalar(s) => Value::Scalar(self.slot_entry(s, name.clone(), b.span)),
            Value::Matrix {
                rows,
                cols,
                entries,
            } => Value::Matrix {
                rows,
                cols,
                entries: entries
                    .into_iter()
                    .enumerate()
                    .map(|(k, s)| {
                        let entry = matrix::entry_name(name, rows, cols, k / cols, k % cols);
                        self.slot_entry(s, entry, b.span)
                    })
                    .collect(),
            },
        };
        Some(value)
    }

    /// Stores one scalar of a let in a slot unless it is a leaf or a
    /// function of the outputs (which is inlined where it is used).
    fn slot_entry(&mut self, s: Scalar, name: String, span: Span) -> Scalar {
        if s.is_atom() || s.info.output.is_some() {
            s
        } else {
            self.slots.push(s, name, span)
        }
    }

    fn resolve_state(&mut self, name: &Name) -> Option<usize> {
        match self.scope.get(&name.text) {
            Some((Entity::State(i), _)) => Some(*i),
            Some((entity, decl)) => {
                let (kind, decl) = (entity.kind(), *decl);
                self.error(
                    Diagnostic::new(
                        name.span,
                        format!("der() of `{}`, which is {kind}, not a state", name.text),
                    )
                    .with_primary("not a state")
                    .with_label(decl, "declared here")
                    .with_help("only states have equations `der(x) = ...`"),
                );
                None
            }
            None => {
                let d = Diagnostic::new(name.span, format!("unknown state `{}`", name.text))
                    .with_primary("not declared");
                let d = self.unknown_help(d, &name.text);
                self.error(d);
                None
            }
        }
    }

    /// The states of a let that is a vector of states, as names at `name`'s span.
    fn state_vector(&self, name: &Name) -> Option<Vec<Name>> {
        let Some((Entity::Let(value), _)) = self.scope.get(&name.text) else {
            return None;
        };
        let Value::Matrix {
            rows,
            cols,
            entries,
        } = value.as_ref()
        else {
            return None;
        };
        if *rows != 1 && *cols != 1 {
            return None;
        }
        entries
            .iter()
            .map(|s| match s.expr {
                Expr::State(i) => Some(Name {
                    text: self.states[i].name.clone(),
                    span: name.span,
                }),
                _ => None,
            })
            .collect()
    }

    fn der(&mut self, target: &DerTarget, rhs: &Ast, span: Span) {
        // `der(q) = qd` where `let q = [q1, q2]` names a vector of states.
        if let DerTarget::One(name) = target
            && let Some(names) = self.state_vector(name)
        {
            return self.der(&DerTarget::Many(names, name.span), rhs, span);
        }
        let targets: Vec<(Option<usize>, Span)> = match target {
            DerTarget::One(name) => vec![(self.resolve_state(name), name.span)],
            DerTarget::Many(names, _) => names
                .iter()
                .map(|n| (self.resolve_state(n), n.span))
                .collect(),
        };
        for (index, _) in &targets {
            if let Some(i) = index {
                self.der_written[*i] = true;
            }
        }
        self.slots.enabled = true;
        let Some(value) = self.lower(rhs) else {
            return;
        };
        let scalars: Vec<Scalar> = match (target, value) {
            (DerTarget::One(_), Value::Scalar(s)) => vec![s],
            (
                DerTarget::Many(names, _),
                Value::Matrix {
                    rows,
                    cols,
                    entries,
                },
            ) if (cols == 1 && rows == names.len()) || (rows == 1 && cols == names.len()) => {
                entries
            }
            (target, value) => {
                let wanted = match target {
                    DerTarget::One(_) => "a scalar".to_string(),
                    DerTarget::Many(names, _) => format!("a {}x1 vector", names.len()),
                };
                let target_span = match target {
                    DerTarget::One(n) => n.span,
                    DerTarget::Many(_, s) => *s,
                };
                self.error(
                    Diagnostic::new(
                        rhs.span,
                        format!(
                            "dimension mismatch: the left side needs {wanted}, the right side is {}",
                            value.shape()
                        ),
                    )
                    .with_primary(value.shape())
                    .with_label(target_span, format!("needs {wanted}")),
                );
                return;
            }
        };
        for ((index, target_span), s) in targets.into_iter().zip(scalars) {
            let Some(index) = index else { continue };
            let state = self.states[index].name.clone();
            if !self.check(&s, Context::Dynamics, &format!("der({state})")) {
                continue;
            }
            if let Some((first, _)) = &self.ders[index] {
                let first = *first;
                self.error(
                    Diagnostic::new(
                        target_span,
                        format!("`{state}` has more than one equation der({state}) = ..."),
                    )
                    .with_primary("second equation")
                    .with_label(first, "first equation here"),
                );
                continue;
            }
            self.ders[index] = Some((span, s.expr));
        }
    }

    /// An output is declared even when its expression is wrong, so that its
    /// uses and the output count do not produce follow-up errors.
    fn output(&mut self, b: &Binding) {
        let expr = self.output_expr(b);
        let index = self.outputs.len();
        if self.declare(&b.name, Entity::Output(index)) {
            let expr = expr.unwrap_or_else(|| Expr::Const(BigRational::from_integer(0.into())));
            self.outputs.push((symbol(&b.name), expr));
        }
    }

    fn output_expr(&mut self, b: &Binding) -> Option<Expr> {
        self.slots.enabled = true;
        let value = self.lower(&b.value)?;
        let Value::Scalar(s) = value else {
            self.error(
                Diagnostic::new(
                    b.value.span,
                    format!("an output must be a scalar, found {}", value.shape()),
                )
                .with_primary(value.shape())
                .with_help("declare one output per component, as in `output y1 = ..., y2 = ...`"),
            );
            return None;
        };
        let subject = format!("the output `{}`", b.name.text);
        self.check(&s, Context::OutputDef, &subject)
            .then_some(s.expr)
    }

    /// Lowers a function of the outputs: scalar, polynomial, no states.
    pub fn output_function(&mut self, ast: &Ast, subject: &str) -> Option<Scalar> {
        self.slots.enabled = false;
        let value = self.lower(ast)?;
        let Value::Scalar(s) = value else {
            self.error(Diagnostic::new(
                ast.span,
                format!("{subject} must be a scalar, found {}", value.shape()),
            ));
            return None;
        };
        self.check(&s, Context::OutputFn, subject).then_some(s)
    }

    fn set(&mut self, kind: SetKind, b: &Binding) {
        let (slot, word) = match kind {
            SetKind::Safe => (0, "safe set"),
            SetKind::Target => (1, "target set"),
            SetKind::Guide => (2, "guide"),
        };
        self.set_written[slot] = true;
        let subject = format!("the {word} `{}`", b.name.text);
        let Some(s) = self.output_function(&b.value, &subject) else {
            return;
        };
        if let Some(first) = &self.sets[slot] {
            let first = first.span;
            self.error(
                Diagnostic::new(b.name.span, format!("a second {word}"))
                    .with_label(first, "the first one is here")
                    .with_help(format!("a model has one {word}")),
            );
            return;
        }
        if !self.function_name(&b.name) {
            return;
        }
        self.sets[slot] = Some(OutputFn {
            name: b.name.text.clone(),
            expr: s.expr,
            span: b.name.span,
        });
    }

    /// Names of sets and domain facts must differ from each other.
    fn function_name(&mut self, name: &Name) -> bool {
        if let Some(first) = self.fn_names.get(&name.text) {
            let first = *first;
            self.error(
                Diagnostic::new(name.span, format!("the name `{}` is used twice", name.text))
                    .with_label(first, "first used here"),
            );
            return false;
        }
        self.fn_names.insert(name.text.clone(), name.span);
        true
    }

    fn domain(&mut self, name: &Name, lhs: &Ast, cmp: Comparison, rhs: &Ast, span: Span) {
        let subject = format!("the domain fact `{}`", name.text);
        let l = self.output_function(lhs, &subject);
        let r = self.output_function(rhs, &subject);
        let (Some(l), Some(r)) = (l, r) else { return };
        let difference = match cmp {
            Comparison::AtLeast => l.sub(r),
            Comparison::AtMost => r.sub(l),
        };
        let s = match difference {
            Ok(s) => s,
            Err(e) => {
                self.error(Diagnostic::new(span, e.to_string()));
                return;
            }
        };
        if !self.function_name(name) {
            return;
        }
        self.domain.push(OutputFn {
            name: name.text.clone(),
            expr: s.expr,
            span: name.span,
        });
    }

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
                            "{subject} uses {}: outputs must not depend on inputs",
                            o.describe()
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
    fn output_hint(&self, origin: &Origin) -> String {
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

    // ------------------------------------------------------------ expressions

    fn fold_error(&mut self, span: Span, e: FoldError) {
        let d = Diagnostic::new(span, e.to_string());
        let d = match e {
            FoldError::Number(number::NumberError::DivisionByZero) => {
                d.with_primary("divides by zero")
            }
            FoldError::Number(_) => d.with_primary("too large"),
            FoldError::TooLarge => d.with_help("name shared parts with `let` in the states"),
        };
        self.error(d);
    }

    fn matrix_error(&mut self, span: Span, e: MatrixError, labels: &[(Span, String)]) {
        self.matrix_error_at(span, e, labels, "");
    }

    fn matrix_error_at(
        &mut self,
        span: Span,
        e: MatrixError,
        labels: &[(Span, String)],
        primary: &str,
    ) {
        match e {
            MatrixError::Fold(f) => self.fold_error(span, f),
            other => {
                let mut d = Diagnostic::new(span, other.to_string()).with_primary(primary);
                for (s, text) in labels {
                    d = d.with_label(*s, text.clone());
                }
                self.error(d);
            }
        }
    }

    /// Lowers an expression, reporting errors; `None` once anything failed.
    pub fn lower(&mut self, ast: &Ast) -> Option<Value> {
        let span = ast.span;
        match &ast.kind {
            AstKind::Number(text) => match number::parse_decimal(text) {
                Ok(q) => Some(Value::Scalar(Scalar::constant(q))),
                Err(e) => {
                    self.error(Diagnostic::new(span, e.to_string()).with_primary("this number"));
                    None
                }
            },
            AstKind::Name(name) => self.name(name, span),
            AstKind::Call(name, args) => self.call(name, args, span),
            AstKind::List(items) => self.list(items, span),
            AstKind::Sum(first, rest) => self.sum(first, rest),
            AstKind::Product(first, rest) => self.product(first, rest),
            AstKind::Neg(inner) => {
                let v = self.lower(inner)?;
                matrix::neg(v)
                    .map_err(|e| self.matrix_error(span, e, &[]))
                    .ok()
            }
            AstKind::Power(base, exponents) => self.power(base, exponents, span),
            AstKind::Postfix(base, ops) => self.postfix(base, ops),
        }
    }

    fn name(&mut self, name: &str, span: Span) -> Option<Value> {
        if name == "pi" {
            let info = Info {
                nonpoly: Some(Origin::new(span, "`pi`, which is not rational")),
                ..Info::default()
            };
            return Some(Value::Scalar(Scalar::leaf(Expr::Pi, info)));
        }
        let leaf = |expr: Expr, field: fn(&mut Info) -> &mut Option<Origin>, what: String| {
            let mut info = Info::default();
            *field(&mut info) = Some(Origin::new(span, what));
            Some(Value::Scalar(Scalar::leaf(expr, info)))
        };
        match self.scope.get(name) {
            Some((Entity::State(i), _)) => leaf(
                Expr::State(*i),
                |i| &mut i.state,
                format!("the state `{name}`"),
            ),
            Some((Entity::Input(i), _)) => leaf(
                Expr::Input(*i),
                |i| &mut i.input,
                format!("the input `{name}`"),
            ),
            Some((Entity::Output(i), _)) => leaf(
                Expr::Output(*i),
                |i| &mut i.output,
                format!("the output `{name}`"),
            ),
            Some((Entity::Param(i), _)) => Some(Value::Scalar(Scalar::constant(
                self.params[*i].value.clone(),
            ))),
            Some((Entity::Failed, _)) => None,
            Some((Entity::Let(value), _)) => {
                let through = |s: &Scalar| Scalar::leaf(s.expr.clone(), s.info.through(name, span));
                Some(match value.as_ref() {
                    Value::Scalar(s) => Value::Scalar(through(s)),
                    Value::Matrix {
                        rows,
                        cols,
                        entries,
                    } => Value::Matrix {
                        rows: *rows,
                        cols: *cols,
                        entries: entries.iter().map(through).collect(),
                    },
                })
            }
            None => {
                let d = if SCALAR_FUNCTIONS.iter().any(|(f, _)| *f == name)
                    || MATRIX_FUNCTIONS.contains(&name)
                {
                    Diagnostic::new(span, format!("`{name}` is a function"))
                        .with_primary("used without arguments")
                        .with_help(format!("call it, as in `{name}(x)`"))
                } else {
                    let d = Diagnostic::new(span, format!("unknown name `{name}`"))
                        .with_primary("not declared");
                    self.unknown_help(d, name)
                };
                self.error(d);
                None
            }
        }
    }

    /// Help for an unknown name: declared later, or a near miss.
    fn unknown_help(&self, d: Diagnostic, name: &str) -> Diagnostic {
        // Past the errors that will be shown, suggestions are wasted work.
        if self.diags.len() > crate::diagnostic::MAX_DIAGNOSTICS {
            return d;
        }
        if let Some(later) = self.declared_anywhere.get(name) {
            let (line, _) = crate::diagnostic::line_col(self.source, later.start);
            return d
                .with_label(*later, "declared here, later")
                .with_help(format!("`{name}` is declared on line {line}; names must be declared before they are used"));
        }
        let mut candidates: Vec<&str> = self.scope.keys().map(String::as_str).collect();
        candidates.extend(SCALAR_FUNCTIONS.iter().map(|(f, _)| *f));
        candidates.extend(MATRIX_FUNCTIONS);
        candidates.push("pi");
        match did_you_mean(name, &candidates) {
            Some(best) => d.with_help(format!("did you mean `{best}`?")),
            None => d,
        }
    }

    fn call(&mut self, name: &Name, args: &[Ast], span: Span) -> Option<Value> {
        let f = name.text.as_str();
        let scalar_fn = SCALAR_FUNCTIONS
            .iter()
            .find(|(n, _)| *n == f)
            .map(|(_, f)| *f);
        if scalar_fn.is_none() && !MATRIX_FUNCTIONS.contains(&f) {
            let d = match self.scope.get(f) {
                Some((entity, _)) => Diagnostic::new(
                    name.span,
                    format!("`{f}` is {}, not a function", entity.kind()),
                )
                .with_primary("called here")
                .with_help(format!(
                    "multiplication is written explicitly, as in `{f}*(...)`"
                )),
                None => {
                    let d = Diagnostic::new(name.span, format!("unknown function `{f}`"))
                        .with_primary("not a function");
                    let mut all: Vec<&str> = SCALAR_FUNCTIONS.iter().map(|(f, _)| *f).collect();
                    all.extend(MATRIX_FUNCTIONS);
                    match did_you_mean(f, &all) {
                        Some(best) => d.with_help(format!("did you mean `{best}`?")),
                        None => d.with_help(format!("the functions are {}", all.join(", "))),
                    }
                }
            };
            // Lower the arguments anyway so their errors are reported too.
            for a in args {
                self.lower(a);
            }
            self.error(d);
            return None;
        }
        let values: Vec<Option<Value>> = args.iter().map(|a| self.lower(a)).collect();
        if args.len() != 1 {
            self.error(
                Diagnostic::new(
                    span,
                    format!("`{f}` takes one argument, {} given", args.len()),
                )
                .with_primary("wrong number of arguments"),
            );
            return None;
        }
        let arg = values.into_iter().next()??;
        let arg_span = args[0].span;
        if let Some(func) = scalar_fn {
            let Value::Scalar(s) = arg else {
                self.error(
                    Diagnostic::new(
                        arg_span,
                        format!("`{f}` applies to a scalar, not to {}", arg.shape()),
                    )
                    .with_primary(arg.shape()),
                );
                return None;
            };
            return s
                .func(func, f, name.span)
                .map(Value::Scalar)
                .map_err(|e| self.fold_error(span, e))
                .ok();
        }
        let label = self.label(arg_span);
        let shape = arg.shape();
        let result = match f {
            "transpose" => Ok(matrix::transpose(arg)),
            "det" => matrix::det(arg, &mut self.slots, &label, span).map(Value::Scalar),
            _ => matrix::inv(arg, &mut self.slots, &label, span),
        };
        result
            .map_err(|e| self.matrix_error(span, e, &[(arg_span, shape)]))
            .ok()
    }

    fn list(&mut self, items: &[Ast], span: Span) -> Option<Value> {
        if items.is_empty() {
            self.error(Diagnostic::new(span, "empty list").with_primary("nothing inside"));
            return None;
        }
        if items.len() > MAX_SIDE {
            self.error(Diagnostic::new(
                span,
                format!(
                    "list too long ({} entries; at most {MAX_SIDE})",
                    items.len()
                ),
            ));
            return None;
        }
        let values: Vec<Option<Value>> = items.iter().map(|a| self.lower(a)).collect();
        let values: Vec<Value> = values.into_iter().collect::<Option<_>>()?;
        let rows_literal = items.iter().all(|a| matches!(a.kind, AstKind::List(_)));
        if !rows_literal {
            let mut entries = Vec::with_capacity(values.len());
            let mut ok = true;
            for (v, a) in values.into_iter().zip(items) {
                match v {
                    Value::Scalar(s) => entries.push(s),
                    other => {
                        ok = false;
                        self.error(
                            Diagnostic::new(
                                a.span,
                                format!(
                                    "a list entry must be a scalar (or every entry a row `[...]`), found {}",
                                    other.shape()
                                ),
                            )
                            .with_primary(other.shape()),
                        );
                    }
                }
            }
            let rows = entries.len();
            return ok.then_some(Value::Matrix {
                rows,
                cols: 1,
                entries,
            });
        }
        // A list of literal lists: each inner list is one row.
        let mut width = None;
        let mut entries = Vec::new();
        let mut ok = true;
        for (v, a) in values.into_iter().zip(items) {
            let Value::Matrix {
                rows: n,
                cols: 1,
                entries: row,
            } = v
            else {
                ok = false;
                self.error(Diagnostic::new(
                    a.span,
                    format!("a matrix row must hold scalars, found {}", v.shape()),
                ));
                continue;
            };
            match width {
                None => width = Some((n, a.span)),
                Some((w, first)) if w != n => {
                    ok = false;
                    self.error(
                        Diagnostic::new(
                            a.span,
                            format!(
                                "matrix rows differ in length: this row has {}, the first has {}",
                                entries_text(n),
                                entries_text(w)
                            ),
                        )
                        .with_primary(entries_text(n))
                        .with_label(first, entries_text(w)),
                    );
                    continue;
                }
                Some(_) => {}
            }
            entries.extend(row);
        }
        let (cols, _) = width?;
        ok.then_some(Value::Matrix {
            rows: items.len(),
            cols,
            entries,
        })
    }

    fn sum(&mut self, first: &Ast, rest: &[(bool, Ast)]) -> Option<Value> {
        let head = self.lower(first);
        let tail: Vec<Option<Value>> = rest.iter().map(|(_, a)| self.lower(a)).collect();
        let head = head?;
        let tail: Vec<Value> = tail.into_iter().collect::<Option<_>>()?;
        let all_scalar =
            matches!(head, Value::Scalar(_)) && tail.iter().all(|v| matches!(v, Value::Scalar(_)));
        if all_scalar {
            let mut terms = Vec::with_capacity(tail.len() + 1);
            for (minus, v) in
                std::iter::once((false, head)).chain(rest.iter().map(|(m, _)| *m).zip(tail))
            {
                if let Value::Scalar(s) = v {
                    terms.push((minus, s));
                }
            }
            let span = Span {
                start: first.span.start,
                end: rest.last().map_or(first.span.end, |(_, a)| a.span.end),
            };
            return value::sum(terms)
                .map(Value::Scalar)
                .map_err(|e| self.fold_error(span, e))
                .ok();
        }
        let mut acc = head;
        let mut acc_span = first.span;
        for ((minus, ast), v) in rest.iter().zip(tail) {
            let labels = [(acc_span, acc.shape()), (ast.span, v.shape())];
            let whole = Span {
                start: acc_span.start,
                end: ast.span.end,
            };
            acc = match matrix::add(acc, v, *minus) {
                Ok(v) => v,
                Err(e) => {
                    self.matrix_error(whole, e, &labels);
                    return None;
                }
            };
            acc_span = whole;
        }
        Some(acc)
    }

    fn product(&mut self, first: &Ast, rest: &[(MulOp, Ast)]) -> Option<Value> {
        let head = self.lower(first);
        let tail: Vec<Option<Value>> = rest.iter().map(|(_, a)| self.lower(a)).collect();
        let mut acc = head?;
        let tail: Vec<Value> = tail.into_iter().collect::<Option<_>>()?;
        // A long run of scalar products is multiplied as a balanced tree,
        // like long sums, so that its depth stays logarithmic.
        let all_scalar = matches!(acc, Value::Scalar(_))
            && tail.iter().all(|v| matches!(v, Value::Scalar(_)))
            && rest.iter().all(|(op, _)| *op == MulOp::Mul);
        if all_scalar && rest.len() > 16 {
            let mut factors: Vec<Scalar> = std::iter::once(acc)
                .chain(tail)
                .filter_map(|v| match v {
                    Value::Scalar(s) => Some(s),
                    Value::Matrix { .. } => None,
                })
                .collect();
            let span = Span {
                start: first.span.start,
                end: rest.last().map_or(first.span.end, |(_, a)| a.span.end),
            };
            while factors.len() > 1 {
                let mut next = Vec::with_capacity(factors.len().div_ceil(2));
                let mut iter = factors.into_iter();
                while let Some(a) = iter.next() {
                    match iter.next() {
                        Some(b) => match a.mul(b) {
                            Ok(p) => next.push(p),
                            Err(e) => {
                                self.fold_error(span, e);
                                return None;
                            }
                        },
                        None => next.push(a),
                    }
                }
                factors = next;
            }
            return factors.pop().map(Value::Scalar);
        }
        let mut acc_span = first.span;
        for ((op, ast), v) in rest.iter().zip(tail) {
            let labels = [(acc_span, acc.shape()), (ast.span, v.shape())];
            let whole = Span {
                start: acc_span.start,
                end: ast.span.end,
            };
            // Labels name helper slots; only matrix operands need them, and
            // computing them for every factor of a long product is quadratic.
            let needs_labels =
                matches!(acc, Value::Matrix { .. }) || matches!(v, Value::Matrix { .. });
            let (left, right) = if needs_labels {
                (self.label(acc_span), self.label(ast.span))
            } else {
                (String::new(), String::new())
            };
            let result = match op {
                MulOp::Mul => matrix::mul(acc, v, &mut self.slots, (&left, &right), whole),
                MulOp::Div => matrix::div(acc, v, &mut self.slots, &right, ast.span),
            };
            acc = match result {
                Ok(v) => v,
                Err(e) => {
                    let at = if *op == MulOp::Div { ast.span } else { whole };
                    self.matrix_error(at, e, &labels);
                    return None;
                }
            };
            acc_span = whole;
        }
        Some(acc)
    }

    /// An integer constant for an exponent or an index.
    fn integer(&mut self, ast: &Ast, what: &str) -> Option<BigRational> {
        let saved = self.slots.enabled;
        let q = self.constant(ast, what);
        self.slots.enabled = saved;
        let q = q?;
        if !q.is_integer() {
            let mut d = Diagnostic::new(
                ast.span,
                format!(
                    "{what} must be an integer, not {}",
                    number::format_rational(&q)
                ),
            )
            .with_primary("not an integer");
            if what == "an exponent" && q == BigRational::new(1.into(), 2.into()) {
                d = d.with_help("write `sqrt(x)` for a square root");
            }
            self.error(d);
            return None;
        }
        Some(q)
    }

    fn capped_power(&mut self, q: &BigRational, span: Span) -> Option<i64> {
        match number::to_integer(q) {
            Some(n) if n.abs() <= MAX_POWER => Some(n),
            _ => {
                self.error(
                    Diagnostic::new(
                        span,
                        format!(
                            "exponent {} is too large (at most {MAX_POWER} in absolute value)",
                            short_number(q)
                        ),
                    )
                    .with_primary("too large"),
                );
                None
            }
        }
    }

    fn power(&mut self, base: &Ast, exponents: &[Exponent], span: Span) -> Option<Value> {
        let base_value = self.lower(base);
        // Right-associative: fold the exponents from the right, all constants.
        let mut exponent: Option<(BigRational, Span)> = None;
        let mut failed = false;
        // The first failure ends the chain: later exponents would only
        // repeat it (a chain may be very long).
        for e in exponents.iter().rev() {
            if failed {
                break;
            }
            let Some(mut q) = self.integer(&e.value, "an exponent") else {
                failed = true;
                continue;
            };
            let mut qspan = e.value.span;
            if let Some((upper, uspan)) = exponent.take() {
                let Some(n) = self.capped_power(&upper, uspan) else {
                    failed = true;
                    continue;
                };
                qspan = Span {
                    start: qspan.start,
                    end: uspan.end,
                };
                match number::pow(&q, n) {
                    Ok(v) => q = v,
                    Err(err) => {
                        self.fold_error(qspan, err.into());
                        failed = true;
                        continue;
                    }
                }
            }
            if e.negated {
                q = -q;
            }
            exponent = Some((q, qspan));
        }
        let base_value = base_value?;
        if failed {
            return None;
        }
        let (q, qspan) = exponent?;
        let n = self.capped_power(&q, qspan)?;
        match base_value {
            Value::Scalar(s) => s
                .pow(n, span)
                .map(Value::Scalar)
                .map_err(|e| self.fold_error(span, e))
                .ok(),
            other => {
                self.error(
                    Diagnostic::new(
                        base.span,
                        format!("powers apply to scalars, not to {}", other.shape()),
                    )
                    .with_primary(other.shape())
                    .with_help("write matrix products out, as in `A*A`"),
                );
                None
            }
        }
    }

    fn postfix(&mut self, base: &Ast, ops: &[Postfix]) -> Option<Value> {
        let mut value = self.lower(base);
        let mut value_span = base.span;
        for op in ops {
            match op {
                Postfix::Transpose(s) => {
                    value = value.map(matrix::transpose);
                    value_span.end = s.end;
                }
                Postfix::Index(indices, s) => {
                    let ints: Vec<Option<BigRational>> = indices
                        .iter()
                        .map(|a| self.integer(a, "an index"))
                        .collect();
                    let v = value.take()?;
                    let ints: Vec<BigRational> = ints.into_iter().collect::<Option<_>>()?;
                    let ints: Vec<i64> = ints
                        .iter()
                        .map(|q| number::to_integer(q).unwrap_or(i64::MAX))
                        .collect();
                    let shape = v.shape();
                    match matrix::index(v, &ints) {
                        Ok(v) => value = Some(v),
                        Err(e) => {
                            self.matrix_error_at(*s, e, &[(value_span, shape)], "this index");
                            return None;
                        }
                    }
                    value_span.end = s.end;
                }
            }
        }
        value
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
        let mut missing = Vec::new();
        for (i, der) in self.ders.iter().enumerate() {
            match der {
                Some((_, e)) => dynamics.push(e.clone()),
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
            params: self.params,
            lets: self.slots.lets,
            dynamics,
            outputs: self.outputs,
            safe,
            target,
            guide,
            domain: self.domain,
            synthesis,
        })
    }
}

fn entries_text(n: usize) -> String {
    format!("{n} entr{}", if n == 1 { "y" } else { "ies" })
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn symbol(name: &Name) -> Symbol {
    Symbol {
        name: name.text.clone(),
        span: name.span,
    }
}

/// The span of a leading keyword of a statement.
fn keyword_span(span: Span, keyword: &str) -> Span {
    Span {
        start: span.start,
        end: span.start + keyword.len(),
    }
}

fn balanced_inside(text: &str) -> bool {
    // "(a)(b)" is two groups, not one call argument.
    let mut depth = 0i32;
    for (i, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 && i + 1 != text.len() {
                    return false;
                }
            }
            _ => {}
        }
    }
    depth == 0
}

/// The file stem of a path: `examples/poly4.rasp` -> `poly4`.
pub(crate) fn file_stem(path: &str) -> String {
    std::path::Path::new(path)
        .file_stem()
        .and_then(|s| s.to_str())
        .filter(|s| !s.is_empty())
        .unwrap_or("model")
        .to_string()
}

/// A rational for a message, shortened when huge.
pub(crate) fn short_number(q: &BigRational) -> String {
    let text = number::format_rational(q);
    if text.len() > 24 {
        format!("{}...({} digits)", &text[..12], text.len())
    } else {
        text
    }
}

/// The closest candidate within a small edit distance.
pub(crate) fn did_you_mean<'a>(name: &str, candidates: &[&'a str]) -> Option<&'a str> {
    // Two-letter names are all one edit apart; suggesting one would be a guess.
    let limit = match name.chars().count() {
        0..=2 => return None,
        3..=4 => 1,
        _ => 2,
    };
    candidates
        .iter()
        .map(|c| (edit_distance(name, c), *c))
        .filter(|(d, _)| *d <= limit)
        .min()
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    if a.len().abs_diff(b.len()) > 2 {
        return 3;
    }
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let cost = usize::from(ca != cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}
