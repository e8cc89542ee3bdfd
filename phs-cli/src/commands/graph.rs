//! `phs graph`: the bond graph as SVG (with causal strokes) or Graphviz DOT.

use std::io::Write;
use std::path::{Path, PathBuf};

use phs_model::Model;

use crate::args::GraphFormat;
use crate::error::{CliError, io, path_error};
use crate::files::OutputFile;
use crate::run::inputs_of;

/// The paths of the parts of `g`, recursively (`ctrl`, `ctrl.inner`).
pub(crate) fn part_paths(g: &phs_core::BondGraph, prefix: &str, out: &mut Vec<String>) {
    for (_, name, el) in g.elements() {
        if let phs_core::ElementKind::Subsystem(sub) = &el.kind {
            let path = format!("{prefix}{name}");
            out.push(path.clone());
            part_paths(sub, &format!("{path}."), out);
        }
    }
}

pub(crate) fn graph(
    path: &Path,
    file: Option<PathBuf>,
    format: Option<GraphFormat>,
    opts: phs_draw::DrawOptions,
    out: &mut dyn Write,
) -> Result<(), CliError> {
    let model = Model::from_file(path)?;
    if let Some(p) = &file {
        crate::files::check_outputs(&[("--out", p)], &inputs_of(&model, path)).map_err(CliError::Usage)?;
    }
    let target = file.as_deref().map(|p| OutputFile::create(p).map_err(|e| path_error("--out", p, &e))).transpose()?;
    let g = model.graph()?;
    if let phs_draw::Expand::Only(names) = &opts.expand {
        for n in names {
            if g.subsystem_at(n).is_none() {
                let mut parts = Vec::new();
                part_paths(&g, "", &mut parts);
                let known = if parts.is_empty() {
                    "it has none".to_owned()
                } else {
                    format!("its parts: {}", parts.join(", "))
                };
                return Err(CliError::Usage(format!("--expand: '{n}' is not a part of the model ({known})")));
            }
        }
    }
    // boxes show the model file's type (`energy_tank_controller`, `gain`)
    let opts = opts.with_types_of(&model, &g);
    let causality = match phs_core::causality(&g) {
        Ok(c) => {
            for p in &c.problems {
                eprintln!("warning: {} (drawn in red)", p.error);
            }
            for p in &c.dependent {
                let by = p.involved.first().map_or(String::new(), |f| format!(" (fixed by '{f}')"));
                eprintln!(
                    "note: '{}' is in derivative causality{by}: it compiles to a constraint with a multiplier",
                    p.culprit
                );
            }
            Some(c)
        }
        Err(e) => {
            eprintln!("warning: no causal strokes: {e}");
            None
        }
    };
    let svg = match format {
        Some(f) => f == GraphFormat::Svg,
        None => file.as_ref().is_some_and(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg"))),
    };
    let title = model.name.as_deref().unwrap_or("model");
    let s = if svg {
        phs_draw::svg(title, &g, causality.as_ref(), &opts)
    } else {
        phs_draw::dot(title, &g, causality.as_ref(), &opts)
    };
    match target {
        Some(f) => {
            let p = f.path().to_owned();
            f.writer()
                .and_then(|mut w| w.write_all(s.as_bytes()).and_then(|()| w.flush()))
                .and_then(|()| f.commit())
                .map_err(|e| path_error("--out", &p, &e))?
        }
        None => out.write_all(s.as_bytes()).map_err(io)?,
    }
    Ok(())
}
