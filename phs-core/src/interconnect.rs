//! Power-preserving interconnection of port-Hamiltonian systems.
//!
//! Joining port `a.p` to port `b.q` identifies the two port variables with a bond: the effort is
//! shared and the power leaving one system enters the other (`u_a = y_b`, `u_b = −y_a` in the
//! usual impedance/admittance pairing). The result is again a PHS, with block-diagonal `H` and a
//! skew `J` that couples the two through `G_a G_bᵀ`. One port of each pair must take an effort
//! and the other a flow as input; two impedance ports cannot be joined directly (that is a
//! causal conflict, reported as such). Ports left open stay inputs of the result.

use crate::compile::compile;
use crate::direct::DirectPhs;
use crate::element::{ElementKind, Variable};
use crate::error::{PhsError, Result};
use crate::graph::{BondGraph, ElementId, PortRef};
use crate::system::Phs;

/// A system that can take part in an interconnection.
#[derive(Debug, Clone)]
pub enum Part {
    /// A PHS written directly.
    Direct(DirectPhs),
    /// A bond graph with exposed ports.
    Graph(BondGraph),
}

impl From<DirectPhs> for Part {
    fn from(d: DirectPhs) -> Self {
        Part::Direct(d)
    }
}

impl From<BondGraph> for Part {
    fn from(g: BondGraph) -> Self {
        Part::Graph(g)
    }
}

/// Builder of an interconnection of several systems.
#[derive(Debug, Clone, Default)]
pub struct Interconnection {
    graph: BondGraph,
    connected: Vec<(ElementId, usize)>,
}

impl Interconnection {
    /// An empty interconnection.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a system under a name (its states become `name.state`).
    pub fn add(&mut self, name: &str, part: impl Into<Part>) -> Result<()> {
        match part.into() {
            Part::Direct(d) => self.graph.add_direct(name, d)?,
            Part::Graph(g) => self.graph.add_subsystem(name, g)?,
        };
        Ok(())
    }

    /// Joins port `a` (`"system.port"`) to port `b`; positive power flows from `a` into `b`.
    pub fn connect(&mut self, a: &str, b: &str) -> Result<()> {
        let pa = self.port(a)?;
        let pb = self.port(b)?;
        self.graph.bond(pa, pb)?;
        self.connected.push((pa.element, pa.port.expect("named port")));
        self.connected.push((pb.element, pb.port.expect("named port")));
        Ok(())
    }

    fn port(&self, path: &str) -> Result<PortRef> {
        let (sys, port) = path.split_once('.').ok_or_else(|| PhsError::UnknownSystemPort {
            system: path.to_owned(),
            port: String::new(),
            available: "write ports as \"system.port\"".into(),
        })?;
        let id = self.graph.expect_id(sys)?;
        self.graph.port_named(id, port).map_err(|e| match e {
            PhsError::NoSuchPort { available, .. } => {
                PhsError::UnknownSystemPort { system: sys.to_owned(), port: port.to_owned(), available }
            }
            other => other,
        })
    }

    /// Compiles the interconnection; open ports become inputs named `system_port.e` / `.f`.
    pub fn compile(mut self) -> Result<Phs> {
        let mut open = Vec::new();
        for (id, name, el) in self.graph.elements() {
            let ports: Vec<(String, Variable)> = match &el.kind {
                ElementKind::Direct(d) => d.ports().iter().map(|p| (p.name.clone(), p.input)).collect(),
                ElementKind::Subsystem(g) => g.ports(),
                _ => continue,
            };
            for (k, (pname, var)) in ports.into_iter().enumerate() {
                if !self.connected.contains(&(id, k)) {
                    open.push((id, k, format!("{name}_{pname}"), var));
                }
            }
        }
        for (id, k, pname, var) in open {
            let p = self.graph.add_port(&pname, var)?;
            self.graph.bond(p, id.port(k))?;
        }
        compile(&self.graph)
    }
}

impl DirectPhs {
    /// Compiles this system alone; each port becomes an input (`port.e` or `port.f`) and its
    /// states are named `name.state`.
    pub fn compile(&self, name: &str) -> Result<Phs> {
        let mut g = BondGraph::new();
        let id = g.add_direct(name, self.clone())?;
        for (k, port) in self.ports().iter().enumerate() {
            let p = g.add_port(&port.name, port.input)?;
            g.bond(p, id.port(k))?;
        }
        compile(&g)
    }
}
