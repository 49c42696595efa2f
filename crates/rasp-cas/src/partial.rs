//! Partial operations: where the model's expressions and the law computed
//! from them are defined.
//!
//! The certificate identity is an identity of formal expressions; it says
//! nothing about states where a `sqrt`, a `log` or a division of the model
//! (or of the Lie derivatives built from it) is undefined. This module
//! collects each such operation with the condition it needs, and proves
//! exactly the conditions that hold at every state. What is left must be
//! proven on the certified set by the synthesis (or the certificate is
//! withdrawn).

use num_traits::{Signed, Zero};
use rasp_dsl::{Model, Span};
use rasp_poly::Q;

use crate::analysis::Analysis;
use crate::cas::Cas;
use crate::node::{Fun, Id, Node};
use crate::nonsingular::prove_nonzero;

/// What a partial operation needs of its argument.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Requirement {
    /// `arg > 0` (`log`, and a division by `sqrt(arg)`).
    Positive,
    /// `arg >= 0` (`sqrt`).
    Nonnegative,
    /// `arg != 0` (a division).
    Nonzero,
}

impl Requirement {
    /// The condition as text, `arg > 0`.
    pub fn relation(self) -> &'static str {
        match self {
            Requirement::Positive => "> 0",
            Requirement::Nonnegative => ">= 0",
            Requirement::Nonzero => "!= 0",
        }
    }

    /// Whether a value satisfies it (in doubles: for sampling only).
    pub fn holds(self, v: f64) -> bool {
        match self {
            Requirement::Positive => v > 0.0,
            Requirement::Nonnegative => v >= 0.0,
            Requirement::Nonzero => v != 0.0 && v.is_finite(),
        }
    }
}

/// One partial operation and the condition under which it is defined.
#[derive(Clone, Debug)]
pub struct PartialOp {
    /// `sqrt`, `log`, `division`, or `division by sqrt`.
    pub operation: &'static str,
    /// The expression the condition is about.
    pub argument: Id,
    /// What the argument must satisfy.
    pub requirement: Requirement,
    /// The argument as text (shortened when large).
    pub text: String,
    /// Where it first appears: `der(h1)`, `the output y1`, or the law.
    pub site: String,
    /// The source span of that site, when it is in the model.
    pub span: Option<Span>,
    /// How it was proven to hold at every state, when it was.
    pub everywhere: Option<String>,
}

impl PartialOp {
    /// `2*g*h1 > 0 (sqrt in der(h1))`.
    pub fn describe(&self) -> String {
        format!(
            "{} {} ({} in {})",
            self.text,
            self.requirement.relation(),
            self.operation,
            self.site
        )
    }
}

/// The model's own partial operations (dynamics and outputs), for `rasp check`.
pub fn model_operations(cas: &mut Cas, model: &Model, analysis: &Analysis) -> Vec<PartialOp> {
    operations_with(cas, model, analysis, &[])
}

/// The partial operations of the model's dynamics and outputs and of
/// `more` (the law's expressions), merged as [`partial_operations`] merges:
/// an operation the model and `more` share is named by the model's site.
pub fn operations_with(
    cas: &mut Cas,
    model: &Model,
    analysis: &Analysis,
    more: &[Source<'_>],
) -> Vec<PartialOp> {
    let sys = &analysis.system;
    let names: Vec<String> = model
        .states
        .iter()
        .map(|s| format!("der({})", s.name))
        .chain(
            model
                .outputs
                .iter()
                .map(|o| format!("the output {}", o.0.name)),
        )
        .collect();
    let mut sources = Vec::new();
    for (i, &f) in sys.f.iter().enumerate() {
        let span = model.spans.dynamics.get(i).copied();
        sources.push(Source {
            root: f,
            site: &names[i],
            span,
        });
        for g in &sys.g {
            sources.push(Source {
                root: g[i],
                site: &names[i],
                span,
            });
        }
    }
    let n = model.states.len();
    for (i, &h) in sys.h.iter().enumerate() {
        let span = model.spans.outputs.get(i).copied();
        sources.push(Source {
            root: h,
            site: &names[n + i],
            span,
        });
    }
    sources.extend(more.iter().map(|m| Source {
        root: m.root,
        site: m.site,
        span: m.span,
    }));
    partial_operations(cas, &sources, &sys.states)
}

/// An expression to scan, with where it comes from.
pub struct Source<'a> {
    /// The expression.
    pub root: Id,
    /// `der(h1)`, `the output y1`, `the control law`.
    pub site: &'a str,
    /// Its span in the model, when it has one.
    pub span: Option<Span>,
}

/// Largest argument printed in full (tree nodes).
const SHOWN_TREE: u64 = 120;

/// The partial operations reachable from `sources`, each once (the first
/// source that reaches it names it), in the order found; a stronger
/// requirement on the same argument replaces a weaker one.
pub fn partial_operations(cas: &mut Cas, sources: &[Source<'_>], states: &[Id]) -> Vec<PartialOp> {
    let mut found: Vec<PartialOp> = Vec::new();
    for src in sources {
        for id in cas.reachable(&[src.root]) {
            for (operation, argument, requirement) in needs(cas, id) {
                if let Some(old) = found.iter_mut().find(|p| p.argument == argument) {
                    // Two different requirements on one argument (`>= 0` and
                    // `!= 0`, or either with `> 0`) together need `> 0`.
                    if old.requirement != requirement {
                        if requirement == Requirement::Positive {
                            old.operation = operation;
                        }
                        old.requirement = Requirement::Positive;
                    }
                    continue;
                }
                let text = if cas.tree_size(&[argument]) <= SHOWN_TREE {
                    cas.to_text(argument)
                } else {
                    "(a large expression)".to_string()
                };
                found.push(PartialOp {
                    operation,
                    argument,
                    requirement,
                    text,
                    site: src.site.to_string(),
                    span: src.span,
                    everywhere: None,
                });
            }
        }
    }
    for p in &mut found {
        p.everywhere = prove_everywhere(cas, p.argument, p.requirement, states);
    }
    found
}

/// The conditions node `id` itself imposes.
fn needs(cas: &Cas, id: Id) -> Vec<(&'static str, Id, Requirement)> {
    match cas.node(id) {
        Node::Func(Fun::Sqrt, a) => vec![("sqrt", *a, Requirement::Nonnegative)],
        Node::Func(Fun::Log, a) => vec![("log", *a, Requirement::Positive)],
        Node::Prod { factors, .. } => factors
            .iter()
            .filter(|(b, k)| *k < 0 && cas.as_const(*b).is_none())
            .map(|&(b, _)| match cas.node(b) {
                Node::Func(Fun::Sqrt, a) => ("division by sqrt", *a, Requirement::Positive),
                _ => ("division", b, Requirement::Nonzero),
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// An exact proof that `arg` meets `req` at every state, in words.
fn prove_everywhere(cas: &mut Cas, arg: Id, req: Requirement, states: &[Id]) -> Option<String> {
    if let Some(q) = cas.as_const(arg) {
        let ok = match req {
            Requirement::Positive => q.is_positive(),
            Requirement::Nonnegative => !q.is_negative(),
            Requirement::Nonzero => !q.is_zero(),
        };
        return ok.then(|| "it is a constant".to_string());
    }
    let never_zero = prove_nonzero(cas, arg, states)?;
    if req == Requirement::Nonzero {
        return Some(never_zero);
    }
    // A continuous function that never vanishes keeps the sign it has at
    // one state: the origin, evaluated exactly.
    if !cas
        .reachable(&[arg])
        .iter()
        .all(|&id| needs(cas, id).is_empty())
    {
        return None;
    }
    let origin: Vec<(Id, Q)> = states.iter().map(|&s| (s, Q::zero())).collect();
    let v = cas.eval_exact(arg, &origin)?;
    v.is_positive()
        .then(|| format!("{never_zero}, and it is positive at the origin"))
}
