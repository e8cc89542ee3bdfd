//! The energy audit (a verdict with typed findings) and helpers for energy-audit tests.
//!
//! ```
//! use phs_core::compile;
//! use phs_solvers::{Method, SimulationOptions, assert_passive, assert_power_balance, simulate};
//! # let g = {
//! #     use phs_core::BondGraph; use phs_elements::*;
//! #     let mut g = BondGraph::new();
//! #     let v = g.add_one("v")?;
//! #     let m = g.add("mass", Mass::new(1.0).with_initial(1.0))?;
//! #     let k = g.add("spring", Spring::new(4.0))?;
//! #     let d = g.add("damper", Damper::new(0.3))?;
//! #     g.bond(v, m)?; g.bond(v, k)?; g.bond(v, d)?;
//! #     g
//! # };
//! let sys = compile(&g)?;
//! let run = simulate(&sys, &sys.initial_state(), SimulationOptions::new(Method::DiscreteGradient, 1e-2, 5.0))
//!     .expect("runs");
//! assert_power_balance(&run, 1e-12); // |ΔH + D − S| ≤ 1e-12 × energy scale at every step
//! assert_passive(&run);              // no element or subsystem created energy
//! # Ok::<(), phs_core::PhsError>(())
//! ```
//!
//! # Tolerance
//!
//! The system's checks (the step residuals, energy created) are relative to the run's energy
//! scale ([`Ledger::energy_scale`]): the energy that moved (how far the stored energy moved
//! from its start, the energy dissipated and supplied) or the booking's round-off scale,
//! whichever is larger; so an offset `H + c` or a large storage that takes no part changes no
//! verdict. An element's own checks (a dissipator that gave energy back, a source inside the
//! model that supplied some, a two-port that kept energy) are relative to the energy that
//! element moved, so a large unrelated storage cannot hide them, and energy circulating through
//! a loop of two-ports (which moves no storage) is judged by what it carried. An embedded
//! subsystem's check allows the larger of the two. A run whose energies were not finite is
//! neither balanced nor passive. By default the ports are the inputs driven from outside (time profiles,
//! external inputs); an input driven by the model's own state is an element, and the energy it
//! supplies is created energy. One default,
//! [`AUDIT_TOLERANCE`], serves `phs audit`, [`assert_passive`](crate::assert_passive), [`assert_passive_wrt`](crate::assert_passive_wrt),
//! [`assert_no_external_supply`](crate::assert_no_external_supply) and the JSON summary, so that they never disagree on the same
//! run; [`assert_power_balance`](crate::assert_power_balance) takes its tolerance explicitly (the structure-preserving
//! methods reach 1e-13 per step, so tests usually ask for 1e-12).

use std::fmt;

use serde::Serialize;

use super::Ledger;
use crate::error::Seconds;
use crate::method::Method;

/// The default relative tolerance of an audit: `phs audit` and the passivity assertions.
/// Cumulative checks (energy created over a whole run) add round-off over many steps, which a
/// per-step tolerance of 1e-12 would not allow on long runs; 1e-10 of the energy scale is still
/// far below any physical effect.
pub const AUDIT_TOLERANCE: f64 = 1e-10;

/// The relative tolerances an audit may be asked for, `[1e-16, 1)`: below 1e-16 of the energy
/// scale no floating-point run can be judged (f64 resolves about that), and 1 would pass anything.
/// The command's `--tolerance` and Python's `tolerance=` are checked against it.
pub const AUDIT_TOLERANCE_RANGE: std::ops::Range<f64> = 1e-16..1.0;

/// Which inputs an audit counts as ports through which energy may be supplied.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Ports {
    /// The default: the inputs driven from outside (all of them when none is driven by the
    /// model's own state).
    All,
    /// Every input, those driven by the model's state included (asked for by name).
    Every,
    /// None: the system is closed, nothing may come from outside.
    Closed,
    /// A watched port set (index into `Ledger::port_sets`).
    Watched(usize),
}

/// What an audit found wrong.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum Finding {
    /// A step's residual `ΔH + D − S` exceeds the tolerance.
    Unbalanced {
        /// Step index.
        step: usize,
        /// Time at the end of the step (s).
        time: f64,
        /// The residual (J).
        residual: f64,
        /// The tolerance (J).
        tolerance: f64,
        /// The integrator.
        #[serde(serialize_with = "crate::method::serialize_name")]
        integrator: Method,
        /// False when the integrator does not keep the balance on this system (an explicit
        /// method, or midpoint/Gauss on a non-quadratic energy): then the integrator, not the
        /// model, is to blame.
        consistent: bool,
    },
    /// The system created energy: its stored energy changed by more than the counted ports supplied.
    Created {
        /// The counted ports (empty: a closed system; `None`: all inputs).
        ports: Option<Vec<String>>,
        /// Step index.
        step: usize,
        /// Time (s).
        time: f64,
        /// `H(t) − H(0) − S(t)`, the energy created (J).
        energy: f64,
    },
    /// An input not counted as a port supplied energy (closed-loop and port-set audits).
    Supplied {
        /// The input.
        input: String,
        /// The most it had supplied by some instant (J).
        energy: f64,
    },
    /// A dissipator gave energy back in a step.
    DissipatorReturned {
        /// Element name.
        element: String,
        /// The (negative) energy of that step (J).
        energy: f64,
        /// True when the integrator's own negative sub-step can do this (`discrete-gradient4`,
        /// whose middle sub-step runs backwards in time): then it is the integrator's doing, not
        /// the model's, and does not by itself break passivity (the system's balance and the
        /// energy created over the run still must hold).
        by_integrator: bool,
    },
    /// A transformer or gyrator (modulated or not) kept (or released) energy in a step.
    TwoPortKept {
        /// Element name.
        element: String,
        /// The largest |net| of a step (J).
        energy: f64,
    },
    /// An embedded subsystem created energy: its stored energy changed by more than its ports supplied.
    SubsystemCreated {
        /// Instance name.
        instance: String,
        /// `ΔH_sub − S_sub`, the energy created (J).
        energy: f64,
    },
    /// An input driven by the model's own state (a source fed back from a measurement: an
    /// active element inside the model, not a port) supplied energy: energy the model created.
    InternalSource {
        /// The input.
        input: String,
        /// The most it had supplied by some instant (J).
        energy: f64,
    },
    /// `discrete-gradient4` created energy through its negative sub-step (a dissipator gave
    /// energy back): the integrator's cause of the [`Finding::Created`] beside it.
    NegativeSubStep,
    /// An energy or a step's residual was not finite: no verdict can rest on the run.
    NonFinite {
        /// Step index.
        step: usize,
        /// Time at the end of the step (s).
        time: f64,
    },
    /// A storage's energy is not bounded below, so no passivity claim can rest on it.
    NotBoundedBelow {
        /// Element name.
        element: String,
        /// Why, with a witness.
        reason: String,
    },
}

impl Finding {
    /// True when the finding contradicts passivity (every finding but [`Finding::Unbalanced`]
    /// and a dissipator's return that the integrator's negative sub-step explains).
    pub fn breaks_passivity(&self) -> bool {
        !matches!(self, Finding::Unbalanced { .. } | Finding::DissipatorReturned { by_integrator: true, .. })
    }
}

fn consistent_hint(integrator: Method) -> &'static str {
    match integrator {
        Method::Midpoint | Method::Gauss2 | Method::Gauss3 => {
            "it keeps the balance only for quadratic energies; use discrete-gradient, which is exact for any H"
        }
        _ => "use discrete-gradient (exact for any H), or midpoint / gauss2 / gauss3 for quadratic energies",
    }
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Finding::Unbalanced { step, time, residual, tolerance, integrator, consistent } => {
                let time = Seconds(*time);
                write!(
                    f,
                    "power balance: step {step} (t = {time} s) has residual {residual:.3e} J > {tolerance:.3e} J"
                )?;
                if !consistent {
                    write!(
                        f,
                        "; the integrator {integrator} is not energy-consistent on this system, so this is not a \
                         fault of the model: {}",
                        consistent_hint(*integrator)
                    )?;
                }
                Ok(())
            }
            Finding::Created { ports, step, time, energy } => {
                let time = Seconds(*time);
                match ports {
                    None => write!(
                        f,
                        "passivity: by step {step} (t = {time} s) the system created {energy:.3e} J (its stored energy changed by that much more than its inputs supplied)"
                    ),
                    Some(p) if p.is_empty() => write!(
                        f,
                        "closed-loop passivity: by step {step} (t = {time} s) the stored energy rose {energy:.3e} J above \
                     its start with no port counted"
                    ),
                    Some(p) => write!(
                        f,
                        "passivity w.r.t. {}: by step {step} (t = {time} s) the system created {energy:.3e} J (its stored \
                     energy changed by that much more than these ports supplied)",
                        p.join(", ")
                    ),
                }
            }
            Finding::Supplied { input, energy } => write!(
                f,
                "input '{input}' supplied {energy:.3e} J from outside the counted ports (an active source inside the loop)"
            ),
            Finding::DissipatorReturned { element, energy, by_integrator } => {
                write!(f, "dissipator '{element}' gave energy back: {energy:.3e} J in one step")?;
                if *by_integrator {
                    f.write_str(
                        ", through the negative sub-step of discrete-gradient4 (its middle sub-step runs backwards in \
                         time): the integrator's doing, not the model's; a smaller dt or discrete-gradient has none",
                    )?;
                }
                Ok(())
            }
            Finding::TwoPortKept { element, energy } => {
                write!(f, "two-port '{element}' kept {energy:.3e} J in one step")
            }
            Finding::SubsystemCreated { instance, energy } => {
                write!(
                    f,
                    "subsystem '{instance}' created {energy:.3e} J (its stored energy changed by that much more than its ports supplied)"
                )
            }
            Finding::InternalSource { input, energy } => write!(
                f,
                "input '{input}' is driven by the model's own state (an active element inside the model, not a port) \
                 and supplied {energy:.3e} J: energy the model created"
            ),
            Finding::NegativeSubStep => f.write_str(
                "cause: the middle sub-step of discrete-gradient4 runs backwards in time and returned a dissipator's \
                 energy: the three sub-steps' dissipation equals the exact one only to fourth order, so a step that \
                 dissipates little (a start from rest, a turning point) can come out below zero, and near h·λ = 1.17 \
                 the composition amplifies a damped mode; discrete-gradient dissipates at every step",
            ),
            Finding::NonFinite { step, time } => write!(
                f,
                "step {step} (t = {} s): an energy or the residual is not finite; the run cannot be audited",
                Seconds(*time)
            ),
            Finding::NotBoundedBelow { element, reason } => write!(
                f,
                "storage '{element}' has an energy that is not bounded below ({reason}): passivity cannot be certified"
            ),
        }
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
    /// The relative tolerance used.
    pub tolerance: f64,
    /// True when the step residuals are within the tolerance.
    pub balanced: bool,
    /// True when neither the system nor any element or subsystem created energy, and every
    /// storage is bounded below.
    pub passive: bool,
    /// What failed.
    pub findings: Vec<Finding>,
    /// The per-element ledger table.
    #[serde(skip)]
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
        let worst =
            self.worst_step.map_or(String::new(), |(k, t)| format!(", worst at step {k} (t = {} s)", Seconds(t)));
        if self.energy_scale <= f64::MIN_POSITIVE {
            // the scale's floor: nothing was stored, released, dissipated or supplied
            writeln!(
                f,
                "max |residual| = {:.3e} J (no energy moved during the run; tolerance {:e}){worst}",
                self.max_abs_residual, self.tolerance
            )?;
        } else {
            writeln!(
                f,
                "max |residual| = {:.3e} J ({:.3e} of the energy scale {:.6e} J; tolerance {:e}){worst}",
                self.max_abs_residual, self.max_rel_residual, self.energy_scale, self.tolerance
            )?;
        }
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
        for v in &self.findings {
            writeln!(f, "  - {v}")?;
        }
        Ok(())
    }
}

/// An element's own tolerance: `rel_tol` of the energy it moved, but never below a millionth
/// of the run's (round-off of an element that barely moved is not a finding).
fn own_tolerance(rel_tol: f64, moved: f64, scale: f64) -> f64 {
    rel_tol * moved.max(1e-6 * scale)
}

pub(crate) fn audit(l: &Ledger, rel_tol: f64, ports: Ports) -> Audit {
    let scale = l.energy_scale();
    let tol = rel_tol * scale;
    let mut findings = Vec::new();
    let worst_at = l.worst.map_or((0, 0.0), |(k, s)| (k, s.t));
    let non_finite = l.non_finite_at.or_else(|| {
        let residual_finite = l.worst.is_none_or(|(_, s)| s.residual.is_finite());
        (!(scale.is_finite() && residual_finite)).then_some(worst_at)
    });
    if let Some((step, time)) = non_finite {
        findings.push(Finding::NonFinite { step, time });
    }
    for u in &l.unbounded {
        findings.push(Finding::NotBoundedBelow { element: u.element.clone(), reason: u.reason.clone() });
    }
    if let Some((step, s)) = l.worst
        && (s.residual.is_nan() || s.residual.abs() > tol)
    {
        findings.push(Finding::Unbalanced {
            step,
            time: s.t,
            residual: s.residual,
            tolerance: tol,
            integrator: l.integrator,
            consistent: l.integrator.keeps_balance(l.all_quadratic),
        });
    }
    // by default the ports are the inputs driven from outside
    let ports = match (ports, l.external_set) {
        (Ports::All, Some(k)) => Ports::Watched(k),
        (p, _) => p,
    };
    let created = match ports {
        Ports::All | Ports::Every => (None, l.max_created, l.created_at),
        Ports::Closed => (Some(Vec::new()), l.max_rise, l.rise_at),
        Ports::Watched(k) => {
            let s = &l.port_sets[k];
            let named = if Some(k) == l.external_set { None } else { Some(s.ports.clone()) };
            (named, s.max_created, s.created_at)
        }
    };
    if created.1 > tol {
        let (step, time) = created.2.unwrap_or((0, 0.0));
        findings.push(Finding::Created { ports: created.0.clone(), step, time, energy: created.1 });
        if l.integrator == Method::DiscreteGradient4 && l.dissipators.iter().any(|d| d.min_step < 0.0) {
            // the energy came back from a dissipator through the backward sub-step
            findings.push(Finding::NegativeSubStep);
        }
    }
    let counted: Option<&[String]> = match ports {
        Ports::All | Ports::Every => None,
        Ports::Closed => Some(&[]),
        Ports::Watched(k) => Some(&l.port_sets[k].ports),
    };
    if let Some(counted) = counted {
        for i in &l.inputs {
            // a multiplier supplies nothing by construction: what it shows is the balance's round-off
            let allowed = if i.constraint { tol } else { own_tolerance(rel_tol, i.moved, scale) };
            if counted.contains(&i.name) || i.max_cumulative <= allowed {
                continue;
            }
            findings.push(if i.internal && Some(ports) == l.external_set.map(Ports::Watched) {
                Finding::InternalSource { input: i.name.clone(), energy: i.max_cumulative }
            } else {
                Finding::Supplied { input: i.name.clone(), energy: i.max_cumulative }
            });
        }
    }
    for d in &l.dissipators {
        if d.min_step < -own_tolerance(rel_tol, d.moved, scale) {
            findings.push(Finding::DissipatorReturned {
                element: d.name.clone(),
                energy: d.min_step,
                by_integrator: l.integrator == Method::DiscreteGradient4,
            });
        }
    }
    for m in &l.two_ports {
        // what a two-port keeps is the round-off of the powers it carries, however large or
        // small the run's energy scale (energy circulating through a loop of two-ports moves
        // no storage)
        if m.max_step_net > own_tolerance(rel_tol, m.through, scale) {
            findings.push(Finding::TwoPortKept { element: m.element.clone(), energy: m.max_step_net });
        }
    }
    for s in &l.subsystems {
        // its balance adds its ports' powers, whose round-off is relative to what they carried
        if s.max_created > tol.max(own_tolerance(rel_tol, s.moved, scale)) {
            findings.push(Finding::SubsystemCreated { instance: s.instance.clone(), energy: s.max_created });
        }
    }
    let worst = l.worst;
    Audit {
        max_abs_residual: l.max_abs_residual(),
        max_rel_residual: l.max_abs_residual() / scale,
        worst_step: worst.map(|(k, s)| (k, s.t)),
        energy_scale: scale,
        tolerance: rel_tol,
        passive: !findings.iter().any(Finding::breaks_passivity),
        balanced: non_finite.is_none() && worst.is_none_or(|(_, s)| s.residual.abs() <= tol),
        findings,
        table: l.table(),
    }
}

impl Ledger {
    /// Checks the balance and passivity with a relative tolerance `rel_tol` (relative to
    /// [`energy_scale`](Self::energy_scale)); passivity with respect to the inputs driven from
    /// outside (every input, unless some is driven by the model's own state: see
    /// [`FlowEntry::internal`](super::FlowEntry::internal)).
    pub fn audit(&self, rel_tol: f64) -> Audit {
        audit(self, rel_tol, Ports::All)
    }

    /// [`audit`](Self::audit) with passivity with respect to `ports` only: the other inputs
    /// count as part of the system, so energy they supply is energy the system created. An
    /// empty set is the closed-loop check (nothing may come from outside). `None` when the set
    /// is neither empty, nor all inputs, nor watched during the run.
    pub fn audit_wrt(&self, rel_tol: f64, ports: &[&str]) -> Option<Audit> {
        if ports.is_empty() {
            return Some(audit(self, rel_tol, Ports::Closed));
        }
        let mut want: Vec<&str> = ports.to_vec();
        want.sort_unstable();
        want.dedup();
        let mut all: Vec<&str> = self.inputs.iter().map(|i| i.name.as_str()).collect();
        all.sort_unstable();
        if want == all {
            return Some(audit(self, rel_tol, Ports::Every));
        }
        let k = self.port_sets.iter().position(|s| {
            let mut have: Vec<&str> = s.ports.iter().map(String::as_str).collect();
            have.sort_unstable();
            have == want
        })?;
        Some(audit(self, rel_tol, Ports::Watched(k)))
    }
}

#[cfg(test)]
mod tests {
    use super::{Finding, Ports, audit};
    use crate::ledger::{Ledger, RoutedEntry, StepTotals, SubsystemEntry};
    use crate::method::Method;

    fn ledger_with_residual(residual: f64) -> Ledger {
        let mut l = Ledger::empty(Method::DiscreteGradient, 1.0);
        l.noise_scale = 1.0;
        l.n_steps = 4;
        l.worst = Some((3, StepTotals { t: 0.4, stored: 0.0, dissipated: 0.0, supplied: 0.0, residual }));
        l
    }

    #[test]
    fn a_residual_that_is_not_finite_is_neither_balanced_nor_passive() {
        for r in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            let a = audit(&ledger_with_residual(r), 1e-10, Ports::All);
            assert!(!a.balanced && !a.passive, "{r}: {a}");
            assert!(a.findings.iter().any(|f| matches!(f, Finding::NonFinite { step: 3, .. })), "{r}: {a}");
            assert!(!a.to_string().contains("balanced and passive"), "{a}");
        }
        // an energy scale that is not finite (an energy that overflowed) likewise
        let mut l = ledger_with_residual(0.0);
        l.noise_scale = f64::INFINITY;
        let a = audit(&l, 1e-10, Ports::All);
        assert!(!a.balanced && !a.passive, "{a}");
        // a finite residual within the tolerance is balanced
        assert!(audit(&ledger_with_residual(1e-17), 1e-10, Ports::All).ok());
    }

    fn two_port(kept: f64, through: f64) -> RoutedEntry {
        RoutedEntry { element: "tf".into(), routed: 0.0, net: kept, max_step_net: kept, through }
    }

    fn kept_findings(l: &Ledger) -> usize {
        audit(l, 1e-10, Ports::All).findings.iter().filter(|f| matches!(f, Finding::TwoPortKept { .. })).count()
    }

    #[test]
    fn a_two_port_is_judged_by_the_energy_it_carried() {
        // energy circulating through a loop of two-ports moves no storage: the run's scale is
        // the booking's round-off of a storage that stood still, far below what they carried
        let mut l = ledger_with_residual(0.0);
        l.noise_scale = 3.7e-18;
        l.two_ports.push(two_port(8.7e-22, 1.3e-4));
        assert_eq!(kept_findings(&l), 0, "{}", audit(&l, 1e-10, Ports::All));
        // a two-port that kept a millionth of what it carried is a finding at any scale
        for scale in [1e-18, 1.0, 1e6] {
            l.noise_scale = scale;
            l.two_ports[0] = two_port(1e-6 * 1.3e-4, 1.3e-4);
            assert_eq!(kept_findings(&l), 1, "scale {scale}");
            assert!(!audit(&l, 1e-10, Ports::All).passive);
        }
        // one that barely carried anything is judged by a millionth of the run's scale
        l.noise_scale = 1.0;
        l.two_ports[0] = two_port(5e-17, 0.0);
        assert_eq!(kept_findings(&l), 0);
        l.two_ports[0] = two_port(5e-16, 0.0);
        assert_eq!(kept_findings(&l), 1);
    }

    #[test]
    fn a_subsystem_is_judged_by_its_ports_and_by_the_run() {
        let sub = |created: f64, moved: f64| SubsystemEntry {
            instance: "arm".into(),
            supplied: 0.0,
            stored_change: created,
            dissipated: 0.0,
            max_created: created,
            through: Vec::new(),
            moved,
            blocks: Vec::new(),
            dissipators: Vec::new(),
            ports: Vec::new(),
            h0: 0.0,
        };
        let created = |l: &Ledger| {
            audit(l, 1e-10, Ports::All).findings.iter().any(|f| matches!(f, Finding::SubsystemCreated { .. }))
        };
        let mut l = ledger_with_residual(0.0);
        // round-off of what its ports carried, far above the run's scale
        l.subsystems.push(sub(1e-16, 10.0));
        l.noise_scale = 1e-9;
        assert!(!created(&l));
        // round-off of the run's scale, though its ports carried little
        l.subsystems[0] = sub(1e-11, 1e-3);
        l.noise_scale = 1.0;
        assert!(!created(&l));
        // created beyond both
        l.subsystems[0] = sub(1e-8, 1e-3);
        assert!(created(&l));
    }
}
