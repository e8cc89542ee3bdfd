//! Discrete gradients `∇̄H(x, x')`: `H(x') − H(x) = ∇̄H·(x' − x)` and `∇̄H(x, x) = ∇H(x)`.
//!
//! * quadratic `H = k x²/2` (or `xᵀQx/2`): `∇̄H = ∇H(x̄)` exactly;
//! * one-state storage: the quotient `(H(x') − H(x))/(x' − x)`, replaced by `H'(x̄)` when
//!   `|x' − x|` is below `∛ε · max(1, |x|, |x'|)` (where the quotient would be mostly
//!   cancellation noise; the fallback errs by `O(Δ³ H''')`, far below round-off);
//! * several states: Gonzalez, `∇H(x̄) + [ΔH − ∇H(x̄)·Δ] Δ / |Δ|²`, with the same fallback.

use phs_core::{EnergyLaw, Hamiltonian, Phs};

use crate::method::GradientKind;

/// `∛ε`: relative increment below which quotients fall back to the midpoint gradient.
pub const QUOTIENT_THRESHOLD: f64 = 6.055454452393343e-6;

/// Scratch for vector blocks, and the block energies `H_b(x')` at the last candidate (the
/// quotients and the Newton matrix share them). The energies at the step's start come from the
/// caller, which has them from the last step's ledger.
#[derive(Debug, Clone, Default)]
pub(crate) struct GradientScratch {
    xbar: Vec<f64>,
    /// `H_b(x')` of each non-quadratic block at the last [`discrete_gradient`] candidate
    pub h_cand: Vec<f64>,
    /// `H_b(x)` at the start of a sub-step of a composition, whose caller has no ledger entry
    /// for it ([`Phs::block_energies_inplace`])
    pub h_sub: Vec<f64>,
    /// `∇H(x̄)` of each block of several states at the last candidate, before Gonzalez's
    /// correction (the Newton matrix's slope reads it: [`gonzalez_slope`]); empty without such
    /// a block
    pub g_mid: Vec<f64>,
}

impl GradientScratch {
    pub fn new(sys: &Phs) -> Self {
        let m = sys.energy_blocks().iter().map(|b| b.len).max().unwrap_or(0);
        let nb = if sys.quadratic_diagonal().is_some() { 0 } else { sys.energy_blocks().len() };
        let g_mid = vec![0.0; if sys.has_vector_energy() { sys.n_states() } else { 0 }];
        Self { xbar: vec![0.0; m], h_cand: vec![0.0; nb], h_sub: vec![0.0; nb], g_mid }
    }
}

/// A step's segment from `x` to `x1`, with each energy block's `H_b(x)` (empty when `H` is
/// quadratic and diagonal, whose discrete gradient reads no energies).
#[derive(Clone, Copy)]
pub(crate) struct Segment<'a> {
    pub x: &'a [f64],
    pub x1: &'a [f64],
    pub h_x: &'a [f64],
}

/// `out = ∇̄H(x, x1)`; with `midpoint = true`, `∇H((x + x1)/2)` instead (implicit midpoint).
/// `H(x1)` is left in `scr.h_cand`.
pub(crate) fn discrete_gradient(
    sys: &Phs,
    kind: GradientKind,
    midpoint: bool,
    seg: Segment<'_>,
    out: &mut [f64],
    scr: &mut GradientScratch,
) {
    let Segment { x, x1, h_x } = seg;
    if let Some(k) = sys.quadratic_diagonal() {
        for i in 0..k.len() {
            out[i] = k[i] * 0.5 * (x[i] + x1[i]);
        }
        return;
    }
    // one pass per kind of block over the compact layout (see `EnergyLayout`)
    let layout = sys.energy_layout();
    for q in &layout.quadratic {
        let i = q.state as usize;
        out[i] = q.k * (0.5 * (x[i] + x1[i]));
    }
    for b in &layout.scalar {
        let (i, bi) = (b.state as usize, b.block as usize);
        let (a, c) = (x[i], x1[i]);
        let d = c - a;
        out[i] = if midpoint {
            b.law.gradient(0.5 * (a + c))
        } else if d.abs() > QUOTIENT_THRESHOLD * a.abs().max(c.abs()).max(1.0) {
            let hc = b.law.energy(c);
            scr.h_cand[bi] = hc;
            (hc - h_x[bi]) / d
        } else {
            b.law.gradient(0.5 * (a + c))
        };
    }
    let blocks = sys.energy_blocks();
    for &bi in &layout.vector {
        let bi = bi as usize;
        let b = &blocks[bi];
        let EnergyLaw::Vector(h) = &b.law else { continue };
        let r = b.start..b.start + b.len;
        let len = b.len;
        let xbar = &mut scr.xbar[..len];
        for k in 0..len {
            xbar[k] = 0.5 * (x[b.start + k] + x1[b.start + k]);
        }
        h.gradient(xbar, &mut out[r.clone()]);
        if midpoint || h.quadratic().is_some() {
            continue;
        }
        scr.g_mid[r.clone()].copy_from_slice(&out[r.clone()]);
        let _ = kind; // Auto and Gonzalez coincide on vector blocks
        let h_cand = &mut scr.h_cand[bi];
        gonzalez(&x[r.clone()], &x1[r.clone()], &mut out[r.clone()], || {
            let hc = h.energy(&x1[r.clone()]);
            *h_cand = hc;
            hc - h_x[bi]
        });
    }
}

/// Gonzalez's correction of `grad`, a function's gradient at the midpoint of the segment from
/// `x` to `x1`, into a discrete derivative of it: `grad += (Δf − grad·Δ) Δ/|Δ|²`, so that
/// `f(x1) − f(x) = grad·Δ` exactly. `change` gives `Δf`; it is called only when the segment is
/// longer than `∛ε · max(1, |x|, |x1|)`, below which the midpoint gradient is kept (as for a
/// one-state storage). Shared by an energy of several states and a holonomic constraint.
pub(crate) fn gonzalez(x: &[f64], x1: &[f64], grad: &mut [f64], change: impl FnOnce() -> f64) {
    let (mut dd, mut gd, mut scale) = (0.0, 0.0, 1.0f64);
    for k in 0..grad.len() {
        let d = x1[k] - x[k];
        dd += d * d;
        gd += grad[k] * d;
        scale = scale.max(x[k].abs()).max(x1[k].abs());
    }
    if too_short(dd, scale) {
        return;
    }
    let c = (change() - gd) / dd;
    for k in 0..grad.len() {
        grad[k] += c * (x1[k] - x[k]);
    }
}

/// Whether a segment of squared length `dd` among states of magnitude `scale` (`max(1, |x|,
/// |x1|)`) is too short for Gonzalez's correction (at most `∛ε · scale`): the midpoint gradient
/// is kept. [`gonzalez`] and [`gonzalez_slope`] decide alike, so the Newton matrix is the slope
/// of the gradient it solves.
fn too_short(dd: f64, scale: f64) -> bool {
    dd.sqrt() <= QUOTIENT_THRESHOLD * scale
}

/// Scratch for [`gonzalez_slope`]: `Δ`, `∇H(x')` and the slope of the correction's
/// coefficient, each as long as the longest energy block.
#[derive(Debug, Clone, Default)]
pub(crate) struct SlopeScratch {
    delta: Vec<f64>,
    g1: Vec<f64>,
    w: Vec<f64>,
}

impl SlopeScratch {
    pub fn new(sys: &Phs) -> Self {
        let m = sys.energy_blocks().iter().filter(|b| b.len > 1).map(|b| b.len).max().unwrap_or(0);
        let v = || vec![0.0; m];
        Self { delta: v(), g1: v(), w: v() }
    }
}

/// One energy block's part of a step: its states at the start and at the iterate, its gradient
/// at the midpoint `∇H(x̄)` (the last candidate's, [`GradientScratch::g_mid`]), and its
/// energies `H(x)` and `H(x1)`.
#[derive(Clone, Copy)]
pub(crate) struct BlockStep<'a> {
    pub x: &'a [f64],
    pub x1: &'a [f64],
    pub g_mid: &'a [f64],
    pub h_x: f64,
    pub h_x1: f64,
}

/// Turns `hess`, the midpoint Hessian `∇²H(x̄)` of a block of several states (column-major),
/// into twice the exact derivative of Gonzalez's discrete gradient with respect to `x1`,
/// `z = ∇H(x̄) + c Δ` with `c = (H(x1) − H(x) − ∇H(x̄)·Δ)/|Δ|²`:
///
/// `2 ∂z/∂x1 = ∇²H(x̄) + 2c I + 2 Δ (∂c/∂x1)ᵀ`,
/// `∂c/∂x1 = (∇H(x1) − ∇H(x̄) − ½ ∇²H(x̄) Δ − 2c Δ)/|Δ|²`
///
/// (doubled, as the stage coefficient is ½). With the midpoint Hessian alone Newton converges
/// linearly, at a rate that grows with the step's `|Δ|`: an arm spinning at 50 rad/s took 22
/// iterations of a 30 ms step and stopped at 10⁻¹¹, which left 3·10⁻⁸ J in the balance. Below
/// the threshold where [`gonzalez`] keeps the midpoint gradient, so does this its Hessian.
pub(crate) fn gonzalez_slope(h: &dyn Hamiltonian, step: BlockStep<'_>, hess: &mut [f64], scr: &mut SlopeScratch) {
    let BlockStep { x, x1, g_mid: g, h_x, h_x1 } = step;
    let len = x.len();
    let (delta, g1, w) = (&mut scr.delta[..len], &mut scr.g1[..len], &mut scr.w[..len]);
    // Δ and the threshold, as `gonzalez` forms them
    let (mut dd, mut scale) = (0.0, 1.0f64);
    for k in 0..len {
        let d = x1[k] - x[k];
        delta[k] = d;
        dd += d * d;
        scale = scale.max(x[k].abs()).max(x1[k].abs());
    }
    if too_short(dd, scale) {
        return;
    }
    h.gradient(x1, g1);
    let gd: f64 = g.iter().zip(delta.iter()).map(|(a, b)| a * b).sum();
    let c = (h_x1 - h_x - gd) / dd;
    for k in 0..len {
        let hd: f64 = (0..len).map(|l| hess[k + l * len] * delta[l]).sum();
        w[k] = (g1[k] - g[k] - 0.5 * hd - 2.0 * c * delta[k]) / dd;
    }
    for l in 0..len {
        for k in 0..len {
            hess[k + l * len] += 2.0 * delta[k] * w[l];
        }
        hess[l + l * len] += 2.0 * c;
    }
}
