//! Benchmark of the generated controllers, printed as a markdown table:
//! nanoseconds per control-law evaluation of the generated C (gcc -O2, the
//! strict flags) and Rust (rustc -O), of the interpreter, and of the CAS's
//! own f64 evaluator on the same law, with the SSA instruction counts, for
//! each example and each polynomial strategy.
//!
//! `cargo run --release -p rasp-codegen --example law_table`
//! (needs `cc` and `rustc` on the PATH).

#[path = "../tests/common/mod.rs"]
mod common;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use common::{EXAMPLES, Example, K1, example_with};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_cas::{Cas, Id};
use rasp_codegen::{Config, Lang, LoweredLaw, PolyStrategy, Scratch, write_lowered};

/// States per timing loop (cycled, so branch predictors see varied data).
const STATES: usize = 512;

const C_TIMER: &str = r#"#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "NAME_controller.h"

#define N STATES

static double xs[N * NAME_NX];

int main(int argc, char **argv)
{
    long reps = argc > 1 ? atol(argv[1]) : 1000;
    double best = 1e300, sink = 0.0;
    int i, trial;
    for (i = 0; i < N * NAME_NX; ++i) {
        unsigned long long bits;
        double d;
        if (scanf("%llx", &bits) != 1) {
            return 1;
        }
        memcpy(&d, &bits, sizeof d);
        xs[i] = d;
    }
    for (trial = 0; trial < 7; ++trial) {
        struct timespec t0, t1;
        long r;
        double ns;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (r = 0; r < reps; ++r) {
            for (i = 0; i < N; ++i) {
                double u[NAME_NU];
                int status = NAME_control(xs + i * NAME_NX, u);
                sink += u[0] + status;
            }
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        ns = ((t1.tv_sec - t0.tv_sec) * 1e9 + (t1.tv_nsec - t0.tv_nsec)) / ((double)reps * N);
        if (ns < best) {
            best = ns;
        }
    }
    printf("%.2f %g\n", best, sink);
    return 0;
}
"#;

const RUST_TIMER: &str = r#"mod NAME_controller;

use std::hint::black_box;
use std::io::Read;
use std::time::Instant;

use NAME_controller::{NU, NX};

fn main() {
    let reps: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let mut text = String::new();
    std::io::stdin().read_to_string(&mut text).expect("stdin");
    let flat: Vec<f64> = text
        .split_whitespace()
        .map(|h| f64::from_bits(u64::from_str_radix(h, 16).expect("hex")))
        .collect();
    let xs: Vec<[f64; NX]> = flat.chunks(NX).map(|c| c.try_into().expect("NX")).collect();
    let mut best = f64::INFINITY;
    let mut sink = 0.0;
    for _ in 0..7 {
        let t = Instant::now();
        for _ in 0..reps {
            for x in &xs {
                let mut u = [0.0; NU];
                let s = NAME_controller::control(black_box(x), &mut u);
                sink += u[0] + s as i32 as f64;
            }
        }
        let ns = t.elapsed().as_nanos() as f64 / (reps * xs.len()) as f64;
        best = best.min(ns);
    }
    println!("{best:.2} {}", black_box(sink));
}
"#;

fn run(cmd: &mut Command, what: &str) -> Result<(), String> {
    let out = cmd.output().map_err(|e| format!("{what}: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "{what} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

fn time_exe(exe: &Path, input: &str, reps: usize) -> Result<f64, String> {
    let mut child = Command::new(exe)
        .arg(reps.to_string())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| e.to_string())?;
    child
        .stdin
        .take()
        .ok_or("no stdin")?
        .write_all(input.as_bytes())
        .map_err(|e| e.to_string())?;
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let text = String::from_utf8_lossy(&out.stdout);
    text.split_whitespace()
        .next()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("bad timer output {text:?}"))
}

/// ns per evaluation of the generated C and Rust.
fn time_generated(law: &LoweredLaw, input: &str, dir: &Path) -> Result<(f64, f64), String> {
    let id = &law.info().ident;
    write_lowered(law, Lang::C, dir).map_err(|e| e.to_string())?;
    write_lowered(law, Lang::Rust, dir).map_err(|e| e.to_string())?;
    let subst = |t: &str| t.replace("NAME", id).replace("STATES", &STATES.to_string());
    std::fs::write(dir.join("timer.c"), subst(C_TIMER)).map_err(|e| e.to_string())?;
    std::fs::write(dir.join("timer.rs"), subst(RUST_TIMER)).map_err(|e| e.to_string())?;
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let strict = [
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Wpedantic",
        "-Werror",
        "-O2",
    ];
    run(
        Command::new(&cc).current_dir(dir).args(strict).args([
            "-c",
            &format!("{id}_controller.c"),
            "-o",
            "controller.o",
        ]),
        "cc controller",
    )?;
    run(
        Command::new(&cc).current_dir(dir).args([
            "-std=c99",
            "-O2",
            "timer.c",
            "controller.o",
            "-lm",
            "-o",
            "c_timer",
        ]),
        "cc timer",
    )?;
    run(
        Command::new("rustc").current_dir(dir).args([
            "--edition",
            "2021",
            "-O",
            "timer.rs",
            "-o",
            "rust_timer",
        ]),
        "rustc timer",
    )?;
    let c = time_exe(&dir.join("c_timer"), input, 400)?;
    let r = time_exe(&dir.join("rust_timer"), input, 400)?;
    Ok((c, r))
}

/// ns per evaluation of `law` by the interpreter.
fn time_interpreter(law: &LoweredLaw, xs: &[Vec<f64>]) -> f64 {
    let mut s = Scratch::default();
    let mut u = vec![0.0; law.nu()];
    let mut best = f64::INFINITY;
    let mut sink = 0.0;
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..20 {
            for x in xs {
                let st = law.control_with(std::hint::black_box(x), &mut u, &mut s);
                sink += u[0] + st.code() as f64;
            }
        }
        best = best.min(t.elapsed().as_nanos() as f64 / (20 * xs.len()) as f64);
    }
    std::hint::black_box(sink);
    best
}

/// ns per evaluation of the same law through `Cas::eval_f64`: A(x) and
/// `v(eta(x)) - alpha(x)` as DAG roots, then the same 2x2 solve.
fn time_cas(ex: &Example, xs: &[Vec<f64>]) -> f64 {
    let mut cas: Cas = ex.cas.clone();
    let eta: Vec<Id> = ex.analysis.eta.iter().flatten().copied().collect();
    let mut roots: Vec<Id> = ex.analysis.a.iter().flatten().copied().collect();
    for (v, &alpha) in ex.backstepping.v.iter().zip(&ex.analysis.alpha) {
        let v = cas.from_poly(v, &eta);
        roots.push(cas.sub(v, alpha));
    }
    let m = ex.analysis.alpha.len();
    let mut best = f64::INFINITY;
    let mut sink = 0.0;
    for _ in 0..3 {
        let t = Instant::now();
        for x in xs.iter().take(100) {
            let point: Vec<(Id, f64)> = ex
                .analysis
                .states
                .iter()
                .copied()
                .zip(x.iter().copied())
                .collect();
            let vals = cas.eval_f64(&roots, &point);
            let a = nalgebra::DMatrix::from_row_slice(m, m, &vals[..m * m]);
            let b = nalgebra::DVector::from_column_slice(&vals[m * m..]);
            if let Some(u) = a.lu().solve(&b) {
                sink += u[0];
            }
        }
        best = best.min(t.elapsed().as_nanos() as f64 / 100.0);
    }
    std::hint::black_box(sink);
    best
}

fn main() {
    let tmp = std::env::temp_dir().join(format!("rasp-law-table-{}", std::process::id()));
    println!(
        "| example | k1 | polynomials | SSA ops (control) | +/- | * | / | calls | C -O2 ns | Rust -O ns | interpreter ns | CAS eval_f64 ns |"
    );
    println!("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (name, _) in EXAMPLES {
        for kind in [K1::Simple, K1::DenseCubic] {
            let ex = example_with(name, kind);
            let law = ex.law();
            let bx = ex.state_box();
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let xs: Vec<Vec<f64>> = (0..STATES)
                .map(|_| bx.iter().map(|&(lo, hi)| rng.gen_range(lo..=hi)).collect())
                .collect();
            let input: String = xs
                .iter()
                .flatten()
                .map(|v| format!("{:016x}\n", v.to_bits()))
                .collect();
            let cas_ns = time_cas(&ex, &xs);
            for strategy in [PolyStrategy::Table, PolyStrategy::Horner] {
                let config = Config {
                    poly: strategy,
                    ..Config::default()
                };
                let lowered = match LoweredLaw::with_config(&law, config) {
                    Ok(l) => l,
                    Err(e) => {
                        eprintln!("{name}: {e}");
                        continue;
                    }
                };
                let dir = tmp.join(format!("{name}-{kind:?}-{strategy:?}"));
                let (c_ns, rs_ns) = match time_generated(&lowered, &input, &dir) {
                    Ok(t) => (format!("{:.1}", t.0), format!("{:.1}", t.1)),
                    Err(e) => {
                        eprintln!("{name}: {e}");
                        ("-".into(), "-".into())
                    }
                };
                let it_ns = time_interpreter(&lowered, &xs);
                let p = lowered.control_program();
                let c = p.op_counts();
                println!(
                    "| {name} | {kind:?} | {strategy:?} | {} | {} | {} | {} | {} | {c_ns} | {rs_ns} | {it_ns:.0} | {cas_ns:.0} |",
                    p.op_count(),
                    c.add,
                    c.mul,
                    c.div,
                    c.call,
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
