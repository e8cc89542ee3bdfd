//! Solutions of the book's exercises that are Rust rather than model files (chapter
//! "Exercises with solutions"); `tests/it/book_exercises.rs` runs them and checks the answers the
//! chapter states.
//!
//! ```text
//! cargo run --example book_exercises
//! ```

use std::error::Error;
use std::path::PathBuf;

use phs::model::Model;
use phs::solvers::assert_power_balance;

type Res<T> = Result<T, Box<dyn Error>>;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

// ANCHOR: sweep
/// Exercise 4: sweep the controller's nominal stiffness `k_co` of scenario A (the tank part on
/// the 1 kg mass) and read the largest power `P_c` the law sends to the plant, and the largest
/// `E_tot`; returns `(k_co, max P_c, max E_tot)` per run.
pub fn peak_power_sweep(stiffnesses: &[f64]) -> Res<Vec<(f64, f64, f64)>> {
    let mut model = Model::from_file(&root().join("examples/models/tank_part_mass.toml"))?;
    let mut rows = Vec::new();
    for &k in stiffnesses {
        model.set("ctrl.k_co", k)?;
        let run = model.simulate()?;
        let max = |name: &str| -> Res<f64> {
            let v = run.trace.column(name).ok_or_else(|| format!("no column {name}"))?;
            Ok(v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        };
        rows.push((k, max("ctrl.P_c")?, max("ctrl.E_tot")?));
    }
    Ok(rows)
}
// ANCHOR_END: sweep

// ANCHOR: audit
/// Exercise 5: an energy audit of the mass–spring chain. Nothing enters the chain, so the
/// energy it loses is exactly what its three dampers dissipate, step by step and in total;
/// returns `(H(0) − H(t_end), the dampers' energy)`.
pub fn audit_chain() -> Res<(f64, f64)> {
    let run = Model::from_file(&root().join("book/src/models/teaching/chain.toml"))?.simulate()?;
    // every step: ΔH + D − S = 0 to round-off
    assert_power_balance(&run, 1e-12);
    let h = run.trace.column("H").ok_or("no H column")?;
    let supplied = run.trace.column("supplied").ok_or("no supplied column")?;
    assert!(supplied.iter().all(|s| *s == 0.0), "nothing is supplied to the chain");
    let lost = h[0] - h[h.len() - 1];
    let dampers: f64 = run.ledger.dissipators.iter().map(|d| d.energy).sum();
    assert!((lost - dampers).abs() <= 1e-12 * h[0], "lost {lost} J, dissipated {dampers} J");
    Ok((lost, dampers))
}
// ANCHOR_END: audit

fn main() -> Res<()> {
    for (k, p, e) in peak_power_sweep(&[25.0, 50.0, 100.0, 200.0, 400.0])? {
        println!("k_co = {k:5} N/m: max P_c = {p:.6} W, max E_tot = {e:.6} J");
    }
    let (lost, dampers) = audit_chain()?;
    println!("chain: lost {lost:.9} J, the dampers dissipated {dampers:.9} J");
    Ok(())
}
