//! The Rust printer: `NAME_controller.rs`, one module, `std` only.

use crate::formatter::Formatter;
use crate::header::{FnNames, header_lines};
use crate::lowered::LoweredLaw;
use crate::precision::Precision;
use crate::program::{Func, Inst, Program};
use crate::render::{Expr, Plan, Prec, Syntax, at_least, plan, shortest_in, text};

struct Rust(Precision);

impl Syntax for Rust {
    fn literal(&self, c: f64) -> (String, Prec) {
        let ty = self.0.rust_type();
        if c.is_nan() {
            return (format!("{ty}::NAN"), Prec::Postfix);
        }
        if c.is_infinite() {
            return if c > 0.0 {
                (format!("{ty}::INFINITY"), Prec::Postfix)
            } else {
                (format!("{ty}::NEG_INFINITY"), Prec::Postfix)
            };
        }
        let p = if c.is_sign_negative() {
            Prec::Unary
        } else {
            Prec::Postfix
        };
        (shortest_in(c, self.0), p)
    }

    fn call(&self, f: Func, arg: (String, Prec), literal: bool) -> String {
        let name = match f {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Exp => "exp",
            Func::Log => "ln",
            Func::Sqrt => "sqrt",
        };
        // A method on an unsuffixed literal does not type-check.
        let arg = if literal {
            (format!("{}_{}", arg.0, self.0.rust_type()), arg.1)
        } else {
            arg
        };
        format!("{}.{name}()", at_least(arg, Prec::Postfix))
    }
}

fn expr(e: &Expr, p: Precision) -> String {
    text(e, &Rust(p)).0
}

fn temps(f: &mut Formatter, plan: &Plan, p: Precision) {
    for (k, e) in plan.temps.iter().enumerate() {
        f.line(format!("let t{k} = {};", expr(e, p)));
    }
}

/// Whether the program reads the state at all (else `x` is unused).
fn reads_state(p: &Program) -> bool {
    p.insts().iter().any(|i| matches!(i, Inst::Input(_)))
}

/// The module source.
pub(crate) fn emit(law: &LoweredLaw) -> String {
    let info = law.info();
    let id = &info.ident;
    let m = law.nu();
    let deployed = info.deployment.is_some();
    let prec = law.config().precision;
    let ty = prec.rust_type();
    let mut f = Formatter::new();
    let names = FnNames {
        control: "control",
        certificate: "certificate",
        eta: "eta",
    };
    for l in header_lines(law, &format!("{id}_controller.rs"), &names) {
        f.line(if l.is_empty() {
            "//!".to_string()
        } else {
            format!("//! {l}")
        });
    }
    f.blank();
    f.line(format!(
        "// Coefficients are exact rationals rounded to the nearest {ty}; one that"
    ));
    f.line("// happens to lie near a named constant such as PI is not that constant.");
    f.line("#![allow(clippy::approx_constant)]");
    f.blank();
    f.line("/// Number of states.");
    f.line(format!("pub const NX: usize = {};", law.nx()));
    f.line("/// Number of inputs.");
    f.line(format!("pub const NU: usize = {};", law.nu()));
    f.line("/// Number of chain coordinates.");
    f.line(format!("pub const NETA: usize = {};", law.neta()));
    f.blank();
    f.line("/// Relative pivot threshold of the solve.");
    f.line(format!(
        "const PIVOT_TOL: {ty} = {};",
        shortest_in(prec.round(law.config().pivot_tolerance), prec)
    ));
    f.line(
        crate::c::det_min_comment(law)
            .replace("/* ", "/// ")
            .replace(" */", ""),
    );
    f.line(format!(
        "const DET_MIN: {ty} = {};",
        shortest_in(law.det_min(), prec)
    ));
    f.blank();
    if let Some(d) = &info.deployment {
        f.line("/// The certified set is `Psi(x) >= LEVEL` (the exact level rounded down).");
        f.line(format!(
            "pub const LEVEL: {ty} = {};",
            shortest_in(d.level_in(prec), prec)
        ));
        f.blank();
    }
    f.line("/// Outcome of [`control`].");
    f.line("#[derive(Clone, Copy, Debug, PartialEq, Eq)]");
    f.block("pub enum Status {", "}", |f| {
        f.line("/// `u` holds the control input.");
        f.line("Ok,");
        f.line("/// The decoupling matrix A(x) is singular within the pivot threshold.");
        f.line("Singular,");
        f.line("/// A state, an intermediate value or the input is NaN or infinite.");
        f.line("NonFinite,");
        if deployed {
            f.line("/// `u` holds the control input, but Psi(x) is below `LEVEL`: the state");
            f.line("/// is outside the certified set.");
            f.line("Outside,");
        }
    });
    f.blank();

    let p = law.control_program();
    let pl = plan(p);
    if deployed {
        f.line(
            "/// `u = A(x)^-1 (v(eta(x)) - alpha(x))`; `u` is zeroed unless the status is `Ok` or `Outside`.",
        );
    } else {
        f.line(
            "/// `u = A(x)^-1 (v(eta(x)) - alpha(x))`; `u` is zeroed unless the status is `Ok`.",
        );
    }
    let xname = if reads_state(p) || deployed {
        "x"
    } else {
        "_x"
    };
    f.block(
        format!("pub fn control({xname}: &[{ty}; NX], u: &mut [{ty}; NU]) -> Status {{"),
        "}",
        |f| {
            f.block(
                format!("if !{xname}.iter().all(|v| v.is_finite()) {{"),
                "}",
                |f| {
                    f.line("*u = [0.0; NU];");
                    f.line("return Status::NonFinite;");
                },
            );
            temps(f, &pl, prec);
            f.line("// decoupling matrix A(x)");
            f.line("let mut a = [[0.0; NU]; NU];");
            for (k, e) in pl.outputs[..m * m].iter().enumerate() {
                f.line(format!("a[{}][{}] = {};", k / m, k % m, expr(e, prec)));
            }
            f.line("// v(eta(x)) - alpha(x)");
            f.line("let mut b = [0.0; NU];");
            for (k, e) in pl.outputs[m * m..].iter().enumerate() {
                f.line(format!("b[{k}] = {};", expr(e, prec)));
            }
            f.line("let status = finish(&mut a, &mut b, u);");
            if deployed {
                f.block("if status != Status::Ok {", "}", |f| {
                    f.line("*u = [0.0; NU];");
                    f.line("return status;");
                });
                f.line("let psi = certificate(x);");
                f.block("if !psi.is_finite() {", "}", |f| {
                    f.line("*u = [0.0; NU];");
                    f.line("return Status::NonFinite;");
                });
                f.block("if psi < LEVEL {", "}", |f| {
                    f.line("return Status::Outside;");
                });
                f.line("Status::Ok");
            } else {
                f.block("if status != Status::Ok {", "}", |f| {
                    f.line("*u = [0.0; NU];");
                });
                f.line("status");
            }
        },
    );
    f.blank();
    f.line("/// Checks, solves `a u = b` and checks again.");
    f.block(
        format!(
            "fn finish(a: &mut [[{ty}; NU]; NU], b: &mut [{ty}; NU], u: &mut [{ty}; NU]) -> Status {{"
        ),
        "}",
        |f| {
            f.block(
                "if !a.iter().flatten().chain(b.iter()).all(|v| v.is_finite()) {",
                "}",
                |f| f.line("return Status::NonFinite;"),
            );
            f.line("let mut w = [0.0; NU];");
            if m == 2 {
                f.line("let solved = solve(a, b, &mut w);");
                f.block("if solved != Status::Ok {", "}", |f| {
                    f.line("return solved;");
                });
            } else {
                f.block("if !solve(a, b, &mut w) {", "}", |f| {
                    f.line("return Status::Singular;");
                });
            }
            f.block("if !w.iter().all(|v| v.is_finite()) {", "}", |f| {
                f.line("return Status::NonFinite;");
            });
            f.line("*u = w;");
            f.line("Status::Ok");
        },
    );
    f.blank();
    if m == 2 {
        solve2(&mut f, ty);
    } else {
        solve(&mut f, ty);
    }
    f.blank();

    let p = law.certificate_program();
    let pl = plan(p);
    let xname = if reads_state(p) { "x" } else { "_x" };
    f.line("/// The certificate `Psi(x)`; NaN for a non-finite state.");
    f.block(
        format!("pub fn certificate({xname}: &[{ty}; NX]) -> {ty} {{"),
        "}",
        |f| {
            f.block(
                format!("if !{xname}.iter().all(|v| v.is_finite()) {{"),
                "}",
                |f| {
                    f.line(format!("return {ty}::NAN;"));
                },
            );
            temps(f, &pl, prec);
            f.line(expr(&pl.outputs[0], prec));
        },
    );
    f.blank();

    let p = law.eta_program();
    let pl = plan(p);
    let xname = if reads_state(p) { "x" } else { "_x" };
    f.line("/// The chain coordinates `eta(x)`; NaN for a non-finite state.");
    f.block(
        format!("pub fn eta({xname}: &[{ty}; NX], eta: &mut [{ty}; NETA]) {{"),
        "}",
        |f| {
            f.block(
                format!("if !{xname}.iter().all(|v| v.is_finite()) {{"),
                "}",
                |f| {
                    f.line(format!("*eta = [{ty}::NAN; NETA];"));
                    f.line("return;");
                },
            );
            temps(f, &pl, prec);
            for (k, (e, name)) in pl.outputs.iter().zip(&info.eta_names).enumerate() {
                f.line(format!("eta[{k}] = {}; // {name}", expr(e, prec)));
            }
        },
    );
    f.finish()
}

/// Cramer's rule for a 2x2 matrix, line for line `crate::solve::solve2`.
fn solve2(f: &mut Formatter, ty: &str) {
    f.line("/// Solves `a w = b` for a 2x2 matrix by Cramer's rule, with no");
    f.line("/// data-dependent branch on the way: `Singular` when `|det a|` is at most");
    f.line("/// `PIVOT_TOL` times the square of the largest `|a_ij|` or at most `DET_MIN`,");
    f.line("/// `NonFinite` when `det a` overflows.");
    f.block(
        format!("fn solve(a: &[[{ty}; NU]; NU], b: &[{ty}; NU], w: &mut [{ty}; NU]) -> Status {{"),
        "}",
        |f| {
            f.line("let mut scale = a[0][0].abs();");
            f.line("let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];");
            f.block(
                "for e in [a[0][1].abs(), a[1][0].abs(), a[1][1].abs()] {",
                "}",
                |f| {
                    f.block("if e > scale {", "}", |f| f.line("scale = e;"));
                },
            );
            f.block("if !det.is_finite() {", "}", |f| {
                f.line("return Status::NonFinite;");
            });
            f.block(
                "if det.abs() <= PIVOT_TOL * scale * scale || det.abs() <= DET_MIN {",
                "}",
                |f| {
                    f.line("return Status::Singular;");
                },
            );
            f.line("// One division, which can start before b is known.");
            f.line("let inv = 1.0 / det;");
            f.line("w[0] = (a[1][1] * b[0] - a[0][1] * b[1]) * inv;");
            f.line("w[1] = (a[0][0] * b[1] - a[1][0] * b[0]) * inv;");
            f.line("Status::Ok");
        },
    );
}

/// The elimination, line for line the algorithm of `crate::solve`.
fn solve(f: &mut Formatter, ty: &str) {
    f.line("/// Solves `a w = b` by Gaussian elimination with partial pivoting,");
    f.line("/// overwriting `a` and `b`; `false` when a pivot is at most `PIVOT_TOL`");
    f.line("/// times the largest `|a_ij|`, or the product of the pivots (`det a` up to");
    f.line("/// its sign) at most `DET_MIN` in magnitude (A(x) singular for the controller).");
    f.line("// The same row and column numbers index `a`, `b` and `w`, which reads");
    f.line("// more plainly than zipped iterators and matches the C version.");
    f.line("#[allow(clippy::needless_range_loop)]");
    f.block(
        format!(
            "fn solve(a: &mut [[{ty}; NU]; NU], b: &mut [{ty}; NU], w: &mut [{ty}; NU]) -> bool {{"
        ),
        "}",
        |f| {
            f.line(format!("let mut scale = 0.0_{ty};"));
            f.line(format!("let mut det = 1.0_{ty};"));
            f.block("for row in a.iter() {", "}", |f| {
                f.block("for e in row {", "}", |f| {
                    f.line("let e = e.abs();");
                    f.block("if e > scale {", "}", |f| f.line("scale = e;"));
                });
            });
            f.block("for k in 0..NU {", "}", |f| {
                f.line("let mut p = k;");
                f.line("let mut best = a[k][k].abs();");
                f.block("for i in k + 1..NU {", "}", |f| {
                    f.line("let e = a[i][k].abs();");
                    f.block("if e > best {", "}", |f| {
                        f.line("best = e;");
                        f.line("p = i;");
                    });
                });
                f.block("if best <= PIVOT_TOL * scale {", "}", |f| {
                    f.line("return false;");
                });
                f.block("if p != k {", "}", |f| {
                    f.line("a.swap(k, p);");
                    f.line("b.swap(k, p);");
                });
                f.line("det *= a[k][k];");
                f.block("for i in k + 1..NU {", "}", |f| {
                    f.line("let g = a[i][k] / a[k][k];");
                    f.block("for j in k + 1..NU {", "}", |f| {
                        f.line("a[i][j] -= g * a[k][j];");
                    });
                    f.line("b[i] -= g * b[k];");
                });
            });
            f.block("if det.abs() <= DET_MIN {", "}", |f| {
                f.line("return false;")
            });
            f.block("for k in (0..NU).rev() {", "}", |f| {
                f.line("let mut s = b[k];");
                f.block("for j in k + 1..NU {", "}", |f| {
                    f.line("s -= a[k][j] * w[j];");
                });
                f.line("w[k] = s / a[k][k];");
            });
            f.line("true");
        },
    );
}
