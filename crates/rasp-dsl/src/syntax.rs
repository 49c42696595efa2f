//! Text to syntax tree: the pest parser, the guards that run before it, syntax
//! error messages, and recovery so that every broken statement is reported.

use pest::Parser;
use pest::error::{Error as PestError, ErrorVariant, InputLocation};
use pest::iterators::{Pair, Pairs};

use crate::ast::*;
use crate::diagnostic::Diagnostic;
use crate::model::Span;

mod generated {
    #![allow(missing_docs)]
    /// The generated pest parser of `grammar/rasp.pest`.
    #[derive(pest_derive::Parser)]
    #[grammar = "../../grammar/rasp.pest"]
    pub struct RaspParser;
}
pub use generated::{RaspParser, Rule};

/// Deepest bracket nesting accepted; deeper text is refused before pest
/// recurses into it.
pub const MAX_BRACKET_DEPTH: usize = 64;
/// Largest source accepted, in bytes.
pub const MAX_SOURCE_BYTES: usize = 1 << 20;
/// Parser steps allowed per parse: a guard against pathological backtracking.
const CALL_LIMIT: usize = 50_000_000;
/// Syntax errors reported per file before giving up.
const MAX_SYNTAX_ERRORS: usize = 20;

/// Words that start a top-level statement; recovery restarts at them.
const STATEMENT_KEYWORDS: [&str; 13] = [
    "model",
    "state",
    "input",
    "disturbance",
    "param",
    "let",
    "der",
    "output",
    "safe",
    "target",
    "guide",
    "domain",
    "synthesis",
];

/// Parses a whole model file into statements, or returns every syntax error.
pub fn parse_file(source: &str) -> Result<Vec<Statement>, Vec<Diagnostic>> {
    guard(source)?;
    let mut errors = Vec::new();
    let mut offset = 0;
    loop {
        let chunk = &source[offset..];
        match parse_rule(Rule::file, chunk) {
            Ok(pairs) => {
                if errors.is_empty() {
                    let reader = Reader { source, offset };
                    let file = pairs.into_iter().next();
                    return Ok(file.map_or_else(Vec::new, |f| reader.file(f)));
                }
                return Err(errors);
            }
            Err(error) => {
                let diagnostic = syntax_error(*error, source, offset);
                let at = diagnostic.span.start;
                errors.push(diagnostic);
                if errors.len() >= MAX_SYNTAX_ERRORS {
                    return Err(errors);
                }
                match restart_point(source, at, offset) {
                    Some(next) => offset = next,
                    None => return Err(errors),
                }
            }
        }
    }
}

/// Parses one expression (the whole text), or returns its syntax error.
pub fn parse_expression(source: &str) -> Result<Ast, Vec<Diagnostic>> {
    guard(source)?;
    match parse_rule(Rule::poly_input, source) {
        Ok(pairs) => {
            let reader = Reader { source, offset: 0 };
            let expr = pairs
                .into_iter()
                .next()
                .and_then(|p| p.into_inner().find(|p| p.as_rule() == Rule::expr));
            match expr {
                Some(expr) => Ok(reader.expr(expr)),
                None => Err(vec![Diagnostic::new(
                    Span { start: 0, end: 0 },
                    "expected an expression",
                )]),
            }
        }
        Err(error) => Err(vec![syntax_error(*error, source, 0)]),
    }
}

fn parse_rule(rule: Rule, text: &str) -> Result<Pairs<'_, Rule>, Box<PestError<Rule>>> {
    // Both settings are process-wide; every parse sets the same values, so
    // concurrent parses cannot disturb each other.
    pest::set_error_detail(true);
    pest::set_call_limit(std::num::NonZeroUsize::new(CALL_LIMIT));
    RaspParser::parse(rule, text).map_err(Box::new)
}

/// Refuses sources that are too large or nest brackets too deeply, before
/// pest (and every recursive pass after it) could exhaust the stack.
fn guard(source: &str) -> Result<(), Vec<Diagnostic>> {
    if source.len() > MAX_SOURCE_BYTES {
        return Err(vec![
            Diagnostic::new(
                Span { start: 0, end: 0 },
                format!(
                    "the file is too large ({} bytes; at most {MAX_SOURCE_BYTES})",
                    source.len()
                ),
            )
            .with_help("split the model or move data out of it"),
        ]);
    }
    let bytes = source.as_bytes();
    let mut depth = 0usize;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                if depth > MAX_BRACKET_DEPTH {
                    return Err(vec![
                        Diagnostic::new(
                            Span {
                                start: i,
                                end: i + 1,
                            },
                            format!(
                                "brackets nested too deeply (more than {MAX_BRACKET_DEPTH} levels)"
                            ),
                        )
                        .with_primary("this bracket is too deep")
                        .with_help("name intermediate quantities with `let`"),
                    ]);
                }
            }
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    Ok(())
}

/// Where to parse again after a syntax error at `at`: at `at` itself when a
/// statement keyword starts there (the error ended the previous statement),
/// else at the first later line whose first word begins a statement. Always
/// after `current`, so recovery makes progress.
fn restart_point(source: &str, at: usize, current: usize) -> Option<usize> {
    let at = at.min(source.len());
    let line_start = source[..at].rfind('\n').map_or(0, |i| i + 1);
    let first_on_line = source[line_start..at].trim().is_empty();
    if at > current && first_on_line && starts_statement(&source[at..]) {
        return Some(at);
    }
    let mut line_start = source[at..].find('\n').map(|i| at + i + 1)?;
    while line_start < source.len() {
        let line_end = source[line_start..]
            .find('\n')
            .map_or(source.len(), |i| line_start + i);
        let line = &source[line_start..line_end];
        let trimmed = line.trim_start();
        let word_start = line_start + (line.len() - trimmed.len());
        if starts_statement(trimmed) {
            return Some(word_start);
        }
        line_start = line_end + 1;
    }
    None
}

fn first_word(text: &str) -> &str {
    let end = text
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(text.len());
    &text[..end]
}

fn starts_statement(text: &str) -> bool {
    STATEMENT_KEYWORDS.contains(&first_word(text))
}

// ---------------------------------------------------------------- syntax errors

/// How a rule reads in an "expected ..." message.
fn rule_text(rule: Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::expr
        | Rule::term
        | Rule::factor
        | Rule::power
        | Rule::postfix
        | Rule::exponent
        | Rule::call
        | Rule::variable
        | Rule::list
        | Rule::number => "an expression",
        Rule::name | Rule::name_vector => "a name",
        Rule::binding => "a binding `name = expression`",
        Rule::setting => "a setting `name = value`",
        Rule::range => "a range `name in [lo, hi]`",
        Rule::input_item => "an input",
        Rule::limits => "limits `[lo, hi]`",
        Rule::comparison => "`>=` or `<=`",
        Rule::add_op | Rule::mul_op | Rule::pow_op => "an operator",
        Rule::index => "`[`",
        Rule::transpose => "an operator",
        Rule::sign => "an expression",
        Rule::kw_model
        | Rule::kw_state
        | Rule::kw_input
        | Rule::kw_disturbance
        | Rule::kw_param
        | Rule::kw_let
        | Rule::kw_der
        | Rule::kw_output
        | Rule::kw_safe
        | Rule::kw_target
        | Rule::kw_guide
        | Rule::kw_domain
        | Rule::kw_synthesis => "a statement",
        Rule::kw_in => "`in`",
        Rule::kw_search => "`search {`",
        Rule::kw_simulate => "`simulate {`",
        Rule::kw_box => "`box`",
        Rule::kw_plot => "`plot`",
        Rule::EOI => "the end of the file",
        _ => return None,
    })
}

/// How a literal token reads in an "expected ..." message; `None` for
/// tokens that say nothing to a user (whitespace, letters inside names and
/// keywords, which the rule names already cover).
fn token_text(token: &str) -> Option<String> {
    let is_range = token.chars().count() == 4 && token.contains("..");
    if token.is_empty()
        || is_range
        || token.chars().all(char::is_whitespace)
        || token == "//"
        || token == "."
        || token.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    {
        return None;
    }
    Some(match token {
        "+" | "-" | "*" | "/" | "^" | "'" => "an operator".to_string(),
        _ => format!("`{token}`"),
    })
}

/// The token found at a byte offset, for "found ..." (and its length).
fn found_token(source: &str, at: usize) -> (String, usize) {
    let rest = &source[at.min(source.len())..];
    let mut chars = rest.chars();
    match chars.next() {
        None => ("the end of the file".to_string(), 0),
        Some(c) if c.is_ascii_alphanumeric() || c == '_' || c == '.' => {
            let word: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '.')
                .take(40)
                .collect();
            (format!("`{word}`"), word.len())
        }
        Some(c) if c.is_control() || c == '\u{feff}' => {
            (format!("the character U+{:04X}", c as u32), c.len_utf8())
        }
        Some(c) => (format!("`{c}`"), c.len_utf8()),
    }
}

fn join_alternatives(items: &[String]) -> String {
    match items {
        [] => "something else".to_string(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// What the parser expected at the error, as phrases for a message.
fn expected_phrases(rules: &[Rule], tokens: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut push = |text: String| {
        if !out.contains(&text) {
            out.push(text);
        }
    };
    for rule in rules {
        if let Some(text) = rule_text(*rule) {
            push(text.to_string());
        }
    }
    for token in tokens {
        if let Some(text) = token_text(token) {
            push(text);
        }
    }
    let has = |out: &[String], s: &str| out.iter().any(|e| e == s);
    // An expression never directly follows another one, so where one may
    // start, `-` and `+` are signs, and `(`, `[` start it rather than call
    // or index something.
    if has(&out, "an expression") {
        out.retain(|e| e != "an operator" && e != "`(`" && e != "`[`");
    } else if has(&out, "an operator") {
        out.retain(|e| e != "`[`" && e != "`(`");
    }
    let statement = out.iter().any(|e| e.starts_with("a statement"));
    if statement {
        out.retain(|e| e != "the end of the file");
    }
    // Operators and new statements are the least specific alternatives.
    out.sort_by_key(|e| (e == "an operator", e.starts_with("a statement")));
    out
}

/// Turns a pest error into a diagnostic with human "expected ..." text.
fn syntax_error(error: PestError<Rule>, source: &str, offset: usize) -> Diagnostic {
    let rule_pos = match error.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let positives: Vec<Rule> = match &error.variant {
        ErrorVariant::ParsingError { positives, .. } => positives.clone(),
        ErrorVariant::CustomError { .. } => Vec::new(),
    };
    // pest places its error at the furthest *rule* it tried; the detailed
    // attempts also know literal tokens (`=`, `)`) tried further on.
    // Only punctuation makes the further position worth reporting: letters
    // tried there are the inside of a name or keyword.
    let (local, rules, tokens) = match error.parse_attempts() {
        Some(attempts)
            if attempts.max_position > rule_pos
                && attempts
                    .expected_tokens()
                    .iter()
                    .any(|t| token_text(&t.to_string()).is_some_and(|p| p.starts_with('`'))) =>
        {
            let tokens: Vec<String> = attempts
                .expected_tokens()
                .iter()
                .map(|t| t.to_string())
                .collect();
            (attempts.max_position, Vec::new(), tokens)
        }
        Some(attempts) if attempts.max_position == rule_pos => {
            let tokens: Vec<String> = attempts
                .expected_tokens()
                .iter()
                .map(|t| t.to_string())
                .collect();
            (rule_pos, positives, tokens)
        }
        _ => (rule_pos, positives, Vec::new()),
    };
    let at = offset + local;
    let (found, len) = found_token(source, at);
    let span = Span {
        start: at,
        end: at + len,
    };
    if let ErrorVariant::CustomError { message } = &error.variant {
        let message = match message.as_str() {
            "call limit reached" | "stack limit reached" => {
                "the file is too complex to parse".to_string()
            }
            other => other.to_string(),
        };
        return Diagnostic::new(span, message).with_primary("parsing stopped here");
    }
    let expected = expected_phrases(&rules, &tokens);
    let mut d = Diagnostic::new(
        span,
        format!("expected {}, found {found}", join_alternatives(&expected)),
    )
    .with_primary(format!("unexpected {found}"));
    let before = source[..at.min(source.len())].trim_end();
    let next = source[at.min(source.len())..].chars().next();
    if before.ends_with(|c: char| c.is_ascii_digit())
        && next.is_some_and(|c| c.is_ascii_alphabetic() || c == '(')
    {
        d = d.with_help("multiplication is written explicitly, as in `2*x`");
    } else if next == Some('*') && before.ends_with('*') {
        d = d.with_help("powers are written with `^`, as in `x^2`");
    } else if let Some(word) = found.strip_prefix('`').and_then(|f| f.strip_suffix('`'))
        && (STATEMENT_KEYWORDS.contains(&word) || word == "in")
        && expected.iter().any(|e| e == "a name")
    {
        d = d.with_help(format!(
            "`{word}` is a keyword and cannot be used as a name"
        ));
    } else if next == Some('=') && source[at..].starts_with("==") {
        d = d.with_help("equations and settings use a single `=`");
    }
    d
}

// ---------------------------------------------------------------- pairs to syntax tree

struct Reader<'s> {
    /// The whole source text.
    source: &'s str,
    /// Byte offset of the parsed chunk in the whole source.
    offset: usize,
}

impl Reader<'_> {
    /// The span of a pair without the whitespace and comments pest lets a
    /// rule swallow after its last token (a rule ending in `x*` keeps the
    /// implicit whitespace it skipped before trying another `x`).
    fn span(&self, pair: &Pair<'_, Rule>) -> Span {
        let s = pair.as_span();
        let start = self.offset + s.start();
        let mut end = self.offset + s.end();
        loop {
            let text = &self.source[start..end];
            let trimmed = text.trim_end();
            end = start + trimmed.len();
            // Only the span's own text is searched: scanning back to the start
            // of a very long line for every pair would be quadratic.
            let line_start = self.source[start..end]
                .rfind('\n')
                .map_or(start, |i| start + i + 1);
            match self.source[line_start..end].find("//") {
                Some(i) => end = line_start + i,
                None => break,
            }
        }
        Span { start, end }
    }

    fn name(&self, pair: Pair<'_, Rule>) -> Name {
        Name {
            text: pair.as_str().to_string(),
            span: self.span(&pair),
        }
    }

    fn file(&self, file: Pair<'_, Rule>) -> Vec<Statement> {
        file.into_inner()
            .filter_map(|p| self.statement(p))
            .collect()
    }

    /// Children that carry meaning (keywords are dropped).
    fn content<'i>(&self, pair: Pair<'i, Rule>) -> impl Iterator<Item = Pair<'i, Rule>> {
        pair.into_inner().filter(|p| !is_keyword(p.as_rule()))
    }

    fn statement(&self, pair: Pair<'_, Rule>) -> Option<Statement> {
        let span = self.span(&pair);
        let rule = pair.as_rule();
        let mut inner = self.content(pair);
        Some(match rule {
            Rule::model_decl => Statement::Model(self.name(inner.next()?)),
            Rule::state_decl => Statement::State(inner.map(|p| self.name(p)).collect()),
            Rule::input_decl => Statement::Input(inner.map(|p| self.input_item(p)).collect()),
            Rule::disturbance_decl => {
                Statement::Disturbance(inner.map(|p| self.input_item(p)).collect())
            }
            Rule::param_decl => Statement::Param(inner.map(|p| self.binding(p)).collect()),
            Rule::let_decl => Statement::Let(inner.map(|p| self.binding(p)).collect()),
            Rule::output_decl => Statement::Output(inner.map(|p| self.binding(p)).collect()),
            Rule::der_decl => {
                let target = inner.next()?;
                let target = match target.as_rule() {
                    Rule::name_vector => {
                        let tspan = self.span(&target);
                        DerTarget::Many(target.into_inner().map(|p| self.name(p)).collect(), tspan)
                    }
                    _ => DerTarget::One(self.name(target)),
                };
                Statement::Der(target, self.expr(inner.next()?), span)
            }
            Rule::safe_decl => Statement::Set(SetKind::Safe, self.binding(inner.next()?)),
            Rule::target_decl => Statement::Set(SetKind::Target, self.binding(inner.next()?)),
            Rule::guide_decl => Statement::Set(SetKind::Guide, self.binding(inner.next()?)),
            Rule::domain_decl => {
                let name = self.name(inner.next()?);
                let lhs = self.expr(inner.next()?);
                let cmp = match inner.next()?.as_str() {
                    ">=" => Comparison::AtLeast,
                    _ => Comparison::AtMost,
                };
                let rhs = self.expr(inner.next()?);
                Statement::Domain(name, lhs, cmp, rhs, span)
            }
            Rule::synthesis_block => {
                Statement::Synthesis(inner.filter_map(|p| self.synth_item(p)).collect(), span)
            }
            _ => return None,
        })
    }

    fn input_item(&self, pair: Pair<'_, Rule>) -> InputItem {
        let span = self.span(&pair);
        let mut inner = self.content(pair);
        let name = inner.next().map(|p| self.name(p)).unwrap_or_else(|| Name {
            text: String::new(),
            span,
        });
        let limits = inner.next().map(|limits| {
            let lspan = self.span(&limits);
            let mut bounds = limits.into_inner().map(|p| self.expr(p));
            let lo = bounds.next().unwrap_or_else(|| empty_ast(lspan));
            let hi = bounds.next().unwrap_or_else(|| empty_ast(lspan));
            (lo, hi, lspan)
        });
        InputItem { name, limits }
    }

    fn binding(&self, pair: Pair<'_, Rule>) -> Binding {
        let span = self.span(&pair);
        let mut inner = pair.into_inner();
        let name = inner.next().map(|p| self.name(p));
        let value = inner.next().map(|p| self.expr(p));
        Binding {
            name: name.unwrap_or_else(|| Name {
                text: String::new(),
                span,
            }),
            value: value.unwrap_or_else(|| empty_ast(span)),
            span,
        }
    }

    fn synth_item(&self, pair: Pair<'_, Rule>) -> Option<SynthItem> {
        let span = self.span(&pair);
        let rule = pair.as_rule();
        let inner = self.content(pair);
        Some(match rule {
            Rule::setting => {
                let mut inner = inner;
                let name = self.name(inner.next()?);
                let value = self.expr(inner.next()?);
                SynthItem::Setting(Binding { name, value, span })
            }
            Rule::search_block => {
                SynthItem::Search(inner.filter_map(|p| self.synth_item(p)).collect(), span)
            }
            Rule::simulate_block => {
                SynthItem::Simulate(inner.filter_map(|p| self.synth_item(p)).collect(), span)
            }
            Rule::box_item => SynthItem::Box(inner.filter_map(|p| self.range(p)).collect(), span),
            Rule::plot_item => SynthItem::Plot(inner.filter_map(|p| self.range(p)).collect(), span),
            _ => return None,
        })
    }

    fn range(&self, pair: Pair<'_, Rule>) -> Option<Range> {
        let span = self.span(&pair);
        let mut inner = self.content(pair);
        let name = self.name(inner.next()?);
        let lo = self.expr(inner.next()?);
        let hi = self.expr(inner.next()?);
        Some(Range { name, lo, hi, span })
    }

    /// `expr`: a sum of terms.
    fn expr(&self, pair: Pair<'_, Rule>) -> Ast {
        self.chain(pair, Self::term, |op| op == "-", AstKind::Sum)
    }

    fn term(&self, pair: Pair<'_, Rule>) -> Ast {
        let op = |op: &str| if op == "/" { MulOp::Div } else { MulOp::Mul };
        self.chain(pair, Self::factor, op, AstKind::Product)
    }

    /// `operand (op operand)*`, kept flat as the first operand and the
    /// `(op, operand)` pairs; a single operand stands for itself.
    fn chain<Op>(
        &self,
        pair: Pair<'_, Rule>,
        operand: fn(&Self, Pair<'_, Rule>) -> Ast,
        op: impl Fn(&str) -> Op,
        build: impl FnOnce(Box<Ast>, Vec<(Op, Ast)>) -> AstKind,
    ) -> Ast {
        let span = self.span(&pair);
        let mut inner = pair.into_inner();
        let Some(first) = inner.next() else {
            return empty_ast(span);
        };
        let first = operand(self, first);
        let mut rest = Vec::new();
        while let (Some(o), Some(next)) = (inner.next(), inner.next()) {
            rest.push((op(o.as_str()), operand(self, next)));
        }
        if rest.is_empty() {
            return first;
        }
        Ast {
            kind: build(Box::new(first), rest),
            span,
        }
    }

    /// `sign* power`: signs cancel in pairs, so at most one `Neg` remains.
    fn factor(&self, pair: Pair<'_, Rule>) -> Ast {
        let span = self.span(&pair);
        let (negated, body) = self.signed(pair, Self::power);
        let body = body.unwrap_or_else(|| empty_ast(span));
        if negated {
            Ast {
                kind: AstKind::Neg(Box::new(body)),
                span,
            }
        } else {
            body
        }
    }

    /// `sign* body`: whether an odd number of minus signs leads, and the body.
    fn signed(
        &self,
        pair: Pair<'_, Rule>,
        body: fn(&Self, Pair<'_, Rule>) -> Ast,
    ) -> (bool, Option<Ast>) {
        let mut negated = false;
        let mut value = None;
        for p in pair.into_inner() {
            match p.as_rule() {
                Rule::sign => negated ^= p.as_str() == "-",
                _ => value = Some(body(self, p)),
            }
        }
        (negated, value)
    }

    fn power(&self, pair: Pair<'_, Rule>) -> Ast {
        let span = self.span(&pair);
        let mut inner = pair.into_inner();
        let Some(base) = inner.next() else {
            return empty_ast(span);
        };
        let base = self.postfix(base);
        let mut exponents = Vec::new();
        for p in inner {
            if p.as_rule() != Rule::exponent {
                continue;
            }
            if let (negated, Some(value)) = self.signed(p, Self::postfix) {
                exponents.push(Exponent { negated, value });
            }
        }
        if exponents.is_empty() {
            return base;
        }
        Ast {
            kind: AstKind::Power(Box::new(base), exponents),
            span,
        }
    }

    fn postfix(&self, pair: Pair<'_, Rule>) -> Ast {
        let span = self.span(&pair);
        let mut inner = pair.into_inner();
        let Some(primary) = inner.next() else {
            return empty_ast(span);
        };
        let primary = self.primary(primary);
        let ops: Vec<Postfix> = inner
            .map(|p| {
                let pspan = self.span(&p);
                match p.as_rule() {
                    Rule::index => {
                        Postfix::Index(p.into_inner().map(|e| self.expr(e)).collect(), pspan)
                    }
                    _ => Postfix::Transpose(pspan),
                }
            })
            .collect();
        if ops.is_empty() {
            return primary;
        }
        Ast {
            kind: AstKind::Postfix(Box::new(primary), ops),
            span,
        }
    }

    fn primary(&self, pair: Pair<'_, Rule>) -> Ast {
        let span = self.span(&pair);
        match pair.as_rule() {
            Rule::number => Ast {
                kind: AstKind::Number(pair.as_str().to_string()),
                span,
            },
            Rule::variable => Ast {
                kind: AstKind::Name(pair.as_str().trim().to_string()),
                span,
            },
            Rule::call => {
                let mut inner = pair.into_inner();
                let Some(name) = inner.next() else {
                    return empty_ast(span);
                };
                let name = self.name(name);
                Ast {
                    kind: AstKind::Call(name, inner.map(|e| self.expr(e)).collect()),
                    span,
                }
            }
            Rule::list => Ast {
                kind: AstKind::List(pair.into_inner().map(|e| self.expr(e)).collect()),
                span,
            },
            Rule::expr => self.expr(pair),
            _ => empty_ast(span),
        }
    }
}

fn is_keyword(rule: Rule) -> bool {
    matches!(
        rule,
        Rule::kw_model
            | Rule::kw_state
            | Rule::kw_input
            | Rule::kw_disturbance
            | Rule::kw_param
            | Rule::kw_let
            | Rule::kw_der
            | Rule::kw_output
            | Rule::kw_safe
            | Rule::kw_target
            | Rule::kw_guide
            | Rule::kw_domain
            | Rule::kw_synthesis
            | Rule::kw_in
            | Rule::kw_search
            | Rule::kw_simulate
            | Rule::kw_box
            | Rule::kw_plot
    )
}

/// Stands in for a part the grammar guarantees but a reader could not find;
/// lowering reports it instead of panicking.
fn empty_ast(span: Span) -> Ast {
    Ast {
        kind: AstKind::List(Vec::new()),
        span,
    }
}
