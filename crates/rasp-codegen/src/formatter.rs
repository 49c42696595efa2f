//! A small text builder with indentation and block helpers.

/// Spaces per indentation level.
const INDENT: &str = "    ";

/// Lines of source text under construction.
#[derive(Clone, Debug, Default)]
pub(crate) struct Formatter {
    out: String,
    level: usize,
}

impl Formatter {
    pub fn new() -> Formatter {
        Formatter::default()
    }

    /// One line at the current indentation (an empty line has no spaces).
    pub fn line(&mut self, text: impl AsRef<str>) {
        let text = text.as_ref();
        if !text.is_empty() {
            for _ in 0..self.level {
                self.out.push_str(INDENT);
            }
            self.out.push_str(text);
        }
        self.out.push('\n');
    }

    /// An empty line.
    pub fn blank(&mut self) {
        self.out.push('\n');
    }

    /// Runs `body` one level deeper.
    pub fn indent(&mut self, body: impl FnOnce(&mut Formatter)) {
        self.level += 1;
        body(self);
        self.level -= 1;
    }

    /// `head`, the indented `body`, then `tail`: `if (c) {` ... `}`.
    pub fn block(&mut self, head: impl AsRef<str>, tail: &str, body: impl FnOnce(&mut Formatter)) {
        self.line(head);
        self.indent(body);
        self.line(tail);
    }

    /// The text written so far.
    pub fn finish(self) -> String {
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_indent() {
        let mut f = Formatter::new();
        f.block("if (x) {", "}", |f| {
            f.line("y();");
            f.blank();
            f.block("while (z) {", "}", |f| f.line("w();"));
        });
        assert_eq!(
            f.finish(),
            "if (x) {\n    y();\n\n    while (z) {\n        w();\n    }\n}\n"
        );
    }
}
