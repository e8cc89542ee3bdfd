//! The arm's element type in model files: the short planar form, a list of joints, or a URDF
//! file, and the fields every form shares (gravity, tip, initial state, damping, friction).
//!
//! The list of joints, for an arm in space written in the model file:
//!
//! | key | meaning | default |
//! |---|---|---|
//! | `name` | the joint (its states, its port) | required |
//! | `type` | `"revolute"`, `"continuous"` or `"prismatic"` | revolute |
//! | `parent` | the joint it is mounted after, or `"base"` | the joint before it |
//! | `axis` | the unit axis in the joint's frame | `[0, 0, 1]` |
//! | `xyz`, `rpy` | the joint's origin in the parent's frame (URDF's conventions) | zeros |
//! | `link` | the link it moves | `link1`, `link2`, … |
//! | `mass` | the link's mass (kg) | required |
//! | `com` | the link's centre of mass in the joint's frame (m) | zeros |
//! | `inertia` | about the centre of mass: `[ixx, iyy, izz]` or `[ixx, ixy, ixz, iyy, iyz, izz]` | required |

use phs_core::{BondGraph, ElementId};

use super::chain::{self, Chain, Tip};
use super::{Arm, tip, urdf};
use crate::registry::{Build, FieldError, FieldReader, TypeDecl, opt};

pub(crate) const TYPES: &[TypeDecl] = &[TypeDecl {
    name: "arm",
    summary: "robot arm: a chain of rigid links, H = ½ pᵀM(q)⁻¹p + V(q), a port per joint, a Cartesian tip port",
    fields: &[
        opt(
            "urdf",
            "",
            "",
            "a URDF file (path relative to the model file): joints, links, inertias; visual and collision geometry ignored",
        ),
        opt(
            "lengths",
            "m",
            "",
            "the short planar form instead: link lengths (joints about z, the arm in the x–y plane)",
        ),
        opt("masses", "kg", "", "planar form: link masses"),
        opt(
            "coms",
            "m",
            "half of each length",
            "planar form: each centre of mass's distance from its joint along the link",
        ),
        opt("inertias", "kg m²", "m l²/12 (a rod)", "planar form: each link's moment about its centre of mass"),
        opt(
            "joints",
            "",
            "q1, q2, …",
            "planar form: the joints' names (states JOINT and p_JOINT, ports JOINT); without `lengths`, the joints in space: \
             [{ name, type, parent, axis, xyz, rpy, link, mass, com, inertia }, …]",
        ),
        opt("gravity", "m/s²", "9.81", "gravity's magnitude, down −y (planar) or −z (URDF); 0 for a horizontal arm"),
        opt("gravity_vector", "m/s²", "", "gravity as a vector [gx, gy, gz] instead"),
        opt("tip", "", "none", "the link whose point is the tip port (URDF link name; planar: link1…)"),
        opt(
            "tip_offset",
            "m",
            "the link frame's origin (planar: the link's end)",
            "the tip point in the tip link's frame",
        ),
        opt("tip_axes", "", "xyz (planar: xy)", "the world axes of the tip port: \"xy\", \"xz\", \"xyz\", …"),
        opt("initial", "rad or m", "zeros", "the joint positions at t = 0"),
        opt("velocity", "rad/s or m/s", "zeros", "the joint velocities at t = 0"),
        opt("damping", "N·m·s/rad", "zeros", "viscous damping per joint"),
        opt("friction", "N·m", "zeros", "Coulomb friction per joint, smoothed over `friction_smoothing`"),
        opt("friction_smoothing", "rad/s", "1e-3", "the speed over which Coulomb friction rises (tanh)"),
        opt(
            "gravity_compensation",
            "",
            "false",
            "true: the storage gravity_compensation, H_g = V_max − V(q) ≥ 0, cancels gravity at every joint and is booked",
        ),
        opt(
            "energy_columns",
            "",
            "true",
            "the trace columns energy.kinetic and energy.potential (false: a faster step without them)",
        ),
        opt(
            "joint_signals",
            "",
            "false",
            "true: the signals joints.JOINT and joints.JOINT_velocity (each joint's position and velocity), for a controller in the model to read (arm.joints.q1)",
        ),
    ],
    ports: &["*"],
    inputs: crate::registry::NONE,
    outputs: &["*"],
    states: &["*"],
    example: "lengths = [0.5, 0.5]\nmasses = [1.0, 1.0]\ninitial = [0.3, 0.5]",
    build: Build::Element(build_arm),
}];

fn per_joint(r: &dyn FieldReader, key: &str, n: usize, default: f64) -> Result<Vec<f64>, FieldError> {
    let v = r.numbers(key)?;
    if v.is_empty() && !r.has(key) {
        return Ok(vec![default; n]);
    }
    if v.len() != n {
        return Err(FieldError::invalid(key, format!("{key} has {} numbers for {n} joints", v.len())));
    }
    // a NaN or an infinity is refused at its field, not later at the arm's inner body
    if let Some((k, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(FieldError::invalid(key, format!("{key}[{k}] = {x}: not a finite number")));
    }
    Ok(v)
}

fn planar_chain(r: &dyn FieldReader) -> Result<Chain, FieldError> {
    let lengths = r.numbers("lengths")?;
    let n = lengths.len();
    if n == 0 {
        return Err(FieldError::invalid("lengths", "a planar arm needs one length per link"));
    }
    if !r.has("masses") {
        return Err(
            FieldError::invalid("masses", "a planar arm needs one mass per link").with_help("masses = [1.0, 1.0]")
        );
    }
    let masses = per_joint(r, "masses", n, 0.0)?;
    for (k, (&l, &m)) in lengths.iter().zip(&masses).enumerate() {
        if !(l.is_finite() && l > 0.0) {
            return Err(FieldError::invalid(
                "lengths",
                format!("link{} has length {l} m: a link's length must be positive", k + 1),
            ));
        }
        if !(m.is_finite() && m > 0.0) {
            return Err(FieldError::invalid(
                "masses",
                format!("link{} has mass {m} kg: a link's mass must be positive", k + 1),
            ));
        }
    }
    let coms = match r.has("coms") {
        true => per_joint(r, "coms", n, 0.0)?,
        false => lengths.iter().map(|l| 0.5 * l).collect(),
    };
    let inertias = match r.has("inertias") {
        true => per_joint(r, "inertias", n, 0.0)?,
        false => lengths.iter().zip(&masses).map(|(l, m)| m * l * l / 12.0).collect(),
    };
    // 0 is a point mass, as in a textbook double pendulum
    if let Some((k, i)) = inertias.iter().enumerate().find(|(_, i)| **i < 0.0) {
        return Err(FieldError::invalid(
            "inertias",
            format!("link{} has the moment of inertia {i} kg m²: a moment is not negative", k + 1),
        ));
    }
    let mut names = r.names("joints")?;
    if names.is_empty() {
        names = (1..=n).map(|k| format!("q{k}")).collect();
    } else if names.len() != n {
        return Err(FieldError::invalid("joints", format!("joints has {} names for {n} links", names.len())));
    }
    let mut chain = Chain::planar(&names, &lengths, &masses, &coms, &inertias);
    if let Some(tip) = r.text("tip")? {
        let k = tip_link(&chain, &tip, &format!("link1 … link{n}"))?;
        let offset = tip_offset(r)?.unwrap_or([lengths[k], 0.0, 0.0]);
        chain.tip = Some(Tip { joint: k, offset, axes: vec![0, 1] });
    }
    Ok(chain)
}

/// The keys of an entry of `joints` (the list form).
const JOINT_KEYS: &[&str] = &["name", "type", "parent", "axis", "xyz", "rpy", "link", "mass", "com", "inertia"];

/// The model file's list of joints: `joints = [{ name, type, parent, axis, xyz, rpy, link,
/// mass, com, inertia }, …]`, each joint after its parent (by default the joint before it;
/// `"base"` for the base), `xyz` and `rpy` its origin in the parent's frame (URDF's
/// conventions), the link's inertia about its centre of mass as `[ixx, iyy, izz]` or
/// `[ixx, ixy, ixz, iyy, iyz, izz]`. Gravity down `−z`; the tip a link named by `tip`.
fn joint_list(r: &dyn FieldReader) -> Result<Chain, FieldError> {
    use super::chain::{Joint, JointKind, Link};
    use crate::registry::RecordValue;
    let records = r.records("joints")?;
    if records.is_empty() {
        return Err(FieldError::invalid("joints", "the list of joints is empty"));
    }
    let mut joints: Vec<Joint> = Vec::with_capacity(records.len());
    for (k, rec) in records.iter().enumerate() {
        let at = |m: String| FieldError::invalid("joints", format!("joint {} of the list: {m}", k + 1));
        if let Some(key) = rec.keys().find(|key| !JOINT_KEYS.contains(&key.as_str())) {
            let hint = chain::nearest(key, JOINT_KEYS.iter().copied())
                .map(|n| format!(" (did you mean `{n}`?)"))
                .unwrap_or_default();
            return Err(at(format!("unknown key `{key}`{hint}; a joint has {}", JOINT_KEYS.join(", "))));
        }
        let text = |key: &str| match rec.get(key) {
            None => Ok(None),
            Some(RecordValue::Text(t)) => Ok(Some(t.clone())),
            Some(_) => Err(at(format!("`{key}` must be a string"))),
        };
        let name = text("name")?.ok_or_else(|| at("it has no `name`".into()))?;
        let at = |m: String| FieldError::invalid("joints", format!("joint '{name}': {m}"));
        let number = |key: &str| -> Result<Option<f64>, FieldError> {
            match rec.get(key) {
                None => Ok(None),
                Some(RecordValue::Number(x)) => Ok(Some(*x)),
                Some(RecordValue::Text(t)) => crate::Expression::parse_multi(t, &[], r.parameters())
                    .map(|e| Some(e.eval_values(&[])))
                    .map_err(|e| at(format!("`{key}` = \"{t}\": {e}"))),
                Some(RecordValue::Numbers(_)) => Err(at(format!("`{key}` is one number, not a list"))),
            }
        };
        let triple = |key: &str, default: [f64; 3]| -> Result<[f64; 3], FieldError> {
            match rec.get(key) {
                None => Ok(default),
                Some(RecordValue::Numbers(v)) => <[f64; 3]>::try_from(v.as_slice())
                    .map_err(|_| at(format!("`{key}` has three numbers, not {}", v.len()))),
                Some(_) => Err(at(format!("`{key}` is a list of three numbers"))),
            }
        };
        let kind = match text("type")?.as_deref() {
            None | Some("revolute" | "continuous") => JointKind::Revolute,
            Some("prismatic") => JointKind::Prismatic,
            Some(o) => return Err(at(format!("the type '{o}' is not a joint's (revolute, continuous or prismatic)"))),
        };
        let parent = match text("parent")?.as_deref() {
            None => k.checked_sub(1),
            Some("base") => None,
            Some(p) => Some(
                joints
                    .iter()
                    .position(|j| j.name == p)
                    .ok_or_else(|| at(format!("its parent '{p}' is not a joint listed before it (or \"base\")")))?,
            ),
        };
        let [roll, pitch, yaw] = triple("rpy", [0.0; 3])?;
        let m = nalgebra::Rotation3::from_euler_angles(roll, pitch, yaw);
        let rotation = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
        let inertia = match rec.get("inertia") {
            Some(RecordValue::Numbers(v)) => match v[..] {
                [xx, yy, zz] => [[xx, 0.0, 0.0], [0.0, yy, 0.0], [0.0, 0.0, zz]],
                [xx, xy, xz, yy, yz, zz] => [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]],
                _ => {
                    return Err(at(format!(
                        "`inertia` has 3 numbers (ixx, iyy, izz) or 6 (ixx, ixy, ixz, iyy, iyz, izz), not {}",
                        v.len()
                    )));
                }
            },
            _ => return Err(at("it needs `inertia = [ixx, iyy, izz]` (about the centre of mass, kg m²)".into())),
        };
        let mass = number("mass")?.ok_or_else(|| at("it needs `mass` (kg)".into()))?;
        let link = text("link")?.unwrap_or_else(|| format!("link{}", k + 1));
        joints.push(Joint {
            name: name.clone(),
            kind,
            parent,
            rotation,
            origin: triple("xyz", [0.0; 3])?,
            axis: triple("axis", [0.0, 0.0, 1.0])?,
            link: Link { name: link, mass, com: triple("com", [0.0; 3])?, inertia },
            limits: None,
        });
    }
    let mut chain = Chain { joints, gravity: [0.0, 0.0, -9.81], base: "base".into(), tip: None };
    if let Some(tip) = r.text("tip")? {
        let names: Vec<&str> = chain.joints.iter().map(|j| j.link.name.as_str()).collect();
        let k = tip_link(&chain, &tip, &names.join(", "))?;
        chain.tip = Some(Tip { joint: k, offset: tip_offset(r)?.unwrap_or([0.0; 3]), axes: vec![0, 1, 2] });
    }
    Ok(chain)
}

/// The joint that carries the tip's link `tip`, or why not (the chain's links, `listed`, and
/// the nearest name).
fn tip_link(chain: &Chain, tip: &str, listed: &str) -> Result<usize, FieldError> {
    chain.link_index(tip).ok_or_else(|| {
        let hint = chain::suggestion(tip, chain.joints.iter().map(|j| j.link.name.as_str()));
        FieldError::invalid("tip", format!("the arm has no link '{tip}'{hint}; its links: {listed}"))
    })
}

fn tip_offset(r: &dyn FieldReader) -> Result<Option<[f64; 3]>, FieldError> {
    if !r.has("tip_offset") {
        return Ok(None);
    }
    let v = r.numbers("tip_offset")?;
    <[f64; 3]>::try_from(v.as_slice())
        .map(Some)
        .map_err(|_| FieldError::invalid("tip_offset", "tip_offset has three numbers, in the tip link's frame"))
}

fn axes_of(text: &str) -> Option<Vec<usize>> {
    let mut axes = Vec::new();
    for c in text.chars() {
        let a = tip::AXES.iter().position(|s| s.starts_with(c))?;
        if axes.contains(&a) {
            return None;
        }
        axes.push(a);
    }
    (!axes.is_empty()).then_some(axes)
}

/// How the model file describes the arm: each form is known by its key.
#[derive(Clone, Copy, PartialEq)]
enum Form {
    /// `lengths`, `masses`, …: in the x–y plane.
    Planar,
    /// `joints = [{ … }, …]` without `lengths`.
    Listed,
    /// `urdf = "…"`.
    Urdf,
}

impl Form {
    /// The field a chain's own error is placed at.
    fn key(self) -> &'static str {
        match self {
            Form::Planar => "lengths",
            Form::Listed => "joints",
            Form::Urdf => "urdf",
        }
    }
}

fn build_arm(r: &dyn FieldReader, g: &mut BondGraph) -> Result<ElementId, FieldError> {
    let model_form = if r.has("lengths") {
        Some(Form::Planar)
    } else if r.has("joints") {
        Some(Form::Listed)
    } else {
        None
    };
    let form = match (r.has("urdf"), model_form) {
        (true, Some(f)) => {
            let key = f.key();
            return Err(FieldError::invalid(key, format!("give `urdf` or `{key}`, not both")));
        }
        (true, None) => Form::Urdf,
        (false, Some(f)) => f,
        (false, None) => {
            return Err(FieldError::invalid("urdf", format!("'{}' needs its description", r.name())).with_help(
                "urdf = \"arm.urdf\"; or the planar form: lengths = [0.5, 0.5], masses = [1.0, 1.0]; or a list of joints: \
                 joints = [{ name = \"j1\", axis = [0, 0, 1], mass = 1.0, inertia = [0.1, 0.1, 0.01] }, …]",
            ));
        }
    };
    let planar = form == Form::Planar;
    let mut chain = match form {
        Form::Planar => planar_chain(r)?,
        Form::Listed => joint_list(r)?,
        Form::Urdf => {
            let (path, text) = r.file("urdf")?;
            let u = urdf::read(&text).map_err(|e| FieldError::invalid("urdf", format!("{path}:{e}")))?;
            match r.text("tip")? {
                None => u.chain,
                Some(tip) => {
                    let offset = tip_offset(r)?.unwrap_or([0.0; 3]);
                    u.with_tip(&tip, offset).map_err(|e| FieldError::invalid("tip", format!("{path}: {e}")))?
                }
            }
        }
    };
    if r.has("gravity") && r.has("gravity_vector") {
        return Err(FieldError::invalid("gravity_vector", "give `gravity` or `gravity_vector`, not both"));
    }
    if let Some(gm) = r.opt_num("gravity")? {
        let down = if planar { 1 } else { 2 };
        chain.gravity = [0.0; 3];
        chain.gravity[down] = -gm;
    }
    if r.has("gravity_vector") {
        let v = r.numbers("gravity_vector")?;
        chain.gravity = <[f64; 3]>::try_from(v.as_slice())
            .map_err(|_| FieldError::invalid("gravity_vector", "gravity_vector has three numbers, [gx, gy, gz]"))?;
    }
    if let Some(t) = &mut chain.tip {
        if let Some(text) = r.text("tip_axes")? {
            t.axes = axes_of(&text).ok_or_else(|| {
                FieldError::invalid(
                    "tip_axes",
                    format!("tip_axes names world axes once each (\"xy\", \"xyz\"), not '{text}'"),
                )
            })?;
            if planar && t.axes.contains(&2) {
                return Err(FieldError::invalid(
                    "tip_axes",
                    "a planar arm moves in the x–y plane: its tip has no z axis (tip_axes = \"xy\", \"x\" or \"y\")",
                ));
            }
        }
    } else if r.has("tip_offset") || r.has("tip_axes") {
        return Err(FieldError::invalid(
            if r.has("tip_offset") { "tip_offset" } else { "tip_axes" },
            "the arm has no tip: name its link with `tip`",
        ));
    }
    let n = chain.dof();
    let q0 = per_joint(r, "initial", n, 0.0)?;
    let qdot0 = per_joint(r, "velocity", n, 0.0)?;
    let damping = per_joint(r, "damping", n, 0.0)?;
    let coulomb = per_joint(r, "friction", n, 0.0)?;
    for (key, v) in [("damping", &damping), ("friction", &coulomb)] {
        if let Some((k, b)) = v.iter().enumerate().find(|(_, b)| !(b.is_finite() && **b >= 0.0)) {
            return Err(FieldError::invalid(
                key,
                format!("joint '{}' has {key} {b}: it must be zero or positive", chain.joints[k].name),
            ));
        }
    }
    let smoothing = r.num_or("friction_smoothing", 1e-3)?;
    if !(smoothing.is_finite() && smoothing > 0.0) {
        return Err(FieldError::invalid(
            "friction_smoothing",
            format!("friction_smoothing is {smoothing}: it must be positive"),
        ));
    }
    let energy_columns = if r.has("energy_columns") { r.flag("energy_columns")? } else { true };
    let arm = Arm::new(chain)
        .map_err(|e| FieldError::invalid(form.key(), e))?
        .with_initial(&q0, &qdot0)
        .with_damping(&damping)
        .with_friction(&coulomb, smoothing)
        .with_energy_columns(energy_columns)
        .with_joint_signals(r.has("joint_signals") && r.flag("joint_signals")?);
    let compensated = r.has("gravity_compensation") && r.flag("gravity_compensation")?;
    let arm = arm.with_gravity_compensation(compensated).map_err(|e| FieldError::invalid("gravity_compensation", e))?;
    Ok(arm.add_to(g, r.name())?)
}
