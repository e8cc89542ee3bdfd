//! A readable account of a compiled system: states and their energies, resistive ports,
//! inputs and outputs, signals, and the structure equations with symbolic coefficients.

use std::fmt::Write;

use super::{EnergyLaw, Phs, ResistiveForm};

impl Phs {
    /// A multi-line description (what `phs check` prints): states with their energy laws,
    /// resistive ports with their causal form, inputs, signals, the equations
    /// `ẋ = S_x·[z; ζ; u]`, `w = S_w·[…]`, `y = S_y·[…]` with coefficients written in terms of
    /// the signals where they depend on them, and the compiler's notes.
    pub fn describe(&self) -> String {
        let n = self.n_states();
        let nr = self.resistors.len();
        let mut out = String::new();
        let _ = writeln!(out, "states ({n}):");
        for b in &self.energy {
            for k in 0..b.len {
                let law = match &b.law {
                    EnergyLaw::Scalar(l) => l.describe(),
                    // one energy of several states: written once, at its first state
                    EnergyLaw::Vector(h) if k == 0 => format!("{} (one energy of {} states)", h.describe(), b.len),
                    EnergyLaw::Vector(_) => format!("in the energy of '{}' above", b.element),
                };
                let _ = writeln!(out, "  {:<24} H: {law}", self.states[b.start + k].name);
            }
        }
        let _ = writeln!(out, "resistive ports ({nr}):");
        for r in &self.resistors {
            let form = match r.form {
                ResistiveForm::Resistance => "resistance form, e = φ(f)",
                ResistiveForm::Conductance => "conductance form, f = φ⁻¹(e)",
            };
            let _ = writeln!(out, "  {:<24} {} ({form})", r.element, r.law.describe());
        }
        let _ = writeln!(out, "inputs ({}):", self.inputs.len());
        for i in &self.inputs {
            let _ = writeln!(out, "  {:<24} output {}", i.name, i.output);
        }
        if !self.signal_names.is_empty() {
            let _ = writeln!(out, "signals: {}", self.signal_names.join(", "));
        }
        let _ = writeln!(out, "equations:");
        for row in 0..self.s.nrows {
            let lhs = if row < n {
                format!("d{}/dt", self.states[row].name)
            } else if row < n + nr {
                format!("w({})", self.resistors[row - n].element)
            } else {
                self.inputs[row - n - nr].output.to_string()
            };
            let _ = writeln!(out, "  {lhs} = {}", self.row_text(row));
        }
        if !self.constraints.is_empty() {
            let _ = writeln!(out, "constraints ({}):", self.constraints.len());
            for c in &self.constraints {
                let _ = writeln!(out, "  {:<24} {}", c.name, c.equation);
            }
        }
        for note in &self.notes {
            let _ = writeln!(out, "note: {note}");
        }
        out
    }

    /// Row `row` of the structure `[ẋ | w | y] = S·[z; ζ; u]` (minus `R_direct z` for the
    /// states), written out: `(coefficient)·column + …`, or `0`.
    pub(crate) fn row_text(&self, row: usize) -> String {
        let (n, nr) = (self.n_states(), self.resistors.len());
        let col_name = |c: usize| -> String {
            if c < n {
                format!("∂H/∂{}", self.states[c].name)
            } else if c < n + nr {
                format!("ζ({})", self.resistors[c - n].element)
            } else {
                self.inputs[c - n - nr].name.to_string()
            }
        };
        let atom = |a: usize| self.atom_names[a].to_string();
        let mut terms = Vec::new();
        for e in self.s.entries(row) {
            terms.push(format!("({})·{}", self.s.describe_entry(e, &atom), col_name(self.s.col(e))));
        }
        if row < n {
            for e in self.r_direct.entries(row) {
                terms.push(format!("-({})·{}", self.r_direct.describe_entry(e, &atom), col_name(self.r_direct.col(e))));
            }
        }
        if terms.is_empty() { "0".to_owned() } else { terms.join(" + ") }
    }
}
