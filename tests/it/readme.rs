//! The README's quick start, compiled and run.

#[test]
fn readme_quick_start() -> Result<(), Box<dyn std::error::Error>> {
    use phs::prelude::*;
    use phs::solvers::{Method, SimulationOptions, assert_passive, assert_power_balance, simulate};

    let mut g = BondGraph::new();
    let v = g.add_one("v")?;
    let force = g.add("force", EffortSource::new(Profile::step(0.0, 1.0)))?;
    let mass = g.add("mass", Mass::new(1.0))?;
    let spring = g.add("spring", Spring::new(100.0))?;
    let damper = g.add("damper", Damper::new(20.0))?;
    g.bond(force, v)?;
    for e in [mass, spring, damper] {
        g.bond(v, e)?;
    }
    let sys = compile(&g)?;
    let m = sys.matrices_at_initial()?;
    assert_eq!(m.interconnection.to_rows(), vec![vec![0.0, -1.0], vec![1.0, 0.0]]);
    let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-3, 1.0))?;
    assert_power_balance(&run, 1e-12);
    assert_passive(&run);
    let dir = std::env::temp_dir().join(format!("phs-readme-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    run.trace.write_csv(std::fs::File::create(dir.join("trace.csv"))?)?;
    let csv = std::fs::read_to_string(dir.join("trace.csv"))?;
    assert!(csv.starts_with("t,mass.p,spring.q,force.e,force.f,H,dissipated,supplied,residual"));
    // the step response settles at F/k
    let q = run.final_state[1];
    assert!((q - 0.01).abs() < 1e-4, "q(1) = {q}");
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
