//! Tank vs constant controller on one experiment: the comparison table (`comparison.csv`,
//! `comparison.md`) and the figures laid out like the paper's.

use std::path::Path;

use crate::energy_tank::{Controller, RunError, RunOptions, Scenario, TankRun, column, run};
use crate::figure::{FAMILY_KEYS, write_svg_keyed};
use phs_draw::plot::{Panel, Series};

/// One scenario run with both controllers (same options otherwise).
#[derive(Debug, Clone)]
pub struct Comparison {
    /// The scenario.
    pub scenario: Scenario,
    /// With the energy-tank controller.
    pub tank: TankRun,
    /// With the constant impedance controller.
    pub constant: TankRun,
}

/// One metric, side by side.
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonRow {
    /// Metric name (the key in `summary.json`).
    pub metric: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// With the tank controller.
    pub tank: f64,
    /// With the constant controller.
    pub constant: f64,
}

/// Runs `opts` with both controllers.
pub fn compare(opts: &RunOptions) -> Result<Comparison, RunError> {
    let tank = run(&RunOptions { controller: Controller::Tank, ..opts.clone() })?;
    let constant = run(&RunOptions { controller: Controller::Constant, ..opts.clone() })?;
    Ok(Comparison { scenario: opts.scenario, tank, constant })
}

type Getter = fn(&TankRun) -> Option<f64>;

fn metric_table(s: Scenario) -> Vec<(&'static str, &'static str, Getter)> {
    let x = if s == Scenario::Head { "m" } else { "rad" };
    let mut rows: Vec<(&'static str, &'static str, Getter)> = vec![
        ("max_tracking_error", x, |r| r.summary.safety.as_ref().map(|m| m.max_tracking_error)),
        ("final_position_error", x, |r| Some(r.summary.final_position_error)),
        ("max_E_tot", "J", |r| Some(r.summary.max_e_tot)),
        ("max_P_c", "W", |r| Some(r.summary.max_p_c)),
        ("max_controller_power", "W", |r| r.summary.safety.as_ref().map(|m| m.max_controller_power)),
        ("max_plant_power", "W", |r| r.summary.safety.as_ref().map(|m| m.max_plant_power)),
        ("energy_from_controller", "J", |r| r.summary.safety.as_ref().map(|m| m.energy_from_controller)),
        ("time_energy_limited", "s", |r| r.summary.safety.as_ref().map(|m| m.time_energy_limited)),
        ("time_power_limited", "s", |r| r.summary.safety.as_ref().map(|m| m.time_power_limited)),
        ("time_tank_gated", "s", |r| r.summary.safety.as_ref().map(|m| m.time_tank_gated)),
        ("final_tank_energy", "J", |r| r.summary.safety.as_ref().map(|m| m.final_tank_energy)),
    ];
    match s {
        Scenario::Exp1Friction => rows.push(("friction_loss", "J", |r| r.summary.safety.as_ref()?.friction_loss)),
        Scenario::Exp2 => rows.extend([
            ("energy_into_obstacle", "J", (|r| r.summary.safety.as_ref()?.energy_into_obstacle) as Getter),
            ("energy_from_human", "J", |r| r.summary.safety.as_ref()?.energy_from_human),
            ("contact_loss", "J", |r| r.summary.safety.as_ref()?.contact_loss),
            ("peak_contact_force", "N·m", |r| r.summary.safety.as_ref()?.peak_contact_force),
            ("contact_time", "s", |r| r.summary.safety.as_ref()?.contact_time),
        ]),
        Scenario::Head => rows.extend([
            ("work_on_head", "J", (|r| r.summary.safety.as_ref()?.work_on_head) as Getter),
            ("peak_contact_force", "N", |r| r.summary.safety.as_ref()?.peak_contact_force),
            ("peak_head_power", "W", |r| r.summary.safety.as_ref()?.peak_head_power),
            ("peak_head_port_power", "W", |r| r.summary.safety.as_ref()?.peak_head_port_power),
            ("peak_head_acceleration_g", "g", |r| r.summary.safety.as_ref()?.peak_head_acceleration_g),
            ("HIC15", "", |r| r.summary.safety.as_ref()?.hic15),
            ("HIC36", "", |r| r.summary.safety.as_ref()?.hic36),
            ("impacts", "", |r| r.summary.safety.as_ref()?.impacts.map(|n| n as f64)),
            ("contact_time", "s", |r| r.summary.safety.as_ref()?.contact_time),
        ]),
        _ => {}
    }
    rows
}

impl Comparison {
    /// The metrics of the scenario, tank vs constant.
    pub fn rows(&self) -> Vec<ComparisonRow> {
        metric_table(self.scenario)
            .into_iter()
            .map(|(metric, unit, get)| ComparisonRow {
                metric,
                unit,
                tank: get(&self.tank).unwrap_or(f64::NAN),
                constant: get(&self.constant).unwrap_or(f64::NAN),
            })
            .collect()
    }

    /// The table as CSV (`metric,unit,tank,constant`; shortest exact decimals). The metric
    /// names and units are fixed identifiers without commas or quotes, so no field needs
    /// quoting and the workspace's CSV writer for traces is not needed here.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("metric,unit,tank,constant\n");
        for r in self.rows() {
            s.push_str(&format!("{},{},{:?},{:?}\n", r.metric, r.unit, r.tank, r.constant));
        }
        s
    }

    /// The table as Markdown (six decimals; a value that rounds to zero prints as `0.000000`,
    /// whatever its sign).
    pub fn to_markdown(&self) -> String {
        let mut s = format!(
            "| {} | unit | tank | constant |\n|---|---|---:|---:|\n",
            format_args!("metric ({})", self.scenario)
        );
        for r in self.rows() {
            s.push_str(&format!("| {} | {} | {} | {} |\n", r.metric, r.unit, fixed6(r.tank), fixed6(r.constant)));
        }
        s
    }

    /// Writes `comparison.csv`, `comparison.md` and the scenario's comparison figures into `dir`.
    pub fn write_outputs(&self, dir: &Path) -> Result<Vec<String>, Box<dyn std::error::Error>> {
        std::fs::create_dir_all(dir)?;
        phs_cli::files::write_atomic(&dir.join("comparison.csv"), self.to_csv().as_bytes())?;
        phs_cli::files::write_atomic(&dir.join("comparison.md"), self.to_markdown().as_bytes())?;
        let mut written = vec!["comparison.csv".to_owned(), "comparison.md".to_owned()];
        written.extend(self.write_figures(dir)?);
        Ok(written)
    }

    fn tank_params(&self) -> phs_elements::TankParams {
        self.scenario.params()
    }

    fn write_figures(&self, dir: &Path) -> Result<Vec<String>, Box<dyn std::error::Error>> {
        // the paper trace's columns (a missing one is an error, never zeros)
        let tc = |name: &str| self.tank.trace.require_values(name);
        let cc = |name: &str| self.constant.trace.require_values(name);
        let t = tc(column::T)?;
        let params = self.tank_params();
        let (xd, x_t, x_c) = (tc(column::X_D)?, tc(column::X)?, cc(column::X)?);
        let (e_t, e_c) = (tc(column::E_TOT)?, cc(column::E_TOT)?);
        let (pc_t, pc_c) = (tc(column::P_C)?, cc(column::P_C)?);
        let (k_t, b_t, h_t) = (tc(column::K_C)?, tc(column::B)?, tc(column::H_TANK)?);
        let (err_t, err_c) = (tc(column::X_E)?, cc(column::X_E)?);
        let (pp_t, pp_c) = (tc(column::P_PLANT)?, cc(column::P_PLANT)?);
        let s = |name, values| Series { name, values };
        let panel = |title, y_label, series, limits| Panel { title, y_label, series, limits };
        // the controller's limits and adaptation, shared by the exp1 and exp2 figures
        let limit_panels = || {
            vec![
                panel(
                    "E_tot",
                    "energy [J]",
                    vec![s("tank", &e_t), s("constant", &e_c)],
                    vec![("E_max", params.energy_limit)],
                ),
                panel(
                    "P_c",
                    "power [W]",
                    vec![s("tank", &pc_t), s("constant", &pc_c)],
                    vec![("P_cmax", params.power_limit)],
                ),
                panel("stiffness k_c (tank)", "k_c [N·m/rad]", vec![s("k_c", &k_t)], vec![]),
                panel("damping b (tank)", "b [N·m·s/rad]", vec![s("b", &b_t)], vec![]),
                panel("tank energy", "energy [J]", vec![s("H_tank", &h_t)], vec![("ε", params.epsilon)]),
            ]
        };
        let mut files = Vec::new();
        match self.scenario {
            Scenario::Exp1 | Scenario::Exp1Friction => {
                let f6 = "fig6_motion.svg";
                write_svg_keyed(
                    &dir.join(f6),
                    (800, 480),
                    (1, 1),
                    &t,
                    &[panel(
                        "Fig. 6 — joint angle: reference, tank controller, constant controller",
                        "angle [rad]",
                        vec![s("x_d", &xd), s("x (tank)", &x_t), s("x (constant)", &x_c)],
                        vec![],
                    )],
                    &FAMILY_KEYS,
                )?;
                let f7 = "fig7_safety.svg";
                let mut panels = limit_panels();
                panels.push(panel(
                    "power reaching the link (dE_kin/dt)",
                    "power [W]",
                    vec![s("tank", &pp_t), s("constant", &pp_c)],
                    vec![("P_cmax", params.power_limit)],
                ));
                write_svg_keyed(&dir.join(f7), (1000, 1050), (3, 2), &t, &panels, &FAMILY_KEYS)?;
                let f8 = "fig8_error.svg";
                write_svg_keyed(
                    &dir.join(f8),
                    (800, 480),
                    (1, 1),
                    &t,
                    &[panel(
                        "Fig. 8 — motion error x_d − x with the safety limits (tank) and without (constant)",
                        "error [rad]",
                        vec![s("with limits (tank)", &err_t), s("without limits (constant)", &err_c)],
                        vec![],
                    )],
                    &FAMILY_KEYS,
                )?;
                files.extend([f6, f7, f8].map(String::from));
            }
            Scenario::Exp2 => {
                let (tau_t, tau_c, push) = (tc(column::TAU_CONTACT)?, cc(column::TAU_CONTACT)?, tc(column::TAU_PUSH)?);
                let f10 = "fig10_collision.svg";
                let mut panels = vec![
                    panel(
                        "joint angle (obstacle at x_w)",
                        "angle [rad]",
                        vec![s("x_d", &xd), s("x (tank)", &x_t), s("x (constant)", &x_c)],
                        vec![("obstacle x_w", super::OBSTACLE.0)],
                    ),
                    panel(
                        "contact torque and human push",
                        "torque [N·m]",
                        vec![s("contact (tank)", &tau_t), s("contact (constant)", &tau_c), s("push", &push)],
                        vec![],
                    ),
                ];
                panels.extend(limit_panels());
                panels.push(panel(
                    "motion error",
                    "error [rad]",
                    vec![s("tank", &err_t), s("constant", &err_c)],
                    vec![],
                ));
                write_svg_keyed(&dir.join(f10), (1000, 1400), (4, 2), &t, &panels, &FAMILY_KEYS)?;
                files.push(f10.into());
            }
            Scenario::Head => {
                let (xh_t, xh_c) = (tc(column::X_HEAD)?, cc(column::X_HEAD)?);
                let (f_t, f_c) = (tc(column::F_CONTACT)?, cc(column::F_CONTACT)?);
                let (a_t, a_c) = (tc(column::A_HEAD_G)?, cc(column::A_HEAD_G)?);
                let (ph_t, ph_c) = (tc(column::P_HEAD)?, cc(column::P_HEAD)?);
                let f = "fig_head_impact.svg";
                write_svg_keyed(
                    &dir.join(f),
                    (1000, 1150),
                    (3, 2),
                    &t,
                    &[
                        vec![
                            panel(
                                "robot and head positions",
                                "position [m]",
                                vec![
                                    s("x_d", &xd),
                                    s("robot (tank)", &x_t),
                                    s("robot (constant)", &x_c),
                                    s("head (tank)", &xh_t),
                                    s("head (constant)", &xh_c),
                                ],
                                vec![],
                            ),
                            panel("contact force", "force [N]", vec![s("tank", &f_t), s("constant", &f_c)], vec![]),
                            panel("head acceleration", "a [g]", vec![s("tank", &a_t), s("constant", &a_c)], vec![]),
                            panel(
                                "power into the head m_h a v_h",
                                "power [W]",
                                vec![s("tank", &ph_t), s("constant", &ph_c)],
                                vec![],
                            ),
                        ],
                        // E_tot and P_c, as in the exp1 and exp2 figures
                        limit_panels().into_iter().take(2).collect(),
                    ]
                    .concat(),
                    &FAMILY_KEYS,
                )?;
                files.push(f.into());
            }
            _ => {}
        }
        Ok(files)
    }
}

/// `v` with six decimals, without the sign of a value that rounds to zero (`-1e-15` → `0.000000`):
/// how the comparison tables, and the book's tables of the same runs, print an energy.
pub fn fixed6(v: f64) -> String {
    let s = format!("{v:.6}");
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| b == b'0' || b == b'.') => rest.to_owned(),
        _ => s,
    }
}
