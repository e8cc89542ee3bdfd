//! The arm's energy as a [`Hamiltonian`] of `x = (q₁…qₙ, p₁…pₙ)`:
//! `H = ½ pᵀ M(q)⁻¹ p + V(q)`, its gradient `(∂H/∂q, M⁻¹ p)` from the O(n) recursion of
//! [`dynamics`], and its Hessian: the `q` columns by running the same gradient
//! over dual numbers (forward mode, up to [`LANES`] joints a pass), the `p` columns from them by
//! symmetry and `∂²H/∂p² = M⁻¹`; and [`ArmEnergies`], the block that splits `H` into its
//! kinetic and potential parts for the trace.

use std::sync::{Arc, Mutex, PoisonError};

use phs_core::{Hamiltonian, ParameterViolation, SignalBlock, SignalContext, SignalError};

use super::chain::{Chain, JointKind};
use super::dynamics::{self, Work};
use super::real::{Dual, LANES, Real};

/// The buffers of the dual pass of `L` lanes.
#[derive(Debug)]
struct DualScratch<const L: usize> {
    w: Work<Dual<L>>,
    q: Vec<Dual<L>>,
    p: Vec<Dual<L>>,
}

impl<const L: usize> DualScratch<L> {
    fn new(n: usize) -> Self {
        Self { w: Work::new(n), q: vec![Dual::cst(0.0); n], p: vec![Dual::cst(0.0); n] }
    }

    /// The `q` columns of the Hessian at `x` (`dim × dim`, column-major in `out`), `L`
    /// joints a pass; false where `M(q)` is singular.
    fn q_columns(&mut self, chain: &Chain, x: &[f64], out: &mut [f64]) -> bool {
        let n = chain.dof();
        let d = 2 * n;
        for (k, p) in self.p.iter_mut().enumerate() {
            *p = Dual::cst(x[n + k]);
        }
        for first in (0..n).step_by(L) {
            let lanes = (n - first).min(L);
            for (k, q) in self.q.iter_mut().enumerate() {
                *q = if (first..first + lanes).contains(&k) { Dual::seed(x[k], k - first) } else { Dual::cst(x[k]) };
            }
            if !gradient_in(chain, &self.q, &self.p, &mut self.w) {
                return false;
            }
            for l in 0..lanes {
                let c = first + l;
                for i in 0..n {
                    out[i + c * d] = self.w.grad_q[i].eps[l];
                    // ∂²H/∂pᵢ∂q_c, and the same number at (q_c, pᵢ)
                    let m = self.w.v[i].eps[l];
                    out[(n + i) + c * d] = m;
                    out[c + (n + i) * d] = m;
                }
            }
        }
        true
    }
}

/// The dual pass in as few lanes as the joints need: 2, 4, or 8 (several passes beyond).
#[derive(Debug)]
enum Lanes {
    Two(DualScratch<2>),
    Four(DualScratch<4>),
    Eight(DualScratch<LANES>),
}

/// The buffers of both scalars (one evaluation at a time; the lock is never contended in a
/// simulation, which evaluates the energy from one thread).
#[derive(Debug)]
struct Scratch {
    f: Work<f64>,
    d: Lanes,
    col: Vec<f64>,
    unit: Vec<f64>,
}

/// `H(q, p) = ½ pᵀ M(q)⁻¹ p + V(q)` of a chain.
#[derive(Debug)]
pub struct ArmEnergy {
    chain: Arc<Chain>,
    scratch: Mutex<Scratch>,
}

impl ArmEnergy {
    /// The energy of `chain` (validated).
    pub fn new(chain: Arc<Chain>) -> Self {
        let n = chain.dof();
        let d = match n {
            0..=2 => Lanes::Two(DualScratch::new(n)),
            3..=4 => Lanes::Four(DualScratch::new(n)),
            _ => Lanes::Eight(DualScratch::new(n)),
        };
        let scratch = Scratch { f: Work::new(n), d, col: vec![0.0; n], unit: vec![0.0; n] };
        Self { chain, scratch: Mutex::new(scratch) }
    }

    /// The chain.
    pub fn chain(&self) -> &Arc<Chain> {
        &self.chain
    }

    /// `(kinetic, potential)` energy at `x`; `None` where `M(q)` is not positive definite.
    pub fn kinetic_and_potential(&self, x: &[f64]) -> Option<(f64, f64)> {
        let n = self.chain.dof();
        self.with_velocities(x, |w, v| {
            let t = 0.5 * x[n..2 * n].iter().zip(v).map(|(p, v)| p * v).sum::<f64>();
            (t, dynamics::potential(&self.chain, w))
        })
    }

    /// The joint velocities `q̇ = M(q)⁻¹ p` at `x` into `out`; false where `M(q)` is not
    /// positive definite.
    pub fn velocities(&self, x: &[f64], out: &mut [f64]) -> bool {
        self.with_velocities(x, |_, v| out.copy_from_slice(v)).is_some()
    }

    /// `f` of the kinematics at `q` and the velocities `M(q)⁻¹ p` of `x = (q, p)`; `None` where
    /// `M(q)` is not positive definite.
    fn with_velocities<R>(&self, x: &[f64], f: impl FnOnce(&Work<f64>, &[f64]) -> R) -> Option<R> {
        let n = self.chain.dof();
        let mut s = self.scratch.lock().unwrap_or_else(PoisonError::into_inner);
        let w = &mut s.f;
        dynamics::kinematics(&self.chain, &x[..n], w);
        dynamics::mass_matrix(&self.chain, w);
        if !dynamics::factor(w) {
            return None;
        }
        let mut v = std::mem::take(&mut w.v);
        dynamics::solve(w, &x[n..2 * n], &mut v);
        let r = f(w, &v);
        w.v = v;
        Some(r)
    }

    /// `M(q)` by rows.
    pub fn mass_matrix(&self, q: &[f64]) -> Vec<f64> {
        let mut s = self.scratch.lock().unwrap_or_else(PoisonError::into_inner);
        dynamics::kinematics(&self.chain, q, &mut s.f);
        dynamics::mass_matrix(&self.chain, &mut s.f);
        s.f.mass.clone()
    }

    /// The tip's position and Jacobian (by rows) at `q`.
    pub fn tip(&self, q: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut s = self.scratch.lock().unwrap_or_else(PoisonError::into_inner);
        dynamics::tip_at(&self.chain, q, &mut s.f)
    }
}

/// The `d × d` matrix `m` (column-major) made exactly symmetric: each pair of entries replaced by
/// their mean (a Hessian by dual numbers is symmetric only up to round-off).
pub(super) fn symmetrize(m: &mut [f64], d: usize) {
    for i in 0..d {
        for j in 0..i {
            let mean = 0.5 * (m[i + j * d] + m[j + i * d]);
            m[i + j * d] = mean;
            m[j + i * d] = mean;
        }
    }
}

/// The gradient at `(q, p)` in `w` (`w.grad_q`, `w.v`); false where `M(q)` is singular.
fn gradient_in<S: Real>(chain: &Chain, q: &[S], p: &[S], w: &mut Work<S>) -> bool {
    dynamics::kinematics(chain, q, w);
    dynamics::mass_matrix(chain, w);
    if !dynamics::factor(w) {
        return false;
    }
    let mut v = std::mem::take(&mut w.v);
    dynamics::solve(w, p, &mut v);
    w.v = v;
    dynamics::gradient_q(chain, w);
    true
}

impl Hamiltonian for ArmEnergy {
    fn dim(&self) -> usize {
        2 * self.chain.dof()
    }

    fn energy(&self, x: &[f64]) -> f64 {
        // a singular mass matrix (never, for positive masses and inertias) reads as no energy
        // rather than a panic; the ledger and the bounds check would show it
        self.kinetic_and_potential(x).map_or(f64::NAN, |(t, v)| t + v)
    }

    fn energy_and_scale(&self, x: &[f64]) -> (f64, f64) {
        // energy moves between T and V while T + V stays put (near 0 for an arm released at
        // rest from where V = 0): the round-off of each step's balance scales with both
        self.kinetic_and_potential(x).map_or((f64::NAN, f64::NAN), |(t, v)| (t + v, t.abs() + v.abs()))
    }

    fn gradient(&self, x: &[f64], out: &mut [f64]) {
        let n = self.chain.dof();
        let mut s = self.scratch.lock().unwrap_or_else(PoisonError::into_inner);
        let w = &mut s.f;
        if gradient_in(&self.chain, &x[..n], &x[n..2 * n], w) {
            out[..n].copy_from_slice(&w.grad_q);
            out[n..2 * n].copy_from_slice(&w.v);
        } else {
            out[..2 * n].fill(f64::NAN);
        }
    }

    fn hessian(&self, x: &[f64], out: &mut [f64]) {
        let n = self.chain.dof();
        let d = 2 * n;
        let s = &mut *self.scratch.lock().unwrap_or_else(PoisonError::into_inner);
        // M⁻¹: the p–p block
        dynamics::kinematics(&self.chain, &x[..n], &mut s.f);
        dynamics::mass_matrix(&self.chain, &mut s.f);
        if !dynamics::factor(&mut s.f) {
            out[..d * d].fill(f64::NAN);
            return;
        }
        for j in 0..n {
            s.unit.fill(0.0);
            s.unit[j] = 1.0;
            dynamics::solve(&s.f, &s.unit, &mut s.col);
            for i in 0..n {
                out[(n + i) + (n + j) * d] = s.col[i];
            }
        }
        // the q columns, by dual numbers
        let ok = match &mut s.d {
            Lanes::Two(l) => l.q_columns(&self.chain, x, out),
            Lanes::Four(l) => l.q_columns(&self.chain, x, out),
            Lanes::Eight(l) => l.q_columns(&self.chain, x, out),
        };
        if !ok {
            out[..d * d].fill(f64::NAN);
            return;
        }
        // the q–q and p–p blocks are symmetric up to round-off: made exactly so
        symmetrize(&mut out[..d * d], d);
    }

    fn validate(&self) -> Result<(), ParameterViolation> {
        Ok(())
    }

    fn period(&self, k: usize) -> Option<f64> {
        let j = self.chain.joints.get(k)?;
        (j.kind == JointKind::Revolute).then_some(std::f64::consts::TAU)
    }

    fn parts(&self) -> Vec<String> {
        vec!["kinetic".into(), "potential".into()]
    }

    fn part_energies(&self, x: &[f64], out: &mut [f64]) {
        let (t, v) = self.kinetic_and_potential(x).unwrap_or((f64::NAN, f64::NAN));
        out[0] = t;
        out[1] = v;
    }

    fn report(&self, x0: &[f64]) -> Vec<String> {
        super::report::lines(&self.chain, x0)
    }

    fn describe(&self) -> String {
        let n = self.chain.dof();
        format!(
            "½ pᵀ M(q)⁻¹ p + V(q): an arm of {n} joint{}, {:.6} kg",
            if n == 1 { "" } else { "s" },
            self.chain.total_mass()
        )
    }
}

/// The arm's kinetic and potential energy as signals (`arm.energy.kinetic`,
/// `arm.energy.potential`: trace columns that split the body's `H`). Inputs: the body's states.
#[derive(Debug)]
pub struct ArmEnergies {
    energy: ArmEnergy,
    inputs: Vec<String>,
}

impl ArmEnergies {
    /// The energies of `chain`, reading the states named `inputs` (positions, then momenta).
    pub fn new(chain: Arc<Chain>, inputs: Vec<String>) -> Self {
        Self { energy: ArmEnergy::new(chain), inputs }
    }
}

impl SignalBlock for ArmEnergies {
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }

    fn outputs(&self) -> Vec<String> {
        vec!["kinetic".into(), "potential".into()]
    }

    fn evaluate(&self, ctx: &SignalContext<'_>, outputs: &mut [f64]) -> Result<(), SignalError> {
        let (t, v) = self
            .energy
            .kinetic_and_potential(ctx.inputs)
            .ok_or_else(|| SignalError::new("the arm's mass matrix is not positive definite"))?;
        outputs[0] = t;
        outputs[1] = v;
        Ok(())
    }
}

/// The arm's joint positions and velocities as signals (`arm.joints.q1`,
/// `arm.joints.q1_velocity`): the velocity is `∂H/∂p = M(q)⁻¹ p`.
#[derive(Debug)]
pub struct ArmJoints {
    energy: ArmEnergy,
    inputs: Vec<String>,
    outputs: Vec<String>,
}

impl ArmJoints {
    /// The joints of `chain`, reading the states named `inputs` (positions, then momenta).
    pub fn new(chain: Arc<Chain>, inputs: Vec<String>) -> Self {
        let names: Vec<String> = chain.joints.iter().map(|j| j.name.clone()).collect();
        let outputs = names.iter().cloned().chain(names.iter().map(|n| format!("{n}_velocity"))).collect();
        Self { energy: ArmEnergy::new(chain), inputs, outputs }
    }
}

impl SignalBlock for ArmJoints {
    fn inputs(&self) -> Vec<String> {
        self.inputs.clone()
    }

    fn outputs(&self) -> Vec<String> {
        self.outputs.clone()
    }

    fn evaluate(&self, ctx: &SignalContext<'_>, outputs: &mut [f64]) -> Result<(), SignalError> {
        let n = self.outputs.len() / 2;
        outputs[..n].copy_from_slice(&ctx.inputs[..n]);
        if !self.energy.velocities(ctx.inputs, &mut outputs[n..2 * n]) {
            return Err(SignalError::new("the arm's mass matrix is not positive definite"));
        }
        Ok(())
    }
}
