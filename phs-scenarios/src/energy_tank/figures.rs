//! The output files of a run and the layout of the paper's Figs. 3 and 4.

use phs_elements::TankParams;

use super::{TankRun, column};

impl TankRun {
    /// Writes `trace.csv`, `summary.json`, `fig3_tracking.svg` and `fig4_safety.svg` into
    /// `dir` (created if missing).
    pub fn write_outputs(&self, dir: &std::path::Path, params: &TankParams) -> Result<(), Box<dyn std::error::Error>> {
        use crate::figure::{FAMILY_KEYS, write_svg_keyed};
        use phs_draw::plot::{Panel, Series};
        std::fs::create_dir_all(dir)?;
        let mut csv = Vec::new();
        self.trace.write_csv(&mut csv)?;
        phs_cli::files::write_atomic(&dir.join("trace.csv"), &csv)?;
        let mut summary = self.summary.to_json();
        phs_solvers::unsigned_zeros(&mut summary);
        phs_cli::files::write_atomic(&dir.join("summary.json"), serde_json::to_string_pretty(&summary)?.as_bytes())?;
        use column::*;
        let c = |name: &str| self.trace.require_values(name);
        let t = c(T)?;
        let (xd, x, xe) = (c(X_D)?, c(X)?, c(X_E)?);
        let s = |name, values| Series { name, values };
        write_svg_keyed(
            &dir.join("fig3_tracking.svg"),
            (800, 480),
            (1, 1),
            &t,
            &[Panel {
                title: "Fig. 3 — tracking: desired x_d, actual x, error x_e",
                y_label: "position [m]",
                series: vec![s("x_d", &xd), s("x", &x), s("x_e", &xe)],
                limits: vec![],
            }],
            &FAMILY_KEYS,
        )?;
        let cols: Vec<Vec<f64>> =
            [E_TOT, P_C, K_C, B, F_C, H_TANK, H_PLANT, H_TOTAL].into_iter().map(c).collect::<Result<_, _>>()?;
        let panel = |title, y_label, series, limits| Panel { title, y_label, series, limits };
        write_svg_keyed(
            &dir.join("fig4_safety.svg"),
            (1000, 900),
            (3, 2),
            &t,
            &[
                panel("E_tot (eq. 7)", "energy [J]", vec![s("E_tot", &cols[0])], vec![("E_max", params.energy_limit)]),
                panel("P_c (eq. 9)", "power [W]", vec![s("P_c", &cols[1])], vec![("P_cmax", params.power_limit)]),
                panel("stiffness k_c (eq. 8)", "k_c [N/m]", vec![s("k_c", &cols[2])], vec![]),
                panel("damping b (eq. 10)", "b [N·s/m]", vec![s("b", &cols[3])], vec![]),
                panel("force F_c (eq. 11)", "F_c [N]", vec![s("F_c", &cols[4])], vec![]),
                panel(
                    "energies",
                    "energy [J]",
                    vec![s("H_tank", &cols[5]), s("H_plant", &cols[6]), s("H_total", &cols[7])],
                    vec![],
                ),
            ],
            &FAMILY_KEYS,
        )?;
        Ok(())
    }
}
