//! The energy ledger: per step and cumulated, per element and in total, and the audit.
//!
//! Everything about the ledger lives in this directory: its types (here), the stepper's
//! energies over one step ([`StepLedger`], `step.rs`), the per-step booking the loop calls
//! ([`Booking`], `booking.rs`), the audit with its verdict and findings (`audit.rs`) and the
//! test assertions built on it (`assert.rs`).
//!
//! Every step books, with the scheme's discrete port pair:
//!
//! * `ΔH` of every storage element (from the states before and after the step);
//! * the energy dissipated by every resistive element (`h ζ·w` at the evaluation point);
//! * the energy supplied through every input (`h ū·ȳ`);
//! * the energy routed through every transformer and gyrator, modulated or not (in at one
//!   port, out at the other: the net must vanish), and the gross energy it carried either way;
//! * the energy supplied to every embedded subsystem through its ports;
//! * the residual `ΔH + D − S`, which the structure-preserving schemes keep at round-off.

mod assert;
mod audit;
mod booking;
mod step;

use serde::Serialize;

use crate::method::Method;

pub use assert::{assert_no_external_supply, assert_passive, assert_passive_wrt, assert_power_balance};
pub use audit::{AUDIT_TOLERANCE, AUDIT_TOLERANCE_RANGE, Audit, Finding};
pub(crate) use booking::Booking;
pub(crate) use step::StepLedger;

/// A storage element's energy at the start and at the end.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StorageEntry {
    /// Element name.
    pub element: String,
    /// Energy at the start (J).
    pub initial: f64,
    /// Energy at the end (J).
    pub last: f64,
    /// The parts its energy is the sum of, when its law names them (an arm's kinetic and
    /// potential energy), each at the start and the end.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<PartEntry>,
}

/// A part of a storage's energy ([`Hamiltonian::parts`](phs_core::Hamiltonian::parts)) at the
/// start and at the end.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PartEntry {
    /// The part's name (`kinetic`).
    pub name: String,
    /// Its energy at the start (J).
    pub initial: f64,
    /// Its energy at the end (J).
    pub last: f64,
}

/// An energy flow booked against an element or an input (J), with its extremes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlowEntry {
    /// Element or port name.
    pub name: String,
    /// Cumulated energy (J). For an input, positive means it supplied energy to the system.
    pub energy: f64,
    /// Smallest energy of a single step (J); `+∞` before the first step.
    pub min_step: f64,
    /// Largest cumulated energy reached at any time (J): for an input, the most it had
    /// supplied by some instant.
    pub max_cumulative: f64,
    /// The energy it moved either way, `Σ |step|` (J): its own scale, against which the audit
    /// judges its steps (an element is judged by the energy it handled, not by the system's).
    pub moved: f64,
    /// For an input: driven by the model's own state (a source fed back from a measurement),
    /// so an element inside the model, not a port ([`Phs::inputs_driven_by_state`](phs_core::Phs::inputs_driven_by_state)).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub internal: bool,
    /// For an input: a constraint's multiplier (a storage in derivative causality), whose supply
    /// is zero by construction, so what it shows is the round-off of the whole balance: judged
    /// against the run's energy scale, not against the energy it moved.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub constraint: bool,
}

/// The running values of many [`FlowEntry`]s during a run, in one dense vector: a step adds
/// to every dissipator, and on a model with 10⁵ dampers the entries' names would otherwise be
/// half the memory each step walks through. Written into the entries when the run finishes.
#[derive(Debug, Clone, Default)]
pub(crate) struct FlowTotals {
    /// Per entry: the energy, the least step, the largest cumulative value, the energy moved
    /// (one entry's four values side by side: a step books them together).
    totals: Vec<[f64; 4]>,
}

impl FlowTotals {
    /// Starts from the entries' values.
    pub fn new(entries: &[FlowEntry]) -> Self {
        Self { totals: entries.iter().map(|e| [e.energy, e.min_step, e.max_cumulative, e.moved]).collect() }
    }

    /// Books one step's energies (one per entry); returns their sum (from −0.0, as
    /// `Iterator::sum` forms it; in lanes, see [`crate::sums`]): the step's total, formed
    /// alongside the booking instead of in a pass of its own.
    pub fn add(&mut self, step: &[f64]) -> f64 {
        let n = self.totals.len();
        let (totals, step) = (&mut self.totals[..n], &step[..n]);
        crate::sums::sum(n, -0.0, |k| {
            let v = step[k];
            let [energy, min_step, max_cumulative, moved] = &mut totals[k];
            let e = *energy + v;
            *energy = e;
            *min_step = min_step.min(v);
            *max_cumulative = max_cumulative.max(e);
            *moved += v.abs();
            v
        })
    }

    /// Writes the running values into `entries`.
    pub fn write_into(&self, entries: &mut [FlowEntry]) {
        for (e, &[energy, min_step, max_cumulative, moved]) in entries.iter_mut().zip(&self.totals) {
            e.energy = energy;
            e.min_step = min_step;
            e.max_cumulative = max_cumulative;
            e.moved = moved;
        }
    }
}

/// Energy routed by a two-port (a transformer or a gyrator, modulated or not).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoutedEntry {
    /// Element name.
    pub element: String,
    /// Energy in through port 0 (and out through port 1), cumulated (J).
    pub routed: f64,
    /// Net energy kept by the element, cumulated (J): zero up to round-off.
    pub net: f64,
    /// Largest |net| of a single step (J).
    pub max_step_net: f64,
    /// The energy that went through it either way, `Σ |routed in a step|` (J): what it
    /// carried, where [`routed`](Self::routed) is what is left when the two directions cancel
    /// (the tank's MTF lends the plant a joule and takes it back: `routed` ≈ 0, `through` ≈ 2 J).
    pub through: f64,
}

/// Energy of an embedded subsystem.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SubsystemEntry {
    /// Instance name.
    pub instance: String,
    /// Energy supplied through its ports, cumulated (J).
    pub supplied: f64,
    /// Change of its stored energy (J).
    pub stored_change: f64,
    /// Energy dissipated inside it (J).
    pub dissipated: f64,
    /// Largest `ΔH_sub − S_sub` over the run (J): positive means it created energy (its stored
    /// energy changed by more than its ports supplied).
    pub max_created: f64,
    /// The energy supplied through each of its bonded ports, cumulated (J), in port order:
    /// an arm's joints and tip axes each on their own.
    pub through: Vec<PortFlowEntry>,
    /// The energy its ports carried either way, `Σ |supplied in a step|` over its ports (J):
    /// the scale of its balance's round-off.
    #[serde(skip)]
    pub moved: f64,
    #[serde(skip)]
    pub(crate) blocks: Vec<usize>,
    #[serde(skip)]
    pub(crate) dissipators: Vec<usize>,
    #[serde(skip)]
    pub(crate) ports: Vec<usize>,
    #[serde(skip)]
    pub(crate) h0: f64,
}

/// The energy supplied to a subsystem through one of its ports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PortFlowEntry {
    /// The port's name (`q1`, `tip_x`).
    pub port: String,
    /// Energy supplied through it, cumulated (J, + into the subsystem).
    pub supplied: f64,
}

/// Totals of one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepTotals {
    /// Time at the end of the step (s).
    pub t: f64,
    /// Change of the stored energy (J).
    pub stored: f64,
    /// Energy dissipated (J).
    pub dissipated: f64,
    /// Energy supplied (J).
    pub supplied: f64,
    /// `stored + dissipated − supplied` (J).
    pub residual: f64,
}

/// Passivity with respect to a chosen set of inputs, tracked during a run
/// ([`Simulation::watch_ports`](crate::Simulation::watch_ports)).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PortSetEntry {
    /// The inputs of the set (names).
    pub ports: Vec<String>,
    /// Energy supplied through them, cumulated (J).
    pub supplied: f64,
    /// Largest `H(t) − H(0) − S_set(t)` over the run (J): positive beyond round-off means the
    /// system created energy with respect to these ports (the other inputs count as inside).
    pub max_created: f64,
    /// (step, time) where `max_created` was reached.
    pub created_at: Option<(usize, f64)>,
    #[serde(skip)]
    pub(crate) inputs: Vec<usize>,
}

/// A storage whose energy is not bounded below: passivity cannot be certified with it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UnboundedStorage {
    /// Element name.
    pub element: String,
    /// Why, with a witness (`H = −1e16 J at spring.q = 1e8`).
    pub reason: String,
}

/// The energy ledger of a run.
///
/// It aggregates as the run goes (sums, extremes, the worst step), so its size does not grow
/// with the number of steps; per-step records are kept only when
/// [`SimulationOptions::ledger_steps`](crate::SimulationOptions::ledger_steps) asks for them.
#[derive(Clone, PartialEq, Serialize)]
pub struct Ledger {
    /// The integrator of the run.
    #[serde(serialize_with = "crate::method::serialize_name")]
    pub integrator: Method,
    /// Storage elements.
    pub storage: Vec<StorageEntry>,
    /// Dissipators.
    pub dissipators: Vec<FlowEntry>,
    /// Inputs (sources and external ports), with the energy each supplied (+ into the system).
    pub inputs: Vec<FlowEntry>,
    /// The two-ports (transformers and gyrators, modulated or not): what each carried across,
    /// net and gross.
    pub two_ports: Vec<RoutedEntry>,
    /// Embedded subsystems.
    pub subsystems: Vec<SubsystemEntry>,
    /// Watched port sets.
    pub port_sets: Vec<PortSetEntry>,
    /// Storages whose energy is not bounded below.
    pub unbounded: Vec<UnboundedStorage>,
    /// True when every storage's energy is quadratic (midpoint and Gauss keep the balance).
    pub all_quadratic: bool,
    /// Steps booked.
    pub n_steps: usize,
    /// The step with the largest |residual|: (index, its totals).
    #[serde(skip)]
    pub worst: Option<(usize, StepTotals)>,
    /// Every step's totals, only when asked for (not part of the JSON summary).
    #[serde(skip)]
    pub steps: Vec<StepTotals>,
    /// Total stored energy at the start (J).
    pub initial_energy: f64,
    /// Largest total stored energy seen (J).
    pub max_energy: f64,
    /// Largest `|H(t) − H(0)|` (J): how far the stored energy moved from its start, whatever
    /// its offset.
    pub max_change: f64,
    /// The round-off scale of the booking: the largest `Σ |H_b|` over the energy blocks whose
    /// energy changed in a step (J). An energy's offset counts (its round-off is real); a
    /// storage that does not move (an unrelated flywheel) does not.
    pub noise_scale: f64,
    /// The index in [`port_sets`](Self::port_sets) of the inputs driven from outside, when
    /// some input is driven by the model's own state: the passivity the audit checks by default
    /// is with respect to those.
    #[serde(skip)]
    pub external_set: Option<usize>,
    /// (step, time) of the first step whose energy or residual was not finite.
    pub non_finite_at: Option<(usize, f64)>,
    /// Largest `H(t) − H(0) − S(t)` (J): how much more the stored energy changed than all its
    /// inputs supplied. Positive beyond round-off means the system created energy.
    pub max_created: f64,
    /// (step, time) where `max_created` was reached.
    pub created_at: Option<(usize, f64)>,
    /// Largest `H(t) − H(0)` (J): how far the stored energy ever rose above its start. For a
    /// closed system (nothing supplied from outside) this must stay at round-off.
    pub max_rise: f64,
    /// (step, time) where `max_rise` was reached.
    pub rise_at: Option<(usize, f64)>,
}

/// Short for large models: each per-element list shows its first few entries and a count.
impl std::fmt::Debug for Ledger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        use crate::debug::Abbrev;
        f.debug_struct("Ledger")
            .field("integrator", &self.integrator)
            .field("storage", &Abbrev(&self.storage))
            .field("dissipators", &Abbrev(&self.dissipators))
            .field("inputs", &Abbrev(&self.inputs))
            .field("two_ports", &Abbrev(&self.two_ports))
            .field("subsystems", &Abbrev(&self.subsystems))
            .field("port_sets", &Abbrev(&self.port_sets))
            .field("unbounded", &Abbrev(&self.unbounded))
            .field("all_quadratic", &self.all_quadratic)
            .field("n_steps", &self.n_steps)
            .field("worst", &self.worst)
            .field("steps", &Abbrev(&self.steps))
            .field("initial_energy", &self.initial_energy)
            .field("max_energy", &self.max_energy)
            .field("max_change", &self.max_change)
            .field("noise_scale", &self.noise_scale)
            .field("non_finite_at", &self.non_finite_at)
            .field("max_created", &self.max_created)
            .field("created_at", &self.created_at)
            .field("max_rise", &self.max_rise)
            .field("rise_at", &self.rise_at)
            .finish()
    }
}

impl Ledger {
    /// A ledger with no element and no step yet, at stored energy `h0`.
    pub(crate) fn empty(integrator: Method, h0: f64) -> Self {
        Self {
            integrator,
            storage: Vec::new(),
            dissipators: Vec::new(),
            inputs: Vec::new(),
            two_ports: Vec::new(),
            subsystems: Vec::new(),
            port_sets: Vec::new(),
            unbounded: Vec::new(),
            all_quadratic: true,
            n_steps: 0,
            worst: None,
            steps: Vec::new(),
            initial_energy: h0,
            max_energy: h0,
            max_change: 0.0,
            noise_scale: 0.0,
            external_set: None,
            non_finite_at: None,
            max_created: 0.0,
            created_at: None,
            max_rise: 0.0,
            rise_at: None,
        }
    }

    /// Cumulated energy supplied through all inputs (J).
    pub fn total_supplied(&self) -> f64 {
        self.inputs.iter().map(|e| e.energy).sum()
    }
    /// Cumulated energy dissipated (J).
    pub fn total_dissipated(&self) -> f64 {
        self.dissipators.iter().map(|e| e.energy).sum()
    }
    /// Total stored energy at the end (J).
    pub fn final_energy(&self) -> f64 {
        self.storage.iter().map(|e| e.last).sum()
    }
    /// The energy scale the audit measures residuals against: the energy that moved, not the
    /// energy stored, so that neither an offset `H + c` nor a large storage that does not take
    /// part changes a verdict. The largest of: how far the stored energy moved from its start
    /// (`max |H(t) − H(0)|`), the energy dissipated and supplied (each element's `Σ |step|`),
    /// and the booking's round-off scale ([`noise_scale`](Self::noise_scale)); never zero. Not
    /// finite when an energy was not.
    pub fn energy_scale(&self) -> f64 {
        let moved = |v: &[FlowEntry]| v.iter().map(|e| e.moved).sum::<f64>();
        let s = self.max_change.max(moved(&self.inputs)).max(moved(&self.dissipators)).max(self.noise_scale);
        if s.is_nan() { s } else { s.max(f64::MIN_POSITIVE) }
    }
    /// The step with the largest |residual| and that residual.
    pub fn worst_step(&self) -> Option<(usize, StepTotals)> {
        self.worst
    }
    /// Largest |residual| of a step (J).
    pub fn max_abs_residual(&self) -> f64 {
        self.worst.map_or(0.0, |(_, s)| s.residual.abs())
    }

    /// The per-element table of the ledger.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut t = String::new();
        let _ = writeln!(t, "{:<32} {:>16} {:>16}", "storage", "H(0) [J]", "H(end) [J]");
        for s in &self.storage {
            let _ = writeln!(t, "{:<32} {:>16.9e} {:>16.9e}", s.element, s.initial, s.last);
            for p in &s.parts {
                let _ = writeln!(t, "{:<32} {:>16.9e} {:>16.9e}", format!("  {}", p.name), p.initial, p.last);
            }
        }
        let _ = writeln!(t, "{:<32} {:>16} {:>16}", "dissipator", "energy [J]", "min step [J]");
        // a direct PHS or a field is booked as a dissipator too (its R); one whose R moved
        // nothing (a field, R = 0) has nothing to say in the table
        let silent =
            |d: &FlowEntry| d.energy == 0.0 && d.moved == 0.0 && self.storage.iter().any(|s| *s.element == *d.name);
        for d in self.dissipators.iter().filter(|d| !silent(d)) {
            let min = if d.min_step.is_finite() { format!("{:.3e}", d.min_step) } else { "-".to_owned() };
            let _ = writeln!(t, "{:<32} {:>16.9e} {:>16}", d.name, d.energy, min);
        }
        let _ = writeln!(t, "{:<32} {:>16} {:>16}", "input (+ = into the system)", "supplied [J]", "max by then [J]");
        for d in &self.inputs {
            let _ = writeln!(t, "{:<32} {:>+16.9e} {:>+16.3e}", d.name, d.energy, d.max_cumulative);
        }
        if !self.two_ports.is_empty() {
            // routed: what crossed from port 0 to port 1, net of the two directions; kept: what
            // it kept, zero for a power-conserving element; through: what it carried either way
            let _ =
                writeln!(t, "{:<32} {:>16} {:>16} {:>16}", "two-port", "routed (net) [J]", "kept [J]", "through [J]");
            for m in &self.two_ports {
                let _ = writeln!(t, "{:<32} {:>16.9e} {:>16.3e} {:>16.9e}", m.element, m.routed, m.net, m.through);
            }
        }
        if !self.subsystems.is_empty() {
            let _ = writeln!(t, "{:<32} {:>16} {:>16}", "subsystem", "supplied [J]", "ΔH + D [J]");
            for s in &self.subsystems {
                let _ =
                    writeln!(t, "{:<32} {:>16.9e} {:>16.9e}", s.instance, s.supplied, s.stored_change + s.dissipated);
                // a part of several ports: what came through each
                if s.through.len() > 1 {
                    for p in &s.through {
                        let _ = writeln!(t, "{:<32} {:>16.9e}", format!("  through {}", p.port), p.supplied);
                    }
                }
            }
        }
        t
    }
}
