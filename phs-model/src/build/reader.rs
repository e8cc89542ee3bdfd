//! An element's fields as a model file gives them ([`Fields`]), read by its type's constructor
//! through [`FieldReader`] ([`Reader`]), and every [`FieldError`] placed in the file
//! ([`Reader::place`]): the one place where a rejected field becomes a located diagnostic.

use std::cell::RefCell;
use std::collections::BTreeMap;

use phs_core::{BlockTiming, PhsError};
use phs_elements::ExprError;
use phs_elements::registry::{Definition, FieldError, FieldReader};
use phs_solvers::SignalMode;

use super::{change_help, located, parameter_span};
use crate::diag::{Diagnostic, nearest, short, short_list};
use crate::types::TypeDecl;
use crate::{ElementDef, Model, Value};

/// An element's fields as the model file gives them, with the parameter scope they are read in.
pub(crate) struct Fields<'a> {
    pub(crate) model: &'a Model,
    pub(crate) el: &'a ElementDef,
    pub(crate) params: &'a BTreeMap<String, f64>,
}

impl Fields<'_> {
    pub(crate) fn span(&self, key: &str) -> std::ops::Range<usize> {
        self.el.spans.fields.get(key).cloned().unwrap_or(self.el.spans.name.clone())
    }

    pub(crate) fn get(&self, key: &str) -> Option<&Value> {
        self.el.fields.get(key)
    }

    pub(crate) fn missing(&self, key: &str) -> Diagnostic {
        self.model
            .diag(&self.el.spans.name, format!("element '{}' of type {} needs `{key}`", self.el.name, self.el.kind))
            .help(format!("add {key} = … to the element"))
    }

    /// The field `key` as a matrix written by rows, each entry read by `cell`; `None` when the
    /// field is left out, `bad()` when it is not rows of entries (or, with `shape`, when it has
    /// not that many rows and columns; each row's length is checked before its entries are read).
    pub(crate) fn rows_of<T>(
        &self,
        key: &str,
        shape: Option<(usize, usize)>,
        bad: impl Fn() -> Diagnostic,
        cell: impl Fn(&Value) -> Result<T, Diagnostic>,
    ) -> Result<Option<Vec<Vec<T>>>, Diagnostic> {
        let Some(v) = self.get(key) else { return Ok(None) };
        let Value::Array(rows) = v else { return Err(bad()) };
        if shape.is_some_and(|(r, _)| rows.len() != r) {
            return Err(bad());
        }
        rows.iter()
            .map(|row| match row {
                Value::Array(c) if shape.is_none_or(|(_, n)| c.len() == n) => c.iter().map(&cell).collect(),
                _ => Err(bad()),
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }

    pub(crate) fn number_of(&self, key: &str, v: &Value) -> Result<f64, Diagnostic> {
        match v {
            Value::Number(x) => Ok(*x),
            // a parameter by name, or an expression of the parameters (`mass = "m*l^2"`)
            // (a number in quotes is a mistake the branch below explains)
            Value::Text(p) if !self.params.contains_key(p) && !is_name(p) && p.trim().parse::<f64>().is_err() => {
                let e = phs_elements::Expression::parse_multi(p, &[], self.params).map_err(|e| {
                    self.model.diag(&self.span(key), format!("`{key}` of '{}': {e}", self.el.name)).help(format!(
                        "a number, a parameter or an expression of the parameters ({})",
                        self.param_list()
                    ))
                })?;
                let v = e.eval_values(&[]);
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(self.model.diag(&self.span(key), format!("`{key}` = \"{}\" is {v} (not finite)", short(p))))
                }
            }
            Value::Text(p) => self.params.get(p).copied().ok_or_else(|| {
                let d = self.model.diag(
                    &self.span(key),
                    format!("unknown parameter '{}' in `{key}` of '{}'", short(p), self.el.name),
                );
                if p.trim().parse::<f64>().is_ok() {
                    // `stiffness = "80"`: a number in quotes is a string, which names a parameter
                    return d.help(format!("a number in quotes is text; write it without them: {key} = {}", p.trim()));
                }
                // a part sees its own parameters only (and what its instance passes with `params`)
                let declare = "declare it under [parameters] (a part takes its own, set by its instance's `params`)";
                match nearest(p, self.params.keys().map(String::as_str)) {
                    Some(n) => d.help(format!("did you mean '{n}'? or {declare}; parameters: {}", self.param_list())),
                    None => d.help(format!("{declare}; parameters: {}", self.param_list())),
                }
            }),
            _ => Err(self
                .model
                .diag(&self.span(key), format!("`{key}` of '{}' must be a number or a parameter name", self.el.name))),
        }
    }

    pub(crate) fn param_list(&self) -> String {
        if self.params.is_empty() { "none".into() } else { short_list(self.params.keys().map(String::as_str), 20) }
    }

    pub(crate) fn num(&self, key: &str) -> Result<f64, Diagnostic> {
        let v = self.get(key).ok_or_else(|| self.missing(key))?;
        self.number_of(key, v)
    }

    /// An inline table of expressions (`outputs = { F = "…" }`) as (name, text, span of the
    /// text), in the file's order (for a model built in Rust: the table's, sorted, order).
    pub(crate) fn definitions(&self, key: &str) -> Result<Vec<(String, String, std::ops::Range<usize>)>, Diagnostic> {
        let Some(Value::Table(t)) = self.get(key) else {
            return Err(self.model.diag(
                &self.span(key),
                format!("`{key}` of '{}' must be a table: {key} = {{ name = \"expression\", … }}", self.el.name),
            ));
        };
        let order: Vec<(String, std::ops::Range<usize>)> = match self.el.spans.tables.get(key) {
            Some(o) if o.len() == t.len() => o.clone(),
            _ => t.keys().map(|k| (k.clone(), self.span(key))).collect(),
        };
        let mut defs = Vec::with_capacity(order.len());
        for (name, span) in order {
            match t.get(&name) {
                Some(Value::Text(e)) => defs.push((name, e.clone(), span)),
                _ => {
                    return Err(self.model.diag(
                        &span,
                        format!(
                            "{} '{name}' of '{}' must be an expression string",
                            key.trim_end_matches('s'),
                            self.el.name
                        ),
                    ));
                }
            }
        }
        Ok(defs)
    }

    /// A block's own `mode` ("continuous" | "sampled") and `rate` (Hz): a rate alone means
    /// sampled; neither means the run's default. A rate given by a parameter whose value is 0
    /// (`rate = "law_rate"` with `law_rate = 0`) means continuous, so that a part can leave the
    /// choice to each instance (`params = { law_rate = 100.0 }`); a literal `rate = 0` is an
    /// error.
    pub(crate) fn timing(&self) -> Result<BlockTiming, Diagnostic> {
        let rate = match self.get("rate") {
            None => None,
            Some(v) => {
                let r = self.number_of("rate", v)?;
                if r == 0.0
                    && matches!(v, Value::Text(_))
                    && self.el.kind != "sample_hold"
                    && self.text("mode")?.is_none()
                {
                    return Ok(BlockTiming::Continuous);
                }
                if !(r > 0.0 && r.is_finite()) {
                    return Err(self.model.diag(
                        &self.span("rate"),
                        format!("rate = {r:?} of '{}': must be finite and > 0 (Hz)", self.el.name),
                    ));
                }
                Some(r)
            }
        };
        let mode = self.text("mode")?.map(|m| m.parse::<SignalMode>().map_err(|_| m)).transpose();
        match (mode, rate) {
            (Ok(None), None) => Ok(BlockTiming::Default),
            (Ok(None | Some(SignalMode::Sampled { .. })), Some(rate)) => Ok(BlockTiming::Sampled { rate }),
            (Ok(Some(SignalMode::Continuous)), None) => Ok(BlockTiming::Continuous),
            (Ok(Some(SignalMode::Continuous)), Some(_)) => Err(self
                .model
                .diag(
                    &self.span("rate"),
                    format!("'{}' is continuous: a rate applies to mode = \"sampled\"", self.el.name),
                )
                .help("remove rate, or write mode = \"sampled\"")),
            (Ok(Some(SignalMode::Sampled { .. })), None) => Err(self
                .model
                .diag(&self.span("mode"), format!("'{}' is sampled but has no rate", self.el.name))
                .help("add rate = HZ (its period must be a whole number of steps dt)")),
            (Err(other), _) => Err(self
                .model
                .diag(&self.span("mode"), format!("unknown mode '{}' for block '{}'", short(&other), self.el.name))
                .help(format!(
                    "{}mode is \"continuous\" or \"sampled\" (with rate = HZ); without it the block follows \
                     [simulation]",
                    nearest(&other, SignalMode::NAMES).map_or(String::new(), |n| format!("did you mean '{n}'? "))
                ))),
        }
    }

    /// `enable = true|false`.
    pub(crate) fn flag(&self, key: &str) -> Result<bool, Diagnostic> {
        match self.get(key) {
            None => Ok(false),
            Some(Value::Bool(b)) => Ok(*b),
            Some(_) => {
                Err(self.model.diag(&self.span(key), format!("`{key}` of '{}' must be true or false", self.el.name)))
            }
        }
    }

    pub(crate) fn text(&self, key: &str) -> Result<Option<String>, Diagnostic> {
        match self.get(key) {
            None => Ok(None),
            Some(Value::Text(s)) => Ok(Some(s.clone())),
            Some(_) => Err(self.model.diag(&self.span(key), format!("`{key}` of '{}' must be a string", self.el.name))),
        }
    }

    /// Fails on fields the type does not have (before anything is built, so that a
    /// misspelled field is reported as such rather than as a missing one).
    pub(crate) fn check_fields(&self, decl: &TypeDecl) -> Result<(), Diagnostic> {
        for k in self.el.fields.keys() {
            if decl.field(k).is_none() {
                let names = decl.field_names();
                let d = self.model.diag(
                    &self.span(k),
                    format!("unknown field `{}` for an element of type {}", short(k), self.el.kind),
                );
                return Err(match nearest(k, names.iter().copied()) {
                    Some(n) => {
                        d.help(format!("did you mean `{n}`? (fields of {}: {})", self.el.kind, names.join(", ")))
                    }
                    None if names.is_empty() => d.help(format!("elements of type {} take no fields", self.el.kind)),
                    None => d.help(format!("fields of {}: {}", self.el.kind, names.join(", "))),
                });
            }
        }
        Ok(())
    }
}

/// [`Fields`] as a [`FieldReader`]: a value that cannot be read is reported here, kept, and
/// given back by [`place`](Self::place) when the constructor returns
/// [`FieldError::Reported`].
pub(crate) struct Reader<'a> {
    f: Fields<'a>,
    reported: RefCell<Option<Diagnostic>>,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(f: Fields<'a>) -> Self {
        Self { f, reported: RefCell::new(None) }
    }

    /// Keeps the diagnostic of a value that could not be read.
    fn keep<T>(&self, r: Result<T, Diagnostic>) -> Result<T, FieldError> {
        r.map_err(|d| {
            *self.reported.borrow_mut() = Some(d);
            FieldError::Reported
        })
    }

    /// The diagnostic of `e`, at the field (or the expression, the definition, the element) it
    /// concerns.
    pub(crate) fn place(&self, e: FieldError) -> Diagnostic {
        let Fields { model, el, .. } = self.f;
        let f = &self.f;
        let unbuilt = || model.diag(&el.spans.name, format!("element '{}' could not be built", el.name));
        match e {
            FieldError::Reported => self.reported.borrow_mut().take().unwrap_or_else(unbuilt),
            FieldError::Missing { key } => f.missing(&key),
            FieldError::Invalid { key, message, help } => {
                let d = model.diag(&f.span(&key), message);
                match help {
                    Some(h) => d.help(h),
                    None => d,
                }
            }
            FieldError::NonPhysical { key, violation } => {
                let help = change_help(el, &key, &violation.requirement);
                let e = violation.with_field(&key).into_error(&el.name);
                model.diag(&f.span(&key), e.to_string()).help(help)
            }
            FieldError::Expression(x) => match &x.definition {
                None => expr_diag(model, &f.span(&x.key), &x.text, &x.error),
                Some(d) => {
                    let mut diag = expr_diag(model, &d.span, &x.text, &x.error);
                    // `in output 'F' of 'law'`, `in constraint 'rod' of 'frame'`
                    let what = format!("in {} '{}' of '{}'", x.key.trim_end_matches('s'), d.name, el.name);
                    diag.message = diag.message.replacen("in expression", &what, 1);
                    diag
                }
            },
            FieldError::At { span: Some(span), message, .. } => model.diag(&span, message),
            FieldError::At { key, span: None, message } => model.diag(&f.span(&key), message),
            // the part names itself: point at the field the parameter came from
            FieldError::Part(e) => match *e {
                PhsError::NonPhysicalParameter { parameter, value, requirement, field, .. } => {
                    let e = PhsError::NonPhysicalParameter {
                        element: el.name.to_string(),
                        parameter,
                        value,
                        requirement,
                        field: field.clone(),
                    };
                    match parameter_span(el, field.as_deref()) {
                        Some(s) => model.diag(&s, e.to_string()),
                        None => located(model, &el.spans.name, e),
                    }
                }
                e => located(model, &el.spans.name, e),
            },
            // an element's own check of a parameter (a field's start): at that parameter's field
            FieldError::Graph(e) => {
                let span = match &*e {
                    PhsError::NonPhysicalParameter { field: Some(f), .. } => parameter_span(el, Some(f)),
                    _ => None,
                };
                match span {
                    Some(s) => model.diag(&s, e.to_string()),
                    None => located(model, &el.spans.name, *e),
                }
            }
            _ => unbuilt(),
        }
    }
}

impl FieldReader for Reader<'_> {
    fn name(&self) -> &str {
        &self.f.el.name
    }

    fn parameters(&self) -> &BTreeMap<String, f64> {
        self.f.params
    }

    fn has(&self, key: &str) -> bool {
        self.f.get(key).is_some()
    }

    fn num(&self, key: &str) -> Result<f64, FieldError> {
        self.keep(self.f.num(key))
    }

    fn opt_num(&self, key: &str) -> Result<Option<f64>, FieldError> {
        self.keep(self.f.get(key).map(|v| self.f.number_of(key, v)).transpose())
    }

    fn text(&self, key: &str) -> Result<Option<String>, FieldError> {
        self.keep(self.f.text(key))
    }

    fn flag(&self, key: &str) -> Result<bool, FieldError> {
        self.keep(self.f.flag(key))
    }

    fn profile(&self, key: &str) -> Result<phs_elements::Profile, FieldError> {
        self.keep(self.f.profile(key))
    }

    fn timing(&self) -> Result<BlockTiming, FieldError> {
        self.keep(self.f.timing())
    }

    fn names(&self, key: &str) -> Result<Vec<String>, FieldError> {
        let bad =
            || self.f.model.diag(&self.f.span(key), format!("`{key}` of '{}' must be a list of names", self.f.el.name));
        let names = match self.f.get(key) {
            None => Ok(Vec::new()),
            Some(Value::Array(a)) => a
                .iter()
                .map(|v| match v {
                    Value::Text(s) => Ok(s.clone()),
                    _ => Err(bad()),
                })
                .collect(),
            Some(_) => Err(bad()),
        };
        self.keep(names)
    }

    fn definitions(&self, key: &str) -> Result<Vec<Definition>, FieldError> {
        let defs = self.keep(self.f.definitions(key))?;
        Ok(defs.into_iter().map(|(name, text, span)| Definition { name, text, span }).collect())
    }

    fn numbers(&self, key: &str) -> Result<Vec<f64>, FieldError> {
        let bad = || {
            self.f.model.diag(&self.f.span(key), format!("`{key}` of '{}' must be a list of numbers", self.f.el.name))
        };
        let v = match self.f.get(key) {
            None => Ok(Vec::new()),
            Some(Value::Array(a)) => a.iter().map(|v| self.f.number_of(key, v)).collect(),
            Some(_) => Err(bad()),
        };
        self.keep(v)
    }

    fn expression_matrix(&self, key: &str) -> Result<Vec<Vec<String>>, FieldError> {
        let bad = || {
            self.f.model.diag(
                &self.f.span(key),
                format!(
                    "`{key}` of '{}' must be a matrix of expressions written by rows: [[\"…\", …], …]",
                    self.f.el.name
                ),
            )
        };
        let text = |v: &Value| match v {
            Value::Text(t) => Ok(t.clone()),
            Value::Number(x) => Ok(format!("{x:?}")),
            _ => Err(bad()),
        };
        self.keep(self.f.rows_of(key, None, bad, text).map(Option::unwrap_or_default))
    }

    fn records(&self, key: &str) -> Result<Vec<phs_elements::registry::Record>, FieldError> {
        use phs_elements::registry::RecordValue;
        let bad =
            |what: String| self.f.model.diag(&self.f.span(key), format!("`{key}` of '{}': {what}", self.f.el.name));
        let list = match self.f.get(key) {
            None => return Ok(Vec::new()),
            Some(Value::Array(a)) => a,
            Some(_) => return self.keep(Err(bad("a list of inline tables expected: [{ … }, { … }]".into()))),
        };
        let mut out = Vec::with_capacity(list.len());
        for (k, item) in list.iter().enumerate() {
            let Value::Table(t) = item else {
                return self.keep(Err(bad(format!("entry {} is not an inline table {{ … }}", k + 1))));
            };
            let mut rec = phs_elements::registry::Record::new();
            for (name, v) in t {
                let value = match v {
                    Value::Number(x) => RecordValue::Number(*x),
                    Value::Text(s) => RecordValue::Text(s.clone()),
                    Value::Array(a) => {
                        let mut numbers = Vec::with_capacity(a.len());
                        for x in a {
                            numbers.push(self.keep(self.f.number_of(key, x))?);
                        }
                        RecordValue::Numbers(numbers)
                    }
                    _ => {
                        return self.keep(Err(bad(format!(
                            "entry {}: `{name}` must be a number, a string or a list of numbers",
                            k + 1
                        ))));
                    }
                };
                rec.insert(name.clone(), value);
            }
            out.push(rec);
        }
        Ok(out)
    }

    fn file(&self, key: &str) -> Result<(String, String), FieldError> {
        use crate::source::{NAMED_FILE, ReadError, read_as};
        let rel = self.keep(self.f.text(key))?.unwrap_or_default();
        let base = self.f.model.path.as_deref().and_then(std::path::Path::parent).unwrap_or(std::path::Path::new("."));
        // the rules of model files: regular files only, bounded, UTF-8 (a bad byte located in
        // that file); the others placed at the field
        let text = read_as(&base.join(&rel), &NAMED_FILE).map_err(|e| match e {
            ReadError::Io(m) => self.f.model.diag(&self.f.span(key), m),
            ReadError::Located(d) => *d,
        });
        Ok((rel, self.keep(text)?))
    }

    fn matrix(&self, key: &str) -> Result<Vec<Vec<f64>>, FieldError> {
        let bad = || {
            self.f.model.diag(
                &self.f.span(key),
                format!("`{key}` of '{}' must be a matrix written by rows: [[…], […]]", self.f.el.name),
            )
        };
        let m = self.f.rows_of(key, None, bad, |v| self.f.number_of(key, v));
        self.keep(m.map(Option::unwrap_or_default))
    }
}

fn expr_diag(model: &Model, span: &std::ops::Range<usize>, text: &str, e: &ExprError) -> Diagnostic {
    crate::diag::expression_at(&model.file, &model.src, span, text, e)
}

/// A bare name (a parameter's), as opposed to an expression.
pub(crate) fn is_name(p: &str) -> bool {
    p.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_')
        && p.chars().all(|c| c.is_alphanumeric() || c == '_')
}
