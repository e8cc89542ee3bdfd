//! `phs generate`: a model's step as a Rust module with no dependency (phs-codegen).

use std::io::Write;
use std::path::{Path, PathBuf};

use phs_solvers::Method;

use crate::args::SimArgs;
use crate::error::{CliError, io, path_error};
use crate::files::OutputFile;
use crate::run::{inputs_of, load, options};

pub(crate) fn generate(path: &Path, a: &SimArgs, file: Option<PathBuf>, out: &mut dyn Write) -> Result<(), CliError> {
    let (model, sys) = load(path, a)?;
    let opts = options(&model, a)?;
    if opts.method != Method::DiscreteGradient {
        let message = format!(
            "generated code steps with the discrete gradient, and the run asks for {}: leave `integrator` out or \
             set it to discrete-gradient",
            opts.method
        );
        return Err(match model.simulation_diag("integrator", &message) {
            Some(d) if a.integrator.is_none() => CliError::Model(Box::new(d)),
            _ => CliError::Usage(message),
        });
    }
    if let Some(p) = &file {
        crate::files::check_outputs(&[("--out", p)], &inputs_of(&model, path)).map_err(CliError::Usage)?;
    }
    let name = path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    let mut o = phs_codegen::Options::new(opts.dt, &format!("`{name}`"));
    o.tolerance = opts.newton_tolerance;
    o.max_iterations = opts.max_iterations;
    let text = phs_codegen::generate(&sys, &o).map_err(|e| match &e.element {
        Some(el) => {
            CliError::Model(Box::new(model.element_diag(el, format!("cannot generate code for '{el}': {}", e.message))))
        }
        None => CliError::Usage(format!("cannot generate code for {}: {}", path.display(), e.message)),
    })?;
    match file {
        Some(p) => {
            let f = OutputFile::create(&p).map_err(|e| path_error("--out", &p, &e))?;
            f.writer()
                .and_then(|mut w| w.write_all(text.as_bytes()).and_then(|()| w.flush()))
                .and_then(|()| f.commit())
                .map_err(|e| path_error("--out", &p, &e))
        }
        None => out.write_all(text.as_bytes()).map_err(io),
    }
}
