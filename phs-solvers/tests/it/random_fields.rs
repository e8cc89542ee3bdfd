//! Random multi-state energies with state-dependent structure (issue 26 §5): a PHS written
//! directly whose `H` couples every state (`½ xᵀ A x + c Σ xᵢ⁴ + d (x₀ x₁)²`, `A` positive
//! definite), whose `J(x)` is skew and `R(x) = B(x) B(x)ᵀ` positive semi-definite at every
//! state, driven through a port by a sine. Every run balances per step to round-off of its
//! energy scale and is passive, for the discrete gradient.

use std::sync::Arc;

use phs_core::{DirectPhs, Hamiltonian, Matrix, Variable, compile};
use phs_solvers::{Method, SimulationOptions, assert_passive, assert_power_balance, simulate};
use phs_testkit::random::Xorshift;

/// `H = ½ xᵀ A x + c Σ xᵢ⁴ + d (x₀ x₁)²` with its gradient and Hessian.
#[derive(Debug)]
struct Coupled {
    a: Vec<f64>,
    n: usize,
    c: f64,
    d: f64,
}

impl Hamiltonian for Coupled {
    fn dim(&self) -> usize {
        self.n
    }
    fn energy(&self, x: &[f64]) -> f64 {
        let n = self.n;
        let mut e = 0.0;
        for i in 0..n {
            for j in 0..n {
                e += 0.5 * x[i] * self.a[i + j * n] * x[j];
            }
            e += self.c * x[i].powi(4);
        }
        e + self.d * (x[0] * x[1]).powi(2)
    }
    fn gradient(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            out[i] = (0..n).map(|j| self.a[i + j * n] * x[j]).sum::<f64>() + 4.0 * self.c * x[i].powi(3);
        }
        out[0] += 2.0 * self.d * x[0] * x[1] * x[1];
        out[1] += 2.0 * self.d * x[1] * x[0] * x[0];
    }
    fn hessian(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        for i in 0..n {
            for j in 0..n {
                out[i + j * n] = self.a[i + j * n];
            }
            out[i + i * n] += 12.0 * self.c * x[i] * x[i];
        }
        out[0] += 2.0 * self.d * x[1] * x[1];
        out[1 + n] += 2.0 * self.d * x[0] * x[0];
        out[1] += 4.0 * self.d * x[0] * x[1];
        out[n] += 4.0 * self.d * x[0] * x[1];
    }
}

fn random_system(rng: &mut Xorshift) -> (phs_core::Phs, usize) {
    let n = 2 + (rng.next_u64() % 4) as usize;
    // A = M Mᵀ + 0.1 I: positive definite
    let m: Vec<f64> = (0..n * n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let mut a = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            a[i + j * n] = (0..n).map(|k| m[i + k * n] * m[j + k * n]).sum::<f64>() + if i == j { 0.1 } else { 0.0 };
        }
    }
    let h = Coupled { a, n, c: rng.uniform(0.0, 0.5), d: rng.uniform(0.0, 0.5) };
    // J(x): J_ij = α_ij + β_ij sin(x_k) above the diagonal, minus that below
    let upper: Vec<(usize, usize)> = (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))).collect();
    let coef: Arc<Vec<(f64, f64, usize)>> = Arc::new(
        upper
            .iter()
            .map(|_| (rng.uniform(-2.0, 2.0), rng.uniform(-1.0, 1.0), (rng.next_u64() % n as u64) as usize))
            .collect(),
    );
    let pattern: Vec<(usize, usize)> = upper.iter().flat_map(|&(i, j)| [(i, j), (j, i)]).collect();
    let cj = Arc::clone(&coef);
    let j = Matrix::function(n, n, pattern, move |x, _m, out| {
        for (k, &(al, be, s)) in cj.iter().enumerate() {
            let v = al + be * x[s].sin();
            out[2 * k] = v;
            out[2 * k + 1] = -v;
        }
    });
    // R(x) = B(x) B(x)ᵀ with B_ik = γ_ik cos(x_i + x_k): symmetric, ⪰ 0 everywhere
    let g: Arc<Vec<f64>> = Arc::new((0..n * n).map(|_| rng.uniform(-0.5, 0.5)).collect());
    let full: Vec<(usize, usize)> = (0..n).flat_map(|j| (0..n).map(move |i| (i, j))).collect();
    let r = Matrix::function(n, n, full, move |x, _m, out| {
        let b = |i: usize, k: usize| g[i + k * n] * (x[i] + x[k]).cos();
        for jj in 0..n {
            for ii in 0..n {
                out[ii + jj * n] = (0..n).map(|k| b(ii, k) * b(jj, k)).sum();
            }
        }
    });
    let names: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let x0: Vec<f64> = (0..n).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let mut col = vec![0.0; n];
    col[n - 1] = 1.0;
    let d = DirectPhs::builder(&names, h)
        .interconnection(j)
        .dissipation(r)
        .port("u", Variable::Effort, &col)
        .initial(&x0)
        .build("field")
        .unwrap();
    let mut graph = phs_core::BondGraph::new();
    let field = graph.add_direct("field", d).unwrap();
    let push = graph.add("push", phs_elements::EffortSource::new(phs_elements::Profile::sine(0.5, 1.3))).unwrap();
    graph.bond(push, field.port(0)).unwrap();
    (compile(&graph).unwrap(), n)
}

#[test]
fn random_coupled_fields_with_state_dependent_structure_balance_and_are_passive() {
    let mut rng = Xorshift::new(26);
    for case in 0..12 {
        let (sys, n) = random_system(&mut rng);
        let opts = SimulationOptions::new(Method::DiscreteGradient, 1e-2, 2.0);
        let run =
            simulate(&sys, &sys.initial_state(), opts).unwrap_or_else(|f| panic!("case {case} (n = {n}): {}", f.error));
        assert_power_balance(&run, 1e-12);
        assert_passive(&run);
        assert!(run.ledger.total_dissipated() > 0.0, "case {case}: R(x) dissipates");
    }
}
