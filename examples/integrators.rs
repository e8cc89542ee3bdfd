//! Every integrator on the reference systems: the per-step power-balance residual, the energy
//! drift on a lossless oscillator, and the observed order of convergence.
//!
//! Run: `cargo run --release --example integrators`

use phs::core::compile;
use phs::prelude::*;
use phs::solvers::{Method, SimulationOptions, simulate};
use phs_testkit::reference::{self, DcMotor};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let systems: Vec<(&str, BondGraph, f64)> = vec![
        ("mass-spring-damper", reference::mass_spring_damper(1.0, 100.0, 2.0, Profile::sine(1.0, 2.0))?, 1e-3),
        ("lossless oscillator", reference::lossless_oscillator(1.0, 4.0, 1.0, 0.0)?, 1e-2),
        ("hardening spring", reference::hardening_oscillator(1.0, 4.0, 50.0, 0.1, 0.8)?, 5e-3),
        ("pendulum", reference::pendulum(0.5, 0.8, 9.81, 2.5)?, 1e-2),
        ("driven RLC", reference::series_rlc(2.0, 0.1, 0.01, Profile::sine(5.0, 5.0))?, 1e-3),
        ("DC motor", reference::dc_motor(DcMotor::default(), Profile::step(0.0, 12.0))?, 1e-3),
        ("modulated lever", reference::modulated_lever()?, 1e-2),
    ];
    println!("max |ΔH + D − S| per step, relative to the energy scale (1000 steps):");
    print!("{:<22}", "system");
    for m in Method::ALL {
        print!("{:>19}", m.name());
    }
    println!();
    for (name, g, dt) in &systems {
        let sys = compile(g)?;
        print!("{name:<22}");
        for m in Method::ALL {
            let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(m, *dt, 1000.0 * dt))?;
            print!("{:>19.2e}", run.ledger.audit(1e-12).max_rel_residual);
        }
        println!();
    }

    println!("\nrelative energy drift of the lossless oscillator (ω = 1, h = 0.05, 2000 steps):");
    let osc = compile(&reference::lossless_oscillator(1.0, 1.0, 1.0, 0.0)?)?;
    let x0 = osc.initial_state();
    let h0 = osc.hamiltonian(&x0);
    for m in Method::ALL {
        let run = simulate(&osc, &x0, SimulationOptions::new(m, 0.05, 100.0))?;
        println!("  {:<18} {:+.3e}", m.name(), (osc.hamiltonian(&run.final_state) - h0) / h0);
    }

    println!("\nobserved order on the damped oscillator (m = 1, k = 4, b = 0.4, t = 2, analytic reference):");
    for (name, h) in reference::ORDER_TEST_STEPS {
        let m: Method = name.parse()?;
        let sys = compile(&reference::damped_oscillator(1.0, 4.0, 0.4, 1.0, 0.0)?)?;
        let (q, p) = reference::mass_spring_damper_solution(1.0, 4.0, 0.4, 1.0, 0.0, 2.0);
        let err = |h: f64| -> Result<f64, Box<dyn std::error::Error>> {
            let x = simulate(&sys, &sys.initial_state(), SimulationOptions::new(m, h, 2.0))?.final_state;
            Ok(((x[0] - p).powi(2) + (x[1] - q).powi(2)).sqrt())
        };
        let (e1, e2) = (err(h)?, err(h / 2.0)?);
        println!(
            "  {:<18} h = {h:<6} error {e1:.3e} → {e2:.3e}, order {:.3} (nominal {})",
            m.name(),
            (e1 / e2).log2(),
            m.order()
        );
    }
    Ok(())
}
