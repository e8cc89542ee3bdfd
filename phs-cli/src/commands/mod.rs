//! One file per subcommand of `phs`.

pub(crate) mod audit;
pub(crate) mod check;
pub(crate) mod generate;
pub(crate) mod graph;
pub(crate) mod replay;
pub(crate) mod safety;
pub(crate) mod simulate;
pub(crate) mod sweep;
pub(crate) mod types;
