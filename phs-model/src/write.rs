//! [`Model`] → TOML text that reads back to an equal model.

use std::fmt::Write;

use super::{Model, Value};

fn key(k: &str) -> String {
    if !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        k.to_owned()
    } else {
        quote(k)
    }
}

fn quote(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn number(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        // `{:?}` is the shortest form that parses back to the same f64, with a '.' or an 'e'
        format!("{x:?}")
    }
}

fn value(v: &Value) -> String {
    match v {
        Value::Number(x) => number(*x),
        Value::Text(s) => quote(s),
        Value::Bool(b) => b.to_string(),
        Value::Array(a) => format!("[{}]", a.iter().map(value).collect::<Vec<_>>().join(", ")),
        Value::Table(t) => {
            format!(
                "{{ {} }}",
                t.iter().map(|(k, v)| format!("{} = {}", key(k), value(v))).collect::<Vec<_>>().join(", ")
            )
        }
    }
}

/// A field's value; an inline table keeps the file's key order (an expression block's
/// definitions are evaluated in it), other values are written as [`value`] writes them.
fn field(v: &Value, order: Option<&Vec<(String, super::Span)>>) -> String {
    match (v, order) {
        (Value::Table(t), Some(order)) if order.len() == t.len() && order.iter().all(|(k, _)| t.contains_key(k)) => {
            let entries: Vec<String> =
                order.iter().filter_map(|(k, _)| t.get(k).map(|x| format!("{} = {}", key(k), value(x)))).collect();
            format!("{{ {} }}", entries.join(", "))
        }
        _ => value(v),
    }
}

pub(crate) fn to_toml(m: &Model) -> String {
    let mut out = String::new();
    if let Some(n) = &m.name {
        let _ = writeln!(out, "name = {}", quote(n));
    }
    // a value set inside a part instance's own instances or elements (`ctrl.inner.k`,
    // `ctrl.spring.stiffness`) has no place in a model file: the part's definition is shared by
    // its instances, and an instance's `params` set the part's parameters only
    let deeper: Vec<String> = m
        .overrides
        .iter()
        .filter(|(path, _)| path.contains('.'))
        .flat_map(|(path, set)| set.iter().map(move |(k, v)| format!("{path}.{k} = {}", number(*v))))
        .collect();
    if !deeper.is_empty() {
        let _ = writeln!(
            out,
            "# not written (a model file cannot set a value inside a part's instances or elements): {}",
            deeper.join(", ")
        );
    }
    write_body(m, "", &mut out);
    if let Some(s) = &m.simulation {
        let _ = writeln!(out, "\n[simulation]");
        if let Some(v) = &s.integrator {
            let _ = writeln!(out, "integrator = {}", quote(v));
        }
        for (k, v) in [("dt", s.dt), ("t_end", s.t_end), ("rate", s.rate)] {
            if let Some(v) = v {
                let _ = writeln!(out, "{k} = {}", number(v));
            }
        }
        if let Some(v) = &s.mode {
            let _ = writeln!(out, "mode = {}", quote(v));
        }
        for (k, v) in [("constraints", &s.constraints), ("start", &s.start)] {
            if let Some(v) = v {
                let _ = writeln!(out, "{k} = {}", quote(v));
            }
        }
        if let Some(n) = s.max_iterations {
            let _ = writeln!(out, "max_iterations = {n}");
        }
        if let Some(d) = s.decimation {
            let _ = writeln!(out, "decimation = {d}");
        }
        if !s.probes.is_empty() {
            let _ = writeln!(out, "probes = [{}]", s.probes.iter().map(|x| quote(x)).collect::<Vec<_>>().join(", "));
        }
        if let Some(c) = &s.columns {
            let _ = writeln!(out, "columns = [{}]", c.iter().map(|x| quote(x)).collect::<Vec<_>>().join(", "));
        }
    }
    out
}

/// Writes parameters, elements, bonds, links and subsystems under the table path `prefix`
/// (`""` at the top, `"subsystem."` inside the last `[[subsystem]]`, …).
fn write_body(m: &Model, prefix: &str, out: &mut String) {
    if !m.parameters.is_empty() {
        let _ = writeln!(out, "\n[{prefix}parameters]");
        for (k, v) in &m.parameters {
            if m.derived.iter().any(|(n, _)| n == k) {
                continue;
            }
            match m.parameter_info.get(k) {
                None => {
                    let _ = writeln!(out, "{} = {}", key(k), number(*v));
                }
                Some(info) => {
                    let mut parts = vec![format!("default = {}", number(*v))];
                    if let Some(u) = &info.unit {
                        parts.push(format!("unit = {}", quote(u)));
                    }
                    if let Some(d) = &info.doc {
                        parts.push(format!("doc = {}", quote(d)));
                    }
                    for (bound, b) in [("min", info.min), ("max", info.max)] {
                        if let Some(b) = b {
                            parts.push(format!("{bound} = {}", number(b)));
                        }
                    }
                    let _ = writeln!(out, "{} = {{ {} }}", key(k), parts.join(", "));
                }
            }
        }
        for (k, text) in &m.derived {
            let _ = writeln!(out, "{} = {}", key(k), quote(text));
        }
    }
    for r in &m.requirements {
        let _ = writeln!(out, "\n[[{prefix}require]]\ncondition = {}", quote(&r.condition));
        if let Some(message) = &r.message {
            let _ = writeln!(out, "message = {}", quote(message));
        }
    }
    for e in &m.elements {
        let _ = writeln!(out, "\n[[{prefix}element]]\nname = {}\ntype = {}", quote(&e.name), quote(&e.kind));
        // the values `Model::set` gave this element's fields, or this instance's parameters (its
        // `params`), written in; they live on the model read (`prefix` empty)
        let set = if prefix.is_empty() { m.overrides.get(e.name.as_str()) } else { None };
        let mut fields = std::borrow::Cow::Borrowed(&e.fields);
        if let Some(set) = set {
            let fields = fields.to_mut();
            if e.kind == "subsystem" {
                let mut params = match fields.get("params") {
                    Some(Value::Table(t)) => t.clone(),
                    _ => Default::default(),
                };
                params.extend(set.iter().map(|(k, v)| (k.clone(), Value::Number(*v))));
                fields.insert("params".into(), Value::Table(params));
            } else {
                for (k, v) in set {
                    fields.insert(k.as_str().into(), Value::Number(*v));
                }
            }
        }
        for (k, v) in fields.iter() {
            let _ = writeln!(out, "{} = {}", key(k), field(v, e.spans.tables.get(k.as_str())));
        }
    }
    for (table, list) in [("bond", &m.bonds), ("link", &m.links)] {
        for c in list {
            let _ = writeln!(out, "\n[[{prefix}{table}]]\nfrom = {}\nto = {}", quote(&c.from), quote(&c.to));
        }
    }
    for (name, sub) in &m.subsystems {
        let _ = writeln!(out, "\n[[{prefix}subsystem]]\nname = {}", quote(name));
        write_body(sub, &format!("{prefix}subsystem."), out);
    }
}
