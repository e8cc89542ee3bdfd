//! Allocation-free evaluation of a compiled system.
//!
//! One evaluation has two halves, which the integrators call separately:
//!
//! 1. [`Phs::update`] at an evaluation point `(t, x)`: `z = ∇H(x)`, the signal blocks in
//!    dependency order, the runtime-filled matrix entries, the inputs `u`, and the values of the
//!    structure `S(m)`;
//! 2. [`Phs::flow_inplace`] for a co-energy vector `z` (by default `∇H(x)` from step 1, or e.g.
//!    a discrete gradient): the resistive ports (with their algebraic loops, by Newton) and the
//!    state rates `ẋ`.
//!
//! [`Phs::rhs`] does both. All buffers live in the [`Workspace`].

use super::{BlockSelection, Gradient, InputDrive, Phs, ResistiveForm};
use crate::error::{PhsError, Result};
use crate::linalg::DenseLu;

/// Scratch space of one compiled system; create with [`Phs::workspace`] and reuse.
#[derive(Debug, Clone)]
pub struct Workspace {
    /// [z | ζ | u]
    pub(crate) v: Vec<f64>,
    pub(crate) w: Vec<f64>,
    pub(crate) slope: Vec<f64>,
    pub(crate) atoms: Vec<f64>,
    pub(crate) s_vals: Vec<f64>,
    pub(crate) r_vals: Vec<f64>,
    pub(crate) external: Vec<f64>,
    /// The values of the system's signal inputs ([`Phs::signal_inputs`])
    pub(crate) signal_in: Vec<f64>,
    pub(crate) y: Vec<f64>,
    pub(super) block_in: Vec<f64>,
    mbuf: Vec<f64>,
    /// Scratch of the check of a state-dependent `R` (`n × n` of the largest such direct PHS).
    r_dense: Vec<f64>,
    loop_lu: DenseLu,
    loop_rhs: Vec<f64>,
    n: usize,
    nr: usize,
    n_signals: usize,
    time: f64,
}

impl Workspace {
    /// The co-energies `z` used by the last [`Phs::flow_inplace`].
    pub fn co_energy(&self) -> &[f64] {
        &self.v[..self.n]
    }
    /// The co-energies for a caller that computes them itself, for
    /// [`Phs::flow_inplace`]`(None, …)` to read, instead of handing them over (and having them
    /// copied in): an integrator that forms the midpoint and its co-energy in one pass.
    pub fn co_energy_mut(&mut self) -> &mut [f64] {
        &mut self.v[..self.n]
    }
    /// Resistor outputs `ζ` (efforts in resistance form, flows in conductance form).
    pub fn resistor_outputs(&self) -> &[f64] {
        &self.v[self.n..self.n + self.nr]
    }
    /// Resistor inputs `w`; the power dissipated by resistor k is `ζₖ wₖ`.
    pub fn resistor_inputs(&self) -> &[f64] {
        &self.w
    }
    /// The inputs `u` at the last update.
    pub fn inputs(&self) -> &[f64] {
        &self.v[self.n + self.nr..]
    }
    /// The outputs `y` from the last [`Phs::outputs_inplace`].
    pub fn outputs(&self) -> &[f64] {
        &self.y
    }
    /// The signals (block outputs) at the last update.
    pub fn signals(&self) -> &[f64] {
        &self.atoms[..self.n_signals]
    }
    /// Sets an externally driven input (an open port of the compiled system).
    pub fn set_external(&mut self, input: usize, value: f64) {
        self.external[input] = value;
    }
    /// Sets the system's signal input `k` (in the order of [`Phs::signal_inputs`]); it holds
    /// until set again. An index past the last is ignored.
    pub fn set_signal_input(&mut self, k: usize, value: f64) {
        if let Some(v) = self.signal_in.get_mut(k) {
            *v = value;
        }
    }
    /// Time of the last update.
    pub fn time(&self) -> f64 {
        self.time
    }
}

/// Power terms of one evaluation: `stored = zᵀẋ`, `dissipated = ζᵀw + zᵀR_d z`, `supplied = uᵀy`;
/// `stored + dissipated − supplied` is zero up to round-off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerBalance {
    /// Power into storage.
    pub stored: f64,
    /// Power into resistive elements.
    pub dissipated: f64,
    /// Power supplied through the inputs.
    pub supplied: f64,
}

impl PowerBalance {
    /// `stored + dissipated − supplied`.
    pub fn residual(&self) -> f64 {
        self.stored + self.dissipated - self.supplied
    }
}

impl Phs {
    /// A workspace for this system.
    pub fn workspace(&self) -> Workspace {
        let n = self.n_states();
        let nr = self.resistors.len();
        let ni = self.inputs.len();
        let max_in = self.blocks.iter().map(|b| b.inputs.len()).max().unwrap_or(0);
        let max_m = self
            .resistors
            .iter()
            .map(|r| r.signals.len())
            .chain(self.directs.iter().map(|d| d.signals.len()))
            .max()
            .unwrap_or(0);
        let nk = self.loop_set.len();
        let mut ws = Workspace {
            v: vec![0.0; n + nr + ni],
            w: vec![0.0; nr],
            slope: vec![0.0; nr],
            atoms: vec![0.0; self.n_atoms],
            s_vals: vec![0.0; self.s.nnz()],
            r_vals: vec![0.0; self.r_direct.nnz()],
            external: vec![0.0; ni],
            signal_in: self.blocks.iter().filter_map(|b| b.block.open_input()).collect(),
            y: vec![0.0; ni],
            block_in: vec![0.0; max_in],
            mbuf: vec![0.0; max_m],
            r_dense: vec![
                0.0;
                self.directs
                    .iter()
                    .filter(|d| d.dissipation.is_some())
                    .map(|d| d.states.len().pow(2))
                    .max()
                    .unwrap_or(0)
            ],
            loop_lu: DenseLu::new(nk),
            loop_rhs: vec![0.0; nk],
            n,
            nr,
            time: 0.0,
            n_signals: self.signal_names.len(),
        };
        // every entry once (an update recomputes only those that depend on an atom)
        self.s.eval(&ws.atoms, &mut ws.s_vals);
        if let Some(c) = &self.linear_resistors {
            // constant slopes: set once here, not at every evaluation
            ws.slope.copy_from_slice(c);
        }
        self.r_direct.eval(&ws.atoms, &mut ws.r_vals);
        ws
    }

    /// Prepares an evaluation at `(t, x)`: `z = ∇H(x)`, signals, inputs and the structure.
    /// `block_state` is the blocks' discrete state ([`Phs::initial_block_state`]).
    pub fn update(&self, t: f64, x: &[f64], block_state: &[f64], ws: &mut Workspace) -> Result<()> {
        self.update_with(t, x, block_state, BlockSelection::All, ws, true)
    }

    /// Sets the inputs `u` at time `t` and nothing else, when that is all an update would
    /// change besides `∇H` (no signal blocks, no direct PHS matrices, constant structure).
    /// Returns false, doing nothing, otherwise: then call [`update`](Self::update).
    pub fn update_inputs(&self, t: f64, ws: &mut Workspace) -> bool {
        if !(self.blocks.is_empty() && self.directs.is_empty() && self.s.is_constant() && self.r_direct.is_constant()) {
            return false;
        }
        ws.time = t;
        self.set_inputs(t, ws);
        true
    }

    fn set_inputs(&self, t: f64, ws: &mut Workspace) {
        let uoff = self.n_states() + self.resistors.len();
        for (j, inp) in self.inputs.iter().enumerate() {
            ws.v[uoff + j] = match &inp.drive {
                InputDrive::Time(f) => f.value(t),
                InputDrive::External | InputDrive::Multiplier => ws.external[j],
                InputDrive::Signal(s) => ws.atoms[*s],
            };
        }
    }

    /// Like [`update`](Self::update) but evaluates only the selected blocks; the others keep
    /// their outputs from the last evaluation (a zero-order hold: the simulation loop passes
    /// the continuous blocks between samples). With [`Gradient::IfMeasured`] it leaves out
    /// `∇H(x)` unless a block measures a co-energy ([`measures_co_energy`](Self::measures_co_energy)):
    /// for a caller that hands its own co-energy to [`flow_inplace`](Self::flow_inplace) (a
    /// discrete gradient).
    pub fn update_selected(
        &self,
        t: f64,
        x: &[f64],
        block_state: &[f64],
        which: BlockSelection<'_>,
        gradient: Gradient,
        ws: &mut Workspace,
    ) -> Result<()> {
        let compute = matches!(gradient, Gradient::Compute) || self.measures_co_energy();
        self.update_with(t, x, block_state, which, ws, compute)
    }

    /// True when some signal block reads a measurement (whose value involves the co-energy
    /// `∇H(x)` of the evaluation point).
    pub fn measures_co_energy(&self) -> bool {
        self.measures_co_energy
    }

    /// The update, with `∇H(x)` into the workspace when `co_energy`.
    fn update_with(
        &self,
        t: f64,
        x: &[f64],
        block_state: &[f64],
        which: BlockSelection<'_>,
        ws: &mut Workspace,
        co_energy: bool,
    ) -> Result<()> {
        let n = self.n_states();
        debug_assert_eq!(x.len(), n);
        ws.time = t;
        if co_energy {
            self.gradient_inplace(x, &mut ws.v[..n]);
        }
        self.set_inputs(t, ws);
        self.fill_direct(x, ws, false)?;
        for &bi in &self.block_order {
            if which.includes(bi) {
                self.eval_block(bi, t, x, block_state, ws)?;
            }
        }
        self.finish_update(x, ws)
    }

    fn finish_update(&self, x: &[f64], ws: &mut Workspace) -> Result<()> {
        self.fill_direct(x, ws, true)?;
        if !self.s.is_constant() {
            self.s.eval_varying(&ws.atoms, &mut ws.s_vals);
        }
        if !self.r_direct.is_constant() {
            self.r_direct.eval_varying(&ws.atoms, &mut ws.r_vals);
        }
        Ok(())
    }

    pub(super) fn fill_direct(&self, x: &[f64], ws: &mut Workspace, modulated: bool) -> Result<()> {
        for d in &self.directs {
            if d.signals.is_empty() == modulated {
                continue;
            }
            for (k, &s) in d.signals.iter().enumerate() {
                ws.mbuf[k] = ws.atoms[s];
            }
            for (f, (base, mat)) in d.fills.iter().enumerate() {
                if let crate::direct::Matrix::Function { pattern, fill, .. } = mat {
                    let vals = &mut ws.atoms[*base..*base + pattern.len()];
                    fill(&x[d.states.clone()], &ws.mbuf[..d.signals.len()], vals);
                    if let Some(k) = vals.iter().position(|v| !v.is_finite()) {
                        let (i, j) = pattern[k];
                        return Err(PhsError::NonFinite {
                            element: d.element.to_string(),
                            what: format!("matrix entry ({i},{j})"),
                        });
                    }
                    if d.dissipation == Some(f) {
                        super::psd::check_dissipation(&d.element, d.states.len(), pattern, vals, &mut ws.r_dense)
                            .map_err(|e| super::psd::at_state(e, self, d, x))?;
                    }
                }
            }
        }
        Ok(())
    }

    /// State rates `ẋ` for the co-energies `z` (or, with `None`, for `∇H(x)` of the last
    /// [`update`](Self::update)), solving the resistive ports on the way.
    pub fn flow_inplace(&self, z: Option<&[f64]>, ws: &mut Workspace, xdot: &mut [f64]) -> Result<()> {
        let n = self.n_states();
        if let Some(z) = z {
            ws.v[..n].copy_from_slice(z);
        }
        self.solve_resistive(ws)?;
        self.s.rows_dot(0, &ws.s_vals, &ws.v, &mut xdot[..n]);
        if self.r_direct.nnz() > 0 {
            for (i, xd) in xdot.iter_mut().enumerate().take(n) {
                *xd -= self.r_direct.row_dot(i, &ws.r_vals, &ws.v[..n]);
            }
        }
        Ok(())
    }

    /// The outputs `y` for the last [`flow_inplace`](Self::flow_inplace), into the workspace.
    #[inline]
    pub fn outputs_inplace(&self, ws: &mut Workspace) {
        let off = self.n_states() + self.resistors.len();
        let ni = self.inputs.len();
        self.s.rows_dot(off, &ws.s_vals, &ws.v, &mut ws.y[..ni]);
    }

    /// `ẋ = f(t, x)`: [`update`](Self::update) then [`flow_inplace`](Self::flow_inplace).
    pub fn rhs(&self, t: f64, x: &[f64], block_state: &[f64], ws: &mut Workspace, xdot: &mut [f64]) -> Result<()> {
        self.update(t, x, block_state, ws)?;
        self.flow_inplace(None, ws, xdot)
    }

    /// Power terms of the last evaluation (`xdot` from [`flow_inplace`](Self::flow_inplace)).
    pub fn power_balance(&self, ws: &mut Workspace, xdot: &[f64]) -> PowerBalance {
        let n = self.n_states();
        self.outputs_inplace(ws);
        let z = &ws.v[..n];
        let stored = z.iter().zip(xdot).map(|(a, b)| a * b).sum();
        let mut dissipated: f64 = ws.resistor_outputs().iter().zip(&ws.w).map(|(a, b)| a * b).sum();
        for i in 0..n {
            dissipated += z[i] * self.r_direct.row_dot(i, &ws.r_vals, z);
        }
        let supplied = ws.inputs().iter().zip(&ws.y).map(|(a, b)| a * b).sum();
        PowerBalance { stored, dissipated, supplied }
    }

    /// Power into each two-port (TF, GY, MTF, MGY) through its port 0 and port 1 for the last
    /// [`flow_inplace`](Self::flow_inplace): `out[2k]`, `out[2k+1]` for element k of
    /// [`two_port_elements`](Self::two_port_elements). The two sum to zero (a two-port routes
    /// power, it never stores or makes it); `out[2k]` is the power it carries.
    #[inline]
    pub fn two_port_powers_inplace(&self, ws: &Workspace, out: &mut [f64]) {
        for k in 0..self.two_ports.len() {
            let r = 4 * k;
            let v = |row| self.probe.row_dot_atoms(row, &ws.atoms, &ws.v);
            out[2 * k] = v(r) * v(r + 1);
            out[2 * k + 1] = v(r + 2) * v(r + 3);
        }
    }

    /// Power into each embedded subsystem through each of its ports (in the order of
    /// [`subsystem_ports`](Self::subsystem_ports)) for the last
    /// [`flow_inplace`](Self::flow_inplace).
    #[inline]
    pub fn boundary_powers_inplace(&self, ws: &Workspace, out: &mut [f64]) {
        let off = 4 * self.two_ports.len();
        for k in 0..self.boundary.len() {
            let r = off + 2 * k;
            out[k] = self.probe.row_dot_atoms(r, &ws.atoms, &ws.v) * self.probe.row_dot_atoms(r + 1, &ws.atoms, &ws.v);
        }
    }

    /// Power dissipated by each dissipator ([`dissipator_names`](Self::dissipator_names)) for
    /// the last [`flow_inplace`](Self::flow_inplace): `ζₖ wₖ` for each resistive port, then
    /// `z_bᵀ (R z)_b` for each direct PHS with a dissipation matrix.
    pub fn dissipation_inplace(&self, ws: &Workspace, out: &mut [f64]) {
        let out = &mut out[..self.resistors.len() + self.directs.len()];
        self.for_each_dissipation(ws, |k, p| out[k] = p);
    }

    /// Like [`dissipation_inplace`](Self::dissipation_inplace), handing each dissipator's power
    /// to `put(k, p)` in order: a caller that books energies does so in the same pass.
    #[inline]
    pub fn for_each_dissipation(&self, ws: &Workspace, mut put: impl FnMut(usize, f64)) {
        let n = self.n_states();
        let nr = self.resistors.len();
        for (k, (&zeta, &w)) in ws.v[n..n + nr].iter().zip(&ws.w[..nr]).enumerate() {
            put(k, zeta * w);
        }
        for (d, slot) in self.directs.iter().enumerate() {
            let mut p = 0.0;
            for i in slot.states.clone() {
                p += ws.v[i] * self.r_direct.row_dot(i, &ws.r_vals, &ws.v[..n]);
            }
            put(nr + d, p);
        }
    }

    fn law_eval(&self, k: usize, w: f64, ws: &mut Workspace) -> (f64, f64) {
        let r = &self.resistors[k];
        if let Some(c) = r.linear {
            return (c * w, c);
        }
        for (i, &s) in r.signals.iter().enumerate() {
            ws.mbuf[i] = ws.atoms[s];
        }
        let m = &ws.mbuf[..r.signals.len()];
        match r.form {
            ResistiveForm::Resistance => r.law.effort(w, m),
            ResistiveForm::Conductance => r.law.flow(w, m),
        }
    }

    fn solve_resistive(&self, ws: &mut Workspace) -> Result<()> {
        let n = self.n_states();
        let nr = self.resistors.len();
        if let Some(c) = &self.linear_resistors {
            // without loops no resistor's input reads another's output: w in one pass
            self.s.rows_dot(n, &ws.s_vals, &ws.v, &mut ws.w[..nr]);
            let (c, w, v) = (&c[..nr], &ws.w[..nr], &mut ws.v[n..n + nr]);
            // 0·v is 0 for a finite v and NaN otherwise: one check for the whole pass, in four
            // lanes (one running sum is a chain of additions as long as the pass); the slopes
            // are the constants the workspace was made with
            let mut probe = [0.0f64; 4];
            let mut k = 0;
            while k < nr {
                for (l, p) in probe.iter_mut().enumerate().take(nr - k) {
                    let zeta = c[k + l] * w[k + l];
                    v[k + l] = zeta;
                    *p += zeta * 0.0;
                }
                k += 4;
            }
            if (probe[0] + probe[1] + probe[2] + probe[3]).is_nan() {
                let k = v.iter().position(|z| !z.is_finite()).expect("a non-finite output");
                return Err(PhsError::NonFinite {
                    element: self.resistors[k].element.to_string(),
                    what: format!("law at input {:e}", w[k]),
                });
            }
            return Ok(());
        }
        let loops = !self.loop_set.is_empty();
        for k in 0..nr {
            if loops && self.loop_pos_of(k).is_some() {
                continue;
            }
            let w = self.s.row_dot(n + k, &ws.s_vals, &ws.v);
            let (zeta, d) = self.law_eval(k, w, ws);
            if !zeta.is_finite() {
                return Err(PhsError::NonFinite {
                    element: self.resistors[k].element.to_string(),
                    what: format!("law at input {w:e}"),
                });
            }
            ws.w[k] = w;
            ws.v[n + k] = zeta;
            ws.slope[k] = d;
        }
        if self.loop_set.is_empty() {
            return Ok(());
        }
        self.solve_loops(ws)
    }

    fn loop_pos_of(&self, k: usize) -> Option<usize> {
        self.loop_set.binary_search(&k).ok()
    }

    /// Newton on the loop equations `w_K = c_K + S_wζ φ(w_K)` with a dense LU of size |K|.
    fn solve_loops(&self, ws: &mut Workspace) -> Result<()> {
        let n = self.n_states();
        let nk = self.loop_set.len();
        let mut residual = f64::INFINITY;
        for iter in 0..60 {
            for a in 0..nk {
                let k = self.loop_set[a];
                let (zeta, d) = self.law_eval(k, ws.w[k], ws);
                ws.v[n + k] = zeta;
                ws.slope[k] = d;
            }
            let mut scale = 0.0f64;
            residual = 0.0;
            let jac = ws.loop_lu.matrix_mut();
            jac.fill(0.0);
            for a in 0..nk {
                let k = self.loop_set[a];
                let row = n + k;
                let target = self.s.row_dot(row, &ws.s_vals, &ws.v);
                let r = ws.w[k] - target;
                ws.loop_rhs[a] = r;
                residual = residual.max(r.abs());
                scale = scale.max(ws.w[k].abs()).max(target.abs());
                jac[a + a * nk] += 1.0;
                for e in self.s.entries(row) {
                    let c = self.s.col(e);
                    if c >= n
                        && c < n + self.resistors.len()
                        && let Some(bp) = self.loop_pos_of(c - n)
                    {
                        jac[a + bp * nk] -= ws.s_vals[e] * ws.slope[c - n];
                    }
                }
            }
            if !residual.is_finite() {
                break;
            }
            if residual <= 1e-14 * scale.max(f64::MIN_POSITIVE) || (iter > 0 && residual == 0.0) {
                return Ok(());
            }
            if !ws.loop_lu.factor() {
                break;
            }
            ws.loop_lu.solve(&mut ws.loop_rhs);
            for a in 0..nk {
                ws.w[self.loop_set[a]] -= ws.loop_rhs[a];
            }
        }
        // the last iterate may be at round-off level without meeting the relative test
        if residual.is_finite() && residual <= 1e-10 * ws.w.iter().fold(1.0f64, |m, v| m.max(v.abs())) {
            return Ok(());
        }
        Err(PhsError::ResistiveLoopDiverged {
            elements: self.loop_set.iter().map(|&k| self.resistors[k].element.to_string()).collect(),
            residual,
            iterations: 60,
        })
    }
}
