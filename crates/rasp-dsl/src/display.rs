//! Text of expressions and models: precedence-aware printing that the parser
//! reads back (for expressions without let-slots), and a stable rendering of
//! a whole model for reports and snapshots.

use std::fmt::Write;

use num_rational::BigRational;
use num_traits::{One, Signed};

use crate::model::{Expr, Func, Gains, Model};
use crate::number::format_rational;

/// The names expressions refer to by index.
#[derive(Clone, Debug, Default)]
pub struct Names<'a> {
    /// State names in order.
    pub states: Vec<&'a str>,
    /// Input names in order.
    pub inputs: Vec<&'a str>,
    /// Disturbance names in order.
    pub disturbances: Vec<&'a str>,
    /// Output names in order.
    pub outputs: Vec<&'a str>,
    /// Let-slot names in order (printed in braces: `{M[1,2]}`).
    pub lets: Vec<&'a str>,
}

impl Model {
    /// The names of this model's states, inputs, outputs and slots.
    pub fn names(&self) -> Names<'_> {
        Names {
            states: self.states.iter().map(|s| s.name.as_str()).collect(),
            inputs: self.inputs.iter().map(|s| s.name.as_str()).collect(),
            disturbances: self.disturbances.iter().map(|s| s.name.as_str()).collect(),
            outputs: self.outputs.iter().map(|(s, _)| s.name.as_str()).collect(),
            lets: self.lets.iter().map(|l| l.name.as_str()).collect(),
        }
    }

    /// An expression of this model as text.
    pub fn display(&self, expr: &Expr) -> String {
        format_expr(expr, &self.names())
    }
}

// Precedence levels: higher binds tighter.
const SUM: u8 = 1;
const PRODUCT: u8 = 2;
const NEG: u8 = 3;
const POWER: u8 = 4;
const ATOM: u8 = 5;

/// An expression as text, parenthesised by precedence. Without let-slots,
/// `parse_output_poly` reads the text back to the same value.
pub fn format_expr(expr: &Expr, names: &Names<'_>) -> String {
    let mut out = String::new();
    write_expr(expr, names, &mut out);
    out
}

fn constant_precedence(q: &BigRational) -> u8 {
    if q.is_negative() {
        NEG
    } else if q.denom().is_one() {
        ATOM
    } else {
        PRODUCT
    }
}

fn precedence(expr: &Expr) -> u8 {
    match expr {
        Expr::Const(q) => constant_precedence(q),
        Expr::Add(..) | Expr::Sub(..) => SUM,
        Expr::Mul(..) | Expr::Div(..) => PRODUCT,
        Expr::Neg(_) => NEG,
        Expr::Pow(..) => POWER,
        _ => ATOM,
    }
}

fn write_operand(expr: &Expr, names: &Names<'_>, at_least: u8, out: &mut String) {
    if precedence(expr) < at_least {
        out.push('(');
        write_expr(expr, names, out);
        out.push(')');
    } else {
        write_expr(expr, names, out);
    }
}

fn name_or<'a>(list: &[&'a str], i: usize, kind: &str) -> std::borrow::Cow<'a, str> {
    match list.get(i) {
        Some(n) => std::borrow::Cow::Borrowed(*n),
        None => std::borrow::Cow::Owned(format!("{kind}#{i}")),
    }
}

fn func_name(f: Func) -> &'static str {
    match f {
        Func::Sin => "sin",
        Func::Cos => "cos",
        Func::Tan => "tan",
        Func::Exp => "exp",
        Func::Log => "log",
        Func::Sqrt => "sqrt",
    }
}

fn write_expr(expr: &Expr, names: &Names<'_>, out: &mut String) {
    match expr {
        Expr::Const(q) => out.push_str(&format_rational(q)),
        Expr::Pi => out.push_str("pi"),
        Expr::State(i) => out.push_str(&name_or(&names.states, *i, "state")),
        Expr::Input(i) => out.push_str(&name_or(&names.inputs, *i, "input")),
        Expr::Disturbance(i) => out.push_str(&name_or(&names.disturbances, *i, "disturbance")),
        Expr::Output(i) => out.push_str(&name_or(&names.outputs, *i, "output")),
        Expr::Let(i) => {
            out.push('{');
            out.push_str(&name_or(&names.lets, *i, "let"));
            out.push('}');
        }
        Expr::Neg(a) => {
            // `-a*b` reads back as `(-a)*b`, the same value.
            out.push('-');
            write_operand(a, names, PRODUCT, out);
        }
        Expr::Add(a, b) | Expr::Sub(a, b) => {
            write_operand(a, names, SUM, out);
            out.push_str(if matches!(expr, Expr::Add(..)) {
                " + "
            } else {
                " - "
            });
            // A negative right operand gets parentheses: `a - (-b)`.
            write_operand(
                b,
                names,
                if precedence(b) == NEG { ATOM } else { PRODUCT },
                out,
            );
        }
        Expr::Mul(a, b) | Expr::Div(a, b) => {
            // `(1/2)*x` rather than the correct but misleading `1/2*x`.
            let fraction = matches!(&**a, Expr::Const(q) if !q.denom().is_one());
            write_operand(a, names, if fraction { ATOM } else { PRODUCT }, out);
            out.push(if matches!(expr, Expr::Mul(..)) {
                '*'
            } else {
                '/'
            });
            write_operand(b, names, POWER, out);
        }
        Expr::Pow(a, n) => {
            write_operand(a, names, ATOM, out);
            let _ = write!(out, "^{n}");
        }
        Expr::Func(f, a) => {
            out.push_str(func_name(*f));
            out.push('(');
            write_expr(a, names, out);
            out.push(')');
        }
    }
}

fn gains_text(g: &Option<Gains>) -> String {
    match g {
        None => "-".to_string(),
        Some(Gains::Uniform(q)) => format_rational(q),
        Some(Gains::PerChain(chains)) => {
            let lists: Vec<String> = chains
                .iter()
                .map(|c| {
                    let v: Vec<String> = c.iter().map(format_rational).collect();
                    format!("[{}]", v.join(", "))
                })
                .collect();
            format!("[{}]", lists.join(", "))
        }
    }
}

fn opt<T: std::fmt::Display>(v: &Option<T>) -> String {
    v.as_ref()
        .map_or_else(|| "-".to_string(), |v| v.to_string())
}

/// A stable, complete text rendering of a model (for reports and snapshots).
pub fn render_model(model: &Model) -> String {
    let names = model.names();
    let mut out = String::new();
    let list = |v: Vec<&str>| {
        if v.is_empty() {
            "-".to_string()
        } else {
            v.join(", ")
        }
    };
    let _ = writeln!(out, "model {}", model.name);
    let _ = writeln!(out, "states: {}", list(names.states.clone()));
    let inputs: Vec<String> = model
        .inputs
        .iter()
        .enumerate()
        .map(
            |(j, u)| match model.input_limits.get(j).cloned().flatten() {
                Some((lo, hi)) => format!(
                    "{} in [{}, {}]",
                    u.name,
                    format_rational(&lo),
                    format_rational(&hi)
                ),
                None => u.name.clone(),
            },
        )
        .collect();
    let _ = writeln!(
        out,
        "inputs: {}",
        list(inputs.iter().map(String::as_str).collect())
    );
    if !model.disturbances.is_empty() {
        let ws: Vec<String> = model
            .disturbances
            .iter()
            .zip(&model.disturbance_bounds)
            .map(|(w, d)| match d {
                Some(d) => format!(
                    "{} in [-{}, {}]",
                    w.name,
                    format_rational(d),
                    format_rational(d)
                ),
                None => w.name.clone(),
            })
            .collect();
        let _ = writeln!(
            out,
            "disturbances: {}",
            list(ws.iter().map(String::as_str).collect())
        );
    }
    let _ = writeln!(out, "params:");
    for p in &model.params {
        let _ = writeln!(out, "  {} = {}", p.name, format_rational(&p.value));
    }
    let _ = writeln!(out, "lets:");
    for (i, l) in model.lets.iter().enumerate() {
        let _ = writeln!(
            out,
            "  #{i} {{{}}} = {}",
            l.name,
            format_expr(&l.expr, &names)
        );
    }
    let _ = writeln!(out, "dynamics:");
    for (s, e) in model.states.iter().zip(&model.dynamics) {
        let _ = writeln!(out, "  der({}) = {}", s.name, format_expr(e, &names));
    }
    let _ = writeln!(out, "outputs:");
    for (s, e) in &model.outputs {
        let _ = writeln!(out, "  {} = {}", s.name, format_expr(e, &names));
    }
    let _ = writeln!(
        out,
        "safe {} = {}",
        model.safe.name,
        format_expr(&model.safe.expr, &names)
    );
    let _ = writeln!(
        out,
        "target {} = {}",
        model.target.name,
        format_expr(&model.target.expr, &names)
    );
    if let Some(g) = &model.guide {
        let _ = writeln!(out, "guide {} = {}", g.name, format_expr(&g.expr, &names));
    }
    for d in &model.domain {
        let _ = writeln!(
            out,
            "domain {} = {} >= 0",
            d.name,
            format_expr(&d.expr, &names)
        );
    }
    let s = &model.synthesis;
    let _ = writeln!(out, "synthesis:");
    let _ = writeln!(
        out,
        "  lambda = {}",
        s.lambda.as_ref().map_or("-".to_string(), format_rational)
    );
    let _ = writeln!(out, "  mu = {}", gains_text(&s.mu));
    let _ = writeln!(out, "  kappa = {}", gains_text(&s.kappa));
    let _ = writeln!(out, "  k1_degree = {}", opt(&s.k1_degree));
    // Only when set, so the digests of models without it stay as they were.
    if let Some(k) = &s.k1_scale {
        let _ = writeln!(out, "  k1_scale = {}", format_rational(k));
    }
    let _ = writeln!(out, "  multiplier_degree = {}", opt(&s.multiplier_degree));
    if let Some(search) = &s.search {
        let _ = writeln!(
            out,
            "  search: degree = {}, iterations = {}",
            opt(&search.degree),
            opt(&search.iterations)
        );
    }
    let sim = &s.simulation;
    let boxed = |b: &Option<Vec<(BigRational, BigRational)>>, labels: &[&str]| match b {
        None => "-".to_string(),
        Some(v) => v
            .iter()
            .zip(labels)
            .map(|((lo, hi), n)| {
                format!("{n} in [{}, {}]", format_rational(lo), format_rational(hi))
            })
            .collect::<Vec<_>>()
            .join(", "),
    };
    let _ = writeln!(out, "  box: {}", boxed(&sim.initial_box, &names.states));
    let _ = writeln!(out, "  plot: {}", boxed(&sim.output_box, &names.outputs));
    let _ = writeln!(
        out,
        "  horizon = {}",
        sim.horizon
            .as_ref()
            .map_or("-".to_string(), format_rational)
    );
    let _ = writeln!(out, "  samples = {}", opt(&sim.samples));
    out
}
