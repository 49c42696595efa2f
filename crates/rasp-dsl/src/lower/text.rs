//! Text for messages: snippets, names, numbers and "did you mean" hints.

use super::*;

impl<'s> Lowerer<'s> {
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
    pub(super) fn label(&self, span: Span) -> String {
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
}

pub(super) fn entries_text(n: usize) -> String {
    format!("{n} entr{}", if n == 1 { "y" } else { "ies" })
}

pub(super) fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

pub(super) fn symbol(name: &Name) -> Symbol {
    Symbol {
        name: name.text.clone(),
        span: name.span,
    }
}

/// The span of a leading keyword of a statement.
pub(super) fn keyword_span(span: Span, keyword: &str) -> Span {
    Span {
        start: span.start,
        end: span.start + keyword.len(),
    }
}

pub(super) fn balanced_inside(text: &str) -> bool {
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

pub(super) fn edit_distance(a: &str, b: &str) -> usize {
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
