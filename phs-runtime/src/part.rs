//! A part compiled alone, with the channels a controller reads and writes.

use std::path::Path;
use std::sync::Arc;

use phs_core::{InputDrive, Phs};
use phs_model::Model;
use phs_solvers::Method;

use crate::error::RuntimeError;

/// What a channel of a controller carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelKind {
    /// A power port's input variable (a velocity port's flow, averaged over the last period),
    /// or as an output its conjugate (the force to hold over the coming period): input
    /// `index` of the compiled system.
    Port {
        /// The input's index in [`Phs::inputs`].
        input: usize,
    },
    /// As an input only: a power port's input variable integrated since the start (a
    /// velocity port's displacement: the position from the encoders), named `plant.f.integral`.
    /// Its change over the last period, divided by the period, is the flow that period's step
    /// holds, so that the energy booked through the port is the held effort times the
    /// displacement, exactly.
    PortIntegral {
        /// The input's index in [`Phs::inputs`].
        input: usize,
    },
    /// A signal input of the part (`signal_input`), or as an output any signal: its index in
    /// [`Phs::signal_names`].
    Signal {
        /// The signal's index.
        signal: usize,
        /// As an input: its index in [`Phs::signal_inputs`].
        input: usize,
    },
}

/// One input or output of a controller, by name.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Its name: `plant.f` (a port's input), `plant.e` (its conjugate), `x_d`, `E_tot`.
    pub name: String,
    /// What it carries.
    pub kind: ChannelKind,
}

/// The parameter at which the energy-tank parts sample their law. On a robot it is the tick's
/// rate: left at 0 the law would be continuous, evaluated inside each tick's step, and the
/// force the step books would not be the force held.
pub const LAW_RATE: &str = "law_rate";

/// Sets `model`'s [`LAW_RATE`] parameter to `rate` (the tick's) when it has one left at 0 (the
/// parts' default: no rate chosen); true when it did. A rate already set (by the file, by
/// `Model::set`) is kept: a controller ticked at a rate that does not divide it is refused,
/// never silently resampled; so is a rate that is not a finite positive number, which is left
/// for the controller to refuse ([`RuntimeError::Rate`]). `phs replay`, the Python
/// `Model.controller` and the ticks bench follow this convention; a value given explicitly
/// after it overrides it.
pub fn sample_law_at(model: &mut Model, rate: f64) -> Result<bool, RuntimeError> {
    let unset = model.parameters.get(LAW_RATE).is_some_and(|&r| r == 0.0);
    if !(unset && rate.is_finite() && rate > 0.0) {
        return Ok(false);
    }
    model.set(LAW_RATE, rate).map_err(|message| RuntimeError::Parameter { name: LAW_RATE.to_owned(), message })?;
    Ok(true)
}

/// The part file at `path` as a model, with `parameters` set; with `tick_rate`, its law left at
/// 0 Hz sampled at that rate first ([`sample_law_at`]), so that a `law_rate` among
/// `parameters` (0 for the continuous law) still has the last word.
pub(crate) fn read_with(
    path: &Path,
    tick_rate: Option<f64>,
    parameters: &[(&str, f64)],
) -> Result<Model, RuntimeError> {
    let mut model = Model::from_file(path)?;
    if let Some(rate) = tick_rate {
        sample_law_at(&mut model, rate)?;
    }
    for (name, value) in parameters {
        model.set(name, *value).map_err(|m| RuntimeError::Parameter { name: (*name).to_owned(), message: m })?;
    }
    Ok(model)
}

/// A part compiled alone: its power ports and signal inputs are the controller's inputs; the
/// ports' conjugate variables and the part's signal outputs are its outputs. Cloning it shares
/// the compiled system (each controller keeps a clone: it borrows nothing).
#[derive(Debug, Clone)]
pub struct Part {
    sys: Arc<Phs>,
    x0: Vec<f64>,
    method: Method,
    inputs: Vec<Channel>,
    outputs: Vec<Channel>,
    /// Each output's value when a fault withholds the commands (the port's or the
    /// `signal_output`'s `safe` field; 0 when it has none)
    safe: Vec<f64>,
}

impl Part {
    /// Reads and compiles a part file (a model whose `port` and `signal_input` elements are
    /// left open: the energy-tank controller of `examples/models/parts/`).
    pub fn from_file(path: &Path) -> Result<Self, RuntimeError> {
        Self::from_model(&Model::from_file(path)?)
    }

    /// [`from_file`](Self::from_file) with parameters set first (the energy-tank part's
    /// `law_rate` to the controller's rate, so that its law is sampled at each tick).
    pub fn from_file_with(path: &Path, parameters: &[(&str, f64)]) -> Result<Self, RuntimeError> {
        Self::from_model(&read_with(path, None, parameters)?)
    }

    /// Compiles a model as a part; its `[simulation] integrator`, if it names one, is the
    /// controller's method (the discrete gradient otherwise).
    /// Each output's `safe` value is its element's field (the port's for its conjugate
    /// variable, the `signal_output`'s), as the build reads it (`--set plant.safe=…` too).
    pub fn from_model(model: &Model) -> Result<Self, RuntimeError> {
        let sys = model.compile()?;
        let method = model.simulation_options()?.method;
        let x0 = sys.initial_state();
        let mut part = Self::from_phs(sys, x0, method);
        for (o, ch) in part.outputs.iter().enumerate() {
            let element = match ch.kind {
                ChannelKind::Port { input } | ChannelKind::PortIntegral { input } => {
                    part.sys.inputs()[input].element.to_string()
                }
                ChannelKind::Signal { .. } => ch.name.clone(),
            };
            // the build has read the field (a finite number, or an error placed in the file)
            part.safe[o] = model.param(&format!("{element}.safe")).unwrap_or(0.0);
        }
        Ok(part)
    }

    /// A compiled system as a part, from the state `x0`, stepped by `method`.
    pub fn from_phs(sys: Phs, x0: Vec<f64>, method: Method) -> Self {
        let mut inputs = Vec::new();
        let mut outputs = Vec::new();
        for (j, i) in sys.inputs().iter().enumerate() {
            if matches!(i.drive, InputDrive::External) {
                inputs.push(Channel { name: i.name.to_string(), kind: ChannelKind::Port { input: j } });
                let integral = format!("{}.integral", i.name);
                inputs.push(Channel { name: integral, kind: ChannelKind::PortIntegral { input: j } });
                outputs.push(Channel { name: i.output.to_string(), kind: ChannelKind::Port { input: j } });
            }
        }
        let open: Vec<(String, usize)> = sys.signal_inputs().map(|(n, s, _)| (n.to_owned(), s)).collect();
        for (k, (name, signal)) in open.iter().enumerate() {
            inputs.push(Channel { name: name.clone(), kind: ChannelKind::Signal { signal: *signal, input: k } });
        }
        // the part's signal outputs: the signals of its top level's `signal_output` elements,
        // named without a dot (an inner block's signals are `block.output`)
        for (s, name) in sys.signal_names().iter().enumerate() {
            if !name.contains('.') && !open.iter().any(|(n, _)| n == name.as_str()) {
                outputs.push(Channel { name: name.to_string(), kind: ChannelKind::Signal { signal: s, input: 0 } });
            }
        }
        let safe = vec![0.0; outputs.len()];
        Self { sys: Arc::new(sys), x0, method, inputs, outputs, safe }
    }

    /// The compiled system.
    pub fn system(&self) -> &Phs {
        &self.sys
    }

    /// The compiled system, shared (a controller's run holds it so).
    pub(crate) fn shared_system(&self) -> Arc<Phs> {
        Arc::clone(&self.sys)
    }

    /// The initial state.
    pub fn initial_state(&self) -> &[f64] {
        &self.x0
    }

    /// The method a tick steps with.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The controller's inputs, in the order [`Controller::tick`](crate::Controller::tick) takes them: each power port's
    /// input variable now and its integral since the start (`plant.f`, `plant.f.integral`),
    /// then the signal inputs.
    pub fn inputs(&self) -> &[Channel] {
        &self.inputs
    }

    /// The controller's outputs, in the order [`Controller::tick`](crate::Controller::tick) writes them: the power
    /// ports' conjugate variables first, then the part's signal outputs.
    pub fn outputs(&self) -> &[Channel] {
        &self.outputs
    }

    /// Each output's value when a fault withholds the commands, in the order of
    /// [`outputs`](Self::outputs): the `safe` field of its port or `signal_output` (0 when it
    /// has none, and for a part made by [`from_phs`](Self::from_phs)).
    pub fn safe_outputs(&self) -> &[f64] {
        &self.safe
    }

    /// The inputs' names.
    pub fn input_names(&self) -> Vec<&str> {
        self.inputs.iter().map(|c| c.name.as_str()).collect()
    }

    /// The outputs' names.
    pub fn output_names(&self) -> Vec<&str> {
        self.outputs.iter().map(|c| c.name.as_str()).collect()
    }

    /// The position of the input called `name`.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|c| c.name == name)
    }

    /// The position of the output called `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|c| c.name == name)
    }

    /// The storages whose energies [`Controller::storage_energy`](crate::Controller::storage_energy) reads (the tank), in order.
    pub fn storages(&self) -> Vec<&str> {
        self.sys.energy_blocks().iter().map(|b| b.element.as_str()).collect()
    }
}
