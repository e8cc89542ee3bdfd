//! Robot arms: a kinematic tree of rigid links as one port-Hamiltonian element.
//!
//! The arm's states are its joint positions `q` and momenta `p = M(q) q̇`, its energy
//! `H(q, p) = ½ pᵀ M(q)⁻¹ p + V(q)` with `M(q)` from the links' masses, centres of mass and
//! inertia tensors and `V(q)` the links' gravity potential ([`ArmEnergy`]). Compiled, the arm is
//! a part ([`Arm::graph`]):
//!
//! * `body`: a PHS written directly with the canonical structure `q̇ = ∂H/∂p`,
//!   `ṗ = −∂H/∂q + τ`, one port per joint (the torque or force `τⱼ` in, the joint velocity out);
//! * per joint a 1-junction `JOINT_joint` (the joint's velocity) where the part's port `JOINT`
//!   (named after the joint), the body's port and the joint's damping and friction meet, so
//!   that the ledger books each joint's dissipation on its own row;
//! * the block `energy` (unless `energy_columns = false`), whose signals `energy.kinetic` and
//!   `energy.potential` split `H` in the trace;
//! * with `joint_signals = true`, the block `joints`, whose signals `joints.JOINT` and
//!   `joints.JOINT_velocity` are each joint's position and velocity, for a controller to read;
//! * with a tip, the block `tip` (the tip's position and Jacobian `J(q)` from the joint
//!   positions, [`TipKinematics`]) and a configuration-modulated transformer per Jacobian entry
//!   from each joint junction to a 0-junction per tip axis, whose ports `tip_x`, `tip_y`
//!   (`tip_z`) take a force: `ẋ = J(q) q̇`, `τ = J(q)ᵀ F`, power-conserving for every `q`.
//!
//! Every power port of the arm is *free*: left unbonded it takes no torque or force (a free
//! joint, a free tip), so an arm swings under gravity with no bond at all.
//!
//! Why the algorithms are written here rather than taken from a rigid-body crate: the Rust
//! crates that compute `M(q)` (phyz-rigid, featherstone, nabled-dynamics, multibody_dynamics;
//! dynamics-rs has no mass matrix yet) were read for this (their documentation on docs.rs and
//! phyz-rigid's CRBA source, December 2026; none was run): all are young (versions 0.0.x–0.4),
//! work in `f64` with heap matrices per call, and give `M(q)`, RNEA and ABA for a Lagrangian
//! simulation; none gives `∂H/∂q` at fixed momentum, a Hessian, or a generic scalar through
//! which dual numbers could give them. The energy, its gradient (O(n), from the subtrees'
//! momenta), its Hessian and the tip's Jacobian are one generic code path here
//! ([`dynamics`]), allocation-free, tested against independent computations
//! (`tests/it/arms.rs`).
//!
//! The description comes from the model file (the short planar form, `lengths`, `masses`, …:
//! [`Chain::planar`]; or a list of joints in space) or from a URDF file ([`urdf`]). Visual and
//! collision geometry carry no dynamics and are ignored.

pub mod chain;
pub mod compensation;
pub mod dynamics;
pub mod energy;
mod model;
pub mod real;
pub mod report;
pub mod tip;
pub mod urdf;

use std::sync::Arc;

use phs_core::{BondGraph, DirectPhs, Element, ElementId, JunctionKind, Matrix, Measure, Variable};

pub use chain::{Chain, Joint, JointKind, Link, Tip};
pub use compensation::GravityCompensation;
pub use energy::ArmEnergy;
pub use tip::TipKinematics;

pub(crate) use model::TYPES;

use crate::{Damper, Friction, ModulatedTransformer, RotationalDamper};

/// An arm: its chain, each joint's damping and Coulomb friction, and its initial state.
#[derive(Debug, Clone)]
pub struct Arm {
    chain: Arc<Chain>,
    damping: Vec<f64>,
    coulomb: Vec<f64>,
    smoothing: f64,
    q0: Vec<f64>,
    qdot0: Vec<f64>,
    energy_columns: bool,
    joint_signals: bool,
    compensation: bool,
}

/// The name of the momentum state of joint `joint`.
pub fn momentum_name(joint: &str) -> String {
    format!("p_{joint}")
}

impl Arm {
    /// An arm of `chain` at rest at `q = 0`, without damping or friction. Checks the chain.
    pub fn new(mut chain: Chain) -> Result<Self, String> {
        chain.validate()?;
        let n = chain.dof();
        // links may be point masses or thin rods; the joints must still move some inertia: the
        // run's own factor of M(q) at q = 0 must succeed
        let chain = Arc::new(chain);
        let energy = ArmEnergy::new(Arc::clone(&chain));
        let (x, mut v) = (vec![0.0; 2 * n], vec![0.0; n]);
        if !energy.velocities(&x, &mut v) {
            let m = energy.mass_matrix(&x[..n]);
            return Err(format!(
                "the mass matrix M(q) is singular at q = 0: a joint moves no inertia (a link that is a point mass on \
                 its joint's axis: give it a moment of inertia, or move its centre of mass off the axis); M = {m:?}"
            ));
        }
        Ok(Self {
            chain,
            damping: vec![0.0; n],
            coulomb: vec![0.0; n],
            smoothing: 1e-3,
            q0: vec![0.0; n],
            qdot0: vec![0.0; n],
            energy_columns: true,
            joint_signals: false,
            compensation: false,
        })
    }

    /// The chain.
    pub fn chain(&self) -> &Arc<Chain> {
        &self.chain
    }

    /// Starts at joint positions `q0` with joint velocities `qdot0` (`p₀ = M(q₀) q̇₀`).
    pub fn with_initial(mut self, q0: &[f64], qdot0: &[f64]) -> Self {
        self.q0 = q0.to_vec();
        self.qdot0 = qdot0.to_vec();
        self
    }

    /// Viscous damping per joint (N·m·s/rad or N·s/m).
    pub fn with_damping(mut self, b: &[f64]) -> Self {
        self.damping = b.to_vec();
        self
    }

    /// Coulomb friction per joint (N·m or N), smoothed over `smoothing` (rad/s or m/s).
    pub fn with_friction(mut self, coulomb: &[f64], smoothing: f64) -> Self {
        self.coulomb = coulomb.to_vec();
        self.smoothing = smoothing;
        self
    }

    /// With (the default) or without the block `energy`, whose signals `energy.kinetic` and
    /// `energy.potential` split the body's `H` in the trace. It is evaluated wherever the step
    /// evaluates signals (a fifth of a 7-DOF arm's step): leave it out where speed matters.
    pub fn with_energy_columns(mut self, on: bool) -> Self {
        self.energy_columns = on;
        self
    }

    /// With the block `joints`, whose signals `joints.JOINT` and `joints.JOINT_velocity` are
    /// each joint's position and velocity (`∂H/∂p = M(q)⁻¹ p`), for a controller written in
    /// the model file to read (`arm.joints.q1`); without it (the default) the trace is as before.
    pub fn with_joint_signals(mut self, on: bool) -> Self {
        self.joint_signals = on;
        self
    }

    /// With a booked gravity compensation ([`GravityCompensation`], the storage
    /// `gravity_compensation` whose ports meet the joints): gravity's torque cancelled by a
    /// storage `H_g = V_max − V(q) ≥ 0`, so a controller moves the arm as if it weighed nothing
    /// and the ledger books what the compensation gives and takes. Revolute joints only: an
    /// error names the first prismatic joint.
    pub fn with_gravity_compensation(mut self, on: bool) -> Result<Self, String> {
        if on {
            GravityCompensation::new(Arc::clone(&self.chain))?;
        }
        self.compensation = on;
        Ok(self)
    }

    /// The energy.
    pub fn energy(&self) -> ArmEnergy {
        ArmEnergy::new(Arc::clone(&self.chain))
    }

    /// The initial state `(q₀, M(q₀) q̇₀)`.
    pub fn initial_state(&self) -> Vec<f64> {
        let n = self.chain.dof();
        let m = self.energy().mass_matrix(&self.q0);
        let p0 = (0..n).map(|i| (0..n).map(|j| m[i * n + j] * self.qdot0[j]).sum::<f64>());
        self.q0.iter().copied().chain(p0).collect()
    }

    /// The body's states: the joints' positions (named after the joints), then their momenta.
    pub fn body_states(&self) -> Vec<String> {
        let mut states: Vec<String> = self.chain.joints.iter().map(|j| j.name.clone()).collect();
        states.extend(self.chain.joints.iter().map(|j| momentum_name(&j.name)));
        states
    }

    /// The body: `J = [[0, I], [−I, 0]]`, `R = 0`, a port per joint driving its momentum.
    pub fn body(&self) -> phs_core::Result<DirectPhs> {
        let n = self.chain.dof();
        let states = self.body_states();
        let names: Vec<&str> = states.iter().map(String::as_str).collect();
        let mut rows = vec![vec![0.0; 2 * n]; 2 * n];
        for i in 0..n {
            rows[i][n + i] = 1.0;
            rows[n + i][i] = -1.0;
        }
        let rows: Vec<&[f64]> = rows.iter().map(Vec::as_slice).collect();
        let mut b = DirectPhs::builder(&names, self.energy()).interconnection(Matrix::from_rows(&rows));
        let mut column = vec![0.0; 2 * n];
        for (i, j) in self.chain.joints.iter().enumerate() {
            column.fill(0.0);
            column[n + i] = 1.0;
            b = b.port(&j.name, Variable::Effort, &column);
        }
        b.initial(&self.initial_state()).build("body")
    }

    /// The part: the body, the joints' junctions, dampers and friction, the tip.
    pub fn graph(&self) -> phs_core::Result<BondGraph> {
        let n = self.chain.dof();
        for (what, v) in
            [("damping", &self.damping), ("friction", &self.coulomb), ("initial", &self.q0), ("velocity", &self.qdot0)]
        {
            if v.len() != n {
                return Err(phs_core::PhsError::DimensionMismatch {
                    what: format!("the arm's {what}"),
                    expected: n,
                    found: v.len(),
                });
            }
        }
        let mut g = BondGraph::new();
        let body = g.add_direct("body", self.body()?)?;
        let mut junctions = Vec::with_capacity(n);
        for (i, j) in self.chain.joints.iter().enumerate() {
            let port = g.add_free_port(&j.name, Variable::Effort)?;
            let junction = g.add(&format!("{}_joint", j.name), Element::junction(JunctionKind::One))?;
            g.bond(port, junction)?;
            g.bond(junction, g.port_named(body, &j.name)?)?;
            let (b, c) = (self.damping[i], self.coulomb[i]);
            if c != 0.0 {
                let f = g.add(&format!("{}_friction", j.name), Friction::new(b, c, self.smoothing))?;
                g.bond(junction, f)?;
            } else if b != 0.0 {
                let name = format!("{}_damping", j.name);
                let d = match j.kind {
                    JointKind::Revolute => g.add(&name, RotationalDamper::new(b))?,
                    JointKind::Prismatic => g.add(&name, Damper::new(b))?,
                };
                g.bond(junction, d)?;
            }
            junctions.push(junction);
        }
        if self.compensation {
            let energy = GravityCompensation::new(Arc::clone(&self.chain)).map_err(|requirement| {
                phs_core::PhsError::NonPhysicalParameter {
                    element: "gravity_compensation".into(),
                    parameter: "joints".into(),
                    value: f64::NAN,
                    requirement,
                    field: Some("gravity_compensation".into()),
                }
            })?;
            let names: Vec<&str> = self.chain.joints.iter().map(|j| j.name.as_str()).collect();
            let mut b = DirectPhs::builder(&names, energy);
            let mut column = vec![0.0; n];
            for (k, name) in names.iter().enumerate() {
                column.fill(0.0);
                column[k] = 1.0;
                // a C-field: each port takes its joint's velocity
                b = b.port(name, Variable::Flow, &column);
            }
            let comp = g.add_direct("gravity_compensation", b.initial(&self.q0).build("gravity_compensation")?)?;
            for (j, &junction) in self.chain.joints.iter().zip(&junctions) {
                g.bond(junction, g.port_named(comp, &j.name)?)?;
            }
        }
        if self.energy_columns {
            let states: Vec<String> = self.body_states();
            let energies = g.add_block("energy", energy::ArmEnergies::new(Arc::clone(&self.chain), states.clone()))?;
            for (k, s) in states.iter().enumerate() {
                g.link(Measure::state_k(body, k), energies, s)?;
            }
        }
        if self.joint_signals {
            let states: Vec<String> = self.body_states();
            let joints = g.add_block("joints", energy::ArmJoints::new(Arc::clone(&self.chain), states.clone()))?;
            for (k, s) in states.iter().enumerate() {
                g.link(Measure::state_k(body, k), joints, s)?;
            }
        }
        if let Some(t) = &self.chain.tip {
            let block = g.add_block("tip", TipKinematics::new(Arc::clone(&self.chain)))?;
            for (i, j) in self.chain.joints.iter().enumerate() {
                g.link(Measure::state_k(body, i), block, &j.name)?;
            }
            // the joints the tip's position depends on
            let mut path = vec![false; n];
            for i in self.chain.path(t.joint) {
                path[i] = true;
            }
            for &axis in &t.axes {
                let name = format!("tip_{}", tip::AXES[axis]);
                let port = g.add_free_port(&name, Variable::Effort)?;
                let sum = g.add(&format!("{name}_junction"), Element::junction(JunctionKind::Zero))?;
                g.bond(sum, port)?;
                for (i, j) in self.chain.joints.iter().enumerate().filter(|(i, _)| path[*i]) {
                    let entry = tip::entry_name(axis, &j.name);
                    let mtf = g.add(&format!("{entry}_mtf"), ModulatedTransformer)?;
                    g.link(Measure::output(block, &entry), mtf, "ratio")?;
                    g.bond(junctions[i], mtf.port(0))?;
                    g.bond(mtf.port(1), sum)?;
                }
            }
        }
        Ok(g)
    }

    /// Adds the arm to `g` as the part `name`.
    pub fn add_to(&self, g: &mut BondGraph, name: &str) -> phs_core::Result<ElementId> {
        let sub = self.graph()?;
        g.add_subsystem(name, sub)
    }
}

#[cfg(test)]
mod tests;
