//! The names of the paper trace's columns ([`COLUMNS`](super::COLUMNS)) and of the columns
//! the experiments add ([`crate::experiments::extend_trace`]).

/// Time (s).
pub const T: &str = "t";
/// Plant position (m or rad).
pub const X: &str = "x";
/// Plant velocity.
pub const V: &str = "v";
/// Reference.
pub const X_D: &str = "x_d";
/// Error `x_d − x`.
pub const X_E: &str = "x_e";
/// `E_tot` (J).
pub const E_TOT: &str = "E_tot";
/// `P_c` (W).
pub const P_C: &str = "P_c";
/// `k_c`.
pub const K_C: &str = "k_c";
/// `b`.
pub const B: &str = "b";
/// `F_c`.
pub const F_C: &str = "F_c";
/// MTF ratio.
pub const U: &str = "u";
/// Tank state.
pub const S: &str = "s";
/// Tank energy (J).
pub const H_TANK: &str = "H_tank";
/// Plant energy (J).
pub const H_PLANT: &str = "H_plant";
/// Their sum (J).
pub const H_TOTAL: &str = "H_total";
/// The step's residual (J).
pub const RESIDUAL: &str = "residual";
/// Energy limit flag.
pub const ENERGY_LIMITED: &str = "energy_limited";
/// Power limit flag.
pub const POWER_LIMITED: &str = "power_limited";
/// Gate flag.
pub const TANK_GATED: &str = "tank_gated";
/// Experiments: the force the controller exerts.
pub const F_APPLIED: &str = "F_applied";
/// Experiments: `F_applied ẋ` (W).
pub const P_CTRL: &str = "P_ctrl";
/// Experiments: the rate of the plant's kinetic energy (W).
pub const P_PLANT: &str = "P_plant";
/// `exp1-friction`: the friction torque.
pub const TAU_FRICTION: &str = "tau_friction";
/// `exp2`: the penetration.
pub const DELTA: &str = "delta";
/// `exp2`: the contact torque.
pub const TAU_CONTACT: &str = "tau_contact";
/// `exp2`: 1 in contact.
pub const IN_CONTACT: &str = "in_contact";
/// `exp2`: the push torque.
pub const TAU_PUSH: &str = "tau_push";
/// `head`: head position (m).
pub const X_HEAD: &str = "x_head";
/// `head`: head velocity (m/s).
pub const V_HEAD: &str = "v_head";
/// `head`: contact force (N).
pub const F_CONTACT: &str = "F_contact";
/// `head`: head acceleration (m/s²).
pub const A_HEAD: &str = "a_head";
/// `head`: head acceleration (g).
pub const A_HEAD_G: &str = "a_head_g";
/// `head`: power into the head (W).
pub const P_HEAD: &str = "P_head";
/// `head`: power through the head's port (W).
pub const P_HEAD_PORT: &str = "P_head_port";
