//! Sources: effort and flow sources driven by a time profile, by a signal (modulated sources),
//! or from outside.
//!
//! Bond *away* from a source: its input `u` is the effort (or flow) it imposes and its output
//! `y` the conjugate variable, so that `u·y` is the power it supplies to the system.

use std::sync::Arc;

use phs_core::{Drive, Element, ElementKind, IntoElement, Source, TimeFunction, Variable};

use crate::profile::Profile;
use crate::registry::{ONE, TypeDecl, VALUE, profile};

fn source(kind: Variable, drive: Drive, type_name: &'static str) -> Element {
    Element::new(ElementKind::Source(Source { kind, drive }), type_name)
}

/// Effort source `Se` (force, torque, voltage) following a time function.
#[derive(Debug, Clone)]
pub struct EffortSource(pub Arc<dyn TimeFunction>);

impl EffortSource {
    /// From a profile (or any [`TimeFunction`]; a plain `f64` is a constant).
    pub fn new(f: impl TimeFunction + 'static) -> Self {
        Self(Arc::new(f))
    }
}

impl IntoElement for EffortSource {
    fn into_element(self) -> Element {
        source(Variable::Effort, Drive::Time(self.0), "se")
    }
}

/// Flow source `Sf` (velocity, angular velocity, current) following a time function.
#[derive(Debug, Clone)]
pub struct FlowSource(pub Arc<dyn TimeFunction>);

impl FlowSource {
    /// From a profile (or any [`TimeFunction`]).
    pub fn new(f: impl TimeFunction + 'static) -> Self {
        Self(Arc::new(f))
    }
}

impl IntoElement for FlowSource {
    fn into_element(self) -> Element {
        source(Variable::Flow, Drive::Time(self.0), "sf")
    }
}

/// Modulated effort source `MSe`: its input `value` takes a signal link.
#[derive(Debug, Clone, Copy, Default)]
pub struct ModulatedEffortSource;

impl IntoElement for ModulatedEffortSource {
    fn into_element(self) -> Element {
        source(Variable::Effort, Drive::Signal, "mse")
    }
}

/// Modulated flow source `MSf`: its input `value` takes a signal link.
#[derive(Debug, Clone, Copy, Default)]
pub struct ModulatedFlowSource;

impl IntoElement for ModulatedFlowSource {
    fn into_element(self) -> Element {
        source(Variable::Flow, Drive::Signal, "msf")
    }
}

/// An effort or flow input set by the caller at simulation time
/// ([`phs_core::Workspace::set_external`]).
#[derive(Debug, Clone, Copy)]
pub struct ExternalSource(pub Variable);

impl IntoElement for ExternalSource {
    fn into_element(self) -> Element {
        source(self.0, Drive::External, "external")
    }
}

/// A profile is a time function for sources.
impl From<Profile> for EffortSource {
    fn from(p: Profile) -> Self {
        EffortSource::new(p)
    }
}

// ── model-file declarations (see `crate::registry`) ──

/// The sources of model files.
pub(crate) const TYPES: &[TypeDecl] = &[
    TypeDecl::new("se", "effort source (force, voltage, torque) with a time profile", |r, g| {
        Ok(g.add(r.name(), EffortSource::new(r.profile("value")?))?)
    })
    .fields(&[profile("value", "")])
    .ports(ONE)
    .example("value = 1.0"),
    TypeDecl::new("sf", "flow source (velocity, current) with a time profile", |r, g| {
        Ok(g.add(r.name(), FlowSource::new(r.profile("value")?))?)
    })
    .fields(&[profile("value", "")])
    .ports(ONE)
    .example("value = 1.0"),
    TypeDecl::new("mse", "modulated effort source: the effort is a signal", |r, g| {
        Ok(g.add(r.name(), ModulatedEffortSource)?)
    })
    .ports(ONE)
    .inputs(VALUE),
    TypeDecl::new("msf", "modulated flow source: the flow is a signal", |r, g| {
        Ok(g.add(r.name(), ModulatedFlowSource)?)
    })
    .ports(ONE)
    .inputs(VALUE),
];
