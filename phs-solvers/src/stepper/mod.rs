//! One step of each integrator, with the energy bookkeeping of the step.
//!
//! One file per method family around one Newton driver ([`driver`]): the discrete gradient
//! and the midpoint rule ([`discrete_gradient`]), the fourth-order composition of discrete
//! gradient steps ([`composition`]), Gauss–Legendre collocation ([`gauss`]),
//! explicit Runge–Kutta ([`explicit`]), with their tableaux ([`tableau`]).
//!
//! Implicit methods solve their stage equations by Newton with the matrix `I − h (C ⊗ A H)`
//! (see [`crate::newton`]), factored once for the whole run on linear time-invariant models.
//! On other models the one-stage methods (discrete gradient, midpoint) refresh it at the first
//! iteration of every step, with the signals' dependence on the state in it (finite
//! differences), and halve a step that raises the residual (kinked laws); Gauss–Legendre keeps
//! the matrix of the step's start until convergence slows. A linear model's one-stage step is
//! one solve for the midpoint and one evaluation (`predict_linear`). The tolerance is raised to
//! the round-off of the longest sum a flow row forms, and a residual that an exact Newton step
//! no longer halves stops at that floor (see [`driver`]). The discrete-gradient and midpoint
//! steps take as their result the increment of the converged discrete gradient,
//! `x' = x + h F(∇̄H)` (formed in the pass of the last residual), not the last iterate, so that
//! the power balance holds to round-off rather than to the Newton tolerance.

mod composition;
mod constrained;
mod discrete_gradient;
mod driver;
pub use driver::ROUND_OFF_MARGIN;
mod explicit;
mod gauss;
pub(crate) mod switch;
mod tableau;

use phs_core::{BlockSelection, Gradient, Phs, PhsError, Workspace};

use crate::ledger::StepLedger;
use composition::CompositionScratch;
use constrained::ConstrainedScratch;
use discrete_gradient::OneStageScratch;
use explicit::ExplicitScratch;
use gauss::GaussScratch;
use switch::SwitchScratch;
use tableau::Tableau;

use crate::method::{GradientKind, Method};
use crate::newton::NewtonMatrix;

/// What every step works from: the system, the start `(t, x)`, the step `h` and the blocks'
/// discrete state.
#[derive(Clone, Copy)]
pub(crate) struct StepAt<'a> {
    pub sys: &'a Phs,
    pub t: f64,
    pub h: f64,
    pub x: &'a [f64],
    pub bs: &'a [f64],
}

/// The energy at a step's start, as the ledger left it: each energy block's `H_b(x)` (`blocks`,
/// so that the discrete gradient's quotients need not recompute them; empty when
/// `H = ½ Σ kᵢ xᵢ²`, whose discrete gradient reads no energies) and the total `H(x)` (a scheme
/// that can amplify a damped mode judges by it).
#[derive(Clone, Copy)]
pub(crate) struct Stored<'a> {
    pub blocks: &'a [f64],
    pub total: f64,
}

/// Why a step failed (the simulation adds time, step and the partial trace).
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum StepFailure {
    Newton {
        residual: f64,
        iterations: usize,
    },
    Singular,
    Model(PhsError),
    /// The scheme amplifies a damped mode: its dissipators returned `energy` over the last
    /// steps, with `stored` in the system (see [`composition`]).
    DampingAmplified {
        energy: f64,
        stored: f64,
    },
}

impl From<PhsError> for StepFailure {
    fn from(e: PhsError) -> Self {
        StepFailure::Model(e)
    }
}

/// Counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Statistics {
    /// Steps taken.
    pub steps: usize,
    /// Model evaluations (update and flow), finite-difference columns included; the inputs a
    /// linear step reads before its solve are not counted.
    pub evaluations: usize,
    /// Newton iterations, summed over steps.
    pub newton_iterations: usize,
    /// Newton-matrix factorizations.
    pub factorizations: usize,
    /// Trial steps beyond the first, taken to solve switches (an energy tank's gate at its
    /// floor; see `phs_core::signal`, *Switches*).
    pub switch_trials: usize,
}

/// One step of the run's integrator: what every scheme shares (the workspace, the Newton
/// matrix, the tolerance, the step's ledger, the statistics) and the scratch of the scheme's
/// own family (allocated for that family only; the others stay empty).
pub(crate) struct Stepper {
    pub method: Method,
    tol: f64,
    max_iter: usize,
    pub ws: Workspace,
    newton: Option<NewtonMatrix>,
    lti: bool,
    /// Some energy block of several states is not quadratic (a field), so Newton's rate is
    /// linear: the discrete gradient solves to a hundredth of the tolerance.
    vector_energy: bool,
    /// Some block measures a co-energy ([`Phs::measures_co_energy`]).
    measures_co_energy: bool,
    /// `B = ∂ẋ/∂u` of a linear system as (row, column, value).
    input_flow: Vec<(usize, usize, f64)>,
    factored_h: f64,
    tab: Tableau,
    /// The discrete gradient's and the midpoint rule's scratch (also the composition's).
    one: OneStageScratch,
    /// The fourth-order composition's.
    comp: CompositionScratch,
    /// Gauss–Legendre's.
    gauss: GaussScratch,
    /// Explicit Runge–Kutta's.
    explicit: ExplicitScratch,
    /// The constrained one-stage step's (empty without constraints).
    pub(crate) con: ConstrainedScratch,
    pub ledger: StepLedger,
    /// The switches' scratch (empty without switches).
    pub switches: SwitchScratch,
    /// True when some block is sampled: the evaluations of a step then evaluate only the
    /// continuous blocks (period 0 in `periods`) and the others keep their held outputs.
    held: bool,
    /// Each block's sample period in steps ([`BlockClock::periods`](crate::BlockClock::periods)).
    periods: Vec<usize>,
    pub stats: Statistics,
}

/// The co-energy an evaluation's flow is taken at.
#[derive(Clone, Copy)]
enum CoEnergy<'z> {
    /// `∇H(x)` at the evaluation point.
    Gradient,
    /// These values (a discrete gradient).
    Given(&'z [f64]),
    /// Already in the workspace ([`Workspace::co_energy_mut`]), and equal to `∇H(x)`: written by
    /// the pass that formed the evaluation point.
    InWorkspace,
    /// In the workspace as for `InWorkspace`, and the inputs of this time with it, on a system
    /// whose update sets nothing else ([`Phs::update_inputs`] succeeded): the update is skipped.
    Updated,
}

/// The residual is relative to `max |x|`, but to no less than this (`MIN_POSITIVE/ε ≈ 1e-292`):
/// a state decaying towards the subnormal range (below 2.2e-308, a damped system after
/// thousands of seconds) loses relative precision, and a residual relative to it would never
/// converge. Generated code (`phs generate`) takes it too.
pub const SMALLEST_SCALE: f64 = f64::MIN_POSITIVE / f64::EPSILON;

fn max_abs(v: &[f64]) -> f64 {
    max_abs_of(v.len(), |i| v[i])
}

/// `max |f(i)|` over `i < n`, NaN when some `f(i)` is not finite (a residual must not hide
/// one). Reduced in four independent lanes: one running maximum is a chain of compare and
/// select whose latency, at two per state, cost as much as the rest of the residual.
#[inline(always)]
fn max_abs_of(n: usize, mut f: impl FnMut(usize) -> f64) -> f64 {
    max_abs2_of(n, |i| (f(i), 0.0)).0
}

/// `(max |a(i)|, max |b(i)|)` over `i < n` for `f(i) = (a(i), b(i))`, each NaN when some of its
/// terms is not finite, in one pass (see [`max_abs_of`]).
#[inline(always)]
fn max_abs2_of(n: usize, mut f: impl FnMut(usize) -> (f64, f64)) -> (f64, f64) {
    let (mut ma, mut mb) = ([0.0f64; 4], [0.0f64; 4]);
    // 0·v is 0 for a finite v and NaN otherwise
    let (mut pa, mut pb) = ([0.0f64; 4], [0.0f64; 4]);
    let mut lane = |l: usize, (a, b): (f64, f64)| {
        let (aa, ab) = (a.abs(), b.abs());
        ma[l] = if aa > ma[l] { aa } else { ma[l] };
        mb[l] = if ab > mb[l] { ab } else { mb[l] };
        pa[l] += a * 0.0;
        pb[l] += b * 0.0;
    };
    let mut i = 0;
    while i + 4 <= n {
        for l in 0..4 {
            lane(l, f(i + l));
        }
        i += 4;
    }
    while i < n {
        lane(0, f(i));
        i += 1;
    }
    let max = |m: [f64; 4], p: [f64; 4]| {
        if (p[0] + p[1] + p[2] + p[3]).is_nan() { f64::NAN } else { m[0].max(m[1]).max(m[2].max(m[3])) }
    };
    (max(ma, pa), max(mb, pb))
}

impl Stepper {
    /// `periods`: each block's sample period in steps ([`BlockClock::periods`](crate::BlockClock::periods));
    /// with any sampled block, a step evaluates only the continuous ones.
    pub fn new(sys: &Phs, method: Method, kind: GradientKind, tol: f64, max_iter: usize, periods: Vec<usize>) -> Self {
        let n = sys.n_states();
        let tab = Tableau::for_method(method);
        let s = tab.s;
        let held = periods.iter().any(|&p| p > 0);
        let which = if held { BlockSelection::Continuous(&periods) } else { BlockSelection::All };
        let newton = method.is_implicit().then(|| NewtonMatrix::new(sys, s, &tab.a, which));
        // a residual cannot be resolved below the round-off of the longest sum forming it (a
        // junction gathering 10⁶ bonds): ask for no less than 4ε per term
        let floor = 4.0 * f64::EPSILON * newton.as_ref().map_or(0, |m| m.longest_sum) as f64;
        let coupled = newton.as_ref().is_some_and(|m| !m.coupling.states.is_empty());
        let lti = sys.is_linear();
        let one_stage = matches!(method, Method::DiscreteGradient | Method::Midpoint | Method::DiscreteGradient4);
        let composed = method == Method::DiscreteGradient4;
        let gauss = matches!(method, Method::Gauss2 | Method::Gauss3);
        Self {
            method,
            tol: tol.max(floor),
            max_iter,
            ws: sys.workspace(),
            newton,
            lti,
            vector_energy: sys
                .energy_blocks()
                .iter()
                .any(|b| matches!(&b.law, phs_core::EnergyLaw::Vector(h) if h.quadratic().is_none())),
            measures_co_energy: sys.measures_co_energy(),
            input_flow: if lti && method.is_implicit() {
                sys.input_flow_matrix().map(|b| b.triplets()).unwrap_or_default()
            } else {
                Vec::new()
            },
            factored_h: f64::NAN,
            one: if one_stage { OneStageScratch::new(sys, kind, coupled) } else { OneStageScratch::default() },
            comp: if composed {
                CompositionScratch::new(n, lti.then(|| NewtonMatrix::new(sys, s, &tab.a, which)))
            } else {
                CompositionScratch::default()
            },
            gauss: if gauss { GaussScratch::new(s, n) } else { GaussScratch::default() },
            explicit: if method.is_implicit() { ExplicitScratch::default() } else { ExplicitScratch::new(s, n) },
            con: if one_stage { ConstrainedScratch::new(sys) } else { ConstrainedScratch::default() },
            tab,
            ledger: StepLedger::new(sys),
            switches: SwitchScratch::new(sys),
            held,
            periods,
            stats: Statistics::default(),
        }
    }

    /// The first half of an evaluation at `(t, x)`: `∇H(x)`, signals, inputs, structure
    /// (only the continuous blocks when some are sampled).
    fn update(&mut self, sys: &Phs, t: f64, x: &[f64], bs: &[f64]) -> Result<(), PhsError> {
        if self.held {
            sys.update_selected(t, x, bs, BlockSelection::Continuous(&self.periods), Gradient::Compute, &mut self.ws)
        } else {
            sys.update(t, x, bs, &mut self.ws)
        }
    }

    /// A whole evaluation at `(t, x)`: the update, then the flow for the co-energy (see
    /// [`CoEnergy`]), into `out`.
    fn eval(
        &mut self,
        sys: &Phs,
        t: f64,
        x: &[f64],
        z: CoEnergy<'_>,
        bs: &[f64],
        out: &mut [f64],
    ) -> Result<(), PhsError> {
        self.stats.evaluations += 1;
        if matches!(z, CoEnergy::Updated) {
            // the update would set the same inputs again, and nothing else
        } else if !matches!(z, CoEnergy::Gradient) && !self.measures_co_energy {
            // the flow takes `z`, and no block reads `∇H(x)`: skip computing it
            let which = if self.held { BlockSelection::Continuous(&self.periods) } else { BlockSelection::All };
            sys.update_selected(t, x, bs, which, Gradient::IfMeasured, &mut self.ws)?;
        } else {
            // (with the co-energy in the workspace, this writes the same `∇H(x)` over it)
            self.update(sys, t, x, bs)?;
        }
        let z = match z {
            CoEnergy::Given(z) => Some(z),
            CoEnergy::Gradient | CoEnergy::InWorkspace | CoEnergy::Updated => None,
        };
        sys.flow_inplace(z, &mut self.ws, out)
    }

    /// The Newton tolerance the steps iterate to (the run's, raised to the model's round-off).
    pub fn tolerance(&self) -> f64 {
        self.tol
    }

    /// Advances `at.x` by `at.h` from `at.t` into `out`; returns Newton iterations and final
    /// residual. On failure `out` holds whatever the last iterate left (scratch, not a state).
    /// `stored` is the energy at `x` ([`Stored`]).
    /// With switches, the step solves for their values ([`switch`]).
    pub fn step(&mut self, at: StepAt<'_>, stored: Stored<'_>, out: &mut [f64]) -> Result<(usize, f64), StepFailure> {
        self.stats.steps += 1;
        if self.switches.is_empty() { self.step_fixed(at, stored, out) } else { self.step_switched(at, stored, out) }
    }

    /// `Some(time)` when the last successful [`step`](Self::step) left in the workspace the
    /// evaluation at its end `(time, out)` of every block its evaluations select, with the
    /// switches' accepted σ: a step with switches ends with the trial that took them, whose
    /// margins were read from that evaluation (`switch.rs`). A commit at that time then needs
    /// no evaluation of its own ([`Phs::commit_evaluated`]).
    pub fn evaluated_end(&self) -> Option<f64> {
        self.switches.evaluated_at()
    }

    /// One step of the method with the block state of `at` (switches fixed).
    fn step_fixed(&mut self, at: StepAt<'_>, stored: Stored<'_>, out: &mut [f64]) -> Result<(usize, f64), StepFailure> {
        self.ledger.clear();
        match self.method {
            Method::DiscreteGradient | Method::Midpoint if !self.con.active.is_empty() => {
                self.constrained_step(at, stored.blocks, out)
            }
            Method::DiscreteGradient | Method::Midpoint => self.dg_sub_step(at, 1.0, Some(stored.blocks), out),
            Method::DiscreteGradient4 => self.step_composed(at, stored, out),
            Method::Gauss2 | Method::Gauss3 => self.step_gauss(at, out),
            Method::Rk4 | Method::Euler => self.step_explicit(at, out).map(|_| (0, 0.0)),
        }
    }

    /// Refreshes the Newton matrix from the evaluation in `ws` and the Hessian at `at`, and
    /// factors it for the step `h`.
    fn refactor(&mut self, sys: &Phs, at: &[f64], h: f64) -> Result<(), StepFailure> {
        let nm = self.newton.as_mut().expect("implicit method");
        if !nm.refresh(sys, &self.ws, at, h) {
            return Err(StepFailure::Singular);
        }
        self.stats.factorizations += 1;
        self.factored_h = h;

        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{max_abs, max_abs_of};

    #[test]
    fn the_four_lane_maximum_is_the_maximum_and_keeps_non_finite_values() {
        for n in 0..11 {
            let v: Vec<f64> = (0..n).map(|i| ((i * 5) % 7) as f64 - 3.5).collect();
            let expect = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            assert_eq!(max_abs(&v), expect, "n = {n}");
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                // in every lane and in the remainder
                for k in 0..n {
                    let mut w = v.clone();
                    w[k] = bad;
                    assert!(max_abs_of(n, |i| w[i]).is_nan(), "n = {n}, {bad} at {k}");
                }
            }
        }
    }
}
