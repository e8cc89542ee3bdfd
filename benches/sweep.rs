//! `phs sweep` on one core against two, on the 64-point grid of the issue: 64 runs of the
//! paper's scenario A (1 s each, 16 energy limits × 4 power limits) with `--jobs 1` and
//! `--jobs 2`; the ratio of the two times is the parallel speed-up. And what a run costs
//! besides its steps: the model cloned, its parameters set and compiled (the set-up), against
//! one 1-second run.
//!
//! `cargo bench --bench sweep`
// criterion's group macros define undocumented public functions
#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use phs_cli::sweep::{Grid, Sweep};

fn sweep() -> Sweep {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/models/energy_tank_a.toml");
    let model = phs::model::Model::from_file(&path).unwrap();
    let options = phs::solvers::SimulationOptions { t_end: 1.0, ..model.simulation_options().unwrap() };
    Sweep {
        model,
        grids: vec![
            Grid::parse("ctrl.energy_limit=2:0.25:5.75").unwrap(),
            Grid::parse("ctrl.power_limit=2,3,4,5").unwrap(),
        ],
        metrics: vec![],
        options,
    }
}

fn bench(c: &mut Criterion) {
    let s = sweep();
    let n = s.total().unwrap();
    assert_eq!(n, 64);
    let mut group = c.benchmark_group("sweep of 64 runs");
    group.sample_size(10);
    for jobs in [1, 2] {
        group.bench_function(format!("jobs = {jobs}"), |b| {
            b.iter(|| s.run(0..n, jobs, &|_| {}, &mut |_| Ok(())).unwrap())
        });
    }
    group.finish();
    // a run's set-up (clone, set, compile) against its steps
    let mut group = c.benchmark_group("one run of the sweep");
    group.sample_size(20);
    group.bench_function("set-up", |b| {
        b.iter(|| {
            let mut m = s.model.clone();
            m.set("ctrl.energy_limit", 3.0).unwrap();
            m.compile().unwrap()
        })
    });
    let sys = s.model.compile().unwrap();
    group.bench_function("1-second run", |b| {
        b.iter(|| {
            let sink = phs::solvers::Discard::default();
            phs::solvers::simulate_into(&sys, &sys.initial_state(), s.options, &phs::solvers::Columns::All, sink)
                .unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
