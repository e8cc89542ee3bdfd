//! TOML → [`Model`], keeping the position of every key and value for diagnostics.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use phs_core::Name;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::diag::{Diagnostic, nearest, short};
use super::source::{self, ReadError};
use super::{Connection, ElementDef, Model, SimulationDef, Span, Spans, Value};

/// Subsystem files may include others, up to this depth.
const MAX_INCLUDE_DEPTH: usize = 16;
/// Inline subsystems (and files) nest up to this depth.
const MAX_NESTING: usize = 64;

/// What one load shares: every subsystem file read so far (by canonical path), so that each
/// is read and parsed once however often it is included, and the chain of files being read,
/// to report an include cycle as one.
#[derive(Default)]
struct Loader {
    files: HashMap<PathBuf, Arc<Model>>,
    chain: Vec<PathBuf>,
}

struct Ctx<'a> {
    file: &'a str,
    src: &'a Arc<str>,
}

impl Ctx<'_> {
    fn diag(&self, span: Span, msg: impl Into<String>) -> Diagnostic {
        Diagnostic::at(self.file, self.src, span, msg)
    }

    fn unknown_key(&self, key: &Spanned<std::borrow::Cow<'_, str>>, what: &str, allowed: &[&str]) -> Diagnostic {
        let k = key.get_ref().as_ref();
        let d = self.diag(key.span(), format!("unknown field `{}` in {what}", short(k)));
        match nearest(k, allowed.iter().copied()) {
            Some(n) => d.help(format!("did you mean `{n}`? (allowed: {})", allowed.join(", "))),
            None => d.help(format!("allowed: {}", allowed.join(", "))),
        }
    }

    fn value(&self, v: &Spanned<DeValue<'_>>) -> Result<Value, Diagnostic> {
        Ok(match v.get_ref() {
            DeValue::String(s) => Value::Text(s.to_string()),
            DeValue::Integer(i) => match i64::from_str_radix(i.as_str(), i.radix()) {
                Ok(x) => Value::Number(x as f64),
                Err(_) => return Err(self.diag(v.span(), "integer out of range")),
            },
            DeValue::Float(f) => match f.as_str().parse::<f64>() {
                Ok(x) => Value::Number(x),
                Err(_) => return Err(self.diag(v.span(), "not a number")),
            },
            DeValue::Boolean(b) => Value::Bool(*b),
            DeValue::Datetime(_) => return Err(self.diag(v.span(), "dates are not model values")),
            DeValue::Array(a) => Value::Array(a.iter().map(|x| self.value(x)).collect::<Result<_, _>>()?),
            DeValue::Table(t) => {
                let mut m = BTreeMap::new();
                for (k, x) in t.iter() {
                    m.insert(k.get_ref().to_string(), self.value(x)?);
                }
                Value::Table(m)
            }
        })
    }

    fn string(&self, v: &Spanned<DeValue<'_>>, what: &str) -> Result<String, Diagnostic> {
        match v.get_ref() {
            DeValue::String(s) => Ok(s.to_string()),
            _ => Err(self.diag(v.span(), format!("{what} must be a string"))),
        }
    }

    fn number(&self, v: &Spanned<DeValue<'_>>, what: &str) -> Result<f64, Diagnostic> {
        match self.value(v)? {
            Value::Number(x) => Ok(x),
            _ => Err(self.diag(v.span(), format!("{what} must be a number"))),
        }
    }

    fn tables<'b, 'i>(
        &self,
        v: &'b Spanned<DeValue<'i>>,
        what: &str,
    ) -> Result<Vec<&'b Spanned<DeValue<'i>>>, Diagnostic> {
        match v.get_ref() {
            DeValue::Array(a) => {
                for item in a.iter() {
                    if !matches!(item.get_ref(), DeValue::Table(_)) {
                        return Err(self.diag(item.span(), format!("each {what} must be a table ([[{what}]])")));
                    }
                }
                Ok(a.iter().collect())
            }
            _ => Err(self.diag(v.span(), format!("`{what}` must be an array of tables: write [[{what}]]"))),
        }
    }
}

impl Ctx<'_> {
    fn table<'b, 'i>(&self, v: &'b Spanned<DeValue<'i>>, what: &str) -> Result<&'b DeTable<'i>, Diagnostic> {
        match v.get_ref() {
            DeValue::Table(t) => Ok(t),
            _ => Err(self.diag(v.span(), format!("each {what} must be a table ([[{what}]])"))),
        }
    }
}

/// Parses model text; `file` names it and anchors relative subsystem paths.
pub(crate) fn parse(src: &str, file: &str) -> Result<Model, Diagnostic> {
    parse_in(&mut Loader::default(), Arc::from(src), file, 0)
}

/// Reads and parses the model file at `path` with the files it includes.
pub(crate) fn load(path: &Path) -> Result<Model, Diagnostic> {
    let shown = path.display().to_string();
    let src = source::read(path).map_err(|e| e.into_diag(&shown))?;
    let canonical = std::fs::canonicalize(path).ok();
    let mut loader = Loader { files: HashMap::new(), chain: canonical.iter().cloned().collect() };
    let mut model = parse_in(&mut loader, Arc::from(src), &shown, 0)?;
    model.path = canonical;
    Ok(model)
}

/// Parses a model file (`depth`: how deep in subsystem includes).
fn parse_in(loader: &mut Loader, src: Arc<str>, file: &str, depth: usize) -> Result<Model, Diagnostic> {
    let ctx = Ctx { file, src: &src };
    // TOML lines end with \n or \r\n; its own message for a lone \r points at the next line
    if let Some((i, _)) = src.match_indices('\r').find(|(i, _)| src.as_bytes().get(i + 1) != Some(&b'\n')) {
        return Err(ctx
            .diag(i..i + 1, "TOML syntax: a carriage return (\\r) must be followed by a newline (\\n)")
            .help("save the file with \\n or \\r\\n line ends"));
    }
    let doc = DeTable::parse(&src).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        let at = src.get(super::diag::floor_boundary(&src, span.start)..).and_then(|s| s.chars().next());
        let d = ctx.diag(span, format!("TOML syntax: {}", e.message().trim()));
        match at.and_then(|c| phs_elements::expression::ascii_lookalike(c).map(|a| (c, a))) {
            Some((c, a)) => d.help(format!("'{c}' (U+{:04X}) is not '{a}': write the ASCII '{a}'", u32::from(c))),
            None => d.help("see https://toml.io for the syntax; strings need quotes, tables [[element]] need a name"),
        }
    })?;
    let mut model = body(&ctx, loader, doc.get_ref(), depth)?;
    model.file = file.to_owned();
    model.src = Arc::clone(&src);
    Ok(model)
}

const TOP: [&str; 7] = ["name", "parameters", "element", "bond", "link", "subsystem", "simulation"];

fn body(ctx: &Ctx<'_>, loader: &mut Loader, t: &DeTable<'_>, depth: usize) -> Result<Model, Diagnostic> {
    let mut m = Model::default();
    for (k, v) in t.iter() {
        match k.get_ref().as_ref() {
            "name" => m.name = Some(ctx.string(v, "name")?),
            "parameters" => {
                let DeValue::Table(p) = v.get_ref() else {
                    return Err(ctx.diag(v.span(), "[parameters] must be a table of numbers"));
                };
                for (pk, pv) in p.iter() {
                    let name = pk.get_ref().to_string();
                    // `k = 1.0`, or `k = { default = 1.0, unit = "N/m", doc = "…" }`
                    let x = match pv.get_ref() {
                        DeValue::Table(t) => {
                            let mut info = super::ParameterInfo::default();
                            let mut default = None;
                            for (fk, fv) in t.iter() {
                                match fk.get_ref().as_ref() {
                                    "default" => default = Some(ctx.number(fv, &format!("the default of `{name}`"))?),
                                    "unit" => info.unit = Some(ctx.string(fv, "unit")?),
                                    "doc" => info.doc = Some(ctx.string(fv, "doc")?),
                                    _ => {
                                        return Err(ctx.unknown_key(
                                            fk,
                                            &format!("parameter `{name}`"),
                                            &["default", "unit", "doc"],
                                        ));
                                    }
                                }
                            }
                            m.parameter_info.insert(name.clone(), info);
                            default.ok_or_else(|| {
                                ctx.diag(pv.span(), format!("parameter `{name}` needs a default"))
                                    .help(format!("write {name} = {{ default = 1.0, unit = \"…\" }}"))
                            })?
                        }
                        _ => ctx.number(pv, &format!("parameter `{name}`"))?,
                    };
                    if !x.is_finite() {
                        return Err(ctx.diag(pv.span(), format!("parameter `{name}` is not finite")));
                    }
                    m.parameters.insert(name, x);
                }
            }
            "element" => {
                for e in ctx.tables(v, "element")? {
                    m.elements.push(element(ctx, e)?);
                }
            }
            "bond" => {
                for b in ctx.tables(v, "bond")? {
                    m.bonds.push(connection(ctx, b, "bond")?);
                }
            }
            "link" => {
                for b in ctx.tables(v, "link")? {
                    m.links.push(connection(ctx, b, "link")?);
                }
            }
            "subsystem" => {
                for s in ctx.tables(v, "subsystem")? {
                    m.subsystems.push(subsystem(ctx, loader, s, depth)?);
                }
            }
            "simulation" => m.simulation = Some(simulation(ctx, v)?),
            _ => return Err(ctx.unknown_key(k, "the model", &TOP)),
        }
    }
    Ok(m)
}

fn element(ctx: &Ctx<'_>, v: &Spanned<DeValue<'_>>) -> Result<ElementDef, Diagnostic> {
    let t = ctx.table(v, "element")?;
    let mut spans = Spans { whole: v.span(), ..Spans::default() };
    let (mut name, mut kind) = (None, None);
    let mut fields = BTreeMap::new();
    for (k, x) in t.iter() {
        match k.get_ref().as_ref() {
            "name" => {
                name = Some(ctx.string(x, "name")?);
                spans.name = x.span();
            }
            "type" => {
                kind = Some(ctx.string(x, "type")?);
                spans.kind = x.span();
            }
            other => {
                if let DeValue::Table(inner) = x.get_ref() {
                    let mut keys: Vec<(String, Span)> =
                        inner.iter().map(|(ik, iv)| (ik.get_ref().to_string(), iv.span())).collect();
                    keys.sort_by_key(|(_, span)| span.start);
                    spans.tables.insert(other.to_owned(), keys);
                }
                fields.insert(Name::new(other), ctx.value(x)?);
                spans.fields.insert(Name::new(other), k.span().start..x.span().end);
            }
        }
    }
    let head = v.span().start..v.span().start + 1;
    let name = name.ok_or_else(|| ctx.diag(head.clone(), "element without `name`").help("add name = \"…\""))?;
    let kind = kind.ok_or_else(|| {
        ctx.diag(spans.name.clone(), format!("element '{name}' has no `type`"))
            .help("add type = \"mass\", \"1\", \"mtf\", …")
    })?;
    Ok(ElementDef { name: name.into(), kind: kind.into(), fields, spans })
}

fn connection(ctx: &Ctx<'_>, v: &Spanned<DeValue<'_>>, what: &str) -> Result<Connection, Diagnostic> {
    let t = ctx.table(v, what)?;
    let (mut from, mut to) = (None, None);
    for (k, x) in t.iter() {
        match k.get_ref().as_ref() {
            "from" => from = Some((ctx.string(x, "from")?, x.span())),
            "to" => to = Some((ctx.string(x, "to")?, x.span())),
            _ => return Err(ctx.unknown_key(k, &format!("a {what}"), &["from", "to"])),
        }
    }
    let head = v.span().start..v.span().start + 1;
    let (from, from_span) = from.ok_or_else(|| ctx.diag(head.clone(), format!("{what} without `from`")))?;
    let (to, to_span) = to.ok_or_else(|| ctx.diag(head, format!("{what} without `to`")))?;
    Ok(Connection { from: from.into(), to: to.into(), from_span, to_span })
}

fn subsystem(
    ctx: &Ctx<'_>,
    loader: &mut Loader,
    v: &Spanned<DeValue<'_>>,
    depth: usize,
) -> Result<(String, Arc<Model>), Diagnostic> {
    let t = ctx.table(v, "subsystem")?;
    let name = t
        .get("name")
        .map(|x| ctx.string(x, "name"))
        .transpose()?
        .ok_or_else(|| ctx.diag(v.span().start..v.span().start + 1, "subsystem without `name`"))?;
    if let Some(f) = t.get("file") {
        if t.len() > 2 {
            return Err(ctx.diag(v.span(), format!("subsystem '{name}' has a `file` and inline content: choose one")));
        }
        let rel = ctx.string(f, "file")?;
        if depth >= MAX_INCLUDE_DEPTH {
            return Err(
                ctx.diag(f.span(), format!("subsystem files nest deeper than {MAX_INCLUDE_DEPTH} (at '{rel}')"))
            );
        }
        let base = Path::new(ctx.file).parent().unwrap_or(Path::new("."));
        let path = base.join(&rel);
        let shown = path.display().to_string();
        let canonical = std::fs::canonicalize(&path)
            .map_err(|e| ctx.diag(f.span(), format!("cannot read subsystem file '{shown}': {e}")))?;
        if let Some(i) = loader.chain.iter().position(|p| *p == canonical) {
            let cycle: Vec<String> =
                loader.chain.iter().skip(i).chain([&canonical]).map(|p| p.display().to_string()).collect();
            return Err(ctx
                .diag(f.span(), format!("subsystem file '{rel}' includes itself: {}", cycle.join(" → ")))
                .help("a subsystem file cannot include, directly or not, the file that includes it"));
        }
        if let Some(m) = loader.files.get(&canonical) {
            return Ok((name, Arc::clone(m)));
        }
        let src = source::read(&path).map_err(|e| match e {
            ReadError::Io(m) => ctx.diag(f.span(), format!("subsystem '{name}': {m}")),
            ReadError::Located(d) => *d,
        })?;
        loader.chain.push(canonical.clone());
        let inner = parse_in(loader, Arc::from(src), &shown, depth + 1);
        loader.chain.pop();
        let mut inner = inner?;
        inner.path = Some(canonical.clone());
        let inner = Arc::new(inner);
        loader.files.insert(canonical, Arc::clone(&inner));
        return Ok((name, inner));
    }
    if depth >= MAX_NESTING {
        return Err(ctx.diag(
            v.span().start..v.span().start + 1,
            format!("subsystem '{name}': subsystems nest deeper than {MAX_NESTING}"),
        ));
    }
    // inline: the same keys as a model file (element, bond, link, subsystem, parameters)
    let mut inner_table = DeTable::new();
    for (k, x) in t.iter() {
        if k.get_ref() != "name" {
            inner_table.insert(k.clone(), x.clone());
        }
    }
    let mut inner = body(ctx, loader, &inner_table, depth + 1)?;
    inner.file = ctx.file.to_owned();
    inner.src = Arc::clone(ctx.src);
    Ok((name, Arc::new(inner)))
}

const SIM_KEYS: [&str; 7] = ["integrator", "dt", "t_end", "mode", "rate", "decimation", "columns"];

fn simulation(ctx: &Ctx<'_>, v: &Spanned<DeValue<'_>>) -> Result<SimulationDef, Diagnostic> {
    let DeValue::Table(t) = v.get_ref() else {
        return Err(ctx.diag(v.span(), "[simulation] must be a table"));
    };
    let mut s = SimulationDef::default();
    for (k, x) in t.iter() {
        let key = k.get_ref().as_ref();
        s.spans.insert(key.to_owned(), x.span());
        match key {
            "integrator" => s.integrator = Some(ctx.string(x, "integrator")?),
            "mode" => s.mode = Some(ctx.string(x, "mode")?),
            "dt" => s.dt = Some(ctx.number(x, "dt")?),
            "t_end" => s.t_end = Some(ctx.number(x, "t_end")?),
            "rate" => s.rate = Some(ctx.number(x, "rate")?),
            "decimation" => {
                let d = ctx.number(x, "decimation")?;
                if d < 1.0 || d.fract() != 0.0 {
                    return Err(ctx.diag(x.span(), "decimation must be a whole number ≥ 1"));
                }
                s.decimation = Some(d as usize);
            }
            "columns" => {
                let Value::Array(a) = ctx.value(x)? else {
                    return Err(ctx.diag(x.span(), "columns = [\"t\", \"mass.p\", …] (an array of names)"));
                };
                let mut cols = Vec::new();
                for c in a {
                    match c {
                        Value::Text(s) => cols.push(s),
                        _ => return Err(ctx.diag(x.span(), "column names are strings")),
                    }
                }
                s.columns = Some(cols);
            }
            _ => return Err(ctx.unknown_key(k, "[simulation]", &SIM_KEYS)),
        }
    }
    Ok(s)
}
