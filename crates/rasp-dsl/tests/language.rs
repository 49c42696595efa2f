//! Data-driven checks of the language: each input expression is lowered in a
//! tiny model and compared with its printed form (or its first error).

use rasp_dsl::{parse_model, parse_output_poly};

/// Lowers `expr` as the right side of `der(x)` in a model with states `x, w`,
/// input `u`, parameter `k = 3`; returns its printed form or the first error.
fn lower(expr: &str) -> String {
    let source = format!(
        "param k = 3\nstate x, w\ninput u\noutput y = x\nder(x) = {expr}\nder(w) = u\nsafe psi = 1 - y^2\ntarget phi = y^2 - 1/4\n"
    );
    match parse_model(&source, "t.rasp") {
        Ok(m) => m.display(&m.dynamics[0]),
        Err(d) => d
            .iter()
            .next()
            .map(|d| d.message.clone())
            .unwrap_or_default(),
    }
}

fn check(expr: &str, expect: &str) {
    assert_eq!(lower(expr), expect, "der(x) = {expr}");
}

#[test]
fn precedence_and_associativity() {
    check("-x^2", "-x^2");
    check("(-x)^2", "(-x)^2");
    check("2^3^2 * x", "512*x");
    check("-2^2 * x", "-4*x");
    check("x^-2", "x^-2");
    check("x - w - u", "x - w - u");
    check("x - (w - u)", "x - (w - u)");
    check("x / w * u", "x/w*u");
    check("x / (w * u)", "x/(w*u)");
    check("- - x", "x");
    check("x*-w", "-x*w");
    check("k*x + 0*w + 1*u", "3*x + u");
    check("x/2/3", "(1/6)*x");
    check("x + -3*w", "x - 3*w");
}

#[test]
fn exact_constants() {
    check("9.81*x", "(981/100)*x");
    check("1e-3*x", "(1/1000)*x");
    check("0.1 + 0.2 - 0.3 + x", "x");
    check("k^-2*x", "(1/9)*x");
    check("pi*x", "pi*x");
}

#[test]
fn matrices_lower_to_entries() {
    check("([[1, 2], [3, 4]] * [x, w])[2]", "3*x + 4*w");
    check("([x, w]' * [x, w])", "x*x + w*w");
    check("det([[x, 1], [w, 2]])", "2*x - w");
    check("[[1, 2], [3, 4]]'[1, 2]", "3");
    check("(2*[x, w])[2]", "2*w");
}

#[test]
fn errors_name_the_problem() {
    check("x^(1/2)", "an exponent must be an integer, not 1/2");
    check(
        "x^10001",
        "exponent 10001 is too large (at most 10000 in absolute value)",
    );
    check(
        "[x, w]",
        "dimension mismatch: the left side needs a scalar, the right side is a 2x1 vector",
    );
    check(
        "[[1, 2], [3, 4]] * [x, w, u]",
        "cannot multiply a 2x2 matrix by a 3x1 vector: 2 columns against 3 rows",
    );
    check(
        "inv([[1, 2, 3], [4, 5, 6]])",
        "`inv` needs a square matrix, not a 2x3 matrix",
    );
    check(
        "[x, w][3]",
        "index 3 is out of range for a 2x1 vector (indices run from 1 to 2)",
    );
    check(
        "y",
        "der(x) uses the output `y`: dynamics are written in states and inputs",
    );
    check("x/(k - 3)", "division by zero");
    check("q", "unknown name `q`");
}

/// Parses a polynomial over outputs `y1, y2` and prints it back.
fn poly(text: &str) -> String {
    let names = rasp_dsl::Names {
        outputs: vec!["y1", "y2"],
        ..Default::default()
    };
    match parse_output_poly(text, &["y1", "y2"]) {
        Ok(e) => rasp_dsl::format_expr(&e, &names),
        Err(d) => d
            .iter()
            .next()
            .map(|d| d.message.clone())
            .unwrap_or_default(),
    }
}

#[test]
fn output_polynomials_round_trip() {
    for (text, expect) in [
        ("y1^2 - 3/7*y1*y2 + 2", "y1^2 - (3/7)*y1*y2 + 2"),
        ("-(y1 + y2)^3", "-(y1 + y2)^3"),
        ("(1/2)*y2 - (-1/3)*y1", "(1/2)*y2 + (1/3)*y1"),
        (
            "sin(y1)",
            "the polynomial is not a polynomial in the outputs: it uses the function `sin`",
        ),
        ("y3", "unknown name `y3`"),
        ("y1 +", "expected an expression, found the end of the file"),
    ] {
        let printed = poly(text);
        assert_eq!(printed, expect, "{text}");
        if !printed.contains(' ')
            || printed.starts_with("y")
            || printed.starts_with('-')
            || printed.starts_with('(')
        {
            // What the printer writes, the parser reads back to the same text.
            if !expect.contains("polynomial")
                && !expect.contains("unknown")
                && !expect.contains("expected")
            {
                assert_eq!(poly(&printed), printed, "round trip of {text}");
            }
        }
    }
}

#[test]
fn long_sums_read_back_stay_shallow() {
    // A k1 of high degree has hundreds of terms; reading it must not build
    // a tree as deep as the sum is long.
    let terms: Vec<String> = (0..2000)
        .map(|i| format!("{i}/7*y1^{}*y2", i % 9))
        .collect();
    let text = terms.join(" + ");
    let expr = parse_output_poly(&text, &["y1", "y2"]).expect("a long polynomial parses");
    fn depth(e: &rasp_dsl::Expr) -> usize {
        use rasp_dsl::Expr::*;
        match e {
            Neg(a) | Pow(a, _) | Func(_, a) => 1 + depth(a),
            Add(a, b) | Sub(a, b) | Mul(a, b) | Div(a, b) => 1 + depth(a).max(depth(b)),
            _ => 1,
        }
    }
    assert!(depth(&expr) < 40, "depth {}", depth(&expr));
}
