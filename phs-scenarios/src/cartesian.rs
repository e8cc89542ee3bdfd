//! The Cartesian safety case: a multi-DOF arm moved through a head by the Cartesian energy-tank
//! controller (`examples/models/arm7_tank.toml`) or by a constant-parameter Cartesian impedance
//! (`examples/models/arm7_impedance.toml`), the safety metrics of each side by side, and the
//! tank's per-step safety certificate.
//!
//! **The certificate.** With the tank, the arm's side of the contact (the arm, its booked
//! gravity compensation, its joint dampers, the tank) holds `E_robot = T + V + H_g + H_tank`,
//! and `V + H_g = V_max` at every step, so `E_robot = T + V_max + H_tank`. The gate keeps
//! `H_tank ≥ ε` and `T ≥ 0`, and the dampers only take energy; so from any step `k` on, the arm's
//! side can release into its environment at most
//!
//! ```text
//!   B_k = T_k + H_tank,k − ε
//! ```
//!
//! whatever the environment does. [`Certificate`] measures it: for every step `k` the largest
//! release `E_robot(k) − E_robot(j)` over every later step `j` (what left the arm's side, the
//! environment's share of it and the dampers' together) against `B_k`. A body spring of
//! stiffness `k` that takes energy `E` presses with `√(2kE)`, so the arm can never press the
//! contact harder than `√(2 k_contact · max B)`; the summary prints it beside the measured
//! peak force. The constant impedance has no such bound: its force comes from outside the
//! model.

use std::path::Path;

use phs_draw::plot::{Panel, Series};

use phs_model::Model;
use phs_solvers::{Ledger, Trace};

use crate::figure::{FAMILY_KEYS, write_svg_keyed};
use crate::safety;

/// The columns the case reads (the model files' names).
pub mod column {
    /// The head's momentum (kg·m/s).
    pub const HEAD_P: &str = "head.mass.p";
    /// The contact's penetration (m).
    pub const DELTA: &str = "contact.contact.delta";
    /// The arm's kinetic energy (J).
    pub const KINETIC: &str = "arm.energy.kinetic";
    /// The tank's energy (J), with the tank controller.
    pub const H_TANK: &str = "ctrl.H_tank";
    /// The tip's position (m).
    pub const TIP: [&str; 3] = ["arm.tip.x", "arm.tip.y", "arm.tip.z"];
}

/// A failure to run the case: the model's message.
#[derive(Debug)]
pub struct CaseError(pub String);

impl std::fmt::Display for CaseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for CaseError {}

/// The safety metrics of one run (the 1-DOF experiments' definitions, at the tip).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CartesianMetrics {
    /// Energy into the head (and its neck) through its port over the run (J), from the ledger.
    pub energy_to_head: f64,
    /// Largest contact force (N) and when (s).
    pub peak_force: (f64, f64),
    /// Largest power into the head, `m a v` (W), and when (s).
    pub peak_power: (f64, f64),
    /// HIC over 15 ms of the head's acceleration.
    #[serde(rename = "HIC15")]
    pub hic15: f64,
    /// The arm's largest kinetic energy (J).
    pub max_kinetic: f64,
    /// The tip's largest speed (m/s) before the first contact.
    pub speed_at_contact: f64,
}

/// The tank's certificate over a run (see the module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Certificate {
    /// `max_k B_k` (J): the most the arm's side could ever release, at its largest.
    pub largest_bound: f64,
    /// The largest release over any interval `[k, j]` (J).
    pub largest_release: f64,
    /// `B_k` at the start of that interval (J).
    pub bound_there: f64,
    /// `max_k (release from k − B_k)` (J): ≤ 0 when the certificate holds at every step.
    pub worst_margin: f64,
    /// `√(2 k_contact · largest_bound)` (N): the force the arm can never exceed on the contact.
    pub force_bound: f64,
}

/// One run of the case.
#[derive(Debug, Clone)]
pub struct CaseRun {
    /// The model's name.
    pub name: String,
    /// The trace.
    pub trace: Trace,
    /// The ledger.
    pub ledger: Ledger,
    /// Its metrics.
    pub metrics: CartesianMetrics,
    /// The certificate, with a tank (`ctrl.H_tank` in the trace).
    pub certificate: Option<Certificate>,
    /// The tank controller's limits, with a tank.
    pub limits: Option<TankLimits>,
}

/// The tank controller's limits (its part's parameters).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TankLimits {
    /// `E_max` (J).
    pub energy: f64,
    /// `P_max` (W).
    pub power: f64,
    /// `ε` (J).
    pub epsilon: f64,
}

fn col(trace: &Trace, name: &str) -> Result<Vec<f64>, CaseError> {
    trace.column(name).ok_or_else(|| CaseError(format!("the trace has no column '{name}'")))
}

fn param(model: &Model, name: &str) -> Result<f64, CaseError> {
    model.param(name).ok_or_else(|| CaseError(format!("the model has no parameter '{name}'")))
}

/// Runs the model file `path` (the arm, a contact `contact` between its tip and the part
/// `head`) and measures it.
pub fn run_case(path: &Path) -> Result<CaseRun, CaseError> {
    run_case_with(path, &[])
}

/// As [`run_case`], with parameters set first (`("b_joint", 0.0)`, as `--set` does).
pub fn run_case_with(path: &Path, set: &[(&str, f64)]) -> Result<CaseRun, CaseError> {
    let mut model = Model::from_file(path).map_err(|d| CaseError(d.to_string()))?;
    for (name, value) in set {
        model.set(name, *value).map_err(|e| CaseError(e.to_string()))?;
    }
    let r = model.simulate().map_err(|e| CaseError(e.to_string()))?;
    let (trace, ledger) = (r.trace, r.ledger);
    let t = col(&trace, "t")?;
    let contact = param(&model, "contact.stiffness")?;
    let neck =
        (param(&model, "head.mass")?, param(&model, "head.neck_stiffness")?, param(&model, "head.neck_damping")?);
    let (delta, momentum, deflection) =
        (col(&trace, column::DELTA)?, col(&trace, column::HEAD_P)?, col(&trace, "head.neck.q")?);
    // the head measured as the 1-DOF head experiment measures it
    let head = safety::head_signals(&delta, &momentum, &deflection, contact, neck);
    let kinetic = col(&trace, column::KINETIC)?;
    let tip_x = col(&trace, column::TIP[0])?;
    let first_contact = delta.iter().position(|d| *d > 0.0).unwrap_or(t.len() - 1);
    let speed_at_contact =
        (1..=first_contact).map(|k| (tip_x[k] - tip_x[k - 1]).abs() / (t[k] - t[k - 1])).fold(0.0, f64::max);
    let metrics = CartesianMetrics {
        energy_to_head: safety::subsystem_energy(&ledger, "head").unwrap_or(f64::NAN),
        peak_force: safety::peak(&t, &head.force),
        peak_power: safety::peak(&t, &head.power),
        hic15: safety::hic(&t, &head.acceleration_g, 0.015).value,
        max_kinetic: kinetic.iter().copied().fold(0.0, f64::max),
        speed_at_contact,
    };
    let (certificate, limits) = match trace.column(column::H_TANK) {
        None => (None, None),
        Some(h_tank) => {
            let limits = TankLimits {
                energy: param(&model, "ctrl.E_max")?,
                power: param(&model, "ctrl.P_max")?,
                epsilon: param(&model, "ctrl.epsilon")?,
            };
            // the environment's energy at every row: the contact spring and the head on its neck
            let (m, k_neck, _) = neck;
            let environment: Vec<f64> = (0..t.len())
                .map(|k| {
                    0.5 * contact * delta[k].max(0.0).powi(2)
                        + momentum[k] * momentum[k] / (2.0 * m)
                        + 0.5 * k_neck * deflection[k] * deflection[k]
                })
                .collect();
            let robot: Vec<f64> = col(&trace, "H")?.iter().zip(&environment).map(|(h, e)| h - e).collect();
            let bound: Vec<f64> = kinetic.iter().zip(&h_tank).map(|(t, h)| t + h - limits.epsilon).collect();
            (Some(certificate(&robot, &bound, contact)), Some(limits))
        }
    };
    Ok(CaseRun { name: model.name.clone().unwrap_or_default(), trace, ledger, metrics, certificate, limits })
}

/// The certificate of a run with the tank: the arm's side's energy `robot` (the stored energy
/// less the environment's) at every row against `bound`, `B_k = T_k + H_tank,k − ε`; the force
/// bound for a contact spring of stiffness `contact`.
fn certificate(robot: &[f64], bound: &[f64], contact: f64) -> Certificate {
    // the least robot energy from k on, by a backward sweep
    let mut least_after = robot.to_vec();
    for k in (0..robot.len().saturating_sub(1)).rev() {
        least_after[k] = least_after[k].min(least_after[k + 1]);
    }
    let (mut worst, mut release, mut there) = (f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0);
    for k in 0..robot.len() {
        let r = robot[k] - least_after[k];
        worst = worst.max(r - bound[k]);
        if r > release {
            (release, there) = (r, bound[k]);
        }
    }
    let largest_bound = bound.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Certificate {
        largest_bound,
        largest_release: release,
        bound_there: there,
        worst_margin: worst,
        force_bound: (2.0 * contact * largest_bound).sqrt(),
    }
}

/// The comparison table (Markdown) of a run with the tank and one with the constant impedance,
/// and the certificate's lines.
pub fn comparison_markdown(tank: &CaseRun, constant: &CaseRun) -> String {
    let (a, b) = (&tank.metrics, &constant.metrics);
    let rows = [
        ("energy into the head", "J", a.energy_to_head, b.energy_to_head),
        ("peak contact force", "N", a.peak_force.0, b.peak_force.0),
        ("peak power into the head", "W", a.peak_power.0, b.peak_power.0),
        ("HIC15", "", a.hic15, b.hic15),
        ("largest kinetic energy of the arm", "J", a.max_kinetic, b.max_kinetic),
        ("tip speed before the contact", "m/s", a.speed_at_contact, b.speed_at_contact),
    ];
    let mut s = String::from("| metric | unit | Cartesian tank | constant impedance |\n|---|---|---|---|\n");
    for (m, u, x, y) in rows {
        s.push_str(&format!("| {m} | {u} | {x:.4} | {y:.4} |\n"));
    }
    if let Some(c) = &tank.certificate {
        s.push_str(&format!(
            "\nCertificate (tank): the arm's side can release at most B = KE + H_tank − ε from any step on.\n\
             - largest B over the run: {:.6} J\n\
             - largest release over any interval: {:.6} J (B at its start: {:.6} J)\n\
             - worst margin, max over steps of (release − B): {:.3e} J\n\
             - force bound on the contact spring √(2 k B_max): {:.2} N; measured peak force {:.2} N \
             (constant impedance: {:.2} N)\n",
            c.largest_bound,
            c.largest_release,
            c.bound_there,
            c.worst_margin,
            c.force_bound,
            a.peak_force.0,
            b.peak_force.0
        ));
    }
    s
}

/// The null space of the redundant arm with and without its joint dampers (the same tank run,
/// `b_joint = 0` in the second): what the dampers take from the tank and what they give back
/// (Markdown).
pub fn null_space_markdown(damped: &CaseRun, undamped: &CaseRun) -> Result<String, CaseError> {
    let row = |r: &CaseRun| -> Result<[f64; 5], CaseError> {
        let last = |c: &str| col(&r.trace, c).map(|v| v.last().copied().unwrap_or(f64::NAN));
        let joints: f64 = r
            .ledger
            .dissipators
            .iter()
            .filter(|d| d.name.starts_with("arm.") && d.name.ends_with("_damping"))
            .map(|d| d.energy)
            .sum::<f64>()
            + 0.0; // an empty sum is −0
        Ok([joints, last(column::H_TANK)?, last(column::KINETIC)?, last("ctrl.k_c")?, r.metrics.energy_to_head])
    };
    let (a, b) = (row(damped)?, row(undamped)?);
    let names = [
        ("energy the joint dampers took", "J"),
        ("tank at the end", "J"),
        ("the arm's kinetic energy at the end", "J"),
        ("stiffness k_c at the end", "N/m"),
        ("energy into the head", "J"),
    ];
    let mut s =
        String::from("| at t = 2 s | unit | joint dampers 0.5 N·m·s/rad | no joint dampers |\n|---|---|---|---|\n");
    for (((name, unit), x), y) in names.iter().zip(a).zip(b) {
        s.push_str(&format!("| {name} | {unit} | {x:.4} | {y:.4} |\n"));
    }
    Ok(s)
}

/// Writes `tip_path.svg` (the tip's x and z against the reference and the head) and
/// `energies.svg` (kinetic energies, the tank, `E_tot`, the bound; the controller's power) into
/// `out`.
pub fn write_figures(
    out: &std::path::Path,
    tank: &CaseRun,
    constant: &CaseRun,
) -> Result<(), Box<dyn std::error::Error>> {
    let t = tank.trace.column("t").ok_or("no t")?;
    let get = |r: &CaseRun, c: &str| r.trace.column(c).ok_or_else(|| format!("no column {c}"));
    let (xt, xc) = (get(tank, column::TIP[0])?, get(constant, column::TIP[0])?);
    let (zt, zc) = (get(tank, column::TIP[2])?, get(constant, column::TIP[2])?);
    let xd = get(tank, "path_x.value")?;
    let head_x: Vec<f64> = {
        let q = get(tank, "head.neck.q")?;
        let x0 = tank.trace.column("contact.contact.delta").and_then(|d| d.first().copied()).unwrap_or(0.0);
        let start = xt.first().copied().unwrap_or(0.0) - x0;
        q.iter().map(|q| start + q).collect()
    };
    let panels = [
        Panel {
            title: "tip x",
            y_label: "x [m]",
            series: vec![
                Series { name: "reference", values: &xd },
                Series { name: "tank", values: &xt },
                Series { name: "constant", values: &xc },
                Series { name: "head (tank run)", values: &head_x },
            ],
            limits: vec![],
        },
        Panel {
            title: "tip z",
            y_label: "z [m]",
            series: vec![Series { name: "tank", values: &zt }, Series { name: "constant", values: &zc }],
            limits: vec![],
        },
    ];
    write_svg_keyed(&out.join("tip_path.svg"), (900, 600), (2, 1), &t, &panels, &FAMILY_KEYS)?;
    let (ke_t, ke_c) = (get(tank, column::KINETIC)?, get(constant, column::KINETIC)?);
    let h_tank = get(tank, column::H_TANK)?;
    let e_tot = get(tank, "ctrl.E_tot")?;
    let p_c = get(tank, "ctrl.P_c")?;
    let limits = tank.limits.ok_or("the first run has no tank")?;
    let bound: Vec<f64> = ke_t.iter().zip(&h_tank).map(|(k, h)| k + h - limits.epsilon).collect();
    let panels = [
        Panel {
            title: "energies",
            y_label: "J",
            series: vec![
                Series { name: "KE (tank)", values: &ke_t },
                Series { name: "KE (constant)", values: &ke_c },
                Series { name: "H_tank", values: &h_tank },
                Series { name: "E_tot", values: &e_tot },
                Series { name: "bound KE + H_tank − ε", values: &bound },
            ],
            limits: vec![("E_max", limits.energy)],
        },
        Panel {
            title: "controller power (tank)",
            y_label: "W",
            series: vec![Series { name: "P_c", values: &p_c }],
            limits: vec![("P_max", limits.power)],
        },
    ];
    write_svg_keyed(&out.join("energies.svg"), (900, 600), (2, 1), &t, &panels, &FAMILY_KEYS)?;
    Ok(())
}
