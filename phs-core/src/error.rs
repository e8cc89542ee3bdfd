//! The one error type of `phs-core`.
//!
//! Every variant carries the data a person needs to find the culprit: the (hierarchical) name of
//! the element, the port, the parameter and its value. Messages name the element first so that a
//! long model still points at the right line of its description.

use thiserror::Error;

/// Result alias used throughout `phs-core`.
pub type Result<T, E = PhsError> = std::result::Result<T, E>;

/// What can go wrong while building a model, compiling it, or evaluating the compiled system.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PhsError {
    /// Two elements of one graph share a name.
    #[error("duplicate element name '{name}': names must be unique within a graph")]
    DuplicateName {
        /// The name used twice.
        name: String,
    },
    /// A name is empty or contains the hierarchy separator `.`.
    #[error("invalid element name '{name}': {reason}")]
    InvalidName {
        /// The rejected name.
        name: String,
        /// Why it was rejected.
        reason: String,
    },
    /// A name or id that does not refer to an element of the graph.
    #[error("unknown element '{name}'")]
    UnknownElement {
        /// The name (or a printed id) that was looked up.
        name: String,
    },
    /// A port index or port name that the element does not have.
    #[error("element '{element}' has no port {port} (its ports: {available})")]
    NoSuchPort {
        /// The element.
        element: String,
        /// The requested port (index or name).
        port: String,
        /// The ports it does have.
        available: String,
    },
    /// A port that is already taken by another bond.
    #[error("port {port} of '{element}' is connected twice (already bonded to '{other}')")]
    PortConnectedTwice {
        /// The element.
        element: String,
        /// The port: its name (a part's `tip_x`), or its index for an element of numbered ports.
        port: String,
        /// The element at the other end of the existing bond.
        other: String,
    },
    /// A junction with no bond at all.
    #[error("junction '{element}' has no bond: a junction joins bonds (bond it, or remove it)")]
    LonelyJunction {
        /// The junction.
        element: String,
    },
    /// A power port that no bond attaches to.
    #[error("port {port} of '{element}' is not connected: every power port needs exactly one bond")]
    DanglingPort {
        /// The element.
        element: String,
        /// The port (index or name).
        port: String,
    },
    /// A subsystem port whose bond inside and bond outside both point into the port, or both
    /// out of it: power passes through a port, in on one side and out on the other.
    #[error(
        "port '{port}' of '{instance}': its bond inside the part and its bond outside both point {}, \
         so the part would see the outside's flow reversed. Hint: power passes through a port: make \
         one bond point into it and the other out of it: the outside bond {} (or, in a part file of \
         your own, the inside bond {})",
        if *into { "into the port" } else { "away from the port" },
        if *into { format!("`from = \"{instance}.{port}\"`") } else { format!("`to = \"{instance}.{port}\"`") },
        if *into { format!("`from = \"{port}\"`") } else { format!("`to = \"{port}\"`") }
    )]
    PortReversed {
        /// The subsystem instance.
        instance: String,
        /// Its port.
        port: String,
        /// Whether both bonds point into the port (else both away from it).
        into: bool,
    },
    /// A bond from an element to itself.
    #[error("a bond from '{element}' to itself: a bond joins two different elements")]
    SelfBond {
        /// The element.
        element: String,
    },
    /// A bond or link whose kind does not fit the port (power vs signal, or no such input).
    #[error("wrong port kind at '{element}': {reason}")]
    WrongPortKind {
        /// The element.
        element: String,
        /// What was expected and what was found.
        reason: String,
    },
    /// A name resolved against a compiled system (by a part's handle, a trace reader) that
    /// the system does not have.
    #[error("the compiled system has no {kind} '{name}'")]
    UnknownQuantity {
        /// What was looked for (`state`, `signal`, `input`, `subsystem`, …).
        kind: String,
        /// The name.
        name: String,
    },
    /// A parameter outside its physical range.
    #[error("element '{element}': parameter {parameter} = {value} is not physical ({requirement})")]
    NonPhysicalParameter {
        /// The element.
        element: String,
        /// The parameter's name (with its unit).
        parameter: String,
        /// The rejected value.
        value: f64,
        /// The range it must lie in.
        requirement: String,
        /// The parameter's key (the model-file field: `mass`, `stiffness`, `energy_limit`),
        /// when the element knows it; model-file errors point at this field.
        field: Option<String>,
    },
    /// A modulation input (MTF ratio, MSe value, modulated damping, ...) without a signal link.
    #[error("modulation input '{input}' of '{element}' has no signal link (connect a signal block output to it)")]
    UnconnectedModulation {
        /// The modulated element.
        element: String,
        /// The input's name.
        input: String,
    },
    /// A modulation or block input fed by two links.
    #[error("input '{input}' of '{element}' is fed by two signal links")]
    InputLinkedTwice {
        /// The element or block.
        element: String,
        /// The input's name.
        input: String,
    },
    /// A storage element whose state is not independent (derivative causality).
    #[error(
        "storage '{element}' is in derivative causality: its {variable} is already fixed by '{forced_by}'{via}, \
         and the model asks to refuse that ([simulation] constraints = \"refuse\"). Hint: its state depends on \
         another storage (e.g. two masses rigidly joined by a 1-junction); leave constraints at \"keep\" (a \
         constraint with a multiplier) or \"eliminate\", merge the two into one element, or put a compliance \
         (spring) or resistance between them"
    )]
    DerivativeCausality {
        /// The dependent storage.
        element: String,
        /// The element whose causality fixed it.
        forced_by: String,
        /// "effort" or "flow".
        variable: String,
        /// " through junction 'j'" or empty.
        via: String,
    },
    /// Two elements impose the same variable on one junction or two-port.
    #[error(
        "causal conflict at '{at}': '{first}' and '{second}' both impose the {variable}. \
         Hint: two effort sources on one 0-junction (or two flow sources on one 1-junction) \
         contradict each other, and so do two ports of fields or of PHS written directly whose \
         storages a junction joins rigidly (only a one-port storage in derivative causality becomes \
         a constraint); put a resistance or storage between them, or merge the two fields"
    )]
    CausalConflict {
        /// The junction or two-port where the two meet.
        at: String,
        /// The first element.
        first: String,
        /// The second element.
        second: String,
        /// "effort" or "flow".
        variable: String,
    },
    /// A loop of junctions and two-ports with no element to break it.
    #[error(
        "algebraic loop in the junction structure through {elements:?}. \
         Hint: a closed loop of bonds between junctions with no storage or resistance on it has no \
         unique solution; remove a redundant bond or add an element on the loop"
    )]
    JunctionLoop {
        /// The junctions and two-ports on the loop.
        elements: Vec<String>,
    },
    /// A junction none of whose bonds can set its common variable: every element on it wants to
    /// receive it (a lone spring on a 1-junction: nothing says how fast its end moves).
    #[error(
        "junction '{junction}' has nothing that sets its common {variable}: {elements:?} all need to \
         receive it. Hint: a 1-junction needs one bond that sets the flow (a mass, a flow source, a \
         damper), a 0-junction one that sets the effort (a spring or capacitor, an effort source)"
    )]
    UndeterminedJunction {
        /// The junction.
        junction: String,
        /// "flow" (a 1-junction) or "effort" (a 0-junction).
        variable: String,
        /// The elements on it.
        elements: Vec<String>,
    },
    /// A loop among signal blocks (an algebraic loop in the controller).
    #[error("signal blocks form a loop: {blocks:?} (a block may not depend on its own output in the same instant)")]
    SignalLoop {
        /// The blocks on the loop.
        blocks: Vec<String>,
    },
    /// A user-supplied interconnection matrix that is not skew-symmetric.
    #[error("element '{element}': J is not skew-symmetric, J[{row},{col}] + J[{col},{row}] = {defect:e}{at}")]
    NotSkewSymmetric {
        /// The element.
        element: String,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// The defect `J[i,j] + J[j,i]`.
        defect: f64,
        /// Where, for a state-dependent matrix (` at q = 1e0, p = 2e0`; empty at the initial state).
        at: String,
    },
    /// A user-supplied dissipation matrix that is not symmetric.
    #[error("element '{element}': R is not symmetric, R[{row},{col}] - R[{col},{row}] = {defect:e}{at}")]
    NotSymmetric {
        /// The element.
        element: String,
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// The defect.
        defect: f64,
        /// Where, for a state-dependent matrix (empty at the initial state).
        at: String,
    },
    /// A dissipation matrix with a negative eigenvalue (it would create energy).
    #[error(
        "element '{element}': R is not positive semi-definite (eigenvalue {eigenvalue:e}{at}); it would create energy"
    )]
    NotPositiveSemidefinite {
        /// The element.
        element: String,
        /// The most negative eigenvalue.
        eigenvalue: f64,
        /// Where, for a state-dependent matrix (empty at the initial state).
        at: String,
    },
    /// A resistive law that delivers power (e·f < 0) somewhere.
    #[error(
        "resistive element '{element}' is not passive: at flow {flow:e} its law gives effort {effort:e} (e·f < 0 creates energy)"
    )]
    NotPassive {
        /// The element.
        element: String,
        /// The flow where it fails.
        flow: f64,
        /// The effort it returned.
        effort: f64,
    },
    /// A vector or matrix of the wrong size.
    #[error("{what}: expected length {expected}, got {found}")]
    DimensionMismatch {
        /// What was passed.
        what: String,
        /// Expected size.
        expected: usize,
        /// Actual size.
        found: usize,
    },
    /// A port of a compiled system that does not exist (interconnection).
    #[error("system '{system}' has no port '{port}' (its ports: {available})")]
    UnknownSystemPort {
        /// The system.
        system: String,
        /// The requested port.
        port: String,
        /// The ports it has.
        available: String,
    },
    /// A measurement the compiler cannot provide to a signal block.
    #[error("signal input '{input}' of block '{block}' cannot be measured: {reason}")]
    UnmeasurableSignal {
        /// The block.
        block: String,
        /// The input's name.
        input: String,
        /// Why.
        reason: String,
    },
    /// A value that became NaN or infinite while evaluating the system.
    #[error("evaluation produced a non-finite value in '{element}' ({what})")]
    NonFinite {
        /// The element where it appeared.
        element: String,
        /// Which quantity.
        what: String,
    },
    /// The algebraic equations of resistive loops could not be solved.
    #[error(
        "resistive loop through {elements:?} did not converge: residual {residual:e} after {iterations} iterations"
    )]
    ResistiveLoopDiverged {
        /// The resistive elements on the loop.
        elements: Vec<String>,
        /// The final residual.
        residual: f64,
        /// Iterations taken.
        iterations: usize,
    },
    /// A signal block reported an error.
    #[error("signal block '{block}' failed: {message}")]
    SignalBlock {
        /// The block.
        block: String,
        /// Its message.
        message: String,
    },
    /// A state that violates a constraint where the run starts (or where a direct PHS is
    /// built): a holonomic `g(x) = 0`, its derivative along the motion, or a storage in
    /// derivative causality whose co-energy disagrees with the one imposed on it.
    #[error("'{element}': the initial state violates constraint '{constraint}' ({equation}): {detail}")]
    InconsistentStart {
        /// The element the constraint belongs to.
        element: String,
        /// The constraint's name.
        constraint: String,
        /// Its equation.
        equation: String,
        /// The values (the residual and the states it was computed from) and what to do.
        detail: String,
    },
    /// Constraints whose Jacobian has dependent rows at the start (a zero gradient, or two
    /// constraints saying the same thing): their multipliers are not determined.
    #[error(
        "'{element}': the Jacobian of constraint{plural} {constraints} is singular at the initial state ({detail}); \
         the multiplier is not determined there: remove a redundant constraint, write g rather than a power of it \
         (g² has a zero gradient wherever g = 0), or start elsewhere",
        plural = if .constraints.contains(',') { "s" } else { "" }
    )]
    SingularConstraint {
        /// The element.
        element: String,
        /// The constraints, quoted and comma-separated.
        constraints: String,
        /// The gradient norms or the dependence found.
        detail: String,
    },
    /// A model larger than the compiler's 32-bit indices reach.
    #[error("the model has {count} {what}, more than the {limit} the compiler indexes")]
    TooLarge {
        /// What there are too many of (`elements`, `bond ends`, `states, dissipators, inputs or
        /// signals`).
        what: String,
        /// How many there are.
        count: usize,
        /// The most there may be.
        limit: usize,
    },
}
