//! The synthesis block: settings, gains, simulation boxes, each validated.

use std::collections::HashMap;

use num_rational::BigRational;
use num_traits::{Signed, Zero};

use crate::ast::{Ast, AstKind, Binding, Range, SynthItem};
use crate::diagnostic::Diagnostic;
use crate::limits::{self, IntRange};
use crate::lower::{Entity, Lowerer, did_you_mean, short_number};
use crate::model::{Gains, GuideSearch, Span, Synthesis};
use crate::number;

const TOP_KEYS: [&str; 8] = [
    "lambda",
    "mu",
    "kappa",
    "k1_degree",
    "k1_scale",
    "multiplier_degree",
    "search",
    "simulate",
];
const SEARCH_KEYS: [&str; 2] = ["degree", "iterations"];
const SIMULATE_KEYS: [&str; 4] = ["horizon", "samples", "box", "plot"];

/// One `name in [lo, hi]` resolved to a state or output index.
struct Bound {
    index: usize,
    lo: BigRational,
    hi: BigRational,
}

/// The synthesis block while the rest of the file is still being read: the
/// checks that need every state and output run in `finish`.
pub(crate) struct SynthesisBuilder {
    synthesis: Synthesis,
    lambda_span: Option<Span>,
    mu_span: Option<Span>,
    kappa_span: Option<Span>,
    k1_scale_span: Option<Span>,
    boxes: Vec<Bound>,
    box_span: Option<Span>,
    plots: Vec<Bound>,
    plot_span: Option<Span>,
}

/// Which block a setting sits in.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Block {
    Top,
    Search,
    Simulate,
}

impl SynthesisBuilder {
    pub fn lower(lw: &mut Lowerer<'_>, items: &[SynthItem]) -> Self {
        let mut b = Self {
            synthesis: Synthesis::default(),
            lambda_span: None,
            mu_span: None,
            kappa_span: None,
            k1_scale_span: None,
            boxes: Vec::new(),
            box_span: None,
            plots: Vec::new(),
            plot_span: None,
        };
        b.items(lw, items, Block::Top, &mut HashMap::new());
        b.check_kappa(lw);
        b
    }

    fn items(
        &mut self,
        lw: &mut Lowerer<'_>,
        items: &[SynthItem],
        block: Block,
        seen: &mut HashMap<String, Span>,
    ) {
        for item in items {
            match item {
                SynthItem::Setting(binding) => {
                    if once(lw, seen, &binding.name.text, binding.name.span) {
                        self.setting(lw, binding, block);
                    }
                }
                SynthItem::Search(inner, span) => {
                    let head = head_span(*span, "search");
                    if block != Block::Top {
                        misplaced(lw, head, "search", block);
                    } else if once(lw, seen, "search", head) {
                        self.synthesis.search = Some(GuideSearch::default());
                        self.items(lw, inner, Block::Search, &mut HashMap::new());
                    }
                }
                SynthItem::Simulate(inner, span) => {
                    let head = head_span(*span, "simulate");
                    if block != Block::Top {
                        misplaced(lw, head, "simulate", block);
                    } else if once(lw, seen, "simulate", head) {
                        self.items(lw, inner, Block::Simulate, &mut HashMap::new());
                    }
                }
                SynthItem::Box(ranges, span) => {
                    if block != Block::Simulate {
                        misplaced(lw, head_span(*span, "box"), "box", block);
                    } else {
                        self.box_span.get_or_insert(*span);
                        let mut bounds = std::mem::take(&mut self.boxes);
                        ranges_into(lw, ranges, true, &mut bounds);
                        self.boxes = bounds;
                    }
                }
                SynthItem::Plot(ranges, span) => {
                    if block != Block::Simulate {
                        misplaced(lw, head_span(*span, "plot"), "plot", block);
                    } else {
                        self.plot_span.get_or_insert(*span);
                        let mut bounds = std::mem::take(&mut self.plots);
                        ranges_into(lw, ranges, false, &mut bounds);
                        self.plots = bounds;
                    }
                }
            }
        }
    }

    fn setting(&mut self, lw: &mut Lowerer<'_>, b: &Binding, block: Block) {
        let key = b.name.text.as_str();
        let subject = format!("`{key}`");
        match (block, key) {
            (Block::Top, "lambda") => {
                if let Some(q) = positive(lw, &b.value, &subject) {
                    self.synthesis.lambda = Some(q);
                    self.lambda_span = Some(b.value.span);
                }
            }
            (Block::Top, "mu") => {
                if let Some(g) = gains(lw, &b.value, &subject, true) {
                    self.synthesis.mu = Some(g);
                    self.mu_span = Some(b.value.span);
                }
            }
            (Block::Top, "kappa") => {
                if let Some(g) = gains(lw, &b.value, &subject, false) {
                    self.synthesis.kappa = Some(g);
                    self.kappa_span = Some(b.value.span);
                }
            }
            (Block::Top, "k1_scale") => {
                if let Some(q) = positive(lw, &b.value, &subject) {
                    self.synthesis.k1_scale = Some(q);
                    self.k1_scale_span = Some(b.value.span);
                }
            }
            (Block::Top, "k1_degree") => {
                self.synthesis.k1_degree = integer_in(lw, &b.value, &subject, limits::K1_DEGREE);
            }
            (Block::Top, "multiplier_degree") => {
                self.synthesis.multiplier_degree =
                    integer_in(lw, &b.value, &subject, limits::MULTIPLIER_DEGREE);
            }
            (Block::Search, "degree") => {
                let v = integer_in(lw, &b.value, &subject, limits::SEARCH_DEGREE);
                if let Some(s) = &mut self.synthesis.search {
                    s.degree = v;
                }
            }
            (Block::Search, "iterations") => {
                let v = integer_in(lw, &b.value, &subject, limits::SEARCH_ITERATIONS);
                if let Some(s) = &mut self.synthesis.search {
                    s.iterations = v;
                }
            }
            (Block::Simulate, "horizon") => {
                self.synthesis.simulation.horizon = positive(lw, &b.value, &subject);
            }
            (Block::Simulate, "samples") => {
                self.synthesis.simulation.samples =
                    integer_in(lw, &b.value, &subject, limits::SAMPLES);
            }
            _ => {
                let keys: &[&str] = match block {
                    Block::Top => &TOP_KEYS,
                    Block::Search => &SEARCH_KEYS,
                    Block::Simulate => &SIMULATE_KEYS,
                };
                let place = match block {
                    Block::Top => "the synthesis block",
                    Block::Search => "`search { }`",
                    Block::Simulate => "`simulate { }`",
                };
                let mut d =
                    Diagnostic::new(b.name.span, format!("unknown setting `{key}` in {place}"))
                        .with_primary("unknown");
                d = match did_you_mean(key, keys) {
                    Some(best) => d.with_help(format!("did you mean `{best}`?")),
                    None => d.with_help(format!("the settings here are {}", keys.join(", "))),
                };
                lw.error(d);
            }
        }
    }

    /// `kappa <= lambda/2` keeps the certificate (method, section 4), with
    /// the rate `k1_scale lambda` of the scaled `k1`.
    fn check_kappa(&self, lw: &mut Lowerer<'_>) {
        let (Some(lambda), Some(kappa), Some(span)) = (
            &self.synthesis.lambda,
            &self.synthesis.kappa,
            self.kappa_span,
        ) else {
            return;
        };
        let rate = match &self.synthesis.k1_scale {
            Some(s) => lambda * s,
            None => lambda.clone(),
        };
        let half = rate / BigRational::from_integer(2.into());
        let values: Vec<&BigRational> = match kappa {
            Gains::Uniform(q) => vec![q],
            Gains::PerChain(chains) => chains.iter().flatten().collect(),
        };
        if let Some(bad) = values.into_iter().find(|q| **q > half) {
            let mut d = Diagnostic::new(
                span,
                format!(
                    "kappa = {} exceeds {}lambda/2 = {}",
                    short_number(bad),
                    if self.synthesis.k1_scale.is_some() {
                        "k1_scale "
                    } else {
                        ""
                    },
                    short_number(&half)
                ),
            )
            .with_primary("too large")
            .with_help(
                "the certificate needs every kappa <= lambda/2; negative values damp the errors",
            );
            if let Some(l) = self.lambda_span {
                d = d.with_label(l, "lambda set here");
            }
            if let Some(l) = self.k1_scale_span {
                d = d.with_label(l, "the rate of k1 scaled by this");
            }
            lw.error(d);
        }
    }

    /// Checks that need all states and outputs, and the final settings.
    pub fn finish(mut self, lw: &mut Lowerer<'_>) -> Synthesis {
        let chains = lw.outputs.len();
        for (gains, span, key) in [
            (&self.synthesis.mu, self.mu_span, "mu"),
            (&self.synthesis.kappa, self.kappa_span, "kappa"),
        ] {
            if let (Some(Gains::PerChain(lists)), Some(span)) = (gains, span)
                && lists.len() != chains
                && chains > 0
            {
                lw.error(
                    Diagnostic::new(
                        span,
                        format!(
                            "`{key}` gives {} chain{} but the model has {chains} output{}",
                            lists.len(),
                            if lists.len() == 1 { "" } else { "s" },
                            if chains == 1 { "" } else { "s" }
                        ),
                    )
                    .with_primary("one list per chain")
                    .with_help("give one list per output, in output order"),
                );
            }
        }
        if let Some(span) = self.box_span {
            let names: Vec<String> = lw.states.iter().map(|s| s.name.clone()).collect();
            self.synthesis.simulation.initial_box =
                complete(lw, &self.boxes, &names, span, "initial box", "state");
        }
        if let Some(span) = self.plot_span {
            let names: Vec<String> = lw.outputs.iter().map(|(s, _)| s.name.clone()).collect();
            self.synthesis.simulation.output_box =
                complete(lw, &self.plots, &names, span, "output box", "output");
        }
        self.synthesis
    }
}

/// Reports a second use of a key; true the first time.
fn once(lw: &mut Lowerer<'_>, seen: &mut HashMap<String, Span>, key: &str, span: Span) -> bool {
    if let Some(first) = seen.get(key) {
        let first = *first;
        lw.error(
            Diagnostic::new(span, format!("`{key}` is set twice"))
                .with_primary("again here")
                .with_label(first, "first set here"),
        );
        return false;
    }
    seen.insert(key.to_string(), span);
    true
}

fn head_span(span: Span, word: &str) -> Span {
    Span {
        start: span.start,
        end: span.start + word.len(),
    }
}

fn misplaced(lw: &mut Lowerer<'_>, span: Span, what: &str, block: Block) {
    let place = match block {
        Block::Top => "the synthesis block",
        Block::Search => "`search { }`",
        Block::Simulate => "`simulate { }`",
    };
    let home = match what {
        "box" | "plot" => "`simulate { }`",
        _ => "the synthesis block itself",
    };
    lw.error(
        Diagnostic::new(span, format!("`{what}` does not belong in {place}"))
            .with_help(format!("`{what}` goes in {home}")),
    );
}

fn positive(lw: &mut Lowerer<'_>, ast: &Ast, subject: &str) -> Option<BigRational> {
    let q = lw.constant(ast, subject)?;
    if !q.is_positive() {
        lw.error(
            Diagnostic::new(
                ast.span,
                format!("{subject} must be positive, found {}", short_number(&q)),
            )
            .with_primary("not > 0"),
        );
        return None;
    }
    Some(q)
}

fn integer_in(lw: &mut Lowerer<'_>, ast: &Ast, subject: &str, range: IntRange) -> Option<u32> {
    let q = lw.constant(ast, subject)?;
    match number::to_integer(&q) {
        Some(n) if range.contains(n) => u32::try_from(n).ok(),
        _ => {
            lw.error(
                Diagnostic::new(ast.span, range.message(subject, &short_number(&q)))
                    .with_primary("out of range"),
            );
            None
        }
    }
}

/// One value for all chains, or `[[...], [...]]` with one list per chain.
fn gains(lw: &mut Lowerer<'_>, ast: &Ast, subject: &str, must_be_positive: bool) -> Option<Gains> {
    let check = |lw: &mut Lowerer<'_>, a: &Ast| -> Option<BigRational> {
        if must_be_positive {
            positive(lw, a, subject)
        } else {
            lw.constant(a, subject)
        }
    };
    let AstKind::List(chains) = &ast.kind else {
        return check(lw, ast).map(Gains::Uniform);
    };
    if chains.is_empty() {
        lw.error(
            Diagnostic::new(ast.span, format!("{subject} has no chain")).with_primary("empty list"),
        );
        return None;
    }
    if chains.iter().all(|c| !matches!(c.kind, AstKind::List(_))) {
        lw.error(
            Diagnostic::new(
                ast.span,
                format!("{subject} per chain is a list of lists, one list per output"),
            )
            .with_primary("a flat list")
            .with_help(
                "write `[[1, 1], [2, 2]]` (chain by chain, level by level), or one number for all",
            ),
        );
        return None;
    }
    let mut out = Vec::with_capacity(chains.len());
    let mut ok = true;
    for chain in chains {
        let AstKind::List(levels) = &chain.kind else {
            lw.error(
                Diagnostic::new(
                    chain.span,
                    format!("{subject} per chain is a list of lists, one per output"),
                )
                .with_primary("expected `[...]`")
                .with_help("write `[[1, 1], [2, 2]]` (chain by chain, level by level), or one number for all"),
            );
            ok = false;
            continue;
        };
        // An empty list is right for a chain of relative degree one, which has no
        // levels; the synthesis checks every list against the relative degrees.
        let values: Vec<Option<BigRational>> = levels.iter().map(|l| check(lw, l)).collect();
        match values.into_iter().collect::<Option<Vec<_>>>() {
            Some(v) => out.push(v),
            None => ok = false,
        }
    }
    ok.then_some(Gains::PerChain(out))
}

/// Resolves `name in [lo, hi]` to states (`over_states`) or outputs.
fn ranges_into(lw: &mut Lowerer<'_>, ranges: &[Range], over_states: bool, out: &mut Vec<Bound>) {
    for r in ranges {
        let name = &r.name.text;
        let found = lw.scope.get(name).map(|(e, _)| e.clone());
        let index = match (found, over_states) {
            (Some(Entity::State(i)), true) | (Some(Entity::Output(i)), false) => Some(i),
            (Some(Entity::Failed), _) => None,
            (Some(other), _) => {
                let (want, help) = if over_states {
                    ("states", "`plot` gives ranges for the outputs")
                } else {
                    ("outputs", "`box` gives ranges for the states")
                };
                lw.error(
                    Diagnostic::new(
                        r.name.span,
                        format!(
                            "`{name}` is {}; this box ranges over the {want}",
                            other.kind()
                        ),
                    )
                    .with_primary(format!("not one of the {want}"))
                    .with_help(help),
                );
                None
            }
            (None, _) => {
                let what = if over_states { "state" } else { "output" };
                lw.error(
                    Diagnostic::new(r.name.span, format!("unknown {what} `{name}`"))
                        .with_primary("not declared"),
                );
                None
            }
        };
        let lo = lw.constant(&r.lo, "a bound");
        let hi = lw.constant(&r.hi, "a bound");
        let Some(index) = index else { continue };
        if out.iter().any(|b| b.index == index) {
            lw.error(
                Diagnostic::new(r.name.span, format!("`{name}` has two ranges"))
                    .with_primary("again here"),
            );
            continue;
        }
        // A range with a bad bound still names its variable: the box is
        // not also "missing" it (that error would be spurious).
        let (Some(lo), Some(hi)) = (lo, hi) else {
            out.push(Bound {
                index,
                lo: BigRational::zero(),
                hi: BigRational::zero(),
            });
            continue;
        };
        let empty = if over_states { lo > hi } else { lo >= hi };
        if empty {
            lw.error(
                Diagnostic::new(
                    r.span,
                    format!(
                        "empty range for `{name}`: the lower bound {} is not below the upper bound {}",
                        short_number(&lo),
                        short_number(&hi)
                    ),
                )
                .with_primary("empty")
                .with_help("write `[lo, hi]` with lo < hi"),
            );
        }
        out.push(Bound { index, lo, hi });
    }
}

/// The box in declaration order, or an error naming what is missing.
fn complete(
    lw: &mut Lowerer<'_>,
    bounds: &[Bound],
    names: &[String],
    span: Span,
    what: &str,
    kind: &str,
) -> Option<Vec<(BigRational, BigRational)>> {
    let missing: Vec<String> = (0..names.len())
        .filter(|i| !bounds.iter().any(|b| b.index == *i))
        .map(|i| format!("`{}`", names[i]))
        .collect();
    if !missing.is_empty() {
        lw.error(
            Diagnostic::new(
                head_span(span, if what == "initial box" { "box" } else { "plot" }),
                format!(
                    "the {what} gives no range for the {kind}{} {}",
                    if missing.len() == 1 { "" } else { "s" },
                    missing.join(", ")
                ),
            )
            .with_primary("incomplete")
            .with_help(format!("the {what} needs a range for every {kind}")),
        );
        return None;
    }
    let mut out = vec![(BigRational::zero(), BigRational::zero()); names.len()];
    for b in bounds {
        if let Some(slot) = out.get_mut(b.index) {
            *slot = (b.lo.clone(), b.hi.clone());
        }
    }
    Some(out)
}
