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

use std::time::Instant;

use common::{EXAMPLES, Example, K1, example_with};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_cas::{Cas, Id};
use rasp_codegen::timing::{time_generated, time_interpreter};
use rasp_codegen::{Config, LoweredLaw, PolyStrategy};

/// States per timing loop (cycled, so branch predictors see varied data).
const STATES: usize = 512;

/// ns per evaluation of the same law through `Cas::eval_f64`: A(x) and
/// `v(eta(x)) - alpha(x)` as DAG roots, then the same 2x2 solve.
fn time_cas(ex: &Example, xs: &[Vec<f64>]) -> f64 {
    let mut cas: Cas = ex.cas.clone();
    let eta: Vec<Id> = ex.analysis.system.eta.iter().flatten().copied().collect();
    let mut roots: Vec<Id> = ex.analysis.system.a.iter().flatten().copied().collect();
    for (v, &alpha) in ex.backstepping.v.iter().zip(&ex.analysis.system.alpha) {
        let v = cas.from_poly(v, &eta);
        roots.push(cas.sub(v, alpha));
    }
    let m = ex.analysis.system.alpha.len();
    let mut best = f64::INFINITY;
    let mut sink = 0.0;
    for _ in 0..3 {
        let t = Instant::now();
        for x in xs.iter().take(100) {
            let point: Vec<(Id, f64)> = ex
                .analysis
                .system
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
                let (c_ns, rs_ns) = match time_generated(&lowered, &xs, &dir) {
                    Ok(t) => (format!("{:.1}", t.0), format!("{:.1}", t.1)),
                    Err(e) => {
                        eprintln!("{name}: {e}");
                        ("-".into(), "-".into())
                    }
                };
                let it_ns = match time_interpreter(&lowered, &xs) {
                    Ok(t) => format!("{t:.0}"),
                    Err(e) => {
                        eprintln!("{name}: {e}");
                        "-".into()
                    }
                };
                let p = lowered.control_program();
                let c = p.op_counts();
                println!(
                    "| {name} | {kind:?} | {strategy:?} | {} | {} | {} | {} | {} | {c_ns} | {rs_ns} | {it_ns} | {cas_ns:.0} |",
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
