//! An arm's description: a tree of rigid links joined by revolute and prismatic joints, each
//! joint with the link it carries, and the gravity vector; the checks a physical chain passes.
//!
//! Every joint `i` has a parent joint (or the base), a fixed origin (rotation and translation
//! from the parent's frame to the joint's frame before it moves), a unit axis in its own
//! frame, and the child link's inertial data in the joint's frame after it moves: the mass,
//! the centre of mass, and the inertia tensor about the centre of mass (URDF's conventions).

/// Revolute (an angle about the axis) or prismatic (a displacement along it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// An angle (rad) about the axis; URDF's `revolute` and `continuous`.
    Revolute,
    /// A displacement (m) along the axis.
    Prismatic,
}

/// A rigid link's inertial data, in the frame of the joint that carries it.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Its name (a URDF link's, or `link1`… for the short planar form).
    pub name: String,
    /// Mass (kg), positive.
    pub mass: f64,
    /// Centre of mass (m).
    pub com: [f64; 3],
    /// Inertia tensor about the centre of mass (kg m²), by rows, symmetric positive definite.
    pub inertia: [[f64; 3]; 3],
}

/// A joint and the link it carries.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Its name: the position's state and the joint's port are named after it.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// The joint whose link this joint is mounted on (an earlier index), or `None` for the base.
    pub parent: Option<usize>,
    /// The rotation from the parent's frame to this joint's frame (by rows).
    pub rotation: [[f64; 3]; 3],
    /// The joint's origin in the parent's frame (m).
    pub origin: [f64; 3],
    /// The unit axis in the joint's frame.
    pub axis: [f64; 3],
    /// The link it moves.
    pub link: Link,
    /// The position limits a URDF gives (`<limit lower upper>`), which the arm does not
    /// enforce: `phs check` says so (a joint stop is a `rotational_contact` or `contact` bonded
    /// to the joint's port).
    pub limits: Option<[f64; 2]>,
}

/// A point of a link whose position and velocity the arm exposes (the tip port).
#[derive(Debug, Clone, PartialEq)]
pub struct Tip {
    /// The joint whose link carries it.
    pub joint: usize,
    /// The point in that link's frame (m).
    pub offset: [f64; 3],
    /// The world axes exposed, `[0, 1]` (x, y) for a planar arm, `[0, 1, 2]` in space.
    pub axes: Vec<usize>,
}

/// A kinematic tree, its gravity, and its tip.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// The joints, each after its parent.
    pub joints: Vec<Joint>,
    /// Gravity (m/s²) in the world frame: `(0, 0, −9.81)` in space, `(0, −9.81, 0)` for a
    /// planar arm in the x–y plane.
    pub gravity: [f64; 3],
    /// The base link's name (fixed to the world).
    pub base: String,
    /// The tip, when the arm exposes one.
    pub tip: Option<Tip>,
}

/// The closest of `names` to `name` (a typo's correction), when one is close.
/// None when two are equally close (`link9` is as near `link1` as `link2`).
pub fn nearest<'a>(name: &str, names: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let mut close: Vec<(usize, &str)> =
        names.map(|n| (strsim::levenshtein(name, n), n)).filter(|(d, n)| *d <= 2.max(n.len() / 3) && *d > 0).collect();
    close.sort();
    match close[..] {
        [(d, n), (e, _), ..] if d < e => Some(n),
        [(_, n)] => Some(n),
        _ => None,
    }
}

/// `" (did you mean 'x'?)"` for the [`nearest`] of `names` to `name`, or nothing.
pub fn suggestion<'a>(name: &str, names: impl Iterator<Item = &'a str>) -> String {
    nearest(name, names).map(|n| format!(" (did you mean '{n}'?)")).unwrap_or_default()
}

/// The identity rotation.
pub const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

impl Chain {
    /// A planar arm in the x–y plane: revolute joints about z, link `i` of `lengths[i]` along
    /// its own x axis, joint `i + 1` at its end; angles relative to the previous link (the
    /// first from the x axis), gravity `9.81` down `−y`. `coms[i]` is the centre of mass's
    /// distance from joint `i` along the link, `inertias[i]` the moment about it (about the
    /// joint axis direction); the out-of-plane moments, which a planar motion never excites,
    /// are set equal to it. No tip (set [`Chain::tip`] for one).
    pub fn planar(names: &[String], lengths: &[f64], masses: &[f64], coms: &[f64], inertias: &[f64]) -> Self {
        let joints = (0..lengths.len())
            .map(|i| Joint {
                name: names[i].clone(),
                kind: JointKind::Revolute,
                parent: i.checked_sub(1),
                rotation: IDENTITY,
                origin: if i == 0 { [0.0; 3] } else { [lengths[i - 1], 0.0, 0.0] },
                axis: [0.0, 0.0, 1.0],
                link: Link {
                    name: format!("link{}", i + 1),
                    mass: masses[i],
                    com: [coms[i], 0.0, 0.0],
                    inertia: [[inertias[i], 0.0, 0.0], [0.0, inertias[i], 0.0], [0.0, 0.0, inertias[i]]],
                },
                limits: None,
            })
            .collect::<Vec<_>>();
        Self { tip: None, joints, gravity: [0.0, -9.81, 0.0], base: "base".into() }
    }

    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// The total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.joints.iter().map(|j| j.link.mass).sum()
    }

    /// Joint `j` and its ancestors, from `j` to the joint on the base.
    pub fn path(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        std::iter::successors(Some(j), move |&i| self.joints[i].parent)
    }

    /// The index of the joint that carries link `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.link.name == name)
    }

    /// Checks what makes a chain physical: names unique, parents earlier, axes nonzero (made
    /// unit), masses positive, inertia tensors symmetric, positive definite and satisfying the
    /// triangle inequality, every number finite. The message names the joint or link.
    pub fn validate(&mut self) -> Result<(), String> {
        if self.joints.is_empty() {
            return Err("the arm has no moving joint".into());
        }
        for g in self.gravity {
            if !g.is_finite() {
                return Err(format!("gravity {:?} is not finite", self.gravity));
            }
        }
        for i in 0..self.joints.len() {
            let j = &self.joints[i];
            if self.joints[..i].iter().any(|o| o.name == j.name) {
                return Err(format!("two joints are named '{}'", j.name));
            }
            if let Some(p) = j.parent
                && p >= i
            {
                return Err(format!("joint '{}' comes before its parent", j.name));
            }
            let finite = j.origin.iter().chain(j.axis.iter()).chain(j.rotation.iter().flatten()).all(|v| v.is_finite());
            if !finite {
                return Err(format!("joint '{}': its origin or axis is not finite", j.name));
            }
            let norm = j.axis.iter().map(|a| a * a).sum::<f64>().sqrt();
            if norm < 1e-9 {
                return Err(format!("joint '{}': its axis {:?} is zero", j.name, j.axis));
            }
            let link_check = check_link(&j.link);
            let j = &mut self.joints[i];
            j.axis = j.axis.map(|a| a / norm);
            link_check?;
        }
        if let Some(t) = &self.tip
            && (t.joint >= self.joints.len() || t.offset.iter().any(|v| !v.is_finite()))
        {
            return Err("the tip is not on a link of the arm, or its offset is not finite".into());
        }
        Ok(())
    }
}

/// Mass positive, centre of mass finite, inertia symmetric positive definite with the
/// triangle inequality on its principal moments.
pub fn check_link(l: &Link) -> Result<(), String> {
    let name = &l.name;
    if !(l.mass.is_finite() && l.mass > 0.0) {
        return Err(format!("link '{name}' has mass {} kg: a link's mass must be positive", l.mass));
    }
    if l.com.iter().chain(l.inertia.iter().flatten()).any(|v| !v.is_finite()) {
        return Err(format!("link '{name}': its centre of mass or inertia is not finite"));
    }
    let i = &l.inertia;
    let scale = i.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        if (i[a][b] - i[b][a]).abs() > 1e-12 * scale {
            return Err(format!("link '{name}': its inertia tensor is not symmetric"));
        }
    }
    let m = nalgebra::Matrix3::from_fn(|r, c| 0.5 * (i[r][c] + i[c][r]));
    let mut e: Vec<f64> = m.symmetric_eigenvalues().iter().copied().collect();
    e.sort_by(f64::total_cmp);
    // a point mass (all moments 0) or a thin rod (one 0) is a rigid body; whether the joints
    // then move some inertia is the mass matrix's question (`Arm::new`)
    if e[0] < -1e-12 * scale {
        return Err(format!(
            "link '{name}': its inertia tensor is not positive semi-definite (principal moments {:.6e}, {:.6e}, {:.6e} kg m²)",
            e[0], e[1], e[2]
        ));
    }
    if e[0] + e[1] < e[2] * (1.0 - 1e-9) {
        return Err(format!(
            "link '{name}': its principal moments {:.6e}, {:.6e}, {:.6e} kg m² violate the triangle inequality (I₁ + I₂ ≥ I₃): no rigid body has them",
            e[0], e[1], e[2]
        ));
    }
    Ok(())
}
