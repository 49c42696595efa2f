//! n-link planar arm: build from the Lagrangian, then relative degree, A(x)
#![allow(missing_docs)] // criterion_group! generates undocumented items
//! and alpha(x). Prints the DAG size of A next to its tree size per n.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rasp_cas::nlink::{LinkParams, nlink_arm};
use rasp_cas::{Cas, analyse_system};

fn analyse(n: usize) -> (usize, u64) {
    let mut cas = Cas::new();
    let Ok(sys) = nlink_arm(&mut cas, n, &LinkParams::default()) else {
        return (0, 0);
    };
    match analyse_system(&mut cas, &sys) {
        Ok(a) => {
            let entries: Vec<_> = a.a.iter().flatten().copied().collect();
            (cas.dag_size(&entries), cas.tree_size(&entries))
        }
        Err(_) => (0, 0),
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("nlink_analyse");
    group.sample_size(10);
    for n in 2..=5 {
        let (dag, tree) = analyse(n);
        eprintln!("n = {n}: A(x) has {dag} DAG nodes ({tree} as a tree)");
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            b.iter(|| analyse(n))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
