//! Building and compiling cost against model size: chains of N masses, springs and dampers
//! (5N − 1 elements, 2N states) and stars (one 1-junction with a mass, a damper and N springs),
//! N = 10³ … 10⁶. The work is linear; time per element is what to watch (`.ci/bench_tables.py`
//! computes it), and `cargo run --release --example scale` prints it with the bytes per state.
//! Run: `cargo bench --bench compile` (add `-- --quick` for a short run).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use phs::core::compile;
use phs_scenarios::reference::{chain, star};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("build");
    group.sample_size(10);
    for n in [1_000usize, 10_000, 100_000, 1_000_000] {
        for (shape, build) in
            [("chain", (|n| chain(n, 1.0, 100.0, 0.5, &[])) as fn(usize) -> _), ("star", |n| star(n, 1.0, 1.0))]
        {
            let g = build(n).expect("valid graph");
            group.throughput(Throughput::Elements(g.len() as u64));
            group.bench_with_input(BenchmarkId::new(format!("graph_{shape}"), n), &n, |b, &n| {
                b.iter(|| build(n).expect("valid graph"))
            });
            group.bench_with_input(BenchmarkId::new(format!("compile_{shape}"), n), &g, |b, g| {
                b.iter(|| compile(g).expect("compiles"))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
