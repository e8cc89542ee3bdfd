//! How an element type reads its fields: the [`FieldReader`] a front end (model files, and
//! later other front ends) implements, and the [`FieldError`] a constructor returns.
//!
//! A constructor ([`Build::Element`](super::Build::Element)) asks the reader for each field by
//! its key; the reader resolves parameters and profiles and reports what is wrong with a value
//! *as read* (an unknown parameter, a string where a number belongs). What is wrong with a
//! value *as a parameter* (a negative damping) is the element's to say: it returns a
//! [`FieldError`] naming the key, and the front end places it (a model file at the field's line
//! and column) in one place.

use std::collections::BTreeMap;
use std::ops::Range;

use phs_core::{BlockTiming, ParameterViolation, PhsError};

use crate::expression::ExprError;
use crate::profile::Profile;

/// A definition of an expression table (`outputs = { F = "k*x" }`): its name, its text, and
/// where the text stands in its source (a byte range for model files; empty when the reader
/// has no source).
#[derive(Debug, Clone, PartialEq)]
pub struct Definition {
    /// The name defined (`F`).
    pub name: String,
    /// The expression (`k*x`).
    pub text: String,
    /// Where the text stands.
    pub span: Range<usize>,
}

/// A value in a list of inline tables ([`FieldReader::records`]): a number, a string (a name,
/// or a parameter or expression the element evaluates where it expects a number), or a list
/// of numbers (parameters and expressions of them resolved).
#[derive(Debug, Clone, PartialEq)]
pub enum RecordValue {
    /// A number.
    Number(f64),
    /// A string.
    Text(String),
    /// A list of numbers.
    Numbers(Vec<f64>),
}

/// One inline table of a list ([`FieldReader::records`]), by key.
pub type Record = BTreeMap<String, RecordValue>;

/// The fields of one element being built, as its type's constructor reads them.
pub trait FieldReader {
    /// The element's name.
    fn name(&self) -> &str;
    /// The parameters in scope (for expressions, which name them).
    fn parameters(&self) -> &BTreeMap<String, f64>;
    /// True when the field is given.
    fn has(&self, key: &str) -> bool;
    /// A required number (a literal or a parameter).
    fn num(&self, key: &str) -> Result<f64, FieldError>;
    /// A number, or `None` when the field is left out.
    fn opt_num(&self, key: &str) -> Result<Option<f64>, FieldError>;
    /// A number, or `default` when the field is left out.
    fn num_or(&self, key: &str, default: f64) -> Result<f64, FieldError> {
        Ok(self.opt_num(key)?.unwrap_or(default))
    }
    /// A string, or `None` when the field is left out.
    fn text(&self, key: &str) -> Result<Option<String>, FieldError>;
    /// `true` or `false`; `false` when the field is left out.
    fn flag(&self, key: &str) -> Result<bool, FieldError>;
    /// A time profile: a number, a parameter, or a profile table.
    fn profile(&self, key: &str) -> Result<Profile, FieldError>;
    /// A block's own `mode` and `rate`.
    fn timing(&self) -> Result<BlockTiming, FieldError>;
    /// A list of names (`inputs = ["x", "v"]`); empty when the field is left out.
    fn names(&self, key: &str) -> Result<Vec<String>, FieldError>;
    /// An inline table of expressions, in the order they are written.
    fn definitions(&self, key: &str) -> Result<Vec<Definition>, FieldError>;
    /// A list of numbers (literals, parameters or expressions of parameters): `initial = [0.1,
    /// "x0", 0]`; empty when the field is left out.
    fn numbers(&self, key: &str) -> Result<Vec<f64>, FieldError>;
    /// A matrix of numbers written by rows, `Q = [[1, 0], [0, "k"]]`; empty when the field is
    /// left out. The rows may differ in length: the constructor checks the shape it needs.
    fn matrix(&self, key: &str) -> Result<Vec<Vec<f64>>, FieldError>;
    /// A matrix of expressions written by rows, `ratio = [["l*cos(q)", 0], …]` (a number is an
    /// expression too); empty when the field is left out.
    fn expression_matrix(&self, key: &str) -> Result<Vec<Vec<String>>, FieldError>;
    /// A list of inline tables, `joints = [{ name = "j1", axis = [0, 0, 1] }, …]`, in order;
    /// empty when the field is left out. A front end without them refuses.
    fn records(&self, key: &str) -> Result<Vec<Record>, FieldError> {
        Err(FieldError::invalid(key, "this front end reads no lists of tables"))
    }
    /// The file the string field `key` names (a URDF), resolved as the front end resolves
    /// paths (a model file's: relative to its directory): the path as shown in messages, and
    /// the text. A front end without files refuses.
    fn file(&self, key: &str) -> Result<(String, String), FieldError> {
        Err(FieldError::invalid(key, "this front end reads no files"))
    }
}

/// Why an element could not be built from its fields. The front end places each kind: at the
/// field `key` (at the element's name when the field is not given), inside an expression, or
/// where the error names.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum FieldError {
    /// The reader has formed the message itself (an unknown parameter, a string where a number
    /// belongs) and keeps it: the front end takes it back from the reader as it is.
    Reported,
    /// A required field is left out.
    Missing {
        /// Its key.
        key: String,
    },
    /// A field's value is not one the element accepts (`kind must be "c" or "i", not 'x'`).
    Invalid {
        /// Its key.
        key: String,
        /// What is wrong.
        message: String,
        /// What to do, if there is more to say.
        help: Option<String>,
    },
    /// A field's number breaks the element's physical requirement (a negative damping).
    NonPhysical {
        /// Its key.
        key: String,
        /// What was rejected and why.
        violation: ParameterViolation,
    },
    /// An expression field does not parse or names what it cannot.
    Expression(Box<ExpressionFieldError>),
    /// A message at a given place in the source (a definition's text), or at the field `key`.
    At {
        /// The field's key.
        key: String,
        /// The place, when known.
        span: Option<Range<usize>>,
        /// What is wrong.
        message: String,
    },
    /// A part's own check of a parameter (it names itself and the field the value came from):
    /// placed at that field.
    Part(Box<PhsError>),
    /// The graph refused the element (its name, a port): placed at the element's name.
    Graph(Box<PhsError>),
}

/// An expression field that does not parse or names what it cannot ([`FieldError::Expression`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ExpressionFieldError {
    /// The field's key.
    pub key: String,
    /// The definition the error is in (an expression table's entry), with its place.
    pub definition: Option<Definition>,
    /// The expression's text.
    pub text: String,
    /// The error.
    pub error: ExprError,
}

impl FieldError {
    /// An invalid value of `key`.
    pub fn invalid(key: &str, message: impl Into<String>) -> Self {
        FieldError::Invalid { key: key.to_owned(), message: message.into(), help: None }
    }

    /// The same error with `help` (an [`Invalid`](Self::Invalid) one; others are returned
    /// unchanged).
    pub fn with_help(self, text: impl Into<String>) -> Self {
        match self {
            FieldError::Invalid { key, message, .. } => FieldError::Invalid { key, message, help: Some(text.into()) },
            other => other,
        }
    }

    /// `value`, read from the field `key`, if it meets the element's requirement `check`; the
    /// violation otherwise, placed at that field.
    pub fn check_with(
        key: &str,
        value: f64,
        check: impl FnOnce(f64) -> Result<(), ParameterViolation>,
    ) -> Result<f64, FieldError> {
        check(value)
            .map(|()| value)
            .map_err(|v| FieldError::NonPhysical { key: key.to_owned(), violation: v.with_field(key) })
    }

    /// An expression of the field `key` (in `definition`, when a table's entry) that failed.
    pub fn expression(key: &str, definition: Option<Definition>, text: &str, error: ExprError) -> Self {
        FieldError::Expression(Box::new(ExpressionFieldError {
            key: key.to_owned(),
            definition,
            text: text.to_owned(),
            error,
        }))
    }

    /// A parameter violation the element found, placed at the field it names.
    pub fn violation(v: ParameterViolation) -> Self {
        FieldError::NonPhysical { key: v.field.clone().unwrap_or_default(), violation: v }
    }
}

impl From<PhsError> for FieldError {
    fn from(e: PhsError) -> Self {
        FieldError::Graph(Box::new(e))
    }
}

/// At most this many characters of a value are quoted in a message.
pub const SHOWN_CHARS: usize = 64;

/// A value as a message quotes it: whole up to [`SHOWN_CHARS`] characters, cut with `…`
/// beyond (a field may hold megabytes).
pub fn shown(text: &str) -> std::borrow::Cow<'_, str> {
    match text.char_indices().nth(SHOWN_CHARS) {
        None => std::borrow::Cow::Borrowed(text),
        Some((i, _)) => std::borrow::Cow::Owned(format!("{}…", text.get(..i).unwrap_or_default())),
    }
}

/// Adds a block with the timing its fields gave (wrapped in [`Timed`](crate::Timed) unless
/// the default).
pub(crate) fn add_timed<B: phs_core::SignalBlock + 'static>(
    g: &mut phs_core::BondGraph,
    name: &str,
    block: B,
    timing: BlockTiming,
) -> Result<phs_core::ElementId, FieldError> {
    Ok(match timing {
        BlockTiming::Default => g.add_block(name, block)?,
        t => g.add_block(name, crate::Timed::new(block, t))?,
    })
}

/// The error of a required field left out.
pub(crate) fn missing(key: &str) -> FieldError {
    FieldError::Missing { key: key.to_owned() }
}
