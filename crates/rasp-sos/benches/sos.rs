//! Lower bounds of random dense polynomials: SDP set-up and solve in both
//! embeddings, and exact certification. `examples/sos_table.rs` prints the
//! same family as a markdown table with basis sizes.

mod problems;

use criterion::{BenchmarkId, Criterion, criterion_main};
use problems::{bound_program, fixed_program, slack_bound};
use rasp_sos::{CertifyOptions, DirectSolver, Margin, SdpForm, SolveOptions};
use std::time::Duration;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("sos_bound");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    for case in problems::cases(4, false) {
        let p = case.poly(7 + case.nvars() as u64);
        let (prog, gamma) = bound_program(&p);
        let basis = prog.basis_sizes()[0].1;
        let label = format!("{}_basis{basis}", case.label());
        group.bench_with_input(BenchmarkId::new("build", &label), &p, |b, p| {
            b.iter(|| bound_program(p))
        });
        let mut opt = 0.0;
        for (form, solver) in [
            (SdpForm::Kernel, DirectSolver::Qdldl),
            (SdpForm::Image, DirectSolver::Qdldl),
            (SdpForm::Image, DirectSolver::Faer),
        ] {
            let opts = SolveOptions {
                form,
                solver,
                retry: false,
                ..SolveOptions::default()
            };
            if let Ok(sol) = prog.solve(&opts) {
                opt = sol.value(gamma);
            }
            group.bench_with_input(
                BenchmarkId::new(format!("solve_{form:?}_{solver:?}"), &label),
                &opts,
                |b, opts| b.iter(|| prog.solve(opts)),
            );
        }
        let fixed = fixed_program(&p, slack_bound(opt));
        let opts = SolveOptions {
            margin: Some(Margin { cap: 1.0 }),
            ..SolveOptions::default()
        };
        if let Ok(sol) = fixed.solve(&opts) {
            let copts = CertifyOptions::default();
            group.bench_with_input(BenchmarkId::new("certify", &label), &sol, |b, sol| {
                b.iter(|| fixed.certify(sol, &copts))
            });
        }
    }
    group.finish();
}

/// Runs the group with Criterion's command-line configuration.
pub fn benches() {
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
}
criterion_main!(benches);
