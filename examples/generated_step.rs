//! A model's step written by `phs generate`, used as plain Rust: no phs crate, no allocation.
//! The module (`examples/generated/mass_spring_damper.rs`) is what
//! `phs generate examples/models/mass_spring_damper.toml` writes (`tests/it/generated.rs`
//! checks that it still is, and that it steps as the library does).
//!
//! Run: `cargo run --release --example generated_step`

// ANCHOR: use
// the generated module, as a module of the crate (rustfmt would rewrite it)
#[rustfmt::skip]
#[path = "generated/mass_spring_damper.rs"]
mod msd;

fn main() {
    let mut x = msd::INITIAL;
    let mut ledger = msd::Ledger::new();
    for k in 0..2000 {
        // the model's force (a step of 1 N at t = 0) at the step's midpoint
        let force = msd::inputs((k as f64 + 0.5) * msd::DT);
        if let Err(e) = msd::step(&mut x, &force, &mut ledger) {
            eprintln!("step {}: {e}", ledger.steps);
            std::process::exit(1);
        }
    }
    let t = ledger.steps as f64 * msd::DT;
    println!("t = {t} s: {} = {:.6}, {} = {:.6}", msd::STATE_NAMES[0], x[0], msd::STATE_NAMES[1], x[1]);
    for (name, e) in msd::STORAGE_NAMES.iter().zip(ledger.stored) {
        println!("  stored in {name:<8} {e:+.9} J");
    }
    for (name, e) in msd::DISSIPATOR_NAMES.iter().zip(ledger.dissipated) {
        println!("  dissipated by {name:<6} {e:.9} J");
    }
    for (name, e) in msd::INPUT_NAMES.iter().zip(ledger.supplied) {
        println!("  supplied by {name:<8} {e:.9} J");
    }
    println!("  balance {:.1e} J, worst step {:.1e} J", ledger.balance(), ledger.worst_residual);
}
// ANCHOR_END: use
