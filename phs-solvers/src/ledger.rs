//! The energy ledger: per step and cumulated, per element and in total, and the audit.
//!
//! Every step books, with the scheme's discrete port pair:
//!
//! * `ΔH` of every storage element (from the states before and after the step);
//! * the energy dissipated by every resistive element (`h ζ·w` at the evaluation point);
//! * the energy supplied through every input (`h ū·ȳ`);
//! * the energy routed through every modulated transformer or gyrator (in at one port, out at
//!   the other: the net must vanish);
//! * the energy supplied to every embedded subsystem through its ports;
//! * the residual `ΔH + D − S`, which the structure-preserving schemes keep at round-off.

use std::fmt;

use serde::Serialize;

/// A storage element's energy at the start and at the end.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StorageEntry {
    /// Element name.
    pub element: String,
    /// Energy at the start (J).
    pub initial: f64,
    /// Energy at the end (J).
    pub last: f64,
}

/// An energy flow booked against an element (J), with its most negative step.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlowEntry {
    /// Element or port name.
    pub name: String,
    /// Cumulated energy (J).
    pub energy: f64,
    /// Smallest energy of a single step (J).
    pub min_step: f64,
}

/// Energy routed by a modulated element.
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
    /// Largest `ΔH_sub − S_sub` over the run (J): positive means it released more than it got.
    pub max_created: f64,
    #[serde(skip)]
    pub(crate) blocks: Vec<usize>,
    #[serde(skip)]
    pub(crate) dissipators: Vec<usize>,
    #[serde(skip)]
    pub(crate) ports: Vec<usize>,
    #[serde(skip)]
    pub(crate) h0: f64,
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

/// The energy ledger of a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ledger {
    /// Storage elements.
    pub storage: Vec<StorageEntry>,
    /// Dissipators.
    pub dissipators: Vec<FlowEntry>,
    /// Inputs.
    pub inputs: Vec<FlowEntry>,
    /// Modulated elements.
    pub modulated: Vec<RoutedEntry>,
    /// Embedded subsystems.
    pub subsystems: Vec<SubsystemEntry>,
    /// Every step's totals (not part of the JSON summary).
    #[serde(skip)]
    pub steps: Vec<StepTotals>,
    /// Total stored energy at the start (J).
    pub initial_energy: f64,
    /// Largest total stored energy seen (J).
    pub max_energy: f64,
    /// Largest `H(t) − H(0) − S(t)` (J): energy the system released beyond what its ports
    /// supplied. Positive beyond round-off means it created energy.
    pub max_created: f64,
    /// Step where `max_created` was reached.
    pub created_step: Option<usize>,
}

impl Ledger {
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
    /// The energy scale residuals are measured against: the largest stored energy, the energy
    /// supplied or dissipated, whichever is larger (never zero).
    pub fn energy_scale(&self) -> f64 {
        let s: f64 = self.inputs.iter().map(|e| e.energy.abs()).sum();
        self.max_energy.max(s).max(self.total_dissipated()).max(f64::MIN_POSITIVE)
    }
    /// The step with the largest |residual| and that residual.
    pub fn worst_step(&self) -> Option<(usize, StepTotals)> {
        self.steps.iter().copied().enumerate().max_by(|a, b| a.1.residual.abs().total_cmp(&b.1.residual.abs()))
    }
    /// Largest |residual| of a step (J).
    pub fn max_abs_residual(&self) -> f64 {
        self.worst_step().map_or(0.0, |(_, s)| s.residual.abs())
    }

    /// Checks the balance and passivity with a relative tolerance `rel_tol` (relative to
    /// [`energy_scale`](Self::energy_scale)).
    pub fn audit(&self, rel_tol: f64) -> Audit {
        let scale = self.energy_scale();
        let tol = rel_tol * scale;
        let mut violations = Vec::new();
        let worst = self.worst_step();
        if let Some((k, s)) = worst
            && s.residual.abs() > tol
        {
            violations
                .push(format!("power balance: step {k} (t = {} s) has residual {:e} J > {tol:e} J", s.t, s.residual));
        }
        if self.max_created > tol {
            let k = self.created_step.unwrap_or(0);
            violations.push(format!(
                "passivity: by step {k} (t = {} s) the system released {:e} J more than its ports supplied",
                self.steps.get(k).map_or(0.0, |s| s.t),
                self.max_created
            ));
        }
        for d in &self.dissipators {
            if d.min_step < -tol {
                violations.push(format!("dissipator '{}' gave energy back: {:e} J in one step", d.name, d.min_step));
            }
        }
        for m in &self.modulated {
            if m.max_step_net > tol {
                violations.push(format!("modulated element '{}' kept {:e} J in one step", m.element, m.max_step_net));
            }
        }
        for s in &self.subsystems {
            if s.max_created > tol {
                violations.push(format!(
                    "subsystem '{}' released {:e} J more than its ports supplied",
                    s.instance, s.max_created
                ));
            }
        }
        Audit {
            max_abs_residual: worst.map_or(0.0, |(_, s)| s.residual.abs()),
            max_rel_residual: worst.map_or(0.0, |(_, s)| s.residual.abs()) / scale,
            worst_step: worst.map(|(k, s)| (k, s.t)),
            energy_scale: scale,
            passive: !violations.iter().any(|v| !v.starts_with("power balance")),
            balanced: worst.is_none_or(|(_, s)| s.residual.abs() <= tol),
            violations,
            table: self.table(),
        }
    }

    /// The per-element table of the ledger.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut t = String::new();
        let _ = writeln!(t, "{:<32} {:>16} {:>16}", "storage", "H(0) [J]", "H(end) [J]");
        for s in &self.storage {
            let _ = writeln!(t, "{:<32} {:>16.9e} {:>16.9e}", s.element, s.initial, s.last);
        }
        let _ = writeln!(t, "{:<32} {:>16} {:>16}", "dissipator", "energy [J]", "min step [J]");
        for d in &self.dissipators {
            let _ = writeln!(t, "{:<32} {:>16.9e} {:>16.3e}", d.name, d.energy, d.min_step);
        }
        let _ = writeln!(t, "{:<32} {:>16} {:>16}", "input", "supplied [J]", "min step [J]");
        for d in &self.inputs {
            let _ = writeln!(t, "{:<32} {:>16.9e} {:>16.3e}", d.name, d.energy, d.min_step);
        }
        if !self.modulated.is_empty() {
            let _ = writeln!(t, "{:<32} {:>16} {:>16}", "modulated", "routed [J]", "net [J]");
            for m in &self.modulated {
                let _ = writeln!(t, "{:<32} {:>16.9e} {:>16.3e}", m.element, m.routed, m.net);
            }
        }
        if !self.subsystems.is_empty() {
            let _ = writeln!(t, "{:<32} {:>16} {:>16}", "subsystem", "supplied [J]", "ΔH + D [J]");
            for s in &self.subsystems {
                let _ =
                    writeln!(t, "{:<32} {:>16.9e} {:>16.9e}", s.instance, s.supplied, s.stored_change + s.dissipated);
            }
        }
        t
    }
}

/// The verdict of an energy audit.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Audit {
    /// Largest |ΔH + D − S| of a step (J).
    pub max_abs_residual: f64,
    /// The same relative to the energy scale.
    pub max_rel_residual: f64,
    /// (step, time) of the worst residual.
    pub worst_step: Option<(usize, f64)>,
    /// The energy scale used (J).
    pub energy_scale: f64,
    /// True when the step residuals are within the tolerance.
    pub balanced: bool,
    /// True when neither the system nor any element or subsystem created energy.
    pub passive: bool,
    /// What failed, in words.
    pub violations: Vec<String>,
    /// The per-element ledger table.
    pub table: String,
}

impl Audit {
    /// Balanced and passive.
    pub fn ok(&self) -> bool {
        self.balanced && self.passive
    }
}

impl fmt::Display for Audit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.table)?;
        writeln!(
            f,
            "max |residual| = {:e} J ({:e} of the energy scale {:e} J){}",
            self.max_abs_residual,
            self.max_rel_residual,
            self.energy_scale,
            self.worst_step.map_or(String::new(), |(k, t)| format!(", worst at step {k} (t = {t} s)"))
        )?;
        writeln!(
            f,
            "verdict: {}",
            match (self.balanced, self.passive) {
                (true, true) => "balanced and passive",
                (false, true) => "passive, but the power balance does not hold to the tolerance",
                (true, false) => "balanced, but NOT passive",
                (false, false) => "NOT balanced and NOT passive",
            }
        )?;
        for v in &self.violations {
            writeln!(f, "  - {v}")?;
        }
        Ok(())
    }
}
