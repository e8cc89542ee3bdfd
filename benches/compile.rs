//! Compilation cost of a chain of N masses and springs (2N states), with and without a damper
//! on every mass.
//!
//! Baseline in the same run: building the bond graph itself. The ratio compile / build shows
//! that compiling stays linear in the size of the network.
//! Run: `cargo bench --bench compile` (add `-- --quick` for a short run).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use phs::core::compile;
use phs::reference::chain;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("chain");
    group.sample_size(10);
    for n in [10usize, 1_000, 100_000] {
        for (label, damping) in [("", 0.0), ("_damped", 0.5)] {
            group.bench_with_input(BenchmarkId::new(format!("build_graph{label}"), n), &n, |b, &n| {
                b.iter(|| chain(n, 1.0, 100.0, damping, &[]).expect("valid chain"))
            });
            let g = chain(n, 1.0, 100.0, damping, &[]).expect("valid chain");
            group.bench_with_input(BenchmarkId::new(format!("compile{label}"), n), &g, |b, g| {
                b.iter(|| compile(g).expect("compiles"))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
