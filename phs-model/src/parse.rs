//! TOML → [`Model`], keeping the position of every key and value for diagnostics.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use phs_core::Name;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

use super::diag::{Diagnostic, nearest, short};
use super::source::{self, ReadError};
use super::{Connection, ElementDef, Model, Span, Spans, Value, split};

/// Subsystem files may include others, up to this depth.
const MAX_INCLUDE_DEPTH: usize = 16;
/// Inline subsystems (and files) nest up to this depth.
const MAX_NESTING: usize = 64;

/// What one load shares: every subsystem file read so far (by canonical path), so that each
/// is read and parsed once however often it is included, and the chain of files being read,
/// to report an include cycle as one.
struct Loader {
    files: HashMap<PathBuf, Arc<Model>>,
    chain: Vec<PathBuf>,
    /// Subsystem files that failed, by path, depth and the chain of files that included them:
    /// a file read in pieces that fails is read again as a whole (see [`in_pieces`]), and each
    /// level of such files would otherwise read a failing file below it twice as often.
    failed: HashMap<(PathBuf, usize, Vec<PathBuf>), Diagnostic>,
    /// About how much text one piece holds ([`split::PIECE_BYTES`]; tests cut smaller pieces).
    piece: usize,
    /// How many texts were parsed (a test counts them).
    #[cfg(test)]
    parses: usize,
}

impl Default for Loader {
    fn default() -> Self {
        Self {
            files: HashMap::new(),
            chain: Vec::new(),
            failed: HashMap::new(),
            piece: split::PIECE_BYTES,
            #[cfg(test)]
            parses: 0,
        }
    }
}

struct Ctx<'a> {
    file: &'a str,
    src: &'a Arc<str>,
    /// Where in `src` the parsed text starts (a file is parsed in pieces, see [`split`]).
    base: usize,
}

impl Ctx<'_> {
    /// Where `x` is in the file.
    fn at<T>(&self, x: &Spanned<T>) -> Span {
        let s = x.span();
        s.start + self.base..s.end + self.base
    }

    /// The first byte of `x` (where a table's header stands), for what `x` lacks.
    fn head<T>(&self, x: &Spanned<T>) -> Span {
        let start = self.at(x).start;
        start..start + 1
    }

    fn diag(&self, span: Span, msg: impl Into<String>) -> Diagnostic {
        Diagnostic::at(self.file, self.src, span, msg)
    }

    fn unknown_key(&self, key: &Spanned<std::borrow::Cow<'_, str>>, what: &str, allowed: &[&str]) -> Diagnostic {
        let k = key.get_ref().as_ref();
        let d = self.diag(self.at(key), format!("unknown field `{}` in {what}", short(k)));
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
                Err(_) => return Err(self.diag(self.at(v), "integer out of range")),
            },
            DeValue::Float(f) => match f.as_str().parse::<f64>() {
                Ok(x) => Value::Number(x),
                Err(_) => return Err(self.diag(self.at(v), "not a number")),
            },
            DeValue::Boolean(b) => Value::Bool(*b),
            DeValue::Datetime(_) => return Err(self.diag(self.at(v), "dates are not model values")),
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
            _ => Err(self.diag(self.at(v), format!("{what} must be a string"))),
        }
    }

    fn number(&self, v: &Spanned<DeValue<'_>>, what: &str) -> Result<f64, Diagnostic> {
        match self.value(v)? {
            Value::Number(x) => Ok(x),
            _ => Err(self.diag(self.at(v), format!("{what} must be a number"))),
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
                        return Err(self.diag(self.at(item), format!("each {what} must be a table ([[{what}]])")));
                    }
                }
                Ok(a.iter().collect())
            }
            _ => Err(self.diag(self.at(v), format!("`{what}` must be an array of tables: write [[{what}]]"))),
        }
    }
}

impl Ctx<'_> {
    fn table<'b, 'i>(&self, v: &'b Spanned<DeValue<'i>>, what: &str) -> Result<&'b DeTable<'i>, Diagnostic> {
        match v.get_ref() {
            DeValue::Table(t) => Ok(t),
            _ => Err(self.diag(self.at(v), format!("each {what} must be a table ([[{what}]])"))),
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
    let mut loader = Loader { chain: canonical.iter().cloned().collect(), ..Loader::default() };
    let mut model = parse_in(&mut loader, Arc::from(src), &shown, 0)?;
    model.path = canonical;
    Ok(model)
}

/// Parses a model file (`depth`: how deep in subsystem includes), in pieces of about
/// `loader.piece` bytes when it is longer than that.
fn parse_in(loader: &mut Loader, src: Arc<str>, file: &str, depth: usize) -> Result<Model, Diagnostic> {
    #[cfg(test)]
    {
        loader.parses += 1;
    }
    let ctx = Ctx { file, src: &src, base: 0 };
    // TOML lines end with \n or \r\n; its own message for a lone \r points at the next line
    if let Some((i, _)) = src.match_indices('\r').find(|(i, _)| src.as_bytes().get(i + 1) != Some(&b'\n')) {
        return Err(ctx
            .diag(i..i + 1, "TOML syntax: a carriage return (\\r) must be followed by a newline (\\n)")
            .help("save the file with \\n or \\r\\n line ends"));
    }
    let piecewise = if src.len() > loader.piece {
        let starts = split::pieces(&src, loader.piece);
        if starts.len() > 1 { in_pieces(loader, &src, file, depth, &starts) } else { None }
    } else {
        None
    };
    let mut model = match piecewise {
        Some(m) => m,
        None => whole(&ctx, loader, depth)?,
    };
    model.file = file.to_owned();
    model.src = Arc::clone(&src);
    Ok(model)
}

/// The file parsed as one TOML document: the reference reading, whose errors are the ones
/// reported.
fn whole(ctx: &Ctx<'_>, loader: &mut Loader, depth: usize) -> Result<Model, Diagnostic> {
    let src = ctx.src;
    let doc = DeTable::parse(src).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        let at = src.get(super::diag::floor_boundary(src, span.start)..).and_then(|s| s.chars().next());
        let message = e.message().trim();
        let d = ctx.diag(span.clone(), format!("TOML syntax: {message}"));
        if message == "duplicate key" {
            return d.help(duplicate_help(src, span.start));
        }
        match at.and_then(|c| phs_elements::expression::ascii_lookalike(c).map(|a| (c, a))) {
            Some((c, a)) => d.help(format!("'{c}' (U+{:04X}) is not '{a}': write the ASCII '{a}'", u32::from(c))),
            None => d.help("see https://toml.io for the syntax; strings need quotes, tables [[element]] need a name"),
        }
    })?;
    let mut model = Model::default();
    body(ctx, loader, doc.get_ref(), depth, "", &mut model)?;
    Ok(model)
}

/// What to do about a key or table that TOML found defined twice (`at`: where the second one
/// is), naming the line of the first when it is written the same way.
fn duplicate_help(src: &str, at: usize) -> String {
    let start = src.get(..at).and_then(|b| b.rfind('\n')).map_or(0, |i| i + 1);
    let line_of = |i: usize| src.get(..i).map_or(0, |b| b.matches('\n').count()) + 1;
    let text = |a: usize| src.get(a..).and_then(|r| r.lines().next()).unwrap_or_default().trim();
    let this = text(start);
    // the earlier lines, last first, with where each starts
    let earlier = || {
        let head = src.get(..start).unwrap_or_default();
        head.match_indices('\n').map(|(i, _)| i + 1).rev().skip(1).chain(std::iter::once(0)).filter(move |&i| i < start)
    };
    if this.starts_with('[') && !this.starts_with("[[") {
        let header = this.split('#').next().unwrap_or_default().trim();
        if let Some(first) = earlier().find(|&i| text(i).split('#').next().unwrap_or_default().trim() == header) {
            return format!(
                "{header} is already defined at line {}: a table is defined once; merge the two (write [[…]] for an array of tables)",
                line_of(first)
            );
        }
    } else if let Some((key, _)) = this.split_once('=') {
        let key = key.trim();
        // the same key earlier in the same table: back to the table's header
        for i in earlier() {
            let t = text(i);
            if t.starts_with('[') {
                break;
            }
            if t.split_once('=').is_some_and(|(k, _)| k.trim() == key) {
                return format!("`{key}` is already set at line {} of this table: a key is set once", line_of(i));
            }
        }
    }
    "a key is set once in each table, and a [table] is defined once (write [[…]] for an array of tables)".into()
}

/// The file parsed piece by piece (pieces start at top-level table headers, see [`split`]),
/// each piece's document read into the model and freed before the next is parsed: a large
/// file's TOML document (tens of times the text's size) never exists whole.
///
/// `None` when the pieces do not read as the whole file would: a piece that fails to parse
/// or to read, or a top-level key that two pieces both hold when it is not an array of
/// tables (`[[element]]`) in each (`[simulation]` here and `[simulation.x]` there, or a
/// key written twice), or a requirement that names parameters a later piece declares (each
/// piece's reading checks the requirements read so far). The caller then reads the whole file,
/// which gives the answer, and the error, that the file's text does. Pieces concatenate to the
/// file and each begins at a line start, so the only ways the pieces and the whole can differ are
/// how their top-level keys combine and that order of requirements and parameters, which this
/// checks.
fn in_pieces(loader: &mut Loader, src: &Arc<str>, file: &str, depth: usize, starts: &[usize]) -> Option<Model> {
    let mut model = Model::default();
    // top-level keys read so far, and whether each was an array of tables
    let mut seen: HashMap<String, bool> = HashMap::new();
    for (i, &start) in starts.iter().enumerate() {
        let end = starts.get(i + 1).copied().unwrap_or(src.len());
        let doc = DeTable::parse(src.get(start..end)?).ok()?;
        for (k, v) in doc.get_ref().iter() {
            let array = matches!(v.get_ref(), DeValue::Array(_));
            // the first piece holds the file's top-level keys (`name = …`, `x = [...]`); a
            // later piece begins at a header, so an array at its top came from `[[k]]`
            let tables = array && i > 0;
            match seen.get(k.get_ref().as_ref()) {
                Some(&earlier) if !(earlier && tables) => return None,
                Some(_) => {}
                None => {
                    seen.insert(k.get_ref().to_string(), tables);
                }
            }
        }
        let ctx = Ctx { file, src, base: start };
        body(&ctx, loader, doc.get_ref(), depth, "", &mut model).ok()?;
    }
    Some(model)
}

const TOP: [&str; 8] = ["name", "parameters", "require", "element", "bond", "link", "subsystem", "simulation"];

/// Reads the top-level table `t` into `m` (appending to its elements, bonds, links and
/// subsystems); `prefix` is the table path it is written under (`""` in a file,
/// `"subsystem."` in an inline part), for the messages.
fn body(
    ctx: &Ctx<'_>,
    loader: &mut Loader,
    t: &DeTable<'_>,
    depth: usize,
    prefix: &str,
    m: &mut Model,
) -> Result<(), Diagnostic> {
    let under = |key: &str| format!("{prefix}{key}");
    for (k, v) in t.iter() {
        match k.get_ref().as_ref() {
            "name" => m.name = Some(ctx.string(v, "name")?),
            "parameters" => {
                let DeValue::Table(p) = v.get_ref() else {
                    return Err(ctx.diag(ctx.at(v), "[parameters] must be a table of numbers"));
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
                                    "min" => info.min = Some(ctx.number(fv, &format!("the min of `{name}`"))?),
                                    "max" => info.max = Some(ctx.number(fv, &format!("the max of `{name}`"))?),
                                    _ => {
                                        return Err(ctx.unknown_key(
                                            fk,
                                            &format!("parameter `{name}`"),
                                            &["default", "unit", "doc", "min", "max"],
                                        ));
                                    }
                                }
                            }
                            if let (Some(x), Some(why)) = (default, default.and_then(|d| info.violation(d))) {
                                return Err(ctx.diag(ctx.at(pv), format!("the default of `{name}`, {x}, {why}")));
                            }
                            m.parameter_info.insert(name.clone(), info);
                            default.ok_or_else(|| {
                                ctx.diag(ctx.at(pv), format!("parameter `{name}` needs a default"))
                                    .help(format!("write {name} = {{ default = 1.0, unit = \"…\" }}"))
                            })?
                        }
                        // `I = "m*l^2"`: an expression of the other parameters
                        DeValue::String(text) => {
                            m.derived.push((name.clone(), text.to_string()));
                            m.parameter_spans.insert(name.clone(), ctx.at(pv));
                            continue;
                        }
                        _ => ctx.number(pv, &format!("parameter `{name}`"))?,
                    };
                    if !x.is_finite() {
                        return Err(ctx.diag(ctx.at(pv), format!("parameter `{name}` is not finite")));
                    }
                    m.parameters.insert(name, x);
                }
            }
            "element" => {
                for e in ctx.tables(v, &under("element"))? {
                    m.elements.push(element(ctx, e)?);
                }
            }
            "bond" => {
                for b in ctx.tables(v, &under("bond"))? {
                    m.bonds.push(connection(ctx, b, "bond")?);
                }
            }
            "link" => {
                for b in ctx.tables(v, &under("link"))? {
                    m.links.push(connection(ctx, b, "link")?);
                }
            }
            "subsystem" => {
                for s in ctx.tables(v, &under("subsystem"))? {
                    let def = subsystem(ctx, loader, s, depth, prefix)?;
                    // the first would silently win: an element's `of` could mean either
                    if m.subsystems.iter().any(|(n, _)| *n == def.0) {
                        return Err(ctx
                            .diag(ctx.head(s), format!("subsystem '{}' is defined twice", short(&def.0)))
                            .help("give one of the definitions another name (elements choose one with `of`)"));
                    }
                    m.subsystems.push(def);
                }
            }
            "require" => {
                for r in ctx.tables(v, &under("require"))? {
                    m.requirements.push(requirement(ctx, r)?);
                }
            }
            "simulation" => m.simulation = Some(simulation(ctx, v)?),
            _ => {
                let what = if prefix.is_empty() { "the model" } else { "the inline part" };
                return Err(ctx.unknown_key(k, what, &TOP));
            }
        }
    }
    // the derived parameters' values, as the file gives them (every build computes them again)
    if !m.derived.is_empty() {
        let base: BTreeMap<String, f64> = m.parameters.clone();
        m.parameters = m.with_derived(base).map_err(|(name, msg)| {
            let span = m.parameter_spans.get(&name).cloned().unwrap_or(0..0);
            ctx.diag(span, msg).help("a parameter may be a number or an expression of the other parameters")
        })?;
    }
    // the file's own defaults meet its requirements (as each default is within its bounds)
    for r in &m.requirements {
        if let Some(unmet) = r.unmet(&m.parameters) {
            let fix = format!("change the defaults under [{prefix}parameters] (or the condition) so that it holds");
            return Err(r.diagnostic(ctx.file, ctx.src, unmet, "for the defaults", &fix));
        }
    }
    Ok(())
}

/// A `[[require]]` table: `condition` (an expression of the parameters) and an optional
/// `message`.
fn requirement(ctx: &Ctx<'_>, v: &Spanned<DeValue<'_>>) -> Result<super::Requirement, Diagnostic> {
    let t = ctx.table(v, "require")?;
    let (mut condition, mut message) = (None, None);
    for (k, x) in t.iter() {
        match k.get_ref().as_ref() {
            "condition" => {
                let text = ctx.string(x, "condition").map_err(|d| {
                    d.help(
                        "write the condition in quotes, an expression of the parameters: condition = \"H0 > epsilon\"",
                    )
                })?;
                condition = Some((text, ctx.at(x)));
            }
            "message" => message = Some(ctx.string(x, "message")?),
            _ => return Err(ctx.unknown_key(k, "a requirement", &["condition", "message"])),
        }
    }
    let (condition, span) = condition.ok_or_else(|| {
        ctx.diag(ctx.head(v), "requirement without `condition`")
            .help("write condition = \"H0 > epsilon\" (an expression of the parameters that must hold)")
    })?;
    Ok(super::Requirement { condition, message, span: Some(span) })
}

fn element(ctx: &Ctx<'_>, v: &Spanned<DeValue<'_>>) -> Result<ElementDef, Diagnostic> {
    let t = ctx.table(v, "element")?;
    let mut spans = Spans { whole: ctx.at(v), ..Spans::default() };
    let (mut name, mut kind) = (None, None);
    let (mut fields, mut field_spans) = (Vec::new(), Vec::new());
    for (k, x) in t.iter() {
        match k.get_ref().as_ref() {
            "name" => {
                name = Some(ctx.string(x, "name")?);
                spans.name = ctx.at(x);
            }
            "type" => {
                kind = Some(ctx.string(x, "type")?);
                spans.kind = ctx.at(x);
            }
            other => {
                if let DeValue::Table(inner) = x.get_ref() {
                    let mut keys: Vec<(String, Span)> =
                        inner.iter().map(|(ik, iv)| (ik.get_ref().to_string(), ctx.at(iv))).collect();
                    keys.sort_by_key(|(_, span)| span.start);
                    spans.tables.insert(other.to_owned(), keys);
                }
                fields.push((Name::new(other), ctx.value(x)?));
                field_spans.push((Name::new(other), ctx.at(k).start..ctx.at(x).end));
            }
        }
    }
    spans.fields = field_spans.into_iter().collect();
    let fields = fields.into_iter().collect();
    let head = ctx.head(v);
    // a misspelt `name` or `type` is an unknown key: point at it, not at the table's header
    let misspelt = |wanted: &str| {
        spans.fields.iter().find_map(|(k, span)| {
            let k: &str = k.as_ref();
            (k.len() >= 3 && nearest(k, [wanted]).is_some()).then(|| (k.to_owned(), span.clone()))
        })
    };
    let name = name.ok_or_else(|| match misspelt("name") {
        Some((key, span)) => ctx
            .diag(span, format!("element without `name`: `{key}` is not a key of an element"))
            .help(format!("did you mean `name = …` instead of `{key} = …`?")),
        None => ctx.diag(head.clone(), "element without `name`").help("add name = \"…\""),
    })?;
    let kind = kind.ok_or_else(|| match misspelt("type") {
        Some((key, span)) => ctx
            .diag(span, format!("element '{name}' has no `type`: `{key}` is not a key of an element"))
            .help(format!("did you mean `type = …` instead of `{key} = …`?")),
        None => ctx
            .diag(spans.name.clone(), format!("element '{name}' has no `type`"))
            .help("add type = \"mass\", \"1\", \"mtf\", …"),
    })?;
    Ok(ElementDef { name: name.into(), kind: kind.into(), fields, spans })
}

fn connection(ctx: &Ctx<'_>, v: &Spanned<DeValue<'_>>, what: &str) -> Result<Connection, Diagnostic> {
    let t = ctx.table(v, what)?;
    let (mut from, mut to) = (None, None);
    for (k, x) in t.iter() {
        match k.get_ref().as_ref() {
            "from" => from = Some((ctx.string(x, "from")?, ctx.at(x))),
            "to" => to = Some((ctx.string(x, "to")?, ctx.at(x))),
            _ => return Err(ctx.unknown_key(k, &format!("a {what}"), &["from", "to"])),
        }
    }
    let head = ctx.head(v);
    let (from, from_span) = from.ok_or_else(|| ctx.diag(head.clone(), format!("{what} without `from`")))?;
    let (to, to_span) = to.ok_or_else(|| ctx.diag(head, format!("{what} without `to`")))?;
    Ok(Connection { from: from.into(), to: to.into(), from_span, to_span })
}

fn subsystem(
    ctx: &Ctx<'_>,
    loader: &mut Loader,
    v: &Spanned<DeValue<'_>>,
    depth: usize,
    prefix: &str,
) -> Result<(String, Arc<Model>), Diagnostic> {
    let t = ctx.table(v, "subsystem")?;
    let name = t
        .get("name")
        .map(|x| ctx.string(x, "name"))
        .transpose()?
        .ok_or_else(|| ctx.diag(ctx.head(v), "subsystem without `name`"))?;
    if let Some(f) = t.get("file") {
        if t.len() > 2 {
            return Err(ctx.diag(ctx.at(v), format!("subsystem '{name}' has a `file` and inline content: choose one")));
        }
        let rel = ctx.string(f, "file")?;
        if depth >= MAX_INCLUDE_DEPTH {
            return Err(
                ctx.diag(ctx.at(f), format!("subsystem files nest deeper than {MAX_INCLUDE_DEPTH} (at '{rel}')"))
            );
        }
        let base = Path::new(ctx.file).parent().unwrap_or(Path::new("."));
        let path = base.join(&rel);
        let shown = path.display().to_string();
        let canonical = std::fs::canonicalize(&path)
            .map_err(|e| ctx.diag(ctx.at(f), format!("cannot read subsystem file '{shown}': {e}")))?;
        if let Some(i) = loader.chain.iter().position(|p| *p == canonical) {
            let cycle: Vec<String> =
                loader.chain.iter().skip(i).chain([&canonical]).map(|p| p.display().to_string()).collect();
            return Err(ctx
                .diag(ctx.at(f), format!("subsystem file '{rel}' includes itself: {}", cycle.join(" → ")))
                .help("a subsystem file cannot include, directly or not, the file that includes it"));
        }
        if let Some(m) = loader.files.get(&canonical) {
            return Ok((name, Arc::clone(m)));
        }
        let key = (canonical.clone(), depth, loader.chain.clone());
        if let Some(d) = loader.failed.get(&key) {
            return Err(d.clone());
        }
        let src = source::read(&path).map_err(|e| match e {
            ReadError::Io(m) => ctx.diag(ctx.at(f), format!("subsystem '{name}': {m}")),
            ReadError::Located(d) => *d,
        })?;
        loader.chain.push(canonical.clone());
        let inner = parse_in(loader, Arc::from(src), &shown, depth + 1);
        loader.chain.pop();
        let mut inner = inner.inspect_err(|d| {
            loader.failed.insert(key, d.clone());
        })?;
        inner.path = Some(canonical.clone());
        let inner = Arc::new(inner);
        loader.files.insert(canonical, Arc::clone(&inner));
        return Ok((name, inner));
    }
    if depth >= MAX_NESTING {
        return Err(ctx.diag(ctx.head(v), format!("subsystem '{name}': subsystems nest deeper than {MAX_NESTING}")));
    }
    // inline: the same keys as a model file (element, bond, link, subsystem, parameters)
    let mut inner_table = DeTable::new();
    for (k, x) in t.iter() {
        if k.get_ref() != "name" {
            inner_table.insert(k.clone(), x.clone());
        }
    }
    let mut inner = Model::default();
    body(ctx, loader, &inner_table, depth + 1, &format!("{prefix}subsystem."), &mut inner)?;
    inner.file = ctx.file.to_owned();
    inner.src = Arc::clone(ctx.src);
    Ok((name, Arc::new(inner)))
}

mod simulation;
use simulation::simulation;

#[cfg(test)]
mod tests;
