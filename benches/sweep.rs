//! `phs sweep` on one core against two: the same 32 runs of the paper's scenario A (3 s each,
//! 16 energy limits × 2 power limits) with `--jobs 1` and `--jobs 2`; the ratio of the two
//! times is the parallel speed-up. (Eight runs of 1 s, each about 1.6 ms, measured only 1.46×:
//! too little work per thread to hide the set-up.)
//!
//! `cargo bench --bench sweep`
// criterion's group macros define undocumented public functions
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use phs_cli::sweep::{Grid, Sweep};

fn sweep() -> Sweep {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/energy_tank_a.toml");
    let model = phs::model::Model::from_file(&path).unwrap();
    let options = phs::solvers::SimulationOptions { t_end: 3.0, ..model.simulation_options().unwrap() };
    Sweep {
        model,
        grids: vec![
            Grid::parse("ctrl.energy_limit=2:0.25:5.75").unwrap(),
            Grid::parse("ctrl.power_limit=2,4").unwrap(),
        ],
        metrics: vec![],
        options,
    }
}

fn bench(c: &mut Criterion) {
    let s = sweep();
    let n = s.total().unwrap();
    let mut group = c.benchmark_group("sweep of 32 runs");
    group.sample_size(10);
    for jobs in [1, 2] {
        group.bench_function(format!("jobs = {jobs}"), |b| {
            b.iter(|| s.run(0..n, jobs, &|_| {}, &mut |_| Ok(())).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
