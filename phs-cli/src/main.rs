//! `phs check | simulate | audit | graph MODEL`: see `phs --help`.

fn main() -> std::process::ExitCode {
    phs_cli::main()
}
