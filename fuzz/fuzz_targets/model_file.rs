//! Any text as a model file: parsing, building and compiling return a located diagnostic or a
//! system, never panic; the diagnostic renders.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    match phs_model::Model::from_toml(text, "fuzz.toml").and_then(|m| {
        m.simulation_options()?;
        m.compile()
    }) {
        Ok(sys) => {
            let _ = sys.matrices_at_initial();
        }
        Err(d) => {
            assert!(d.line >= 1 && d.column >= 1);
            let _ = d.to_string();
        }
    }
});
