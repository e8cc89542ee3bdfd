//! The tip's kinematics as a continuous signal block: from the joint positions, the tip's
//! position (`x`, `y`, `z`: trace columns and signals a controller reads) and its Jacobian's
//! entries (`dx_dq1`, …), which modulate the transformers from joint to tip flows.

use std::sync::{Arc, Mutex, PoisonError};

use phs_core::{SignalBlock, SignalContext, SignalError};

use super::chain::Chain;
use super::dynamics::{self, Work};

/// The names of the world axes.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// The name of the Jacobian entry `∂ tip_axis / ∂ q_joint`.
pub fn entry_name(axis: usize, joint: &str) -> String {
    format!("d{}_d{joint}", AXES[axis])
}

/// Inputs: the joint positions (named after the joints). Outputs: the tip's position on each
/// exposed axis, then the Jacobian by rows (one row per axis, one entry per joint).
#[derive(Debug)]
pub struct TipKinematics {
    chain: Arc<Chain>,
    work: Mutex<(Work<f64>, Vec<f64>, Vec<f64>)>,
}

impl TipKinematics {
    /// The tip block of `chain` (which has a tip).
    pub fn new(chain: Arc<Chain>) -> Self {
        let n = chain.dof();
        let m = chain.tip.as_ref().map_or(0, |t| t.axes.len());
        Self { work: Mutex::new((Work::new(n), vec![0.0; m], vec![0.0; m * n])), chain }
    }

    fn axes(&self) -> &[usize] {
        self.chain.tip.as_ref().map_or(&[], |t| t.axes.as_slice())
    }
}

impl SignalBlock for TipKinematics {
    fn inputs(&self) -> Vec<String> {
        self.chain.joints.iter().map(|j| j.name.clone()).collect()
    }

    fn outputs(&self) -> Vec<String> {
        let axes = self.axes();
        let mut out: Vec<String> = axes.iter().map(|&a| AXES[a].to_owned()).collect();
        for &a in axes {
            out.extend(self.chain.joints.iter().map(|j| entry_name(a, &j.name)));
        }
        out
    }

    fn evaluate(&self, ctx: &SignalContext<'_>, outputs: &mut [f64]) -> Result<(), SignalError> {
        let n = self.chain.dof();
        let m = self.axes().len();
        let mut guard = self.work.lock().unwrap_or_else(PoisonError::into_inner);
        let (w, x, jac) = &mut *guard;
        dynamics::kinematics(&self.chain, &ctx.inputs[..n], w);
        dynamics::tip(&self.chain, w, x, jac);
        outputs[..m].copy_from_slice(x);
        outputs[m..m + m * n].copy_from_slice(jac);
        Ok(())
    }

    fn continuous(&self) -> bool {
        true
    }
}
