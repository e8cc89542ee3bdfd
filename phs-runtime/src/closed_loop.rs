//! The sampled-data simulation of a plant and a controller: the plant simulated with the
//! controller's command held over each period, the controller ticked on the plant's
//! measurements, exactly as on the robot. What it records is what a replay of the
//! measurements into a fresh [`Controller`] (in Rust, or through the C interface) must
//! reproduce bit for bit.

use phs_core::Phs;
use phs_solvers::{Method, SignalMode, Simulation, SimulationOptions, SimulationResult, SolverError, Trace};

use crate::controller::{Budget, Controller, Faults};
use crate::error::RuntimeError;
use crate::part::ChannelKind;

/// How a plant and a controller are joined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connection<'n> {
    /// A power port of the plant whose input is an effort (`drive.e`: the force on the plant)
    /// joined to a power port of the controller whose input is a flow (`plant.f`): the plant is
    /// driven by minus the controller's effort (power into the controller is power out of the
    /// plant), and the controller reads the plant's flow now and its integral.
    Port {
        /// The plant's input (`drive.e`).
        plant: &'n str,
        /// The controller's input (`plant.f`).
        controller: &'n str,
    },
    /// A signal of the plant (`reference.value`) read by a signal input of the controller
    /// (`x_d`) at each tick.
    Signal {
        /// The plant's signal.
        plant: &'n str,
        /// The controller's signal input.
        controller: &'n str,
    },
}

impl<'n> Connection<'n> {
    /// The connections of `ports`, each (the plant's effort input, the controller's flow
    /// input), then of `signals`, each (the plant's signal, the controller's signal input): a
    /// loop's joins written as two lists of name pairs.
    pub fn all(ports: &[(&'n str, &'n str)], signals: &[(&'n str, &'n str)]) -> Vec<Connection<'n>> {
        let ports = ports.iter().map(|&(plant, controller)| Connection::Port { plant, controller });
        let signals = signals.iter().map(|&(plant, controller)| Connection::Signal { plant, controller });
        ports.chain(signals).collect()
    }
}

/// What the controller saw and did at each tick.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    /// The tick times (s).
    pub times: Vec<f64>,
    /// The controller's inputs at each tick, in the order of [`Part::inputs`](crate::Part::inputs).
    pub inputs: Vec<Vec<f64>>,
    /// Its outputs at each tick, in the order of [`Part::outputs`](crate::Part::outputs).
    pub outputs: Vec<Vec<f64>>,
    /// Its faults at each tick.
    pub faults: Vec<Faults>,
    /// Its budget after each tick.
    pub budgets: Vec<Budget>,
}

impl Recording {
    /// Writes the inputs as a log of measurements, the text `phs replay` reads: a header `t`
    /// and `part`'s input names, then one row per tick, each number in its shortest form that
    /// reads back to the same bits, the sign of a zero included (so that a replay of the log
    /// gives the recorded commands bit for bit).
    pub fn write_inputs(&self, part: &crate::Part, mut w: impl std::io::Write) -> std::io::Result<()> {
        use std::fmt::Write as _;
        let mut line = String::from("t");
        for name in part.input_names() {
            line.push(',');
            line.push_str(name);
        }
        writeln!(w, "{line}")?;
        for (t, row) in self.times.iter().zip(&self.inputs) {
            line.clear();
            let _ = write!(line, "{t:?}");
            for v in row {
                let _ = write!(line, ",{v:?}");
            }
            writeln!(w, "{line}")?;
        }
        Ok(())
    }
}

/// A plant (a compiled model with open power ports) and a controller, sampled at the
/// controller's rate: the plant stepped with the command held over each period, the controller
/// ticked on its measurements; what it records a replay reproduces bit for bit.
pub struct ClosedLoop<'a> {
    plant: Simulation<'a, Trace>,
    controller: Controller,
    /// (plant input, controller flow input slot, its integral's slot, controller effort slot)
    ports: Vec<(usize, usize, usize, usize)>,
    /// (plant signal, controller input slot)
    signals: Vec<(usize, usize)>,
    substeps: usize,
    ticks: usize,
    /// Each joined port's flow integrated since the start (the plant's displacement)
    integrals: Vec<f64>,
}

impl<'a> ClosedLoop<'a> {
    /// Joins `plant` (from `x0`, stepped by `method` `substeps` times a period) and
    /// `controller` by `connections`, for `ticks` periods.
    pub fn new(
        plant: &'a Phs,
        x0: &[f64],
        method: Method,
        substeps: usize,
        controller: Controller,
        connections: &[Connection<'_>],
        ticks: usize,
    ) -> Result<Self, RuntimeError> {
        let part = controller.part();
        let substeps = substeps.max(1);
        let mut ports = Vec::new();
        let mut signals = Vec::new();
        let missing = |what: &str, name: &str, have: Vec<String>| {
            RuntimeError::Connection(format!("the {what} has no '{name}' (it has: {})", have.join(", ")))
        };
        let plant_inputs = || plant.inputs().iter().map(|i| i.name.to_string()).collect();
        let part_inputs = || part.input_names().iter().map(|s| (*s).to_owned()).collect();
        for c in connections {
            match *c {
                Connection::Port { plant: p, controller: q } => {
                    let pi = plant.input_index(p).ok_or_else(|| missing("plant's inputs", p, plant_inputs()))?;
                    let flow = part.input_index(q).ok_or_else(|| missing("controller's inputs", q, part_inputs()))?;
                    let ChannelKind::Port { input } = part.inputs()[flow].kind else {
                        return Err(RuntimeError::Connection(format!(
                            "the controller's input '{q}' is not a power port's"
                        )));
                    };
                    let integral = part.input_index(&format!("{q}.integral")).unwrap_or(flow);
                    let out_name = part.system().inputs()[input].output.to_string();
                    let effort = part.output_index(&out_name).unwrap_or(0);
                    ports.push((pi, flow, integral, effort));
                }
                Connection::Signal { plant: p, controller: q } => {
                    let names = || plant.signal_names().iter().map(ToString::to_string).collect();
                    let s = plant.signal_index(p).ok_or_else(|| missing("plant's signals", p, names()))?;
                    let slot = part.input_index(q).ok_or_else(|| missing("controller's inputs", q, part_inputs()))?;
                    signals.push((s, slot));
                }
            }
        }
        let dt = controller.period() / substeps as f64;
        let opts = SimulationOptions {
            mode: SignalMode::Continuous,
            ..SimulationOptions::new(method, dt, (ticks * substeps) as f64 * dt)
        };
        let plant = Simulation::new(plant, x0, opts)?;
        let integrals = vec![0.0; ports.len()];
        Ok(Self { plant, controller, ports, signals, substeps, ticks, integrals })
    }

    /// Runs every tick: the recording, and the plant's run (its trace and ledger). A step of
    /// the plant that fails ends the run with its error and what was computed.
    pub fn run(mut self) -> (Recording, Result<SimulationResult<Trace>, Box<phs_solvers::SimulationFailure<Trace>>>) {
        let part = self.controller.part();
        let (mut inputs, mut outputs) = (vec![0.0; part.inputs().len()], vec![0.0; part.outputs().len()]);
        let mut rec = Recording::default();
        for _ in 0..self.ticks {
            if let Err(error) = self.tick(&mut inputs, &mut outputs, &mut rec) {
                return (rec, Err(Box::new(phs_solvers::SimulationFailure { error, partial: self.plant.finish() })));
            }
        }
        (rec, self.plant.try_finish())
    }

    fn tick(&mut self, inputs: &mut [f64], outputs: &mut [f64], rec: &mut Recording) -> Result<(), SolverError> {
        // the measurements at t_k: each port's flow now and integral, the signals now
        self.plant.evaluate_now()?;
        let ws = self.plant.workspace();
        for (k, &(pi, flow, integral, _)) in self.ports.iter().enumerate() {
            inputs[flow] = ws.outputs()[pi];
            inputs[integral] = self.integrals[k];
        }
        for &(s, slot) in &self.signals {
            inputs[slot] = ws.signals()[s];
        }
        let faults = self.controller.tick(inputs, outputs);
        rec.times.push(self.plant.time());
        rec.inputs.push(inputs.to_vec());
        rec.outputs.push(outputs.to_vec());
        rec.faults.push(faults);
        rec.budgets.push(self.controller.budget());
        // the command held over the period: the plant driven by minus the controller's effort
        for &(pi, _, _, effort) in &self.ports {
            self.plant.set_input(pi, -outputs[effort]);
        }
        for _ in 0..self.substeps {
            self.plant.step()?;
            let (_, y) = self.plant.last_port_pair();
            let h = self.controller.period() / self.substeps as f64;
            for (k, &(pi, ..)) in self.ports.iter().enumerate() {
                self.integrals[k] += h * y[pi];
            }
        }
        Ok(())
    }
}
