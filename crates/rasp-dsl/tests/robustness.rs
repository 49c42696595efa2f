//! No input may panic, overflow the stack or hang the parser: random bytes,
//! token soup, mutated examples, deep nesting, long chains, huge numbers.

use proptest::prelude::*;

/// Parses on a thread with a fixed 2 MiB stack, so the result does not
/// depend on how the test harness sizes its threads.
fn parse_on_small_stack(source: String) -> Result<(), String> {
    std::thread::Builder::new()
        .stack_size(2 << 20)
        .spawn(move || {
            let result = rasp_dsl::parse_model(&source, "fuzz.rasp");
            if let Err(d) = &result {
                // Rendering must not panic either, and every error has a message.
                let text = d.render(&source, "fuzz.rasp", false);
                assert!(!text.is_empty());
                for diagnostic in d {
                    assert!(!diagnostic.message.is_empty());
                    let (line, column) = diagnostic.line_col(&source);
                    assert!(line >= 1 && column >= 1);
                }
            }
            result.map(|_| ()).map_err(|d| d.to_string())
        })
        .map_err(|e| e.to_string())?
        .join()
        .map_err(|_| "the parser panicked".to_string())?
}

/// The first error message of a source, after checking nothing panicked.
fn first_error(source: String) -> String {
    match parse_on_small_stack(source) {
        Ok(()) => String::new(),
        Err(e) => e.lines().next().unwrap_or_default().to_string(),
    }
}

fn model_around(expr: &str) -> String {
    format!(
        "state x1, x2\ninput u\nder(x1) = {expr}\nder(x2) = u\noutput y = x1\nsafe psi = 1 - y^2\ntarget phi = y^2 - 1/4\n"
    )
}

const TOKENS: &[&str] = &[
    "model",
    "state",
    "input",
    "param",
    "let",
    "der",
    "output",
    "safe",
    "target",
    "guide",
    "domain",
    "synthesis",
    "search",
    "simulate",
    "box",
    "plot",
    "in",
    "x1",
    "x2",
    "u",
    "y",
    "M",
    "inv",
    "det",
    "sin",
    "pi",
    "0",
    "1",
    "2.5",
    "1e-3",
    "99999999999999999999",
    "+",
    "-",
    "*",
    "/",
    "^",
    "'",
    "=",
    ">=",
    "<=",
    ",",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    "\n",
    " ",
    "//",
    "é",
    "\u{0}",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        let source = String::from_utf8_lossy(&bytes).into_owned();
        // Random bytes never form a complete model (it needs states, sets...).
        prop_assert!(parse_on_small_stack(source).is_err());
    }

    #[test]
    fn token_soup_never_panics(picks in proptest::collection::vec(0..TOKENS.len(), 0..120)) {
        let source: Vec<&str> = picks.iter().map(|&i| TOKENS[i]).collect();
        let _ = parse_on_small_stack(source.join(" "));
    }

    #[test]
    fn mutated_examples_never_panic(
        which in 0..3usize,
        edits in proptest::collection::vec((any::<prop::sample::Index>(), 0..TOKENS.len(), any::<bool>()), 1..6),
    ) {
        let name = ["poly4", "dubins", "arm2"][which];
        let path = format!("{}/../../examples/{name}.rasp", env!("CARGO_MANIFEST_DIR"));
        let mut source = std::fs::read_to_string(path).expect("example is readable");
        for (at, token, delete) in edits {
            let mut i = at.index(source.len().max(1)).min(source.len());
            while !source.is_char_boundary(i) {
                i -= 1;
            }
            if delete {
                let end = (i + 3).min(source.len());
                let mut end = end;
                while !source.is_char_boundary(end) {
                    end += 1;
                }
                source.replace_range(i..end, "");
            } else {
                source.insert_str(i, TOKENS[token]);
            }
        }
        let _ = parse_on_small_stack(source);
    }
}

#[test]
fn random_bytes_are_reported_not_accepted() {
    let error = first_error("\u{1}\u{2}garbage$%".to_string());
    assert!(error.starts_with("expected"), "{error}");
}

#[test]
fn deep_nesting_is_refused_before_parsing() {
    for (open, close) in [("(", ")"), ("[", "]"), ("{", "}"), ("sin(", ")")] {
        let deep = format!("{}x2{}", open.repeat(100_000), close.repeat(100_000));
        let error = first_error(model_around(&deep));
        assert!(error.contains("nested too deeply"), "{open}: {error}");
    }
    // Unbalanced: only opening brackets.
    let error = first_error(model_around(&"(".repeat(100_000)));
    assert!(error.contains("nested too deeply"), "{error}");
}

#[test]
fn nesting_within_the_limit_parses() {
    let nested = format!("{}x2{}", "(".repeat(60), ")".repeat(60));
    assert_eq!(first_error(model_around(&nested)), "");
}

#[test]
fn long_flat_chains_parse() {
    let cases = [
        (
            "a long sum",
            std::iter::repeat_n("x2", 50_000)
                .collect::<Vec<_>>()
                .join(" + "),
        ),
        (
            "a long product",
            std::iter::repeat_n("x2", 20_000)
                .collect::<Vec<_>>()
                .join("*"),
        ),
        ("many signs", format!("{}x2", "- ".repeat(100_000))),
        ("many transposes", format!("x2{}", "'".repeat(100_000))),
    ];
    for (what, expr) in cases {
        assert_eq!(first_error(model_around(&expr)), "", "{what}");
    }
}

#[test]
fn huge_numbers_are_refused() {
    let cases = [
        ("x1^99999999999999999999999", "exponent"),
        ("x1^10001", "exponent 10001 is too large"),
        ("2^2^2^2^2^2^2^2^2^2 * x1", "too large"),
        (&format!("x1^{}", "2^".repeat(50_000) + "2"), "too large"),
        ("1e999999999 * x1", "number literal too large"),
        (&"9".repeat(5000), "number literal too large"),
        ("(10^5000)^10000 * x1", "constant too large"),
        (
            "123456789^10000 * 987654321^10000 * x1",
            "constant too large",
        ),
    ];
    for (expr, expect) in cases {
        let error = first_error(model_around(expr));
        assert!(error.contains(expect), "{expr}: {error}");
    }
}

#[test]
fn exploding_lets_are_refused() {
    // Each let squares the previous one; in the outputs they are inlined,
    // so the size limit must stop the growth.
    let mut source = String::from(
        "state x1, x2\ninput u\nder(x1) = x2\nder(x2) = u\noutput y = x1\nlet a0 = y + 1\n",
    );
    for i in 1..40 {
        source.push_str(&format!("let a{i} = a{} * a{}\n", i - 1, i - 1));
    }
    source.push_str("safe psi = 1 - a39\ntarget phi = y^2 - 1/4\n");
    let error = first_error(source);
    assert!(error.contains("expression too large"), "{error}");
    // In the states the same chain is cheap: each let is one slot.
    let mut source = String::from("state x1, x2\ninput u\nlet a0 = x1 + 1\n");
    for i in 1..200 {
        source.push_str(&format!("let a{i} = a{} * a{}\n", i - 1, i - 1));
    }
    source.push_str(
        "der(x1) = a199\nder(x2) = u\noutput y = x1\nsafe psi = 1 - y^2\ntarget phi = y^2 - 1/4\n",
    );
    assert_eq!(first_error(source), "");
}

#[test]
fn many_errors_are_capped() {
    let mut source = String::from(
        "state x1\ninput u\nder(x1) = u\noutput y = x1\nsafe psi = 1 - y^2\ntarget phi = y^2 - 1\n",
    );
    for i in 0..5000 {
        source.push_str(&format!("let a{i} = nope{i}\n"));
    }
    let d = rasp_dsl::parse_model(&source, "m.rasp").expect_err("unknown names");
    assert_eq!(d.len(), rasp_dsl::diagnostic::MAX_DIAGNOSTICS + 1);
    assert!(
        d.iter()
            .last()
            .is_some_and(|d| d.message == "4900 more errors not shown")
    );
}

#[test]
fn a_megabyte_line_is_shortened_in_the_diagnostic() {
    // An unknown name at the end of a line of a million characters.
    let padding = " ".repeat(1_000_000);
    let source = format!(
        "state x\ninput u\nder(x) = u{padding} + nope\noutput y = x\nsafe psi = 1 - y^2\ntarget phi = y^2 - 1/4\n"
    );
    let d = rasp_dsl::parse_model(&source, "long.rasp").expect_err("`nope` is unknown");
    let text = d.render(&source, "long.rasp", false);
    assert!(
        text.contains("long.rasp:3:1000014: unknown name `nope`"),
        "{text}"
    );
    assert!(text.contains("line 3 is 1000017 characters long"), "{text}");
    assert!(
        text.contains("+ nope"),
        "the excerpt shows the span: {text}"
    );
    assert!(text.len() < 1_000, "{} bytes:\n{text}", text.len());
}

#[test]
fn a_byte_order_mark_is_skipped_and_columns_ignore_it() {
    let source = "\u{FEFF}state x\ninput u\nder(x) = nope\n";
    let d = rasp_dsl::parse_model(source, "bom.rasp").expect_err("`nope` is unknown");
    let first = d.iter().next().map(|d| d.line_col(source));
    assert_eq!(first, Some((3, 10)));
    let source = "\u{FEFF}model m";
    let d = rasp_dsl::parse_model(source, "bom.rasp").expect_err("no states");
    assert!(d.iter().all(|d| !d.message.contains("U+FEFF")), "{d}");
}
