//! The declaration of an element type: its fields (unit, default, what they mean), power
//! ports, signal inputs and outputs, states, an example, and how it is built.

use phs_core::{BondGraph, ElementId};

use super::reader::{FieldError, FieldReader};

/// A field of an element type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FieldDecl {
    /// The key in the file.
    pub name: &'static str,
    /// Unit (free text; empty when it has none or depends on the domain).
    pub unit: &'static str,
    /// The default when the field is left out; `None` means the field is required.
    pub default: Option<&'static str>,
    /// What it is.
    pub doc: &'static str,
    /// A profile field: a number, a parameter, or a profile table of one of
    /// [`PROFILE_KINDS`](crate::profile_schema::PROFILE_KINDS) (listed by [`FieldDecl::doc_text`]).
    pub profile: bool,
}

impl FieldDecl {
    /// What it is, with the profile kinds and their fields for a profile field (from the schema
    /// the parser reads profiles with).
    pub fn doc_text(&self) -> String {
        if !self.profile {
            return self.doc.to_owned();
        }
        let kinds: Vec<String> = crate::profile_schema::PROFILE_KINDS.iter().map(ToString::to_string).collect();
        format!("{}: {} (fields without a value are required)", self.doc, kinds.join(" | "))
    }
}

/// How an element of a type is built.
#[derive(Debug, Clone, Copy)]
pub enum Build {
    /// By the library: the constructor reads the fields and adds the element to the graph.
    Element(Constructor),
    /// By the front end: an instance of a part the model file defines (`subsystem`).
    Subsystem,
    /// By the front end: a PHS written directly as matrices (`phs`).
    Direct,
}

/// Reads an element's fields and adds it to the graph under the reader's
/// [`name`](FieldReader::name).
pub type Constructor = fn(&dyn FieldReader, &mut BondGraph) -> Result<ElementId, FieldError>;

/// An element type of model files.
#[derive(Debug, Clone, Copy)]
pub struct TypeDecl {
    /// `type = "…"`.
    pub name: &'static str,
    /// One line on what it is.
    pub summary: &'static str,
    /// Its fields.
    pub fields: &'static [FieldDecl],
    /// Its power ports (bonds name them `elem.PORT`; one-ports take plain `elem`; junctions any
    /// number).
    pub ports: &'static [&'static str],
    /// The signal inputs links can feed (`to = "elem.INPUT"`); `*` when they are the element's
    /// own declaration (blocks with `inputs = […]`, parts).
    pub inputs: &'static [&'static str],
    /// The signal outputs links can read (`from = "elem.OUTPUT"`), `*` as for inputs.
    pub outputs: &'static [&'static str],
    /// Its states (trace columns `elem.STATE`).
    pub states: &'static [&'static str],
    /// Fields of a valid instance, as TOML lines (for `phs-cli/tests/it/types.rs` and the book).
    pub example: &'static str,
    /// How an element of this type is built.
    pub build: Build,
}

impl TypeDecl {
    /// A type called `name`, built by `build`, with no fields, ports, signals or states and an
    /// empty example until the methods below say otherwise (each returns the declaration, so
    /// that a declaration reads as one expression).
    pub const fn new(name: &'static str, summary: &'static str, build: Constructor) -> Self {
        TypeDecl {
            name,
            summary,
            fields: &[],
            ports: NONE,
            inputs: NONE,
            outputs: NONE,
            states: NONE,
            example: "",
            build: Build::Element(build),
        }
    }
    /// With these fields.
    pub const fn fields(mut self, fields: &'static [FieldDecl]) -> Self {
        self.fields = fields;
        self
    }
    /// With these power ports.
    pub const fn ports(mut self, ports: &'static [&'static str]) -> Self {
        self.ports = ports;
        self
    }
    /// With these signal inputs.
    pub const fn inputs(mut self, inputs: &'static [&'static str]) -> Self {
        self.inputs = inputs;
        self
    }
    /// With these signal outputs.
    pub const fn outputs(mut self, outputs: &'static [&'static str]) -> Self {
        self.outputs = outputs;
        self
    }
    /// With these states.
    pub const fn states(mut self, states: &'static [&'static str]) -> Self {
        self.states = states;
        self
    }
    /// With this example.
    pub const fn example(mut self, example: &'static str) -> Self {
        self.example = example;
        self
    }

    /// The field called `name`.
    pub fn field(&self, name: &str) -> Option<&'static FieldDecl> {
        self.fields.iter().find(|f| f.name == name)
    }
    /// The names of its fields.
    pub fn field_names(&self) -> Vec<&'static str> {
        self.fields.iter().map(|f| f.name).collect()
    }
}

pub(crate) const fn req(name: &'static str, unit: &'static str, doc: &'static str) -> FieldDecl {
    FieldDecl { name, unit, default: None, doc, profile: false }
}

pub(crate) const fn opt(name: &'static str, unit: &'static str, default: &'static str, doc: &'static str) -> FieldDecl {
    FieldDecl { name, unit, default: Some(default), doc, profile: false }
}

/// A required profile field.
pub(crate) const fn profile(name: &'static str, unit: &'static str) -> FieldDecl {
    FieldDecl { name, unit, default: None, doc: "a number, a parameter, or a profile table", profile: true }
}

pub(crate) const INITIAL: FieldDecl = opt("initial", "", "0", "initial state");
pub(crate) const MODE: FieldDecl =
    opt("mode", "", "the model's", "\"continuous\" or \"sampled\": when the block is evaluated");
pub(crate) const RATE: FieldDecl = opt("rate", "Hz", "the model's", "sampling rate; alone it means mode = \"sampled\"");
pub(crate) const ONE: &[&str] = &["0"];
pub(crate) const TWO: &[&str] = &["0", "1"];
pub(crate) const NONE: &[&str] = &[];
pub(crate) const VALUE: &[&str] = &["value"];

/// A type's declaration as text (what `phs types TYPE` prints).
pub fn describe(t: &TypeDecl) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "{} — {}", t.name, t.summary);
    if t.fields.is_empty() {
        let _ = writeln!(s, "  fields: none");
    } else {
        let _ = writeln!(s, "  fields:");
        let w = t.fields.iter().map(|f| f.name.chars().count()).max().unwrap_or(0);
        for f in t.fields {
            let unit = if f.unit.is_empty() { String::new() } else { format!(" [{}]", f.unit) };
            let need = match f.default {
                None => "required".to_owned(),
                Some("") => "optional".to_owned(),
                Some(d) => format!("default {d}"),
            };
            let _ = writeln!(s, "    {:<w$}  {}{unit} ({need})", f.name, f.doc_text());
        }
    }
    let list = |v: &[&str]| if v.is_empty() { "none".to_owned() } else { v.join(", ") };
    let star = "(its own declaration)";
    let show = |v: &[&str]| if v == ["*"] { star.to_owned() } else { list(v) };
    let ports = match t.ports {
        ["0"] => "one (bond the element by its name)".to_owned(),
        ["0", "1"] => "two: NAME.0 (the side the bond points into) and NAME.1".to_owned(),
        ["*"] if t.name == "field" => "one per state, named after it (NAME.STATE)".to_owned(),
        v => show(v),
    };
    let _ = writeln!(s, "  power ports: {ports}");
    let _ = writeln!(s, "  signal inputs: {}", show(t.inputs));
    let _ = writeln!(s, "  signal outputs: {}", show(t.outputs));
    let _ = writeln!(s, "  states: {}", show(t.states));
    if !t.ports.is_empty() && t.ports != ["*"] {
        let _ = writeln!(
            s,
            "  links may also read an element's power variables: `NAME.effort`, `NAME.flow` (`NAME.effort.k` \
             for port k), and a storage's `NAME.state`"
        );
    }
    s
}
