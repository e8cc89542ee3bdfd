//! The 2-link arm's closed-form `M(q)` and potential, and the checks of a chain's links.
//! (Random trees against independent computations: `tests/it/arms.rs`.)

use std::sync::Arc;

use super::chain::{Chain, IDENTITY};
use super::energy::ArmEnergy;

#[test]
fn the_planar_two_link_mass_matrix_is_the_closed_form() {
    let (m, l, lc, i) = (1.0, 0.5, 0.25, 1.0 * 0.25 / 12.0);
    let names = ["q1".to_owned(), "q2".to_owned()];
    let mut c = Chain::planar(&names, &[l, l], &[m, m], &[lc, lc], &[i, i]);
    c.validate().unwrap();
    let e = ArmEnergy::new(Arc::new(c));
    let (a, b, d) = (m * lc * lc + i + m * (l * l + lc * lc) + i, m * l * lc, m * lc * lc + i);
    for q2 in [-2.0, 0.0, 0.5, 1.7] {
        let mm = e.mass_matrix(&[0.3, q2]);
        let want = [a + 2.0 * b * q2.cos(), d + b * q2.cos(), d + b * q2.cos(), d];
        for (x, y) in mm.iter().zip(want) {
            assert!((x - y).abs() < 1e-14, "{mm:?} vs {want:?}");
        }
    }
    // the potential: both centres of mass's heights
    let (t, v) = e.kinetic_and_potential(&[0.3, 0.5, 0.0, 0.0]).unwrap();
    let h = m * lc * 0.3f64.sin() + m * (l * 0.3f64.sin() + lc * 0.8f64.sin());
    assert_eq!(t, 0.0);
    assert!((v - 9.81 * h).abs() < 1e-14, "{v}");
}

#[test]
fn unphysical_links_are_refused_with_their_name() {
    let names = ["a".to_owned()];
    let mut c = Chain::planar(&names, &[1.0], &[1.0], &[0.5], &[0.1]);
    c.joints[0].link.mass = 0.0;
    assert!(c.validate().unwrap_err().contains("link 'link1' has mass 0"), "mass");
    let mut c = Chain::planar(&names, &[1.0], &[1.0], &[0.5], &[0.1]);
    c.joints[0].link.inertia = [[0.1, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 0.3]];
    assert!(c.validate().unwrap_err().contains("triangle inequality"), "triangle");
    c.joints[0].link.inertia = [[0.1, 0.2, 0.0], [0.2, 0.1, 0.0], [0.0, 0.0, 0.1]];
    assert!(c.validate().unwrap_err().contains("not positive semi-definite"), "definite");
    c.joints[0].link.inertia = IDENTITY;
    c.joints[0].axis = [0.0; 3];
    assert!(c.validate().unwrap_err().contains("axis"), "axis");
}
