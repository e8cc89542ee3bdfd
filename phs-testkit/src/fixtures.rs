//! Model-file fixtures shared by the tests of every crate, each written once.
//!
//! Each fixture is a macro expanding to a string literal (exported at the crate's root), so
//! that a test can extend it at compile time (`concat!(phs_testkit::mass_on_junction!(), "…")`)
//! and keep `const` fixtures whose line and column numbers its assertions (and the golden
//! files) pin. Changing a fixture moves those positions: rerun the golden tests with
//! `PHS_BLESS=1` and review the diff.

/// The smallest valid model: a mass (`m = 1`, state `mass.p`) on a 1-junction `v`. Twelve
/// lines; the last ends with a newline.
#[macro_export]
macro_rules! mass_on_junction {
    () => {
        "[[element]]\nname = \"v\"\ntype = \"1\"\n\n[[element]]\nname = \"mass\"\ntype = \"mass\"\nmass = 1.0\n\n\
         [[bond]]\nfrom = \"v\"\nto = \"mass\"\n"
    };
}

/// The energy tank's computational unit, the paper's eqs. (7)–(10) (Tadele et al. 2014), as the
/// `locals` of an `expression_block` with inputs `x`, `v`, `x_d` and parameters `m`, `E_max`:
/// the tracking error, `m ẋ²` and the energy room `2 E_max − m ẋ²`.
#[macro_export]
macro_rules! tank_law_locals {
    () => {
        r#"locals = { x_e = "x_d - x", kin2 = "m*v*v", e_room = "2*E_max - kin2" }"#
    };
}

/// The outputs `k_c` (8), `b` (10) and `F_c` (11) of the tank law over [`tank_law_locals`], in
/// the order they are computed (parameters `k_co`, `b_o`, `P_cmax`), without the closing
/// brace: a test appends its further outputs and `}`.
#[macro_export]
macro_rules! tank_law_outputs {
    () => {
        r#"outputs = { k_c = "clamp(if(k_co*x_e*x_e > e_room, e_room/(x_e*x_e), k_co), 0, k_co)", b = "if((k_c*x_e - b_o*v)*v > P_cmax, (k_c*x_e*v - P_cmax)/(v*v), b_o)", F_c = "k_c*x_e - b*v""#
    };
}
