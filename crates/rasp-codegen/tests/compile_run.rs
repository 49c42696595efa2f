//! Compile-and-run: the generated C (strict gcc flags) and Rust (rustc,
//! warnings denied, and clippy) evaluated at 1,000 seeded random states per
//! example, against the interpreter (bit for bit) and against an
//! independent reference (CAS evaluator + nalgebra).

mod common;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use common::{Example, example, singular_state};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_codegen::timing::C_STRICT_FLAGS;
use rasp_codegen::{Config, Lang, LoweredLaw, Precision, Status, write_lowered};

/// Random states per example.
const SAMPLES: usize = 1000;
/// Every this many samples is moved onto the singular set of A(x).
const SINGULAR_EVERY: usize = 20;
/// Condition numbers up to this must give status 0 and match the reference.
const WELL_CONDITIONED: f64 = 1e4;
/// Condition numbers above this must give status 1 (singular).
const ILL_CONDITIONED: f64 = 1e13;

const C_DRIVER: &str = r#"#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "NAME_controller.h"

static double get(char **p)
{
    uint64_t bits = strtoull(*p, p, 16);
    double d;
    memcpy(&d, &bits, sizeof d);
    return d;
}

static void put(double d)
{
    uint64_t bits;
    memcpy(&bits, &d, sizeof bits);
    printf(" %016llx", (unsigned long long)bits);
}

int main(void)
{
    char line[4096];
    while (fgets(line, sizeof line, stdin)) {
        double x[NAME_NX], u[NAME_NU], eta[NAME_NETA];
        char *p = line;
        int i, status;
        for (i = 0; i < NAME_NX; ++i) {
            x[i] = get(&p);
        }
        status = NAME_control(x, u);
        printf("%d", status);
        for (i = 0; i < NAME_NU; ++i) {
            put(u[i]);
        }
        put(NAME_certificate(x));
        NAME_eta(x, eta);
        for (i = 0; i < NAME_NETA; ++i) {
            put(eta[i]);
        }
        printf("\n");
    }
    return 0;
}
"#;

const RUST_DRIVER: &str = r#"mod NAME_controller;

use std::io::{BufRead, Write};

use NAME_controller::{NETA, NU, NX, Status};

/// The generated code's floating-point type.
type F = f64;

fn main() {
    let stdin = std::io::stdin();
    let mut out = std::io::BufWriter::new(std::io::stdout());
    for line in stdin.lock().lines() {
        let line = line.expect("stdin");
        let v: Vec<F> = line
            .split_whitespace()
            .map(|h| f64::from_bits(u64::from_str_radix(h, 16).expect("hex")) as F)
            .collect();
        let x: [F; NX] = v.try_into().expect("NX values");
        let mut u = [0.0; NU];
        let code = match NAME_controller::control(&x, &mut u) {
            Status::Ok => 0,
            Status::Singular => 1,
            Status::NonFinite => 2,
        };
        let mut eta = [0.0; NETA];
        NAME_controller::eta(&x, &mut eta);
        let psi = NAME_controller::certificate(&x);
        write!(out, "{code}").expect("stdout");
        for v in u.iter().chain([psi].iter()).chain(eta.iter()) {
            write!(out, " {:016x}", f64::from(*v).to_bits()).expect("stdout");
        }
        writeln!(out).expect("stdout");
    }
}
"#;

/// One line of driver output.
#[derive(Clone, Debug, PartialEq)]
struct Answer {
    status: i32,
    u: Vec<f64>,
    psi: f64,
    eta: Vec<f64>,
}

fn run(cmd: &mut Command, what: &str) {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot run: {e}"));
    assert!(
        out.status.success(),
        "{what} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

fn drive(exe: &Path, input: &str, nu: usize, neta: usize) -> Vec<Answer> {
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("driver starts");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input.as_bytes())
        .expect("driver reads");
    let out = child.wait_with_output().expect("driver runs");
    assert!(out.status.success(), "driver {} failed", exe.display());
    String::from_utf8(out.stdout)
        .expect("utf-8")
        .lines()
        .map(|l| {
            let mut it = l.split_whitespace();
            let status = it.next().and_then(|s| s.parse().ok()).expect("status");
            let vals: Vec<f64> = it
                .map(|h| f64::from_bits(u64::from_str_radix(h, 16).expect("hex")))
                .collect();
            assert_eq!(vals.len(), nu + 1 + neta, "line {l}");
            Answer {
                status,
                u: vals[..nu].to_vec(),
                psi: vals[nu],
                eta: vals[nu + 1..].to_vec(),
            }
        })
        .collect()
}

/// Compiles the generated C and the C driver with `flags` into `dir/exe`.
fn build_c(ex: &Example, id: &str, dir: &Path, flags: &[&str], exe: &str) -> std::path::PathBuf {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let object = format!("{exe}.o");
    run(
        Command::new(&cc).current_dir(dir).args(flags).args([
            "-c",
            &format!("{id}_controller.c"),
            "-o",
            &object,
        ]),
        &format!("{}: cc {flags:?} of the generated C", ex.name),
    );
    let c_exe = dir.join(exe);
    run(
        Command::new(&cc)
            .current_dir(dir)
            .args(flags)
            .args(["main.c", &object, "-lm", "-o"])
            .arg(&c_exe),
        &format!("{}: cc {flags:?} of the C driver", ex.name),
    );
    c_exe
}

/// Writes the sources and the drivers of `law` into `dir`.
fn write_all(law: &LoweredLaw, dir: &Path) {
    let id = &law.info().ident;
    write_lowered(law, Lang::C, dir).expect("C written");
    write_lowered(law, Lang::Rust, dir).expect("Rust written");
    let mut c_driver = C_DRIVER.replace("NAME", id);
    let mut rust_driver = RUST_DRIVER.replace("NAME", id);
    if law.config().precision == Precision::Single {
        // The states are read as doubles and converted, as a caller would.
        c_driver = c_driver.replace(
            &format!("double x[{id}_NX], u[{id}_NU], eta[{id}_NETA];"),
            &format!("float x[{id}_NX], u[{id}_NU], eta[{id}_NETA];"),
        );
        c_driver = c_driver.replace("x[i] = get(&p);", "x[i] = (float)get(&p);");
        rust_driver = rust_driver.replace("type F = f64;", "type F = f32;");
    }
    std::fs::write(dir.join("main.c"), c_driver).expect("driver");
    if law.info().deployment.is_some() {
        // The generated Status has the extra variant only with a deployment.
        rust_driver = rust_driver.replace(
            "Status::NonFinite => 2,",
            "Status::NonFinite => 2,\n            Status::Outside => 3,",
        );
    }
    std::fs::write(dir.join("main.rs"), rust_driver).expect("driver");
}

/// Builds both drivers for `ex` in `dir`; returns (C, Rust) executables.
fn build(ex: &Example, law: &LoweredLaw, dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let id = &law.info().ident;
    write_all(law, dir);
    let c_exe = build_c(ex, id, dir, &C_STRICT_FLAGS, "c_driver");
    let rs_exe = dir.join("rust_driver");
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    run(
        Command::new(&rustc)
            .current_dir(dir)
            .args(["--edition", "2021", "-O", "-D", "warnings", "main.rs", "-o"])
            .arg(&rs_exe),
        &format!("{}: rustc of the generated Rust", ex.name),
    );
    // Clippy on the module alone, as a library: every default lint denied.
    run(
        Command::new("clippy-driver")
            .current_dir(dir)
            .args(["--edition", "2021", "--crate-type", "lib", "-D", "warnings"])
            .args(["--emit", "metadata", "-o"])
            .arg(dir.join("controller.rmeta"))
            .arg(format!("{id}_controller.rs")),
        &format!("{}: clippy on the generated Rust", ex.name),
    );
    (c_exe, rs_exe)
}

/// The states to evaluate: random in the model's box, some moved onto the
/// singular set, and a few non-finite ones at the end.
fn states(ex: &Example) -> Vec<Vec<f64>> {
    let bx = ex.state_box();
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed ^ ex.name.len() as u64);
    let mut xs: Vec<Vec<f64>> = (0..SAMPLES)
        .map(|k| {
            let x: Vec<f64> = bx.iter().map(|&(lo, hi)| rng.gen_range(lo..=hi)).collect();
            if k % SINGULAR_EVERY == 0 {
                singular_state(&ex.name, x)
            } else {
                x
            }
        })
        .collect();
    let n = bx.len();
    for (k, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
        .into_iter()
        .enumerate()
    {
        for i in [k % n, n - 1] {
            let mut x = xs[k].clone();
            x[i] = bad;
            xs.push(x);
        }
    }
    xs
}

/// The drivers' input: one line of hexadecimal bit patterns per state.
fn hex_lines(xs: &[Vec<f64>]) -> String {
    xs.iter()
        .map(|x| {
            let hex: Vec<String> = x.iter().map(|v| format!("{:016x}", v.to_bits())).collect();
            hex.join(" ") + "\n"
        })
        .collect()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// The interpreter's answer at `x`.
fn interpret(law: &LoweredLaw, x: &[f64]) -> Answer {
    let mut u = vec![0.0; law.nu()];
    let status = law.control(x, &mut u).code();
    let mut eta = vec![0.0; law.neta()];
    law.eta(x, &mut eta);
    Answer {
        status,
        u,
        psi: law.certificate(x),
        eta,
    }
}

fn agree(got: &Answer, want: &Answer) -> bool {
    got.status == want.status
        && got.u.iter().zip(&want.u).all(|(a, b)| close(*a, *b, 1e-15))
        && close(got.psi, want.psi, 1e-15)
        && got
            .eta
            .iter()
            .zip(&want.eta)
            .all(|(a, b)| close(*a, *b, 1e-15))
}

/// Bit-for-bit equality (any NaN equals any NaN).
fn identical(a: &Answer, b: &Answer) -> bool {
    let same = |x: &f64, y: &f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
    a.status == b.status
        && a.u.iter().zip(&b.u).all(|(x, y)| same(x, y))
        && same(&a.psi, &b.psi)
        && a.eta.iter().zip(&b.eta).all(|(x, y)| same(x, y))
}

/// Counts of how the states were judged.
#[derive(Debug, Default)]
struct Tally {
    well: usize,
    singular: usize,
    gray: usize,
    non_finite: usize,
    bitwise: usize,
}

fn check(name: &str) {
    let ex = example(name);
    let law = LoweredLaw::new(&ex.law()).expect("lowers");
    let dir = tempfile::tempdir().expect("temp dir");
    let (c_exe, rs_exe) = build(&ex, &law, dir.path());
    let xs = states(&ex);
    let input = hex_lines(&xs);
    let (nu, neta) = (law.nu(), law.neta());
    let c_out = drive(&c_exe, &input, nu, neta);
    let rs_out = drive(&rs_exe, &input, nu, neta);
    assert_eq!(c_out.len(), xs.len());
    assert_eq!(rs_out.len(), xs.len());
    let mut tally = Tally::default();
    for (k, x) in xs.iter().enumerate() {
        let mine = interpret(&law, x);
        for (lang, got) in [("C", &c_out[k]), ("Rust", &rs_out[k])] {
            assert!(
                agree(got, &mine),
                "{name} {lang} at {x:?}: {got:?} vs interpreter {mine:?}"
            );
        }
        if identical(&c_out[k], &mine) && identical(&rs_out[k], &mine) {
            tally.bitwise += 1;
        }
        let got = &c_out[k];
        if x.iter().any(|v| !v.is_finite()) {
            tally.non_finite += 1;
            assert_eq!(got.status, Status::NonFinite.code(), "{name} at {x:?}");
            assert!(got.u.iter().all(|&v| v == 0.0), "{name}: u is zeroed");
            assert!(
                got.psi.is_nan() && got.eta.iter().all(|v| v.is_nan()),
                "{name} at {x:?}"
            );
            continue;
        }
        let r = ex.reference(x);
        for (g, w) in got.eta.iter().zip(&r.eta) {
            assert!(
                (g - w).abs() <= 1e-12 * w.abs().max(1.0),
                "{name} eta at {x:?}: {g} vs {w}"
            );
        }
        assert!(
            (got.psi - r.psi).abs() <= 1e-9 * r.psi_scale.max(f64::MIN_POSITIVE),
            "{name} Psi at {x:?}: {} vs {} (scale {})",
            got.psi,
            r.psi,
            r.psi_scale
        );
        match (&r.u, r.cond) {
            (Some(u_ref), cond) if cond <= WELL_CONDITIONED => {
                tally.well += 1;
                assert_eq!(got.status, 0, "{name} at {x:?}: cond {cond:e}");
                let norm = u_ref.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let err = got
                    .u
                    .iter()
                    .zip(u_ref)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(
                    err <= 1e-9 * norm,
                    "{name} u at {x:?}: {:?} vs {u_ref:?} (relative error {:e})",
                    got.u,
                    err / norm
                );
            }
            (_, cond) if cond > ILL_CONDITIONED => {
                tally.singular += 1;
                assert_eq!(
                    got.status,
                    Status::Singular.code(),
                    "{name} at {x:?}: cond {cond:e}"
                );
                assert!(got.u.iter().all(|&v| v == 0.0), "{name}: u is zeroed");
            }
            _ => {
                tally.gray += 1;
                assert!(got.status <= 1, "{name} at {x:?}");
            }
        }
    }
    eprintln!("{name}: {tally:?}");
    let expected_singular = SAMPLES / SINGULAR_EVERY;
    assert!(tally.singular >= expected_singular, "{name}: {tally:?}");
    assert!(
        tally.well >= SAMPLES * 8 / 10,
        "{name}: too few well-conditioned states: {tally:?}"
    );
    assert_eq!(
        tally.bitwise,
        xs.len(),
        "{name}: interpreter and compiled code differ in some bits"
    );
}

/// Under `-O3 -ffast-math` a compiler may assume no NaN or infinity exists;
/// the generated C must still return the non-finite status (2) for them.
fn fast_math_check(name: &str, precision: Precision) {
    let ex = example(name);
    let config = Config {
        precision,
        ..Config::default()
    };
    let law = LoweredLaw::with_config(&ex.law(), config).expect("lowers");
    let dir = tempfile::tempdir().expect("temp dir");
    write_all(&law, dir.path());
    let flags = [
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Wpedantic",
        "-Werror",
        "-O3",
        "-ffast-math",
    ];
    let exe = build_c(
        &ex,
        &law.info().ident,
        dir.path(),
        &flags,
        "fast_math_driver",
    );
    let xs = states(&ex);
    let input = hex_lines(&xs);
    let out = drive(&exe, &input, law.nu(), law.neta());
    let mut non_finite = 0;
    for (x, got) in xs.iter().zip(&out) {
        if x.iter().any(|v| !v.is_finite()) {
            non_finite += 1;
            assert_eq!(got.status, Status::NonFinite.code(), "{name} at {x:?}");
            assert!(got.u.iter().all(|&v| v == 0.0), "{name}: u is zeroed");
        } else if got.status == 0 {
            assert!(got.u.iter().all(|v| v.is_finite()), "{name} at {x:?}");
            let mine = interpret(&law, x);
            if mine.status == 0 {
                let tol = match precision {
                    Precision::Double => 1e-6,
                    Precision::Single => 1e-2,
                };
                for (a, b) in got.u.iter().zip(&mine.u) {
                    assert!(close(*a, *b, tol), "{name} at {x:?}: {a} vs {b}");
                }
            }
        }
    }
    assert_eq!(non_finite, 6, "{name}: the non-finite states were driven");
}

#[test]
fn fast_math_keeps_the_non_finite_status() {
    for name in ["poly4", "dubins", "coupled3"] {
        for precision in [Precision::Double, Precision::Single] {
            fast_math_check(name, precision);
        }
    }
}

#[test]
fn poly4_compiles_and_matches() {
    check("poly4");
}

#[test]
fn dubins_compiles_and_matches() {
    check("dubins");
}

#[test]
fn arm2_compiles_and_matches() {
    check("arm2");
}

/// Three inputs take the general elimination solve instead of the 2x2
/// Cramer path, with a singular set `p1 p2 p3 = -1` that depends on the state.
#[test]
fn three_inputs_compile_and_match() {
    let ex = example("coupled3");
    let law = ex.law();
    let (_, c) = rasp_codegen::emit_c(&law).expect("emits C");
    let rs = rasp_codegen::emit_rust(&law).expect("emits Rust");
    // Otherwise the test would pass on the Cramer path and prove nothing.
    assert!(
        c.contains("static int coupled3_solve(double *a, double *b, double *w)"),
        "coupled3: the C takes the general solve"
    );
    assert!(
        rs.contains(
            "fn solve(a: &mut [[f64; NU]; NU], b: &mut [f64; NU], w: &mut [f64; NU]) -> bool"
        ),
        "coupled3: the Rust takes the general solve"
    );
    check("coupled3");
}

/// A deployment at a level between the sampled values of `Psi`: the
/// generated C and Rust return status 3 below it, with `u` computed and
/// equal to the interpreter's (bit for bit) and to the law without a
/// deployment; non-finite and singular states keep status 2 and 1.
fn deployment_check(name: &str) {
    use rasp_codegen::{Deployment, InputBound, f64_to_q};
    let ex = example(name);
    let plain = LoweredLaw::new(&ex.law()).expect("lowers");
    let xs = states(&ex);
    // The level: the median of Psi over the finite sampled states.
    let mut psis: Vec<f64> = xs
        .iter()
        .map(|x| plain.certificate(x))
        .filter(|p| p.is_finite())
        .collect();
    psis.sort_by(f64::total_cmp);
    let median = psis[psis.len() / 2];
    // A level that is not a double, so the rounding down matters.
    let level = f64_to_q(median).expect("finite") + rasp_poly::Q::new(1.into(), 3.into());
    let level_f64 = rasp_codegen::q_to_f64_down(&level);
    assert!(f64_to_q(level_f64).expect("finite") <= level);
    let mut law = plain.clone();
    law.set_deployment(Some(Deployment {
        level,
        reach_time_bound: 12.5,
        input_bounds: law
            .info()
            .inputs
            .iter()
            .map(|i| InputBound {
                input: i.clone(),
                limit: Some((-4.0, 4.0)),
                bound: 3.5,
            })
            .collect(),
        clearance: Some("|det A(x)| >= 0.031".into()),
        det_lower: Some(0.031),
        notes: Vec::new(),
    }));
    let dir = tempfile::tempdir().expect("temp dir");
    let (c_exe, rs_exe) = build(&ex, &law, dir.path());
    let input = hex_lines(&xs);
    let (nu, neta) = (law.nu(), law.neta());
    let c_out = drive(&c_exe, &input, nu, neta);
    let rs_out = drive(&rs_exe, &input, nu, neta);
    let mut counts = [0usize; 4];
    for (k, x) in xs.iter().enumerate() {
        let mine = interpret(&law, x);
        let without = interpret(&plain, x);
        for (lang, got) in [("C", &c_out[k]), ("Rust", &rs_out[k])] {
            assert!(
                identical(got, &mine),
                "{name} {lang} at {x:?}: {got:?} vs interpreter {mine:?}"
            );
        }
        counts[mine.status as usize] += 1;
        match mine.status {
            3 => {
                assert!(mine.psi < level_f64, "{name} at {x:?}");
                assert_eq!(without.status, 0, "{name} at {x:?}");
                assert_eq!(mine.u, without.u, "{name}: u is still computed");
                assert!(mine.u.iter().any(|&v| v != 0.0), "{name} at {x:?}");
            }
            0 => {
                assert!(mine.psi >= level_f64, "{name} at {x:?}");
                assert_eq!(mine.u, without.u, "{name} at {x:?}");
            }
            // The deployment's clearance also raises the determinant
            // threshold to half of it, which can make a state singular
            // that the law without a deployment answers.
            s => assert!(
                s == without.status || (s == 1 && without.status == 0),
                "{name}: 1 and 2 take precedence ({s} vs {})",
                without.status
            ),
        }
    }
    eprintln!("{name} with a deployment: statuses 0..3 {counts:?}");
    assert!(counts[0] > 100 && counts[3] > 100, "{name}: {counts:?}");
    assert!(counts[1] > 0 && counts[2] == 6, "{name}: {counts:?}");
}

#[test]
fn outside_the_certified_set_is_status_3() {
    for name in ["poly4", "dubins"] {
        deployment_check(name);
    }
}

/// Largest relative error of single- against double-precision `u` allowed
/// at the sampled states of `{Psi > 0}` where `A(x)` has a condition number
/// of at most `WELL_CONDITIONED`.
const SINGLE_REL_ERROR_BOUND: f64 = 1e-4;

/// Single precision: the generated `float` C and `f32` Rust compile under
/// the strict flags, match the single-precision interpreter bit for bit at
/// every state (statuses included), and stay within
/// `SINGLE_REL_ERROR_BOUND` of the double-precision law on the candidate
/// certified set.
fn single_check(name: &str) {
    let ex = example(name);
    let double = LoweredLaw::new(&ex.law()).expect("lowers");
    let config = Config {
        precision: Precision::Single,
        ..Config::default()
    };
    let single = LoweredLaw::with_config(&ex.law(), config).expect("lowers in single");
    let dir = tempfile::tempdir().expect("temp dir");
    let (c_exe, rs_exe) = build(&ex, &single, dir.path());
    let source =
        std::fs::read_to_string(dir.path().join(format!("{name}_controller.c"))).expect("readable");
    assert!(
        !source.contains("double"),
        "{name}: no double in single-precision C"
    );
    let xs = states(&ex);
    let input = hex_lines(&xs);
    let (nu, neta) = (single.nu(), single.neta());
    let c_out = drive(&c_exe, &input, nu, neta);
    let rs_out = drive(&rs_exe, &input, nu, neta);
    let (mut compared, mut worst_u, mut worst_psi) = (0usize, 0.0f64, 0.0f64);
    for (k, x) in xs.iter().enumerate() {
        let mine = interpret(&single, x);
        for (lang, got) in [("C", &c_out[k]), ("Rust", &rs_out[k])] {
            assert!(
                identical(got, &mine),
                "{name} single {lang} at {x:?}: {got:?} vs interpreter {mine:?}"
            );
            for v in got.u.iter().chain([got.psi].iter()).chain(got.eta.iter()) {
                assert_eq!(
                    f64::from(*v as f32).to_bits(),
                    v.to_bits(),
                    "{name}: a float"
                );
            }
        }
        if x.iter().any(|v| !v.is_finite()) {
            assert_eq!(mine.status, Status::NonFinite.code(), "{name} at {x:?}");
            continue;
        }
        let want = interpret(&double, x);
        let r = ex.reference(x);
        // Psi against the size of its terms (it crosses zero).
        let psi_err = (mine.psi - want.psi).abs() / r.psi_scale.max(f64::MIN_POSITIVE);
        assert!(
            psi_err <= SINGLE_REL_ERROR_BOUND,
            "{name} Psi at {x:?}: {psi_err:e}"
        );
        worst_psi = worst_psi.max(psi_err);
        if want.psi > 0.0 && want.status == 0 && r.cond <= WELL_CONDITIONED {
            assert_eq!(mine.status, 0, "{name} at {x:?}: cond {:e}", r.cond);
            let norm = want.u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let err = mine
                .u
                .iter()
                .zip(&want.u)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
            let rel = err / norm;
            assert!(
                rel <= SINGLE_REL_ERROR_BOUND,
                "{name} u at {x:?}: single {:?} vs double {:?} (relative error {rel:e}, cond {:e})",
                mine.u,
                want.u,
                r.cond
            );
            compared += 1;
            worst_u = worst_u.max(rel);
        }
    }
    eprintln!(
        "{name} single vs double: {compared} states of Psi > 0 compared, largest relative error of u {worst_u:.3e}, of Psi (to its terms) {worst_psi:.3e}"
    );
    assert!(compared >= 50, "{name}: only {compared} states compared");
}

#[test]
fn single_precision_compiles_and_stays_close_to_double() {
    for name in ["poly4", "dubins", "arm2"] {
        single_check(name);
    }
}

/// Largest `|u|` accepted with status 0 on the ray below: the default
/// threshold `|det A| > 1e-12` keeps `|u|` to about `|b| / 1e-12`.
const RAY_U_BOUND: f64 = 1e15;

/// States `r d` on a ray into poly4's singular origin (on the plane
/// `x2 = x4 = 0` where `A(x)` is singular), `r = 10^-k` for `k = 0..300`.
fn ray() -> Vec<Vec<f64>> {
    let d = [0.3, -0.7, 0.5, 0.2];
    (0..=300)
        .map(|k| d.iter().map(|v| v * 10f64.powi(-k)).collect())
        .collect()
}

/// Along a ray into poly4's singular origin `A(x) -> 0` entry by entry, so
/// the relative test alone never fires and `|u|` grows without bound (to
/// 7.6e152 on this test law, 1e296 on the shipped one); with the absolute threshold on `|det A(x)|` the generated
/// C and Rust return status 1 there instead, agreeing with the interpreter
/// bit for bit, and no state of the ray gets status 0 with an enormous `u`.
#[test]
fn a_ray_into_the_singular_set_is_singular_not_enormous() {
    let ex = example("poly4");
    let xs = ray();
    let relative_only = LoweredLaw::with_config(
        &ex.law(),
        Config {
            det_tolerance: 0.0,
            ..Config::default()
        },
    )
    .expect("lowers");
    let worst = xs
        .iter()
        .map(|x| interpret(&relative_only, x))
        .filter(|a| a.status == 0)
        .flat_map(|a| a.u)
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        worst > 1e100,
        "the relative test alone gave |u| <= {worst:e}"
    );

    let law = LoweredLaw::new(&ex.law()).expect("lowers");
    assert_eq!(law.det_min(), rasp_codegen::DET_TOLERANCE);
    let dir = tempfile::tempdir().expect("temp dir");
    let (c_exe, rs_exe) = build(&ex, &law, dir.path());
    let input = hex_lines(&xs);
    let c = drive(&c_exe, &input, law.nu(), law.neta());
    let rs = drive(&rs_exe, &input, law.nu(), law.neta());
    for ((x, c), rs) in xs.iter().zip(&c).zip(&rs) {
        let mine = interpret(&law, x);
        assert!(identical(c, &mine), "C at {x:?}: {c:?} vs {mine:?}");
        assert!(identical(rs, &mine), "Rust at {x:?}: {rs:?} vs {mine:?}");
        if c.status == 0 {
            assert!(
                c.u.iter().all(|v| v.abs() <= RAY_U_BOUND),
                "status 0 with u = {:?} at {x:?}",
                c.u
            );
        }
    }
    assert_eq!(c[300].status, Status::Singular.code(), "at r = 1e-300");
    let singular = c.iter().filter(|a| a.status == 1).count();
    assert!(singular > 250, "only {singular} of 301 states are singular");
}
