//! Handles: what a controller part hands to scenario code instead of names to spell.
//!
//! A part's handle names its states and signals as the compiled system (and the trace) calls
//! them; the names are read from the part's own graph ([`BondGraph::state_name`],
//! [`BondGraph::signal_name`]) when the part is built, so they cannot drift from it. Scenario
//! code places the handle at the instance path it embeds the part under ([`TankHandle::at`]),
//! then resolves it once, against the compiled system ([`TankHandle::ids`]: typed
//! [`StateId`]s and [`SignalId`]s) or against a trace ([`TankHandle::try_map`] with
//! `Trace::require`), and gets an error naming whatever is missing.

use phs_core::{BondGraph, ElementId, Phs, PhsError, SignalId, StateId};

/// Outputs of the [`TankLaw`](super::TankLaw), in order (the handle names each of them).
pub const LAW_OUTPUTS: [&str; 11] =
    ["F_tank", "F_c", "x_d", "x_e", "E_tot", "P_c", "k_c", "b", "energy_limited", "power_limited", "k_clamped"];

/// A part's graph with the handle that names its quantities.
#[derive(Debug, Clone)]
pub struct PartGraph<H> {
    /// The subsystem graph, to embed with [`BondGraph::add_subsystem`].
    pub graph: BondGraph,
    /// Its quantities, named relative to the part (place them with the handle's `at`).
    pub handle: H,
}

/// The compiled name of a state of `element` in `g`, or an error naming it.
pub(crate) fn state_of(g: &BondGraph, element: ElementId) -> Result<String, PhsError> {
    g.state_name(element, 0)
        .ok_or_else(|| PhsError::UnknownElement { name: format!("{} (a state)", g.name(element).unwrap_or("?")) })
}

/// The compiled name of output `output` of block `block` in `g`, or an error naming it.
pub(crate) fn signal_of(g: &BondGraph, block: ElementId, output: &str) -> Result<String, PhsError> {
    g.signal_name(block, output).ok_or_else(|| PhsError::UnknownElement {
        name: format!("{}.{output} (a signal)", g.name(block).unwrap_or("?")),
    })
}

/// Prefixes a name with an instance path (`tank.s` at `ctrl` is `ctrl.tank.s`).
pub(crate) fn at(instance: &str, name: &str) -> String {
    format!("{instance}.{name}")
}

/// The outputs of the [`TankLaw`](super::TankLaw), one field each (in the order of
/// [`LAW_OUTPUTS`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TankLawSignals<G> {
    /// `F_tank`, the force the tank must deliver.
    pub f_tank: G,
    /// `F_c`, eq. (11).
    pub f_c: G,
    /// `x_d`, the reference.
    pub x_d: G,
    /// `x_e = x_d − x`.
    pub x_e: G,
    /// `E_tot`, eq. (7).
    pub e_tot: G,
    /// `P_c = F_c ẋ`, eq. (9).
    pub p_c: G,
    /// `k_c`, eq. (8).
    pub k_c: G,
    /// `b`, eq. (10).
    pub b: G,
    /// 1 while the energy limit binds.
    pub energy_limited: G,
    /// 1 while the power limit binds.
    pub power_limited: G,
    /// 1 while `k_c` is clamped at 0.
    pub k_clamped: G,
}

impl<G> TankLawSignals<G> {
    /// The fields in the order of [`LAW_OUTPUTS`].
    pub fn as_array(&self) -> [&G; 11] {
        [
            &self.f_tank,
            &self.f_c,
            &self.x_d,
            &self.x_e,
            &self.e_tot,
            &self.p_c,
            &self.k_c,
            &self.b,
            &self.energy_limited,
            &self.power_limited,
            &self.k_clamped,
        ]
    }
    /// Builds the fields from a function of the output's name, in the order of
    /// [`LAW_OUTPUTS`].
    pub fn try_from_outputs<E>(mut f: impl FnMut(&str) -> Result<G, E>) -> Result<Self, E> {
        let [f_tank, f_c, x_d, x_e, e_tot, p_c, k_c, b, energy_limited, power_limited, k_clamped] = LAW_OUTPUTS;
        Ok(Self {
            f_tank: f(f_tank)?,
            f_c: f(f_c)?,
            x_d: f(x_d)?,
            x_e: f(x_e)?,
            e_tot: f(e_tot)?,
            p_c: f(p_c)?,
            k_c: f(k_c)?,
            b: f(b)?,
            energy_limited: f(energy_limited)?,
            power_limited: f(power_limited)?,
            k_clamped: f(k_clamped)?,
        })
    }
    /// Maps every field.
    pub fn try_map<U, E>(&self, mut f: impl FnMut(&G) -> Result<U, E>) -> Result<TankLawSignals<U>, E> {
        Ok(TankLawSignals {
            f_tank: f(&self.f_tank)?,
            f_c: f(&self.f_c)?,
            x_d: f(&self.x_d)?,
            x_e: f(&self.x_e)?,
            e_tot: f(&self.e_tot)?,
            p_c: f(&self.p_c)?,
            k_c: f(&self.k_c)?,
            b: f(&self.b)?,
            energy_limited: f(&self.energy_limited)?,
            power_limited: f(&self.power_limited)?,
            k_clamped: f(&self.k_clamped)?,
        })
    }
}

/// The energy-tank controller's quantities ([`EnergyTankController::part`](super::EnergyTankController::part)):
/// names (`S = G = String`) as the compiled system and the trace call them, or what they were
/// resolved to (`StateId`/`SignalId` by [`ids`](Self::ids), trace columns by
/// [`try_map`](Self::try_map)).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TankHandle<S = String, G = String> {
    /// The tank's state `s` (`H_tank = s²/2`).
    pub tank: S,
    /// The plant position the controller integrates (`x = ∫ẋ`).
    pub position: S,
    /// The law's outputs.
    pub law: TankLawSignals<G>,
    /// The driver's MTF ratio `u`.
    pub u: G,
    /// 1 while the empty-tank gate reduces or stops the power.
    pub tank_gated: G,
    /// 1 while a bounded tank is full.
    pub tank_full: G,
}

impl<S, G> TankHandle<S, G> {
    /// Maps the states with `fs` and the signals with `fg`.
    pub fn try_map<S2, G2, E>(
        &self,
        mut fs: impl FnMut(&S) -> Result<S2, E>,
        mut fg: impl FnMut(&G) -> Result<G2, E>,
    ) -> Result<TankHandle<S2, G2>, E> {
        Ok(TankHandle {
            tank: fs(&self.tank)?,
            position: fs(&self.position)?,
            law: self.law.try_map(&mut fg)?,
            u: fg(&self.u)?,
            tank_gated: fg(&self.tank_gated)?,
            tank_full: fg(&self.tank_full)?,
        })
    }
}

impl TankHandle {
    /// The names when the part is embedded as `instance` (`ctrl`): `ctrl.tank.s`, ….
    pub fn at(&self, instance: &str) -> TankHandle {
        let p = |n: &String| Ok::<_, std::convert::Infallible>(at(instance, n));
        match self.try_map(p, p) {
            Ok(h) => h,
            Err(never) => match never {},
        }
    }
    /// Resolves the names against a compiled system, once.
    pub fn ids(&self, sys: &Phs) -> Result<TankHandle<StateId, SignalId>, PhsError> {
        self.try_map(|s| sys.require_state(s), |g| sys.require_signal(g))
    }
}

/// The constant impedance controller's quantities
/// ([`ImpedanceController::part`](super::ImpedanceController::part)), as [`TankHandle`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImpedanceHandle<S = String, G = String> {
    /// The plant position the controller integrates.
    pub position: S,
    /// The force `F` its actuator applies.
    pub force: G,
    /// The reference `x_d`.
    pub x_d: G,
    /// The error `x_e = x_d − x`.
    pub x_e: G,
}

impl<S, G> ImpedanceHandle<S, G> {
    /// Maps the states with `fs` and the signals with `fg`.
    pub fn try_map<S2, G2, E>(
        &self,
        mut fs: impl FnMut(&S) -> Result<S2, E>,
        mut fg: impl FnMut(&G) -> Result<G2, E>,
    ) -> Result<ImpedanceHandle<S2, G2>, E> {
        Ok(ImpedanceHandle {
            position: fs(&self.position)?,
            force: fg(&self.force)?,
            x_d: fg(&self.x_d)?,
            x_e: fg(&self.x_e)?,
        })
    }
}

impl ImpedanceHandle {
    /// The names when the part is embedded as `instance`.
    pub fn at(&self, instance: &str) -> ImpedanceHandle {
        let p = |n: &String| Ok::<_, std::convert::Infallible>(at(instance, n));
        match self.try_map(p, p) {
            Ok(h) => h,
            Err(never) => match never {},
        }
    }
    /// Resolves the names against a compiled system, once.
    pub fn ids(&self, sys: &Phs) -> Result<ImpedanceHandle<StateId, SignalId>, PhsError> {
        self.try_map(|s| sys.require_state(s), |g| sys.require_signal(g))
    }
}

#[cfg(test)]
mod tests {
    use phs_core::{BondGraph, PhsError, compile};

    use crate::controllers::{EnergyTankController, ImpedanceController, ImpedanceLaw, TankParams};
    use crate::{Mass, Profile};

    fn closed_loop(part: BondGraph) -> phs_core::Phs {
        let mut g = BondGraph::new();
        let v = g.add_one("v").expect("unique");
        let mass = g.add("mass", Mass::new(1.0)).expect("unique");
        g.bond(v, mass).expect("free");
        let c = g.add_subsystem("ctrl", part).expect("unique");
        let port = g.port_named(c, "plant").expect("the part's port");
        g.bond(v, port).expect("free");
        compile(&g).expect("a valid loop")
    }

    #[test]
    fn the_tank_handle_resolves_to_the_parts_own_states_and_signals() {
        let params = TankParams { initial_tank_energy: 2.0, initial_position: 0.25, ..TankParams::default() };
        let part = EnergyTankController::new(params).part().expect("valid parameters");
        let sys = closed_loop(part.graph);
        let names = part.handle.at("ctrl");
        assert_eq!((names.tank.as_str(), names.law.e_tot.as_str()), ("ctrl.tank.s", "ctrl.law.E_tot"));
        let ids = names.ids(&sys).expect("every name is in the system");
        let x0 = sys.initial_state();
        // H_tank(0) = s²/2 = 2 J and x(0) = 0.25 m, read through the ids
        assert!((0.5 * x0[ids.tank.index()].powi(2) - 2.0).abs() < 1e-12);
        assert_eq!(x0[ids.position.index()], 0.25);
        let law: Vec<&str> = ids.law.as_array().iter().filter_map(|&&s| sys.signal_name(s)).collect();
        let expected: Vec<String> = crate::controllers::LAW_OUTPUTS.iter().map(|o| format!("ctrl.law.{o}")).collect();
        assert_eq!(law, expected);
        // placed at the wrong instance, the handle names what is missing
        let err = part.handle.at("ctrl2").ids(&sys).expect_err("no instance ctrl2");
        assert!(matches!(&err, PhsError::UnknownQuantity { name, .. } if name == "ctrl2.tank.s"), "{err}");
    }

    #[test]
    fn the_impedance_handle_resolves_in_the_compiled_loop() {
        let law = ImpedanceLaw { stiffness: 10.0, damping: 1.0, reference: Profile::step(0.0, 1.0) };
        let part = ImpedanceController { law, initial_position: -0.5 }.part().expect("a part");
        let sys = closed_loop(part.graph);
        let ids = part.handle.at("ctrl").ids(&sys).expect("resolves");
        assert_eq!(sys.initial_state()[ids.position.index()], -0.5);
        assert_eq!(sys.signal_name(ids.force), Some("ctrl.law.F"));
    }
}
