//! Any text as an expression in one or several variables: a positioned error or an expression
//! that evaluates (to a number or NaN), never a panic.
#![no_main]

use std::collections::BTreeMap;

use libfuzzer_sys::fuzz_target;
use phs_elements::Expression;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let params = BTreeMap::from([("k".to_owned(), 2.0), ("b".to_owned(), 0.5)]);
    match Expression::parse(text, "q", &params) {
        Ok(e) => {
            let _ = e.eval(0.3);
            let _ = e.eval(-1e300);
        }
        Err(err) => {
            assert!(err.column >= 1);
            let _ = err.to_string();
        }
    }
    if let Ok(e) = Expression::parse_multi(text, &["x", "v"], &params) {
        let _ = e.eval_values(&[1.0, -2.0]);
        let _ = e.eval_values(&[]);
    }
});
