//! How the runtime's example plants (`examples/models/runtime/`) are joined to their controller
//! parts (`examples/models/parts/`): the names each side gives its channels, in one place for
//! the tests, benchmarks and profiles that close those loops (`phs_runtime::Connection` is
//! built from them where it is used; this crate sits below the runtime).

/// A controller part, the plant it runs on, and the channels that join them.
#[derive(Debug, Clone, Copy)]
pub struct Joins {
    /// The part file, under `examples/models/`.
    pub part: &'static str,
    /// The plant's model file, under `examples/models/`.
    pub plant: &'static str,
    /// (the plant's effort input, the controller's flow input): a power port each side.
    pub ports: &'static [(&'static str, &'static str)],
    /// (the plant's signal, the controller's signal input).
    pub signals: &'static [(&'static str, &'static str)],
}

/// The 1-DOF energy-tank part on scenario A's mass and its minimum-jerk reference.
pub const TANK_ON_MASS: Joins = Joins {
    part: "parts/energy_tank_controller.toml",
    plant: "runtime/mass_plant.toml",
    ports: &[("drive.e", "plant.f")],
    signals: &[("reference.value", "x_d")],
};

/// The velocity PI part of stateful blocks on the same mass, its `v_d` from the reference.
pub const PI_ON_MASS: Joins = Joins {
    part: "parts/velocity_pi_controller.toml",
    plant: "runtime/mass_plant.toml",
    ports: &[("drive.e", "plant.f")],
    signals: &[("reference.value", "v_d")],
};

/// The Cartesian energy-tank part on the 2-link horizontal arm's tip
/// (`arm2_cartesian_tank.toml` run apart): the tip's force ports, the tip's position, the arm's
/// kinetic energy and the path.
pub const CARTESIAN_ON_ARM2: Joins = Joins {
    part: "parts/cartesian_tank_controller.toml",
    plant: "runtime/arm2_plant.toml",
    ports: &[("drive_x.e", "tip_x.f"), ("drive_y.e", "tip_y.f")],
    signals: &[
        ("arm.tip.x", "x"),
        ("arm.tip.y", "y"),
        ("arm.energy.kinetic", "kinetic"),
        ("path_x.value", "x_d"),
        ("path_y.value", "y_d"),
    ],
};
