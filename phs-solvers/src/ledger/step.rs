//! The energy bookkeeping of one step: the energies dissipated, supplied and routed per
//! element over the step, by the quadrature of the method's stages.

use phs_core::{Phs, Workspace};

/// Energy bookkeeping of one step: energies over the step, per element.
#[derive(Debug, Clone)]
pub(crate) struct StepLedger {
    pub dissipated: Vec<f64>,
    pub supplied: Vec<f64>,
    pub routed: Vec<f64>,
    pub routed_net: Vec<f64>,
    pub boundary: Vec<f64>,
    pub u: Vec<f64>,
    pub y: Vec<f64>,
    pm: Vec<f64>,
    pb: Vec<f64>,
    /// `dissipated` holds the last step's values, which the next [`add`](Self::add) replaces
    /// instead of adding to: clearing a vector of 10⁶ dampers every step is a pass of its own.
    dissipated_stale: bool,
}

impl StepLedger {
    pub fn new(sys: &Phs) -> Self {
        let nd = sys.dissipator_names().len();
        let ni = sys.n_inputs();
        let nm = sys.two_port_elements().len();
        let nb = sys.subsystem_ports().len();
        Self {
            dissipated: vec![0.0; nd],
            supplied: vec![0.0; ni],
            routed: vec![0.0; nm],
            routed_net: vec![0.0; nm],
            boundary: vec![0.0; nb],
            u: vec![0.0; ni],
            y: vec![0.0; ni],
            pm: vec![0.0; 2 * nm],
            pb: vec![0.0; nb],
            dissipated_stale: false,
        }
    }

    pub fn clear(&mut self) {
        self.dissipated_stale = true;
        for v in [&mut self.supplied, &mut self.routed, &mut self.routed_net, &mut self.boundary] {
            v.fill(0.0);
        }
        self.u.fill(0.0);
        self.y.fill(0.0);
    }

    /// Adds the powers of the evaluation in `ws`, times `h·b` (energy), and `b`·(u, y).
    pub fn add(&mut self, sys: &Phs, ws: &mut Workspace, h: f64, b: f64) {
        let w = h * b;
        let d = &mut self.dissipated[..];
        if std::mem::take(&mut self.dissipated_stale) {
            // `0.0 + ` keeps the result bit-identical to adding into a cleared vector (−0.0)
            sys.for_each_dissipation(ws, |k, p| d[k] = 0.0 + w * p);
        } else {
            sys.for_each_dissipation(ws, |k, p| d[k] += w * p);
        }
        sys.outputs_inplace(ws);
        for j in 0..self.u.len() {
            let (u, y) = (ws.inputs()[j], ws.outputs()[j]);
            self.supplied[j] += w * u * y;
            self.u[j] += b * u;
            self.y[j] += b * y;
        }
        sys.two_port_powers_inplace(ws, &mut self.pm);
        for k in 0..self.routed.len() {
            self.routed[k] += w * self.pm[2 * k];
            self.routed_net[k] += w * (self.pm[2 * k] + self.pm[2 * k + 1]);
        }
        sys.boundary_powers_inplace(ws, &mut self.pb);
        for (e, p) in self.boundary.iter_mut().zip(&self.pb) {
            *e += w * p;
        }
    }

    /// The step's dissipated energy, summed as the simulation books it ([`crate::sums`]).
    pub fn total_dissipated(&self) -> f64 {
        crate::sums::sum(self.dissipated.len(), -0.0, |k| self.dissipated[k])
    }

    /// The step's supplied energy, summed as the simulation books it.
    pub fn total_supplied(&self) -> f64 {
        crate::sums::sum(self.supplied.len(), -0.0, |k| self.supplied[k])
    }
}
