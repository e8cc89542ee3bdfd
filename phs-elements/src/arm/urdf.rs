//! URDF files: the joints and the links' inertial data of a robot, as a [`Chain`].
//!
//! Read with roxmltree, which keeps every element's place, so that each error names the line and
//! column of the URDF element it is about (urdf-rs, the other maintained reader, deserialises
//! through serde and keeps none). What is read: `<link>`'s `<inertial>` (origin, mass, inertia
//! about the centre of mass in the inertial frame) and `<joint>`'s type, parent, child, origin
//! (`xyz`, `rpy`: roll about x, pitch about y, yaw about z, applied in that order to fixed axes)
//! and axis. Visual and collision geometry, limits, dynamics and transmissions are ignored.
//!
//! * `revolute` and `continuous` are revolute joints, `prismatic` prismatic; a `fixed` joint
//!   welds its child to its parent (the child's inertia joins the parent link's);
//! * `floating` and `planar` joints are refused (they need a free base), and so are mimic
//!   joints (one joint driven by another is a constraint);
//! * the chain must be a tree with one root (the base, fixed to the world); every link a joint
//!   moves must carry mass, its own or that of links welded to it.

use nalgebra::{Matrix3, Rotation3, Vector3};
use roxmltree::{Document, Node};

use super::chain::{Chain, Joint, JointKind, Link, Tip, check_link};

/// Where an error is: `line:column: message`.
fn at(doc: &Document<'_>, node: Node<'_, '_>, message: impl std::fmt::Display) -> String {
    let p = doc.text_pos_at(node.range().start);
    format!("{}:{}: {message}", p.row, p.col)
}

/// Three numbers of an attribute (`"0 0 1"`), or the default when it is absent.
fn triple(doc: &Document<'_>, node: Node<'_, '_>, key: &str, default: [f64; 3]) -> Result<[f64; 3], String> {
    let Some(text) = node.attribute(key) else { return Ok(default) };
    let v: Vec<f64> =
        text.split_whitespace().map(str::parse).collect::<Result<_, _>>().map_err(|_| {
            at(doc, node, format!("<{}> {key}=\"{text}\": three numbers expected", node.tag_name().name()))
        })?;
    let v = <[f64; 3]>::try_from(v.as_slice())
        .map_err(|_| at(doc, node, format!("<{}> {key}=\"{text}\": three numbers expected", node.tag_name().name())))?;
    if v.iter().any(|x| !x.is_finite()) {
        return Err(at(doc, node, format!("<{}> {key}=\"{text}\" is not finite", node.tag_name().name())));
    }
    Ok(v)
}

fn number(doc: &Document<'_>, node: Node<'_, '_>, key: &str) -> Result<f64, String> {
    let tag = node.tag_name().name();
    let text = node.attribute(key).ok_or_else(|| at(doc, node, format!("<{tag}> has no {key}")))?;
    text.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| at(doc, node, format!("<{tag}> {key}=\"{text}\" is not a finite number")))
}

fn child<'a, 'i>(node: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    node.children().find(|c| c.is_element() && c.tag_name().name() == tag)
}

/// A rigid transform (rotation, translation).
#[derive(Clone, Copy, Debug)]
struct Frame {
    r: Matrix3<f64>,
    t: Vector3<f64>,
}

impl Frame {
    const IDENTITY: Frame =
        Frame { r: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), t: Vector3::new(0.0, 0.0, 0.0) };

    fn then(&self, o: &Frame) -> Frame {
        Frame { r: self.r * o.r, t: self.t + self.r * o.t }
    }

    /// `<origin xyz rpy>` (identity when absent).
    fn origin(doc: &Document<'_>, node: Node<'_, '_>) -> Result<Frame, String> {
        let Some(o) = child(node, "origin") else { return Ok(Frame::IDENTITY) };
        let xyz = triple(doc, o, "xyz", [0.0; 3])?;
        let [r, p, y] = triple(doc, o, "rpy", [0.0; 3])?;
        Ok(Frame { r: *Rotation3::from_euler_angles(r, p, y).matrix(), t: Vector3::from(xyz) })
    }
}

/// A link's inertia in some frame: mass, centre of mass, tensor about the centre of mass.
#[derive(Clone, Copy)]
struct Inertia {
    m: f64,
    c: Vector3<f64>,
    i: Matrix3<f64>,
}

impl Inertia {
    /// Expressed in the frame `f` is given in (the body's points `x` are at `f.r x + f.t`).
    fn moved(&self, f: &Frame) -> Inertia {
        Inertia { m: self.m, c: f.r * self.c + f.t, i: f.r * self.i * f.r.transpose() }
    }

    /// Two bodies welded together.
    fn joined(&self, o: &Inertia) -> Inertia {
        let m = self.m + o.m;
        let c = (self.c * self.m + o.c * o.m) / m;
        let shift = |b: &Inertia| {
            let d = b.c - c;
            (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * b.m
        };
        Inertia { m, c, i: self.i + shift(self) + o.i + shift(o) }
    }
}

/// The link's `<inertial>` in the link's frame, `None` when it has none.
fn inertial(doc: &Document<'_>, link: Node<'_, '_>) -> Result<Option<Inertia>, String> {
    let Some(n) = child(link, "inertial") else { return Ok(None) };
    let f = Frame::origin(doc, n)?;
    let mass = child(n, "mass").ok_or_else(|| at(doc, n, "<inertial> has no <mass>"))?;
    let m = number(doc, mass, "value")?;
    let t = child(n, "inertia").ok_or_else(|| at(doc, n, "<inertial> has no <inertia>"))?;
    let mut e = [0.0; 6];
    for (v, key) in e.iter_mut().zip(["ixx", "ixy", "ixz", "iyy", "iyz", "izz"]) {
        *v = number(doc, t, key)?;
    }
    let [xx, xy, xz, yy, yz, zz] = e;
    let i = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
    Ok(Some(Inertia { m, c: Vector3::zeros(), i }.moved(&f)))
}

fn rows(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]]
}

struct JointNode<'a, 'i> {
    node: Node<'a, 'i>,
    name: String,
    kind: Option<JointKind>,
    /// `type="continuous"`: a revolute joint whose `<limit>` has no position bounds
    continuous: bool,
    parent: String,
    child: String,
}

/// The chain a URDF text describes and where its links are. Errors read
/// `line:column: message`.
pub fn read(text: &str) -> Result<Urdf, String> {
    let doc = Document::parse(text).map_err(|e| {
        let p = e.pos();
        // roxmltree ends its message with the position, which the prefix already gives
        let message = e.to_string();
        let message = message.rsplit_once(" at ").map_or(message.as_str(), |(m, _)| m);
        format!(
            "{}:{}: not a well-formed XML file: {message} (the mistake may be earlier: an element left open)",
            p.row, p.col
        )
    })?;
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(at(
            &doc,
            robot,
            format!("a URDF file's root element is <robot>, not <{}>", robot.tag_name().name()),
        ));
    }
    let mut links: Vec<(String, Node<'_, '_>)> = Vec::new();
    let mut joints: Vec<JointNode<'_, '_>> = Vec::new();
    for n in robot.children().filter(Node::is_element) {
        match n.tag_name().name() {
            "link" => {
                let name = n.attribute("name").ok_or_else(|| at(&doc, n, "<link> has no name"))?.to_owned();
                if links.iter().any(|(l, _)| *l == name) {
                    return Err(at(&doc, n, format!("two links are named '{name}'")));
                }
                links.push((name, n));
            }
            "joint" => {
                let name = n.attribute("name").ok_or_else(|| at(&doc, n, "<joint> has no name"))?.to_owned();
                let ty = n.attribute("type").ok_or_else(|| at(&doc, n, format!("joint '{name}' has no type")))?;
                let kind = match ty {
                    "revolute" | "continuous" => Some(JointKind::Revolute),
                    "prismatic" => Some(JointKind::Prismatic),
                    "fixed" => None,
                    "floating" | "planar" => {
                        return Err(at(
                            &doc,
                            n,
                            format!(
                                "joint '{name}' is {ty}: a free base is not supported (the arm's base is fixed to the world)"
                            ),
                        ));
                    }
                    other => {
                        return Err(at(
                            &doc,
                            n,
                            format!(
                                "joint '{name}' has the unknown type '{other}' (revolute, continuous, prismatic or fixed)"
                            ),
                        ));
                    }
                };
                if let Some(m) = child(n, "mimic") {
                    return Err(at(
                        &doc,
                        m,
                        format!(
                            "joint '{name}' mimics another: mimic joints are not supported (a joint driven by another is a constraint)"
                        ),
                    ));
                }
                let end = |tag: &str| -> Result<String, String> {
                    child(n, tag)
                        .and_then(|c| c.attribute("link"))
                        .map(str::to_owned)
                        .ok_or_else(|| at(&doc, n, format!("joint '{name}' has no <{tag} link=\"…\"/>")))
                };
                let (parent, child_link) = (end("parent")?, end("child")?);
                if joints.iter().any(|j| j.name == name) {
                    return Err(at(&doc, n, format!("two joints are named '{name}'")));
                }
                joints.push(JointNode {
                    node: n,
                    name,
                    kind,
                    continuous: ty == "continuous",
                    parent,
                    child: child_link,
                });
            }
            _ => {}
        }
    }
    let link_node = |name: &str| links.iter().find(|(l, _)| l == name).map(|(_, n)| *n);
    for j in &joints {
        for l in [&j.parent, &j.child] {
            if link_node(l).is_none() {
                return Err(at(
                    &doc,
                    j.node,
                    format!("joint '{}' names the link '{l}', which the file does not define", j.name),
                ));
            }
        }
        if let Some(o) = joints.iter().find(|o| o.child == j.child && o.name != j.name) {
            return Err(at(
                &doc,
                o.node,
                format!(
                    "link '{}' is the child of two joints ('{}' and '{}'): the chain has a cycle",
                    j.child, j.name, o.name
                ),
            ));
        }
    }
    let roots: Vec<&str> =
        links.iter().map(|(l, _)| l.as_str()).filter(|l| !joints.iter().any(|j| j.child == *l)).collect();
    let root = match roots[..] {
        [r] => r,
        [] => return Err(at(&doc, robot, "every link is a joint's child: the chain has a cycle and no base")),
        _ => {
            return Err(at(
                &doc,
                robot,
                format!("the file has {} roots ({}): an arm has one base", roots.len(), roots.join(", ")),
            ));
        }
    };

    // depth first from the base: each link is carried by a moving joint (or the base), at a
    // fixed frame of that joint's frame
    let mut chain_joints: Vec<Joint> = Vec::new();
    let mut mass: Vec<Option<Inertia>> = Vec::new();
    let mut carried: Vec<(String, Option<usize>, Frame)> = Vec::new();
    let mut stack = vec![(root.to_owned(), None::<usize>, Frame::IDENTITY)];
    while let Some((link, owner, frame)) = stack.pop() {
        let node = link_node(&link).ok_or_else(|| format!("link '{link}' vanished"))?;
        let own = inertial(&doc, node)?;
        if let (Some(k), Some(i)) = (owner, own) {
            let i = i.moved(&frame);
            mass[k] = Some(match mass[k] {
                Some(m) => m.joined(&i),
                None => i,
            });
        }
        carried.push((link.clone(), owner, frame));
        // children in reverse, so that the stack takes them in file order
        for j in joints.iter().rev().filter(|j| j.parent == link) {
            let f = frame.then(&Frame::origin(&doc, j.node)?);
            match j.kind {
                None => stack.push((j.child.clone(), owner, f)),
                Some(kind) => {
                    let axis = match child(j.node, "axis") {
                        Some(a) => triple(&doc, a, "xyz", [1.0, 0.0, 0.0])?,
                        None => [1.0, 0.0, 0.0],
                    };
                    if axis.iter().map(|a| a * a).sum::<f64>() < 1e-18 {
                        return Err(at(&doc, j.node, format!("joint '{}' has a zero axis", j.name)));
                    }
                    chain_joints.push(Joint {
                        name: j.name.clone(),
                        kind,
                        parent: owner,
                        rotation: rows(&f.r),
                        origin: [f.t.x, f.t.y, f.t.z],
                        axis,
                        link: Link { name: j.child.clone(), mass: 0.0, com: [0.0; 3], inertia: [[0.0; 3]; 3] },
                        limits: limits(&doc, j.node, &j.name, j.continuous)?,
                    });
                    mass.push(None);
                    stack.push((j.child.clone(), Some(chain_joints.len() - 1), Frame::IDENTITY));
                }
            }
        }
    }
    // a depth-first order puts every joint after its parent; a joint popped later may have a
    // smaller index than a sibling's descendants, which is fine
    if let Some((l, _)) = links.iter().find(|(l, _)| !carried.iter().any(|(c, _, _)| c == l)) {
        return Err(at(
            &doc,
            link_node(l).unwrap_or(robot),
            format!("link '{l}' is not connected to the base '{root}'"),
        ));
    }
    for (k, j) in chain_joints.iter_mut().enumerate() {
        let node = link_node(&j.link.name).unwrap_or(robot);
        let i = mass[k].ok_or_else(|| {
            at(&doc, node, format!("link '{}' has no inertial data (no <inertial>, nor links welded to it): joint '{}' would move no mass", j.link.name, j.name))
        })?;
        j.link.mass = i.m;
        j.link.com = [i.c.x, i.c.y, i.c.z];
        j.link.inertia = rows(&i.i);
        check_link(&j.link).map_err(|e| at(&doc, node, e))?;
    }
    if chain_joints.is_empty() {
        return Err(at(&doc, robot, "the file has no revolute, continuous or prismatic joint: nothing moves"));
    }
    let links = carried;
    let chain = Chain { joints: chain_joints, gravity: [0.0, 0.0, -9.81], base: root.to_owned(), tip: None };
    Ok(Urdf { chain, links })
}

/// The limits of a joint's `<limit lower upper>`, when it has both (a continuous joint's are
/// ignored, as URDF says). A bound that is not a finite number, or a lower bound above the
/// upper, is an error at the `<limit>`: `phs check` would list it as the joint's range.
fn limits(doc: &Document<'_>, joint: Node<'_, '_>, name: &str, continuous: bool) -> Result<Option<[f64; 2]>, String> {
    let Some(l) = child(joint, "limit").filter(|_| !continuous) else {
        return Ok(None);
    };
    let read = |k: &str| -> Result<Option<f64>, String> {
        let Some(v) = l.attribute(k) else {
            return Ok(None);
        };
        match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(at(doc, l, format!("joint '{name}' has {k}=\"{v}\": a limit is a finite number"))),
        }
    };
    let (Some(lower), Some(upper)) = (read("lower")?, read("upper")?) else {
        return Ok(None);
    };
    if lower > upper {
        return Err(at(doc, l, format!("joint '{name}' has lower={lower} above upper={upper}")));
    }
    Ok(Some([lower, upper]))
}

/// A URDF file read: its chain (no tip yet), and where each of its links is.
#[derive(Clone)]
pub struct Urdf {
    /// The chain.
    pub chain: Chain,
    /// Each link: the joint whose frame carries it (`None`: the base) and its frame there.
    links: Vec<(String, Option<usize>, Frame)>,
}

impl Urdf {
    /// The chain with its tip at the point `offset` of link `name`'s frame; why not, when the
    /// file has no such link or the link does not move.
    pub fn with_tip(mut self, name: &str, offset: [f64; 3]) -> Result<Chain, String> {
        let Some((_, owner, frame)) = self.links.iter().find(|(l, _, _)| l == name) else {
            let names: Vec<&str> = self.links.iter().map(|(l, _, _)| l.as_str()).collect();
            let hint = super::chain::suggestion(name, names.iter().copied());
            return Err(format!("the tip link '{name}' is not in the file{hint}; its links: {}", names.join(", ")));
        };
        let joint = owner.ok_or_else(|| format!("the tip link '{name}' is fixed to the base: it does not move"))?;
        let p = frame.r * Vector3::from(offset) + frame.t;
        self.chain.tip = Some(Tip { joint, offset: [p.x, p.y, p.z], axes: vec![0, 1, 2] });
        Ok(self.chain)
    }
}

/// The chain a URDF text describes, with its tip at link `tip` (the point `tip_offset` of that
/// link's frame) when given: [`read`], then [`Urdf::with_tip`].
pub fn parse(text: &str, tip: Option<&str>, tip_offset: [f64; 3]) -> Result<Chain, String> {
    let u = read(text)?;
    match tip {
        None => Ok(u.chain),
        Some(t) => u.with_tip(t, tip_offset),
    }
}
