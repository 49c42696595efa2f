//! Trajectories per second for the hand-written double-integrator loop.
#![allow(missing_docs)] // criterion's macros define undocumented items

#[path = "../tests/common/mod.rs"]
mod common;

use common::DoubleIntegrator;
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rasp_sim::{SimConfig, simulate};

fn trajectories(c: &mut Criterion) {
    let loop_ = DoubleIntegrator::certified();
    let mut group = c.benchmark_group("double_integrator");
    for threads in [1, 2] {
        let cfg = SimConfig {
            samples: 200,
            seed: 1,
            horizon: 60.0,
            stored_paths: 0,
            threads: Some(threads),
            progress: false,
            ..SimConfig::new(DoubleIntegrator::bounds())
        };
        group.throughput(Throughput::Elements(cfg.samples as u64));
        group.bench_function(format!("{threads}_threads"), |b| {
            b.iter(|| simulate(&loop_, &cfg).map(|r| r.summary.reached))
        });
    }
    group.finish();
}

criterion_group!(benches, trajectories);
criterion_main!(benches);
