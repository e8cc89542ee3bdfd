//! Parameters as a model uses them: the derived ones (`I = "m*l^2"`) computed from the others
//! in dependency order, and [`Model::param`], the value a parameter of the model, of a part
//! instance or of an element has as the build would use it.

use std::collections::BTreeMap;

use crate::{Model, Value};

impl Model {
    /// The value a parameter has in this model as it would be built: `NAME` for the model's
    /// own, `PART.NAME` (any depth) for a part instance's (set with `--set`, by the instance's
    /// `params`, or its default), `ELEMENT.FIELD` for an element's numeric field; derived
    /// parameters computed from the current values. A test reads the limits it checks from
    /// here instead of writing them down twice. `None` for a name that is not there.
    pub fn param(&self, name: &str) -> Option<f64> {
        let scope = self.with_derived(self.parameters.clone()).ok()?;
        let Some((path, param)) = name.rsplit_once('.') else { return scope.get(name).copied() };
        let mut def: &Model = self;
        let mut scope = scope;
        let mut at = String::new();
        for inst in path.split('.') {
            at = if at.is_empty() { inst.to_owned() } else { format!("{at}.{inst}") };
            let el = def.elements.iter().find(|e| e.name == inst)?;
            let value_of = |v: &Value, scope: &BTreeMap<String, f64>| match v {
                Value::Number(x) => Some(*x),
                Value::Text(t) => scope
                    .get(t)
                    .copied()
                    .or_else(|| phs_elements::Expression::parse_multi(t, &[], scope).ok().map(|e| e.eval_values(&[]))),
                _ => None,
            };
            if el.kind != "subsystem" {
                // an element's field (the last step)
                if at != path {
                    return None;
                }
                if let Some(v) = self.overrides.get(path).and_then(|o| o.get(param)) {
                    return Some(*v);
                }
                return el.fields.get(param).and_then(|v| value_of(v, &scope));
            }
            let Some(Value::Text(of)) = el.fields.get("of") else { return None };
            let next = def.subsystems.iter().find(|(n, _)| n == of).map(|(_, d)| d.as_ref())?;
            // the part's scope, as the build forms it
            let mut inner: BTreeMap<String, f64> = next.parameters.clone();
            if let Some(Value::Table(t)) = el.fields.get("params") {
                for (k, v) in t {
                    inner.insert(k.clone(), value_of(v, &scope)?);
                }
            }
            if let Some(set) = self.overrides.get(&at) {
                inner.extend(set.iter().map(|(k, v)| (k.clone(), *v)));
            }
            scope = next.with_derived(inner).ok()?;
            def = next;
        }
        scope.get(param).copied()
    }

    /// `scope` with this model's derived parameters ([`derived`](Self::derived)) computed from
    /// it, in dependency order; an error names the parameter and says why.
    pub(crate) fn with_derived(
        &self,
        mut scope: BTreeMap<String, f64>,
    ) -> Result<BTreeMap<String, f64>, (String, String)> {
        if self.derived.is_empty() {
            return Ok(scope);
        }
        for (name, _) in &self.derived {
            scope.remove(name);
        }
        let mut remaining: Vec<&(String, String)> = self.derived.iter().collect();
        while !remaining.is_empty() {
            let before = remaining.len();
            let mut failed = Vec::new();
            for (name, text) in remaining {
                match phs_elements::Expression::parse_multi(text, &[], &scope) {
                    Ok(e) => {
                        let v = e.eval_values(&[]);
                        if !v.is_finite() {
                            return Err((name.clone(), format!("{name} = \"{text}\" is {v}, not a finite number")));
                        }
                        scope.insert(name.clone(), v);
                    }
                    Err(_) => failed.push((name, text)),
                }
            }
            if let Some(&(name, text)) = failed.first()
                && failed.len() == before
            {
                // no progress: an unknown name or a loop; say which, from the first
                let others: Vec<&str> =
                    failed.iter().map(|(n, _)| n.as_str()).filter(|n| *n != name && text.contains(*n)).collect();
                if !others.is_empty() {
                    let all: Vec<&str> = failed.iter().map(|(n, _)| n.as_str()).collect();
                    return Err((
                        name.clone(),
                        format!(
                            "parameter {name} = \"{text}\" reads {}: the derived parameters {} depend on each other in a loop",
                            others.join(", "),
                            all.join(", ")
                        ),
                    ));
                }
                let why = phs_elements::Expression::parse_multi(text, &[], &scope)
                    .err()
                    .map_or_else(String::new, |e| e.to_string());
                return Err((name.clone(), format!("parameter {name} = \"{text}\": {why}")));
            }
            remaining = self.derived.iter().filter(|(n, _)| failed.iter().any(|(f, _)| *f == n)).collect();
        }
        Ok(scope)
    }
}
