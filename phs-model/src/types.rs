//! Every element type a model file knows: the catalog of `phs-elements`
//! ([`phs_elements::catalog`], declared with [`phs_elements::registry`]), where each type is declared beside its element (fields,
//! ports, signals, states, an example, its constructor).
//!
//! The reader checks fields against these declarations (a misspelled or missing field is
//! reported from them) and builds each element with its type's constructor; `phs types`
//! prints [`describe`]; the book's element reference is generated from [`all`].

pub use phs_elements::catalog::{all, find};
pub use phs_elements::registry::{Build, FieldDecl, TypeDecl, describe};
