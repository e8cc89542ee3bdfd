//! The per-step booking of a run: after every accepted step, the change of the stored energy
//! (summed over the energy blocks), the energies dissipated and supplied (per element, from the
//! stepper's [`StepLedger`]), the routed energy of the two-ports, the subsystems'
//! balances, the largest energy created with respect to every watched set of ports, and the
//! step's residual `ΔH + D − S`.
//!
//! The loop (`simulation.rs`) calls [`Booking::book_step`] once per step and
//! [`Booking::finish`] once at the end; everything the ledger knows comes through here.

use phs_core::{Phs, quadratic_energy};

use super::step::StepLedger;
use super::{
    FlowEntry, FlowTotals, Ledger, PortSetEntry, RoutedEntry, StepTotals, StorageEntry, SubsystemEntry,
    UnboundedStorage,
};
use crate::options::SimulationOptions;
use crate::sums;

/// The ledger of a run being booked, with the running values it is formed from.
pub(crate) struct Booking {
    /// The ledger (its per-element flow entries are written at [`finish`](Self::finish)).
    pub(crate) ledger: Ledger,
    /// The running values of `ledger.dissipators` and `ledger.inputs` (written into them when
    /// the run finishes).
    dissipated: FlowTotals,
    supplied: FlowTotals,
    /// Each energy block's `H_b` at the current state; empty when `H = ½ Σ kᵢ xᵢ²`
    /// ([`Phs::quadratic_diagonal`]), whose blocks' energies are recomputed from the state where
    /// they are needed ([`quadratic_energy`], as the system computes them, so the same numbers,
    /// and no pass writing them at every step; the discrete gradient reads no energies then).
    pub(crate) block_h: Vec<f64>,
    /// The same at the step's new state ([`Phs::block_energies_inplace`]), then summed (as the
    /// initial energy is: [`crate::sums`]) and swapped with `block_h`; empty with `block_h`.
    block_h_new: Vec<f64>,
    /// Each block's round-off scale at the current state and at the new one
    /// ([`Phs::block_energies_and_scales_inplace`]: an arm's `|T| + |V|`), when some block is
    /// a vector one; empty otherwise (the scale is then `|H_b|`).
    block_scale: Vec<f64>,
    block_scale_new: Vec<f64>,
    /// The stored energy at the current state.
    pub(crate) h_now: f64,
    /// The residual of the last step booked (0 before the first).
    pub(crate) last_residual: f64,
    /// The energy dissipated and supplied since the start.
    pub(crate) cum_dissipated: f64,
    pub(crate) cum_supplied: f64,
    /// Keep every step's totals ([`SimulationOptions::ledger_steps`]).
    keep_steps: bool,
    /// The impulse that projected the start onto the constraints, booked as dissipated at the
    /// start (listed after the dissipators when the run finishes).
    impulse: Option<FlowEntry>,
}

impl Booking {
    /// The booking before the first step, at the initial state `x0`.
    pub(crate) fn new(sys: &Phs, opts: &SimulationOptions, x0: &[f64]) -> Self {
        let nb = sys.energy_blocks().len();
        let mut block_h = vec![0.0; nb];
        let mut block_scale = vec![0.0; if sys.has_vector_energy() { nb } else { 0 }];
        if block_scale.is_empty() {
            sys.block_energies_inplace(x0, &mut block_h);
        } else {
            sys.block_energies_and_scales_inplace(x0, &mut block_h, &mut block_scale);
        }
        // summed as every step's energy is, so that a state that does not move rises by zero
        let h0 = sums::sum(block_h.len(), 0.0, |b| block_h[b]);
        let mut ledger = initial_ledger(sys, opts, &block_h, h0);
        for (b, e) in ledger.storage.iter_mut().enumerate() {
            e.parts = part_entries(sys, b, x0);
        }
        if sys.quadratic_diagonal().is_some() {
            block_h = Vec::new();
        }
        let (dissipated, supplied) = (FlowTotals::new(&ledger.dissipators), FlowTotals::new(&ledger.inputs));
        Self {
            ledger,
            dissipated,
            supplied,
            block_h_new: vec![0.0; block_h.len()],
            block_h,
            block_scale_new: vec![0.0; block_scale.len()],
            block_scale,
            h_now: h0,
            last_residual: 0.0,
            cum_dissipated: 0.0,
            cum_supplied: 0.0,
            keep_steps: opts.ledger_steps,
            impulse: None,
        }
    }

    /// Books the projection of the given start `x0` onto the constraints
    /// ([`crate::consistency::project_start`]): the run's initial energy and each storage's are
    /// those of `x0`, and the energy the impulse took is dissipated at the start, under the
    /// constraints' names. The booking itself started from the projected state.
    pub(crate) fn book_projection(&mut self, sys: &Phs, x0: &[f64], p: &crate::consistency::Projection) {
        let mut block_h = vec![0.0; sys.energy_blocks().len()];
        sys.block_energies_inplace(x0, &mut block_h);
        for (e, h) in self.ledger.storage.iter_mut().zip(&block_h) {
            e.initial = *h;
        }
        let h0 = sums::sum(block_h.len(), 0.0, |b| block_h[b]);
        self.ledger.initial_energy = h0;
        self.cum_dissipated = p.loss;
        self.ledger.max_change = (self.h_now - h0).abs();
        self.impulse = Some(FlowEntry {
            name: format!("{} (impulse at the start)", p.names.join(", ")),
            energy: p.loss,
            min_step: p.loss,
            max_cumulative: p.loss,
            moved: p.loss.abs(),
            internal: false,
            constraint: false,
        });
    }

    /// Books step `step` from `x` to `x_new` (ending at `t_next`), whose energies over the step
    /// the stepper left in `lg`; returns the step's residual `ΔH + D − S`, or `None` (booking
    /// nothing) when the new state is not finite.
    pub(crate) fn book_step(
        &mut self,
        sys: &Phs,
        lg: &StepLedger,
        x: &[f64],
        x_new: &[f64],
        step: usize,
        t_next: f64,
    ) -> Option<f64> {
        // the change of the stored energy and the new energy, summed over the blocks (in
        // lanes: `sums`)
        let (stored, h_new, moving);
        if let Some(k) = sys.quadratic_diagonal() {
            // one block per state, in state order, each `H_b` at x and at x' (see `block_h`)
            let (n, x1, x) = (k.len(), &x_new[..k.len()], &x[..k.len()]);
            [stored, h_new, moving] = sums::sum_n(n, 0.0, |i| {
                let (k, x1, x) = (k[i], x1[i], x[i]);
                let (hb, hb0) = (quadratic_energy(k, x1), quadratic_energy(k, x));
                // a block that did not move adds no round-off
                [hb - hb0, hb, if x1 == x { 0.0 } else { hb.abs().max(hb0.abs()) }]
            });
            // a state that is not finite makes its ½ k x² and so the sum not finite (NaN for
            // k = 0): the finiteness check of the state rides along
            if !h_new.is_finite() && x_new.iter().any(|v| !v.is_finite()) {
                return None;
            }
        } else {
            if x_new.iter().any(|v| !v.is_finite()) {
                return None;
            }
            let (new, old) = (&mut self.block_h_new[..], &self.block_h[..]);
            // a block adds round-off when its states moved, even if its energy did not change
            // in its last digit (a field near its equilibrium dissipating 1e-32 J a step of its
            // 0.012 J), and none when they did not
            let blocks = sys.energy_blocks();
            let moved = |b: usize| {
                let r = blocks[b].start..blocks[b].start + blocks[b].len;
                x_new[r.clone()] != x[r]
            };
            if self.block_scale.is_empty() {
                sys.block_energies_inplace(x_new, new);
                [stored, h_new, moving] = sums::sum_n(new.len(), 0.0, |b| {
                    let (n, o) = (new[b], old[b]);
                    [n - o, n, if moved(b) { n.abs().max(o.abs()) } else { 0.0 }]
                });
            } else {
                // a vector block's scale is not its |H_b| (an arm's |T| + |V|)
                let (scale, scale_old) = (&mut self.block_scale_new[..], &self.block_scale[..]);
                sys.block_energies_and_scales_inplace(x_new, new, scale);
                [stored, h_new, moving] = sums::sum_n(new.len(), 0.0, |b| {
                    let (n, o) = (new[b], old[b]);
                    [n - o, n, if moved(b) { scale[b].max(scale_old[b]) } else { 0.0 }]
                });
                std::mem::swap(&mut self.block_scale, &mut self.block_scale_new);
            }
            std::mem::swap(&mut self.block_h, &mut self.block_h_new);
        }
        // the step's totals, summed as the running values are booked
        let (d, s) = (self.dissipated.add(&lg.dissipated), self.supplied.add(&lg.supplied));
        let residual = stored + d - s;
        // no state moved in its last digit, yet energy was booked (a system a digit from its
        // equilibrium, whose increments `h f` round away): what the step booked is round-off
        // of the whole stored energy
        let moving = if moving == 0.0 && (d != 0.0 || s != 0.0) {
            if self.block_scale.is_empty() {
                self.block_h.iter().map(|h| h.abs()).sum::<f64>().max(h_new.abs())
            } else {
                self.block_scale.iter().sum()
            }
        } else {
            moving
        };
        self.last_residual = residual;
        let l = &mut self.ledger;
        for (k, e) in l.two_ports.iter_mut().enumerate() {
            e.routed += lg.routed[k];
            e.net += lg.routed_net[k];
            e.max_step_net = e.max_step_net.max(lg.routed_net[k].abs());
            e.through += lg.routed[k].abs();
        }
        for sub in l.subsystems.iter_mut() {
            let mut supplied = 0.0;
            for (e, &p) in sub.through.iter_mut().zip(&sub.ports) {
                e.supplied += lg.boundary[p];
                supplied += lg.boundary[p];
                sub.moved += lg.boundary[p].abs();
            }
            sub.supplied += supplied;
            sub.dissipated += sub.dissipators.iter().map(|&i| lg.dissipated[i]).sum::<f64>();
            let hs: f64 = sub.blocks.iter().map(|&b| block_energy(sys, &self.block_h, x_new, b)).sum();
            sub.stored_change = hs - sub.h0;
            sub.max_created = sub.max_created.max(sub.stored_change - sub.supplied);
        }
        self.h_now = h_new;
        self.cum_dissipated += d;
        self.cum_supplied += s;
        let at = Some((step, t_next));
        let rise = h_new - l.initial_energy;
        l.max_energy = l.max_energy.max(h_new);
        l.max_change = l.max_change.max(rise.abs());
        l.noise_scale = l.noise_scale.max(moving);
        if !(residual.is_finite() && h_new.is_finite()) && l.non_finite_at.is_none() {
            l.non_finite_at = Some((step, t_next));
        }
        if rise > l.max_rise {
            l.max_rise = rise;
            l.rise_at = at;
        }
        let created = rise - self.cum_supplied;
        if created > l.max_created {
            l.max_created = created;
            l.created_at = at;
        }
        for set in l.port_sets.iter_mut() {
            set.supplied += set.inputs.iter().map(|&i| lg.supplied[i]).sum::<f64>();
            let c = rise - set.supplied;
            if c > set.max_created {
                set.max_created = c;
                set.created_at = at;
            }
        }
        let totals = StepTotals { t: t_next, stored, dissipated: d, supplied: s, residual };
        // a residual that is not finite is the worst there is (NaN compares false)
        if l.worst
            .is_none_or(|(_, w)| w.residual.is_finite() && (residual.is_nan() || residual.abs() > w.residual.abs()))
        {
            l.worst = Some((step, totals));
        }
        l.n_steps += 1;
        if self.keep_steps {
            l.steps.push(totals);
        }
        Some(residual)
    }

    /// The ledger at the end of the run, at the final state `x`: each storage's last energy and
    /// the running per-element values written into the entries.
    pub(crate) fn finish(&mut self, sys: &Phs, x: &[f64]) {
        for (b, e) in self.ledger.storage.iter_mut().enumerate() {
            e.last = block_energy(sys, &self.block_h, x, b);
            for (p, last) in e.parts.iter_mut().zip(part_entries(sys, b, x)) {
                p.last = last.last;
            }
        }
        self.dissipated.write_into(&mut self.ledger.dissipators);
        self.supplied.write_into(&mut self.ledger.inputs);
        if let Some(e) = self.impulse.take() {
            self.ledger.dissipators.push(e);
        }
    }
}

/// The parts of energy block `b` at `x` (as both the start and the end), when its law names
/// them; evaluated at the start and the end of a run only, never per step.
fn part_entries(sys: &Phs, b: usize, x: &[f64]) -> Vec<super::PartEntry> {
    let Some(block) = sys.energy_blocks().get(b) else { return Vec::new() };
    let phs_core::EnergyLaw::Vector(h) = &block.law else { return Vec::new() };
    let names = h.parts();
    if names.is_empty() {
        return Vec::new();
    }
    let mut values = vec![0.0; names.len()];
    h.part_energies(&x[block.start..block.start + block.len], &mut values);
    names.into_iter().zip(values).map(|(name, v)| super::PartEntry { name, initial: v, last: v }).collect()
}

/// Energy block `b`'s `H_b` at `x`, of which `block_h` holds the blocks' energies unless `H` is
/// quadratic and diagonal (see `Booking::block_h`).
fn block_energy(sys: &Phs, block_h: &[f64], x: &[f64], b: usize) -> f64 {
    match sys.quadratic_diagonal() {
        Some(k) => quadratic_energy(k[b], x[b]),
        None => block_h[b],
    }
}

/// The ledger before the first step.
fn initial_ledger(sys: &Phs, opts: &SimulationOptions, block_h: &[f64], h0: f64) -> Ledger {
    let dissipators = sys.dissipator_names();
    // one entry per embedded instance with power ports, in the order of its first port; its
    // storages and dissipators (nested instances' included) come from the compiler's
    // subsystem table, not from the names
    let mut parts: Vec<_> = sys.subsystems().iter().filter(|s| !s.ports.is_empty()).collect();
    parts.sort_by_key(|s| s.ports.first().map(|p| p.index()));
    let subsystems = parts
        .into_iter()
        .map(|s| {
            let blocks: Vec<usize> = s.energy_blocks.iter().map(|b| b.index()).collect();
            SubsystemEntry {
                instance: s.path.clone(),
                supplied: 0.0,
                stored_change: 0.0,
                dissipated: 0.0,
                max_created: 0.0,
                moved: 0.0,
                through: s
                    .ports
                    .iter()
                    .map(|p| super::PortFlowEntry {
                        port: sys.subsystem_port(*p).map_or_else(String::new, |(_, name)| name.to_owned()),
                        supplied: 0.0,
                    })
                    .collect(),
                h0: blocks.iter().filter_map(|&b| block_h.get(b)).sum(),
                dissipators: s.dissipators.iter().map(|d| d.index()).collect(),
                blocks,
                ports: s.ports.iter().map(|p| p.index()).collect(),
            }
        })
        .collect();
    // min_step starts above every step, so it is the smallest step's energy (∞ before a step)
    let flow = |name: String| FlowEntry {
        name,
        energy: 0.0,
        min_step: f64::INFINITY,
        max_cumulative: 0.0,
        moved: 0.0,
        internal: false,
        constraint: false,
    };
    let mut inputs: Vec<FlowEntry> = sys.inputs().iter().map(|i| flow(i.name.to_string())).collect();
    for ((e, internal), i) in inputs.iter_mut().zip(sys.inputs_driven_by_state()).zip(sys.inputs()) {
        e.internal = internal;
        e.constraint = matches!(i.drive, phs_core::InputDrive::Multiplier);
    }
    // with an input driven by the model's own state, passivity is watched with respect to the
    // others, the ports (the first port set)
    let external_set = inputs.iter().any(|i| i.internal).then_some(0);
    let port_sets = match external_set {
        Some(_) => vec![PortSetEntry {
            ports: inputs.iter().filter(|i| !i.internal).map(|i| i.name.clone()).collect(),
            supplied: 0.0,
            max_created: 0.0,
            created_at: None,
            inputs: (0..inputs.len()).filter(|&k| !inputs[k].internal).collect(),
        }],
        None => Vec::new(),
    };
    Ledger {
        storage: sys
            .energy_blocks()
            .iter()
            .zip(block_h)
            .map(|(b, &h)| StorageEntry { element: b.element.to_string(), initial: h, last: h, parts: Vec::new() })
            .collect(),
        dissipators: dissipators.into_iter().map(flow).collect(),
        inputs,
        port_sets,
        external_set,
        two_ports: sys
            .two_port_elements()
            .iter()
            .map(|m| RoutedEntry { element: m.clone(), routed: 0.0, net: 0.0, max_step_net: 0.0, through: 0.0 })
            .collect(),
        subsystems,
        unbounded: sys
            .unbounded_storages()
            .into_iter()
            .map(|u| UnboundedStorage { element: u.element, reason: u.reason })
            .collect(),
        all_quadratic: sys.energy_blocks().iter().all(|b| b.is_quadratic()),
        ..Ledger::empty(opts.method, h0)
    }
}
