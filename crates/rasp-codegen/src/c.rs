//! The C99 printer: `NAME_controller.h` and `NAME_controller.c`.

use crate::formatter::Formatter;
use crate::header::{FnNames, header_lines};
use crate::lowered::LoweredLaw;
use crate::precision::Precision;
use crate::program::{Func, Program};
use crate::render::{Expr, Plan, Prec, Syntax, plan, shortest, text};

struct C(Precision);

impl Syntax for C {
    fn literal(&self, c: f64) -> (String, Prec) {
        if c.is_nan() {
            return ("NAN".into(), Prec::Postfix);
        }
        let huge = match self.0 {
            Precision::Double => "HUGE_VAL",
            Precision::Single => "HUGE_VALF",
        };
        if c.is_infinite() {
            return if c > 0.0 {
                (huge.into(), Prec::Postfix)
            } else {
                (format!("-{huge}"), Prec::Unary)
            };
        }
        let p = if c.is_sign_negative() {
            Prec::Unary
        } else {
            Prec::Postfix
        };
        (literal(c, self.0), p)
    }

    fn call(&self, f: Func, arg: (String, Prec), _literal: bool) -> String {
        let name = match f {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Exp => "exp",
            Func::Log => "log",
            Func::Sqrt => "sqrt",
        };
        match self.0 {
            Precision::Double => format!("{name}({})", arg.0),
            Precision::Single => format!("{name}f({})", arg.0),
        }
    }
}

/// A finite constant as a C literal of the precision (`0.1` or `0.1f`).
fn literal(c: f64, p: Precision) -> String {
    match p {
        Precision::Double => shortest(c),
        Precision::Single => format!("{:?}f", c as f32),
    }
}

fn expr(e: &Expr, p: Precision) -> String {
    text(e, &C(p)).0
}

/// Writes a block comment from plain lines.
fn comment(f: &mut Formatter, lines: &[String]) {
    f.line("/*");
    for l in lines {
        if l.is_empty() {
            f.line(" *");
        } else {
            f.line(format!(" * {l}"));
        }
    }
    f.line(" */");
}

/// The temporaries of `plan` as `const double` (or `float`) declarations.
fn temps(f: &mut Formatter, plan: &Plan, p: Precision) {
    let fl = p.c_type();
    for (k, e) in plan.temps.iter().enumerate() {
        f.line(format!("const {fl} t{k} = {};", expr(e, p)));
    }
}

/// `(void)x;` for a function whose program never reads the state, which
/// `-Wextra` would otherwise reject as an unused parameter.
fn mark_used(f: &mut Formatter, p: &Program) {
    if !p
        .insts()
        .iter()
        .any(|i| matches!(i, crate::program::Inst::Input(_)))
    {
        f.line("(void)x;");
    }
}

/// The header and source files, as `(NAME_controller.h, NAME_controller.c)`.
pub(crate) fn emit(law: &LoweredLaw) -> (String, String) {
    let id = law.info().ident.clone();
    (header(law, &id), source(law, &id))
}

fn header(law: &LoweredLaw, id: &str) -> String {
    let prec = law.config().precision;
    let fl = prec.c_type();
    let mut f = Formatter::new();
    let guard = format!("{}_CONTROLLER_H", id.to_ascii_uppercase());
    let names = FnNames {
        control: &format!("{id}_control"),
        certificate: &format!("{id}_certificate"),
        eta: &format!("{id}_eta"),
    };
    comment(
        &mut f,
        &header_lines(law, &format!("{id}_controller.h"), &names),
    );
    f.line(format!("#ifndef {guard}"));
    f.line(format!("#define {guard}"));
    f.blank();
    f.line(format!("#define {id}_NX {} /* states */", law.nx()));
    f.line(format!("#define {id}_NU {} /* inputs */", law.nu()));
    f.line(format!(
        "#define {id}_NETA {} /* chain coordinates */",
        law.neta()
    ));
    if let Some(d) = &law.info().deployment {
        f.line(format!(
            "#define {id}_LEVEL {} /* certified set: Psi(x) >= this (c rounded down) */",
            literal(d.level_in(prec), prec)
        ));
    }
    f.blank();
    f.line("#ifdef __cplusplus");
    f.line("extern \"C\" {");
    f.line("#endif");
    f.blank();
    if law.info().deployment.is_some() {
        f.line(format!(
            "/* u[{id}_NU] from x[{id}_NX]: returns 0 (ok), 1 (singular A(x)), 2 (non-finite) or 3 (outside the certified set, u still set). */"
        ));
    } else {
        f.line(format!(
            "/* u[{id}_NU] from x[{id}_NX]: returns 0 (ok), 1 (singular A(x)) or 2 (non-finite). */"
        ));
    }
    f.line(format!("int {id}_control(const {fl} *x, {fl} *u);"));
    f.blank();
    f.line("/* The certificate Psi(x); NaN for a non-finite state. */");
    f.line(format!("{fl} {id}_certificate(const {fl} *x);"));
    f.blank();
    f.line(format!(
        "/* eta[{id}_NETA] from x[{id}_NX]; NaN for a non-finite state. */"
    ));
    f.line(format!("void {id}_eta(const {fl} *x, {fl} *eta);"));
    f.blank();
    f.line("#ifdef __cplusplus");
    f.line("}");
    f.line("#endif");
    f.blank();
    f.line(format!("#endif /* {guard} */"));
    f.finish()
}

fn source(law: &LoweredLaw, id: &str) -> String {
    let prec = law.config().precision;
    let fl = prec.c_type();
    let info = law.info();
    let nu = format!("{id}_NU");
    let mut f = Formatter::new();
    comment(
        &mut f,
        &[
            format!(
                "{id}_controller.c: generated by rasp from {}.",
                crate::header::clean(&info.source)
            ),
            format!("Do not edit. Interface and conventions: see {id}_controller.h."),
        ],
    );
    f.line(format!("#include \"{id}_controller.h\""));
    f.blank();
    f.line("#include <math.h>");
    f.blank();
    f.line("/* Relative pivot threshold of the solve. */");
    f.line(format!(
        "#define {id}_PIVOT_TOL {}",
        literal(prec.round(law.config().pivot_tolerance), prec)
    ));
    f.line(det_min_comment(law));
    f.line(format!(
        "#define {id}_DET_MIN {}",
        literal(law.det_min(), prec)
    ));
    f.blank();

    finiteness(&mut f, id, prec, law.nu() != 2);
    f.blank();
    f.block(
        format!("static int {id}_fail({fl} *u, int status)\n{{"),
        "}",
        |f| {
            f.line("int i;");
            f.block(format!("for (i = 0; i < {nu}; ++i) {{"), "}", |f| {
                f.line(format!("u[i] = {};", literal(0.0, prec)));
            });
            f.line("return status;");
        },
    );
    f.blank();
    if law.nu() == 2 {
        solve2(&mut f, id, prec);
    } else {
        solve(&mut f, id, prec);
    }
    f.blank();

    // The control law.
    let p = law.control_program();
    let pl = plan(p);
    let m = law.nu();
    if m == 2 {
        control2(&mut f, law, id, p, &pl);
    } else {
        f.block(
            format!("int {id}_control(const {fl} *x, {fl} *u)\n{{"),
            "}",
            |f| {
                f.line(format!("{fl} a[{nu} * {nu}];"));
                f.line(format!("{fl} b[{nu}];"));
                f.line(format!("{fl} w[{nu}];"));
                f.line("int i;");
                if_state_nonfinite(f, (id, law.nx(), prec), |f| {
                    f.line(format!("return {id}_fail(u, 2);"));
                });
                mark_used(f, p);
                temps(f, &pl, prec);
                f.line("/* decoupling matrix A(x), row-major */");
                for (k, e) in pl.outputs[..m * m].iter().enumerate() {
                    f.line(format!("a[{k}] = {};", expr(e, prec)));
                }
                f.line("/* v(eta(x)) - alpha(x) */");
                for (k, e) in pl.outputs[m * m..].iter().enumerate() {
                    f.line(format!("b[{k}] = {};", expr(e, prec)));
                }
                f.block(
                    format!(
                        "if (!{id}_all_finite(a, {nu} * {nu}) || !{id}_all_finite(b, {nu})) {{"
                    ),
                    "}",
                    |f| f.line(format!("return {id}_fail(u, 2);")),
                );
                if m == 2 {
                    f.line(format!("i = {id}_solve(a, b, w);"));
                    f.block("if (i != 0) {", "}", |f| {
                        f.line(format!("return {id}_fail(u, i);"));
                    });
                } else {
                    f.block(format!("if ({id}_solve(a, b, w) != 0) {{"), "}", |f| {
                        f.line(format!("return {id}_fail(u, 1);"));
                    });
                }
                f.block(format!("if (!{id}_all_finite(w, {nu})) {{"), "}", |f| {
                    f.line(format!("return {id}_fail(u, 2);"));
                });
                f.block(format!("for (i = 0; i < {nu}; ++i) {{"), "}", |f| {
                    f.line("u[i] = w[i];");
                });
                if law.info().deployment.is_some() {
                    f.block("{", "}", |f| {
                        f.line(format!("const {fl} psi = {id}_certificate(x);"));
                        f.block(
                            format!("if ({}) {{", any_nonfinite(id, &["psi".into()], prec)),
                            "}",
                            |f| {
                                f.line(format!("return {id}_fail(u, 2);"));
                            },
                        );
                        f.block(format!("if (psi < {id}_LEVEL) {{"), "}", |f| {
                            f.line("return 3;");
                        });
                    });
                }
                f.line("return 0;");
            },
        );
    }
    f.blank();

    let p = law.certificate_program();
    let pl = plan(p);
    f.block(
        format!("{fl} {id}_certificate(const {fl} *x)\n{{"),
        "}",
        |f| {
            if_state_nonfinite(f, (id, law.nx(), prec), |f| {
                f.line("return NAN;");
            });
            mark_used(f, p);
            temps(f, &pl, prec);
            f.line(format!("return {};", expr(&pl.outputs[0], prec)));
        },
    );
    f.blank();

    let p = law.eta_program();
    let pl = plan(p);
    f.block(
        format!("void {id}_eta(const {fl} *x, {fl} *eta)\n{{"),
        "}",
        |f| {
            if_state_nonfinite(f, (id, law.nx(), prec), |f| {
                f.line("int i;");
                f.block(format!("for (i = 0; i < {id}_NETA; ++i) {{"), "}", |f| {
                    f.line("eta[i] = NAN;");
                });
                f.line("return;");
            });
            mark_used(f, p);
            temps(f, &pl, prec);
            for (k, (e, name)) in pl.outputs.iter().zip(&info.eta_names).enumerate() {
                f.line(format!("eta[{k}] = {}; /* {name} */", expr(e, prec)));
            }
        },
    );
    f.finish()
}

/// The comment above the absolute determinant threshold: where it comes from.
pub(crate) fn det_min_comment(law: &LoweredLaw) -> String {
    if law
        .info()
        .deployment
        .as_ref()
        .and_then(|d| d.det_lower)
        .is_some_and(|d| d > 0.0)
    {
        "/* Absolute threshold on |det A(x)|: half the proven clearance on the certified set. */"
            .into()
    } else {
        "/* Absolute threshold on |det A(x)| (the default; no proven clearance). */".into()
    }
}

/// `NAME_tag(v)` on the exponent bits, and for the general solve
/// (`arrays`) `NAME_all_finite(v, n)` on the tags.
fn finiteness(f: &mut Formatter, id: &str, prec: Precision, arrays: bool) {
    let fl = prec.c_type();
    // -ffast-math lets a compiler assume there is no NaN or infinity and
    // fold isfinite() to 1; the exponent bits cannot be assumed away. The
    // tag turns the test into an or-able bit, so several values cost one
    // and, one add and one or each, and one branch for them all.
    let (bits, mask, unit, top) = match prec {
        Precision::Double => (
            "unsigned long long",
            "0x7ff0000000000000ULL",
            "0x0010000000000000ULL",
            63,
        ),
        Precision::Single => ("unsigned int", "0x7f800000U", "0x00800000U", 31),
    };
    f.line(format!(
        "/* The exponent field plus one unit of it: bit {top} is set exactly when v is NaN or infinite. */"
    ));
    f.block(format!("static {bits} {id}_tag({fl} v)\n{{"), "}", |f| {
        f.line(format!("union {{ {fl} d; {bits} u; }} bits;"));
        f.line("bits.d = v;");
        f.line(format!("return (bits.u & {mask}) + {unit};"));
    });
    if !arrays {
        return;
    }
    f.blank();
    // One branch for the whole vector: early exits would put a branch per
    // entry on the path of every call, for a case that almost never happens.
    f.line("/* Whether every v[i] is finite, tested all at once. */");
    f.block(
        format!("static int {id}_all_finite(const {fl} *v, int n)\n{{"),
        "}",
        |f| {
            f.line(format!("{bits} bad = 0;"));
            f.line("int i;");
            f.block("for (i = 0; i < n; ++i) {", "}", |f| {
                f.line(format!("bad |= {id}_tag(v[i]);"));
            });
            f.line(format!("return !(bad >> {top});"));
        },
    );
}

/// The C condition "some value is NaN or infinite": the tags of `values`
/// or-ed, one test. Straight-line, so the state's check costs no loop on
/// the path of every call (measured on poly4: about a sixth of the call).
fn any_nonfinite(id: &str, values: &[String], prec: Precision) -> String {
    let top = match prec {
        Precision::Double => 63,
        Precision::Single => 31,
    };
    let tags: Vec<String> = values.iter().map(|v| format!("{id}_tag({v})")).collect();
    format!("({}) >> {top}", tags.join(" | "))
}

/// `if (some x[i] is NaN or infinite) { then }`, the state's check at the
/// top of every generated function.
fn if_state_nonfinite(
    f: &mut Formatter,
    (id, nx, prec): (&str, usize, Precision),
    then: impl FnOnce(&mut Formatter),
) {
    let xs: Vec<String> = (0..nx).map(|i| format!("x[{i}]")).collect();
    f.block(
        format!("if ({}) {{", any_nonfinite(id, &xs, prec)),
        "}",
        then,
    );
}

/// The 2x2 control function: `A(x)` and the right-hand side as scalars
/// handed to the inlined solve, with no arrays between them.
fn control2(f: &mut Formatter, law: &LoweredLaw, id: &str, p: &Program, pl: &Plan) {
    let prec = law.config().precision;
    let fl = prec.c_type();
    let deployed = law.info().deployment.is_some();
    f.block(
        format!("int {id}_control(const {fl} *x, {fl} *u)\n{{"),
        "}",
        |f| {
            if deployed {
                f.line("int status;");
            }
            if_state_nonfinite(f, (id, law.nx(), prec), |f| {
                f.line(format!("return {id}_fail(u, 2);"));
            });
            mark_used(f, p);
            temps(f, pl, prec);
            f.line("/* decoupling matrix A(x), row-major */");
            for (k, e) in pl.outputs[..4].iter().enumerate() {
                f.line(format!("const {fl} a{k} = {};", expr(e, prec)));
            }
            f.line("/* v(eta(x)) - alpha(x) */");
            for (k, e) in pl.outputs[4..].iter().enumerate() {
                f.line(format!("const {fl} b{k} = {};", expr(e, prec)));
            }
            let call = format!("{id}_solve(a0, a1, a2, a3, b0, b1, u)");
            if !deployed {
                f.line(format!("return {call};"));
                return;
            }
            f.line(format!("status = {call};"));
            f.block("if (status != 0) {", "}", |f| f.line("return status;"));
            f.block("{", "}", |f| {
                f.line(format!("const {fl} psi = {id}_certificate(x);"));
                f.block(
                    format!("if ({}) {{", any_nonfinite(id, &["psi".into()], prec)),
                    "}",
                    |f| {
                        f.line(format!("return {id}_fail(u, 2);"));
                    },
                );
                f.block(format!("if (psi < {id}_LEVEL) {{"), "}", |f| {
                    f.line("return 3;");
                });
            });
            f.line("return 0;");
        },
    );
}

/// Cramer's rule for a 2x2 matrix, line for line `crate::solve::solve2`,
/// with the control function's checks of the right-hand side and the
/// solution.
fn solve2(f: &mut Formatter, id: &str, prec: Precision) {
    let fl = prec.c_type();
    let fabs = match prec {
        Precision::Double => "fabs",
        Precision::Single => "fabsf",
    };
    f.line("/*");
    f.line(" * Solves (a0 a1; a2 a3) u = (b0, b1) by Cramer's rule. Returns 2 when b or");
    f.line(" * det a is not finite (a non-finite a_ij makes det a non-finite), 1 when");
    f.line(format!(
        " * |det a| is at most {id}_PIVOT_TOL times the square of the largest |a_ij|"
    ));
    f.line(format!(
        " * or at most {id}_DET_MIN (A(x) singular for the controller), 2 when u is not"
    ));
    f.line(" * finite, else 0; u is zeroed unless 0 is returned. Each test is one branch.");
    f.line(" */");
    f.block(
        format!(
            "static int {id}_solve({fl} a0, {fl} a1, {fl} a2, {fl} a3, {fl} b0, {fl} b1, {fl} *u)\n{{"
        ),
        "}",
        |f| {
            f.line(format!("const {fl} det = a0 * a3 - a1 * a2;"));
            f.line(format!("{fl} scale = {fabs}(a0);"));
            f.line(format!("const {fl} e1 = {fabs}(a1);"));
            f.line(format!("const {fl} e2 = {fabs}(a2);"));
            f.line(format!("const {fl} e3 = {fabs}(a3);"));
            for e in ["e1", "e2", "e3"] {
                f.block(format!("if ({e} > scale) {{"), "}", |f| {
                    f.line(format!("scale = {e};"));
                });
            }
            f.block(
                format!("if ({}) {{", any_nonfinite(id, &["b0".into(), "b1".into(), "det".into()], prec)),
                "}",
                |f| f.line(format!("return {id}_fail(u, 2);")),
            );
            f.block(
                format!(
                    "if (({fabs}(det) <= {id}_PIVOT_TOL * scale * scale) | ({fabs}(det) <= {id}_DET_MIN)) {{"
                ),
                "}",
                |f| f.line(format!("return {id}_fail(u, 1);")),
            );
            f.block("{", "}", |f| {
                f.line(format!("const {fl} inv = {} / det;", literal(1.0, prec)));
                f.line(format!("const {fl} w0 = (a3 * b0 - a1 * b1) * inv;"));
                f.line(format!("const {fl} w1 = (a0 * b1 - a2 * b0) * inv;"));
                f.block(
                    format!("if ({}) {{", any_nonfinite(id, &["w0".into(), "w1".into()], prec)),
                    "}",
                    |f| f.line(format!("return {id}_fail(u, 2);")),
                );
                f.line("u[0] = w0;");
                f.line("u[1] = w1;");
            });
            f.line("return 0;");
        },
    );
}

/// The elimination, line for line the algorithm of `crate::solve`.
fn solve(f: &mut Formatter, id: &str, prec: Precision) {
    let fl = prec.c_type();
    let fabs = match prec {
        Precision::Double => "fabs",
        Precision::Single => "fabsf",
    };
    let nu = format!("{id}_NU");
    let at = |r: &str, c: &str| format!("a[{r} * {nu} + {c}]");
    f.line("/*");
    f.line(" * Solves a w = b (a row-major) by Gaussian elimination with partial");
    f.line(" * pivoting, overwriting a and b. Returns 1 when a pivot is at most");
    f.line(format!(
        " * {id}_PIVOT_TOL times the largest |a_ij|, or the product of the pivots (det a"
    ));
    f.line(format!(
        " * up to its sign) at most {id}_DET_MIN in magnitude (A(x) singular for the controller)."
    ));
    f.line(" */");
    f.block(
        format!("static int {id}_solve({fl} *a, {fl} *b, {fl} *w)\n{{"),
        "}",
        |f| {
            f.line(format!("{fl} scale = {};", literal(0.0, prec)));
            f.line(format!("{fl} det = {};", literal(1.0, prec)));
            f.line("int i, j, k;");
            f.block(format!("for (i = 0; i < {nu} * {nu}; ++i) {{"), "}", |f| {
                f.line(format!("const {fl} e = {fabs}(a[i]);"));
                f.block("if (e > scale) {", "}", |f| f.line("scale = e;"));
            });
            f.block(format!("for (k = 0; k < {nu}; ++k) {{"), "}", |f| {
                f.line("int p = k;");
                f.line(format!("{fl} best = {fabs}({});", at("k", "k")));
                f.block(format!("for (i = k + 1; i < {nu}; ++i) {{"), "}", |f| {
                    f.line(format!("const {fl} e = {fabs}({});", at("i", "k")));
                    f.block("if (e > best) {", "}", |f| {
                        f.line("best = e;");
                        f.line("p = i;");
                    });
                });
                f.block(
                    format!("if (best <= {id}_PIVOT_TOL * scale) {{"),
                    "}",
                    |f| {
                        f.line("return 1;");
                    },
                );
                f.block("if (p != k) {", "}", |f| {
                    f.line(format!("{fl} t;"));
                    f.block(format!("for (j = 0; j < {nu}; ++j) {{"), "}", |f| {
                        f.line(format!("t = {};", at("k", "j")));
                        f.line(format!("{} = {};", at("k", "j"), at("p", "j")));
                        f.line(format!("{} = t;", at("p", "j")));
                    });
                    f.line("t = b[k];");
                    f.line("b[k] = b[p];");
                    f.line("b[p] = t;");
                });
                f.line(format!("det *= {};", at("k", "k")));
                f.block(format!("for (i = k + 1; i < {nu}; ++i) {{"), "}", |f| {
                    f.line(format!(
                        "const {fl} g = {} / {};",
                        at("i", "k"),
                        at("k", "k")
                    ));
                    f.block(format!("for (j = k + 1; j < {nu}; ++j) {{"), "}", |f| {
                        f.line(format!("{} -= g * {};", at("i", "j"), at("k", "j")));
                    });
                    f.line("b[i] -= g * b[k];");
                });
            });
            f.block(format!("if ({fabs}(det) <= {id}_DET_MIN) {{"), "}", |f| {
                f.line("return 1;");
            });
            f.block(format!("for (k = {nu} - 1; k >= 0; --k) {{"), "}", |f| {
                f.line(format!("{fl} s = b[k];"));
                f.block(format!("for (j = k + 1; j < {nu}; ++j) {{"), "}", |f| {
                    f.line(format!("s -= {} * w[j];", at("k", "j")));
                });
                f.line(format!("w[k] = s / {};", at("k", "k")));
            });
            f.line("return 0;");
        },
    );
}
