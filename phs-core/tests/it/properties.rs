//! Property tests over random networks of passive elements: the junction structure is skew,
//! `R ⪰ 0`, lossless networks have `R = 0`, and every evaluation satisfies the power balance.

use phs_core::PhsError;
use phs_core::{BondGraph, ElementId, Measure, Phs, compile};
use phs_elements::*;
use phs_testkit::random::{property_cases, property_seed};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// xorshift64*: a small deterministic generator driven by proptest's seed.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn param(&mut self) -> f64 {
        0.1 + 10.0 * self.unit()
    }
    fn coin(&mut self) -> bool {
        self.next() & 1 == 1
    }
}

/// A random connected network; returns it and whether it has resistive elements.
fn network(seed: u64, lossless: bool) -> (BondGraph, bool) {
    let mut r = Rng(seed | 1);
    let mut g = BondGraph::new();
    let nj = 2 + r.below(6) as usize;
    let mut js = Vec::new();
    for i in 0..nj {
        js.push(if r.coin() { g.add_zero(&format!("j{i}")).unwrap() } else { g.add_one(&format!("j{i}")).unwrap() });
    }
    let bond = |g: &mut BondGraph, r: &mut Rng, a: ElementId, b: phs_core::PortRef| {
        if r.coin() {
            g.bond(a, b).unwrap();
        } else {
            g.bond(b, a).unwrap();
        }
    };
    for i in 1..nj {
        let parent = js[r.below(i as u64) as usize];
        bond(&mut g, &mut r, parent, js[i].into());
    }
    let mut lossy = false;
    let mut k = 0;
    for &j in &js {
        for _ in 0..1 + r.below(3) {
            k += 1;
            let name = format!("e{k}");
            match r.below(if lossless { 6 } else { 7 }) {
                0 => {
                    let e = g.add(&name, Mass::new(r.param()).with_initial(r.unit())).unwrap();
                    bond(&mut g, &mut r, j, e.into());
                }
                1 => {
                    let e = g.add(&name, Spring::new(r.param()).with_initial(r.unit())).unwrap();
                    bond(&mut g, &mut r, j, e.into());
                }
                2 => {
                    let s = g.add(&name, EffortSource::new(r.param())).unwrap();
                    g.bond(s, j).unwrap();
                }
                3 => {
                    let s = g.add(&name, FlowSource::new(r.param())).unwrap();
                    g.bond(s, j).unwrap();
                }
                4 => {
                    // a gyrator to a mass
                    let gy = g.add(&name, Gyrator::new(r.param())).unwrap();
                    let m = g.add(&format!("{name}m"), Mass::new(r.param())).unwrap();
                    g.bond(j, gy.port(0)).unwrap();
                    g.bond(gy.port(1), m).unwrap();
                }
                5 => {
                    // a modulated transformer to a spring, its ratio a constant signal
                    let mtf = g.add(&name, ModulatedTransformer).unwrap();
                    let s = g.add(&format!("{name}s"), Spring::new(r.param())).unwrap();
                    let c = g.add_block(&format!("{name}c"), Constant::new(0.5 + r.unit())).unwrap();
                    g.link(Measure::output(c, "value"), mtf, "ratio").unwrap();
                    g.bond(j, mtf.port(0)).unwrap();
                    g.bond(mtf.port(1), s).unwrap();
                }
                _ => {
                    lossy = true;
                    let e = g.add(&name, Damper::new(r.param())).unwrap();
                    bond(&mut g, &mut r, j, e.into());
                }
            }
        }
    }
    (g, lossy)
}

fn compile_or_reject(g: &BondGraph) -> Option<Phs> {
    match compile(g) {
        Ok(s) => Some(s),
        // random graphs often contain dependent storages or contradicting sources
        Err(PhsError::DerivativeCausality { .. } | PhsError::CausalConflict { .. } | PhsError::JunctionLoop { .. }) => {
            None
        }
        Err(e) => panic!("unexpected compile error: {e}"),
    }
}

fn check(sys: &Phs, seed: u64, lossy: bool) -> Result<(), TestCaseError> {
    let mut r = Rng(seed.rotate_left(17) | 1);
    let n = sys.n_states();
    let x: Vec<f64> = (0..n).map(|_| 2.0 * r.unit() - 1.0).collect();
    let mut ws = sys.workspace();
    let mut xdot = vec![0.0; n];
    sys.rhs(0.0, &x, &sys.initial_block_state(), &mut ws, &mut xdot).unwrap();
    let m = sys.matrices_from_workspace(&ws);
    // the junction structure is skew
    let s = sys.junction_structure(&ws);
    let defect = s.add_scaled(1.0, &s.transpose(), 1.0).max_abs();
    prop_assert!(defect <= 1e-12 * s.max_abs().max(1.0), "S + Sᵀ = {defect:e}");
    // R ⪰ 0
    let rd = m.dissipation.to_dense();
    if n > 0 {
        let ev = rd.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
        let min = ev.iter().cloned().fold(f64::INFINITY, f64::min);
        prop_assert!(min >= -1e-10 * m.dissipation.max_abs().max(1.0), "eigenvalue {min:e}");
    }
    if !lossy {
        prop_assert!(m.dissipation.max_abs() <= 1e-12, "lossless network has R ≠ 0");
    }
    // y = Gᵀ ∇H for these networks (no resistor couples an input to the rest directly
    // unless a feedthrough is reported)
    if m.feedthrough.nnz() == 0 {
        let d = m.output.add_scaled(1.0, &m.input.transpose(), -1.0).max_abs();
        prop_assert!(d <= 1e-12 * m.input.max_abs().max(1.0), "C − Gᵀ = {d:e}");
    }
    // the power balance holds for any co-energy vector, not only ∇H(x)
    let z: Vec<f64> = (0..n).map(|_| 4.0 * r.unit() - 2.0).collect();
    sys.flow_inplace(Some(&z), &mut ws, &mut xdot).unwrap();
    let p = sys.power_balance(&mut ws, &xdot);
    let scale = p.stored.abs() + p.dissipated.abs() + p.supplied.abs() + 1.0;
    prop_assert!(p.residual().abs() <= 1e-12 * scale, "power residual {:e}", p.residual());
    prop_assert!(p.dissipated >= -1e-12 * scale, "negative dissipation {:e}", p.dissipated);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: property_cases(300),
        rng_seed: RngSeed::Fixed(property_seed()),
        max_global_rejects: 100_000,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_passive_networks(seed in any::<u64>()) {
        let (g, lossy) = network(seed, false);
        let sys = compile_or_reject(&g);
        prop_assume!(sys.is_some());
        check(&sys.unwrap(), seed, lossy)?;
    }

    #[test]
    fn random_lossless_networks(seed in any::<u64>()) {
        let (g, lossy) = network(seed, true);
        prop_assert!(!lossy);
        let sys = compile_or_reject(&g);
        prop_assume!(sys.is_some());
        check(&sys.unwrap(), seed, false)?;
    }
}

/// The generator must not be so conflict-prone that the properties test nothing.
#[test]
fn enough_random_networks_compile() {
    let ok = (1..400u64).filter(|&s| compile_or_reject(&network(s * 7919, false).0).is_some()).count();
    eprintln!("{ok} of 399 random networks compiled");
    assert!(ok >= 40, "only {ok} of 399 random networks compiled");
}
