//! Building, compiling and model-file reading cost against model size: chains of N masses,
//! springs and dampers (5N − 1 elements, 2N states) and stars (one 1-junction with a mass, a
//! damper and N springs), N = 10³ … 10⁶ (files to 10⁵, the reader's size limit being lower). The work is linear; time per element is what to watch (`.ci/bench_tables.py`
//! computes it), and `cargo run --release --example scale` prints it with the bytes per state.
//! Run: `cargo bench --bench compile` (add `-- --quick` for a short run).
//!
//! Every size is measured with its memory reused, as small sizes always are: glibc returns
//! blocks above 32 MB to the kernel when they are freed, so without [`keep_freed_memory`] every
//! iteration at 10⁶ elements would first touch (and have the kernel zero) a few gigabytes of
//! fresh pages, which on these virtual machines costs more than the compiler's own work and
//! varies several times between runs. That first-touch cost is real for a process that builds
//! one large model once: `examples/scale` measures it, one cold run per size.
// criterion's group macros define undocumented public functions
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use phs::core::{BondGraph, compile};
use phs::elements::{Damper, Mass, Spring};
use phs::model::Model;
use phs_testkit::measure::keep_freed_memory;
use phs_testkit::reference::{chain, chain_file, star, star_file};

/// The same chain as [`chain`] (same names, order and bonds), its elements added one
/// [`BondGraph::add`] at a time between the bonds, as a hand-written builder does: each `add`
/// answers at once whether its name is new, which at 10⁶ elements waits for memory once per
/// element. `chain` adds them with one `add_all`, which checks the names in one pass.
fn chain_one_by_one(n: usize) -> phs::core::Result<BondGraph> {
    let mut g = BondGraph::with_capacity(5 * n, 6 * n);
    let mut prev = None;
    for i in 0..n {
        let v = g.add_one(&format!("v{i}"))?;
        let mass = g.add(&format!("mass{i}"), Mass::new(1.0))?;
        let damper = g.add(&format!("damper{i}"), Damper::new(0.5))?;
        g.bond(v, damper)?;
        let spring = g.add(&format!("spring{i}"), Spring::new(100.0))?;
        g.bond(v, mass)?;
        match prev {
            None => g.bond(v, spring).map(drop)?,
            Some(pv) => {
                let c = g.add_zero(&format!("c{i}"))?;
                g.bond(pv, c)?;
                g.bond(c, spring)?;
                g.bond(c, v)?;
            }
        }
        prev = Some(v);
    }
    Ok(g)
}

fn bench(c: &mut Criterion) {
    keep_freed_memory();
    let mut group = c.benchmark_group("build");
    for n in [1_000usize, 10_000, 100_000, 1_000_000] {
        // the small sizes take milliseconds an iteration, where this virtual machine's
        // interruptions show: more samples keep their means steady
        group.sample_size(if n <= 10_000 { 50 } else { 10 });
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
            // reading the model file of the same graph (parsing, checking, building), up to the
            // largest file the reader takes (about 6·10⁵ elements)
            let text = if shape == "chain" { chain_file(n, 1.0, 100.0, 0.5) } else { star_file(n, 1.0, 1.0) };
            if n <= 100_000 {
                group.bench_with_input(BenchmarkId::new(format!("file_{shape}"), n), &text, |b, text| {
                    b.iter(|| Model::from_toml(text, "network.toml").expect("valid file").graph().expect("valid graph"))
                });
            }
            if shape == "chain" {
                assert_eq!(chain_one_by_one(n).expect("valid graph").bonds(), g.bonds(), "the same chain");
                group.bench_with_input(BenchmarkId::new("graph_chain_add", n), &n, |b, &n| {
                    b.iter(|| chain_one_by_one(n).expect("valid graph"))
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
