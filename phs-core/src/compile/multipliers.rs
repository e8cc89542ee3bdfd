//! Storages in derivative causality, kept as constraints: the flat model's bond of each such
//! storage is split by a junction and a multiplier input ([`FlatModel::split_for_multiplier`]),
//! after which every storage has integral causality and the equations are built as usual; the
//! multiplier input becomes a constraint of the compiled system (its output must vanish: the
//! capacitor's effort equals the one imposed on it, the mass's flow the one imposed on it).
//!
//! Why not the descriptor form `E ẋ = …`: the states stay each storage's own (the ledger books
//! every storage by name, a trace has a column per storage), the structure `J`, `R` keeps its
//! meaning, and the one new unknown per dependent storage is a flow or effort with a physical
//! name (the current into the second capacitor, the force between two rigidly joined masses).
//!
//! With [`ConstraintMode::Eliminate`] the multiplier is solved out instead, where that is
//! exact: when the constraint's storages are linear, its multiplier enters only the rates of
//! states (and outputs), with a constant coefficient, and not the dampers' inputs. Then
//! `λ = −bᵀQ(A z + B u)/(bᵀQ b)` (from `d/dt (bᵀ Q x) = 0`, `b` the multiplier's column of the
//! rates) is substituted into every row: the compiled system is an ODE whose flow keeps
//! `bᵀ Q x` constant, every method runs it, and the trajectories are the hand-merged model's.

use crate::constraint::{ConstraintKind, SystemConstraint};
use crate::error::PhsError;
use crate::graph::FlatModel;
use crate::system::{InputDrive, Phs};

use super::causality;

/// What the compiler does with a storage in derivative causality.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ConstraintMode {
    /// Keep it as a constraint with a multiplier: a port-Hamiltonian DAE (the default).
    #[default]
    Keep,
    /// Solve the multiplier out where that is exact (linear storages); keep it otherwise.
    Eliminate,
    /// Refuse the model, naming the storage (the behaviour before DAEs).
    Refuse,
}

impl ConstraintMode {
    /// The names a model file uses.
    pub const NAMES: [&'static str; 3] = ["keep", "eliminate", "refuse"];

    /// The mode called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "keep" => Some(Self::Keep),
            "eliminate" => Some(Self::Eliminate),
            "refuse" => Some(Self::Refuse),
            _ => None,
        }
    }
}

/// A multiplier the compiler inserted: its input node, the storage and who forced it.
pub(super) struct Inserted {
    pub input: usize,
    storage: usize,
    forced_by: usize,
}

/// Splits the bond of each storage in derivative causality, one at a time (a split can free
/// another storage), until none is left.
pub(super) fn insert(m: &mut FlatModel) -> Vec<Inserted> {
    let mut out = Vec::new();
    loop {
        let a = causality::analyse(m);
        let Some(p) = a.problems.iter().find(|p| matches!(p.error, PhsError::DerivativeCausality { .. })) else {
            break;
        };
        let (storage, forced_by) = (p.culprit, p.involved.first().copied().unwrap_or(p.culprit));
        if out.iter().any(|i: &Inserted| i.storage == storage) {
            // split already and still dependent: leave it to the compiler's error
            break;
        }
        let input = m.split_for_multiplier(storage);
        out.push(Inserted { input, storage, forced_by });
    }
    out
}

/// Marks the inserted inputs as multipliers of the compiled system and records their
/// constraints; `eliminated` lists the inputs solved out of the equations (their constraint
/// still binds the start, and holds along the flow).
pub(super) fn attach(m: &FlatModel, sys: &mut Phs, inserted: &[Inserted], eliminated: &[usize]) {
    let (n, nr) = (sys.n_states(), sys.resistors.len());
    for ins in inserted {
        let name = &m.names[ins.input];
        let Some(j) = sys.inputs.iter().position(|i| &i.element == name) else { continue };
        sys.inputs[j].drive = InputDrive::Multiplier;
        let equation = format!("{} = 0", sys.row_text(n + nr + j));
        sys.constraints.push(SystemConstraint {
            name: name.clone(),
            element: m.names[ins.storage].clone(),
            equation,
            kind: ConstraintKind::Multiplier {
                input: j,
                storage: m.names[ins.storage].clone(),
                forced_by: m.names[ins.forced_by].clone(),
                eliminated: eliminated.contains(&j),
            },
        });
        if eliminated.contains(&j) {
            sys.notes.push(format!(
                "'{}' is in derivative causality (fixed by '{}'): its multiplier '{name}' is solved out of the equations (constraints = \"eliminate\")",
                m.names[ins.storage], m.names[ins.forced_by]
            ));
        }
    }
}
