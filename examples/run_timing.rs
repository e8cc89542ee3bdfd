//! The Rust side of the Python overhead measurement (`phs-python/bench/overhead.py`): a model
//! file read once, then `RUNS` times compiled and simulated with its own `[simulation]` and
//! every trace column in memory (`Model::simulate`), as `phs.Model.simulate()` does from
//! Python; prints each run's seconds, one per line, so that the script computes the same
//! statistics for both sides.
//!
//! Run: `cargo run --release --example run_timing -- examples/models/energy_tank_a.toml 50 [T_END [COLUMNS]]`
//! (`COLUMNS`: the columns to keep, `t,mass.p`; all by default).

use std::time::Instant;

use phs::model::Model;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: run_timing MODEL.toml RUNS [T_END [COLUMNS]]";
    let path = args.first().ok_or(usage)?;
    let runs: usize = args.get(1).ok_or(usage)?.parse()?;
    let mut model = Model::from_file(std::path::Path::new(path))?;
    if let Some(t_end) = args.get(2) {
        let t_end: f64 = t_end.parse()?;
        model.simulation.get_or_insert_with(Default::default).t_end = Some(t_end);
    }
    if let Some(columns) = args.get(3) {
        let columns = columns.split(',').map(str::to_owned).collect();
        model.simulation.get_or_insert_with(Default::default).columns = Some(columns);
    }
    for _ in 0..runs {
        let start = Instant::now();
        let run = model.simulate()?;
        let seconds = start.elapsed().as_secs_f64();
        // the run is used, so that nothing of it is optimised away
        assert!(run.ledger.n_steps > 0);
        println!("{seconds:e}");
    }
    Ok(())
}
