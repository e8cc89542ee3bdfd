//! `phs types`: every element type's fields, ports, signals and states.

use std::io::Write;

use phs_model::did_you_mean;

use crate::error::{CliError, io};

pub(crate) fn types(name: Option<&str>, out: &mut dyn Write) -> Result<(), CliError> {
    match name {
        None => {
            let w = phs_model::types::all().map(|t| t.name.len()).max().unwrap_or(1);
            for t in phs_model::types::all() {
                writeln!(out, "{:<w$}  {}", t.name, t.summary).map_err(io)?;
            }
            writeln!(out, "\n`phs types NAME` gives a type's fields, ports, signals and states.").map_err(io)?;
        }
        Some(n) => {
            let Some(t) = phs_model::types::find(n) else {
                let hint = did_you_mean(n, phs_model::types::all().map(|t| t.name));
                return Err(CliError::Usage(format!("no element type '{n}'{hint}; `phs types` lists them")));
            };
            write!(out, "{}", phs_model::types::describe(t)).map_err(io)?;
        }
    }
    Ok(())
}
