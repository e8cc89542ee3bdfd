//! The storages' own laws against their closed forms and finite differences.
use super::*;

#[test]
fn pendulum_gravity_is_m_g_l_one_minus_cos_with_its_derivatives() {
    let p = PendulumGravity::new(2.0, 0.5);
    let mgl = 2.0 * 9.81 * 0.5;
    for q in [-3.0, -1.0, -1e-4, 0.0, 0.3, 1.0, std::f64::consts::PI, 5.0] {
        let h = p.energy(q);
        assert!((h - mgl * (1.0 - f64::cos(q))).abs() <= 1e-14 * mgl, "H({q}) = {h}");
        assert!(h >= 0.0, "bounded below by 0: H({q}) = {h}");
        let d = 1e-6;
        let fd = (p.energy(q + d) - p.energy(q - d)) / (2.0 * d);
        assert!((p.gradient(q) - fd).abs() < 1e-8, "∂H/∂q at {q}: {} against {fd}", p.gradient(q));
        let fd2 = (p.gradient(q + d) - p.gradient(q - d)) / (2.0 * d);
        assert!((p.hessian(q) - fd2).abs() < 1e-8, "∂²H/∂q² at {q}: {} against {fd2}", p.hessian(q));
    }
    assert!((p.energy(std::f64::consts::PI) - 2.0 * mgl).abs() < 1e-13);
    // near the bottom the half-angle form keeps every digit: H ≈ m g l q²/2
    assert!((p.energy(1e-9) / (0.5 * mgl * 1e-18) - 1.0).abs() < 1e-12);
}

#[test]
fn pendulum_gravity_refuses_a_negative_mass_or_length_and_a_non_finite_g() {
    assert_eq!(PendulumGravity::new(-1.0, 1.0).validate().unwrap_err().field.as_deref(), Some("mass"));
    assert_eq!(PendulumGravity::new(1.0, -1.0).validate().unwrap_err().field.as_deref(), Some("length"));
    let v = PendulumGravity::new(1.0, 1.0).with_gravity(f64::NAN).validate().unwrap_err();
    assert_eq!(v.field.as_deref(), Some("gravity"));
    assert!(PendulumGravity::new(1.0, 1.0).with_gravity(0.0).validate().is_ok());
}
