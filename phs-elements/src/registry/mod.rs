//! The element types of model files, each declared once, beside its element: its fields (unit,
//! default, meaning), power ports, signal inputs and outputs, states, an example, and a
//! constructor that reads its fields ([`FieldReader`]) and adds it to a graph.
//!
//! The model-file reader (`phs-model`) looks a type up in the catalog
//! ([`crate::catalog::find`]), checks the element's fields against its declaration, calls its
//! constructor and places any [`FieldError`] in the file; `phs types` prints [`describe`]; the
//! book's element reference is generated from [`crate::catalog::all`]. A test builds one element of every type from its `example` and checks that the
//! ports, signals and states the declaration lists are what the element has.
//!
//! # Adding an element type
//!
//! In the file of its family (say `storage.rs` for a new storage), next to the element: a
//! [`TypeDecl`] in that file's `TYPES` list, and its constructor, which reads the fields and
//! lets the element check its own parameters:
//!
//! ```text
//! TypeDecl::new("softening_spring", "spring H = k q²/2 − a q⁴/4", |r, g| {
//!     let law = SofteningSpring::new(r.num("stiffness")?, r.num("softening")?);
//!     Ok(g.add(r.name(), law.with_initial(r.num_or("initial", 0.0)?))?)
//! })
//! .fields(&[req("stiffness", "N/m", "stiffness k"), req("softening", "N/m³", "a"), INITIAL])
//! .ports(ONE)
//! .states(&["q"])
//! .example("stiffness = 1.0\nsoftening = 0.1"),
//! ```
//!
//! Nothing else changes: the reader, `phs types`, the book's reference and the type test pick
//! it up from the list. A new family file adds its list to [`crate::catalog::FAMILIES`].

mod decl;
mod reader;
pub(crate) mod structure;

pub use decl::{Build, Constructor, FieldDecl, TypeDecl, describe};
pub(crate) use decl::{INITIAL, MODE, NONE, ONE, RATE, TWO, VALUE, opt, profile, req};
pub use reader::{Definition, ExpressionFieldError, FieldError, FieldReader, Record, RecordValue, SHOWN_CHARS, shown};
pub(crate) use reader::{add_timed, missing};
