//! Storages over several states (issue 26): fields whose energy couples every state, checked
//! against references computed here independently: Hamilton's equations written out by hand
//! and integrated by RK4 at a step 100× finer (the cart–pendulum, the double pendulum), and the
//! closed-form solution of a linear ODE (the coupled coils). Every run balances per step to
//! round-off of its energy scale; Newton's iteration counts are pinned.

use std::path::PathBuf;

use phs::solvers::{Method, SimulationResult, assert_power_balance};

use crate::support::{at_times, col, rk4, run};

/// The cart–pendulum's Hamilton equations, by hand: `ẋ = ∂H/∂p`, `ṗ = −∂H/∂q` for
/// `H = N/(2D) + ½ k x² + m g l (1 − cos θ)`, `N = m l² p_x² − 2 m l cos θ p_x p_θ + (M+m) p_θ²`,
/// `D = (M+m) m l² − (m l cos θ)²`.
fn cart_pendulum(s: &[f64; 4]) -> [f64; 4] {
    let (big_m, m, l, k, g) = (1.0, 0.5, 0.6, 10.0, 9.81);
    let [x, th, px, pt] = *s;
    let (c, sn) = (th.cos(), th.sin());
    let d = (big_m + m) * m * l * l - (m * l * c).powi(2);
    let n = m * l * l * px * px - 2.0 * m * l * c * px * pt + (big_m + m) * pt * pt;
    let dn = 2.0 * m * l * sn * px * pt;
    let dd = 2.0 * (m * l).powi(2) * c * sn;
    let dt_dth = (dn * d - n * dd) / (2.0 * d * d);
    [
        (m * l * l * px - m * l * c * pt) / d,
        (-m * l * c * px + (big_m + m) * pt) / d,
        -k * x,
        -(dt_dth + m * g * l * sn),
    ]
}

/// The double pendulum's, with absolute angles: `T = N/(2D)`, `N = m₂ l₂² p₁² + (m₁+m₂) l₁² p₂²
/// − 2 m₂ l₁ l₂ cos(θ₁−θ₂) p₁ p₂`, `D = m₂ l₁² l₂² (m₁ + m₂ sin²(θ₁−θ₂))`.
fn double_pendulum(s: &[f64; 4]) -> [f64; 4] {
    let (m1, m2, l1, l2, g) = (1.0, 2.0, 1.0, 0.5, 9.81);
    let [t1, t2, p1, p2] = *s;
    let (c, sn) = ((t1 - t2).cos(), (t1 - t2).sin());
    let d = m2 * l1 * l1 * l2 * l2 * (m1 + m2 * sn * sn);
    let n = m2 * l2 * l2 * p1 * p1 + (m1 + m2) * l1 * l1 * p2 * p2 - 2.0 * m2 * l1 * l2 * c * p1 * p2;
    // ∂/∂θ₁ of N and D (∂/∂θ₂ is the negative of each)
    let dn = 2.0 * m2 * l1 * l2 * sn * p1 * p2;
    let dd = m2 * l1 * l1 * l2 * l2 * 2.0 * m2 * sn * c;
    let dt = (dn * d - n * dd) / (2.0 * d * d);
    [
        (m2 * l2 * l2 * p1 - m2 * l1 * l2 * c * p2) / d,
        ((m1 + m2) * l1 * l1 * p2 - m2 * l1 * l2 * c * p1) / d,
        -(dt + (m1 + m2) * g * l1 * t1.sin()),
        -(-dt + m2 * g * l2 * t2.sin()),
    ]
}

#[test]
fn the_cart_pendulum_follows_hamiltons_equations_and_keeps_its_energy() {
    let times = [1.0, 5.0, 10.0];
    let r = run("cart_pendulum.toml", Method::DiscreteGradient, 1e-3, 10.0);
    assert_power_balance(&r, 1e-12);
    let reference = rk4(cart_pendulum, [0.1, 1.0, 0.0, 0.0], 10.0, 100_000, &times);
    let got = at_times(&r, ["body.x", "body.theta"], &times);
    for ((t, g), e) in times.iter().zip(&got).zip(&reference) {
        let err = (g[0] - e[0]).abs().max((g[1] - e[1]).abs());
        // second order at dt = 1 ms: the error grows with the phase error, about 1e-3 at 10 s
        assert!(err < 5e-3, "t = {t}: x, θ = {g:?}, reference {:?} (error {err:e})", &e[..2]);
    }
    let h = col(&r, "H");
    let drift = h.iter().map(|v| (v - h[0]).abs()).fold(0.0, f64::max);
    assert!(drift < 1e-11 * h[0], "energy drift {drift:e} J over 10 s of {} J", h[0]);
    // Newton on the midpoint Hessian of the whole field (not the exact Jacobian of Gonzalez's
    // discrete gradient): pinned, about three iterations a step
    let per_step = r.stats.newton_iterations as f64 / r.stats.steps as f64;
    assert!((2.0..=4.0).contains(&per_step), "{per_step} Newton iterations per step");
    // the junctions' flows are the velocities ∂H/∂p
    let (px, pt, th) = (col(&r, "body.p_x"), col(&r, "body.p_theta"), col(&r, "body.theta"));
    let v = col(&r, "cart.flow");
    for k in [0, 500, 10_000] {
        let f = cart_pendulum(&[0.0, th[k], px[k], pt[k]]);
        assert!((v[k] - f[0]).abs() < 1e-12, "cart speed at row {k}: {} vs {}", v[k], f[0]);
    }
}

#[test]
fn the_double_pendulum_agrees_with_a_fine_reference_over_two_seconds() {
    let times = [0.5, 1.0, 2.0];
    let reference = rk4(double_pendulum, [1.2, -0.4, 0.0, 0.0], 2.0, 200_000, &times);
    let r = run("double_pendulum.toml", Method::DiscreteGradient, 1e-3, 2.0);
    assert_power_balance(&r, 1e-12);
    let got = at_times(&r, ["arm.theta1", "arm.theta2"], &times);
    for ((t, g), e) in times.iter().zip(&got).zip(&reference) {
        let err = (g[0] - e[0]).abs().max((g[1] - e[1]).abs());
        assert!(err < 2e-2, "t = {t}: θ = {g:?}, reference {:?} (error {err:e})", &e[..2]);
    }
}

/// The currents of two RL loops coupled by a mutual inductance, `L di/dt = v − R i` with
/// `v = (1, 0)` V from 0 and `R = I` Ω: `i(t) = (I − exp(−L⁻¹ t)) v`, the matrix exponential by
/// the eigen-decomposition of the symmetric `L⁻¹`.
fn coil_currents(t: f64) -> [f64; 2] {
    let (l1, l2, m): (f64, f64, f64) = (1e-3, 4e-3, 1.5e-3);
    let det = l1 * l2 - m * m;
    let a = [[l2 / det, -m / det], [-m / det, l1 / det]];
    let (tr, dt) = (a[0][0] + a[1][1], a[0][0] * a[1][1] - a[0][1] * a[1][0]);
    let disc = (tr * tr / 4.0 - dt).sqrt();
    let lam = [tr / 2.0 + disc, tr / 2.0 - disc];
    // eigenvectors of a symmetric 2×2: (a01, λ − a00), normalised
    let vecs: Vec<[f64; 2]> = lam
        .iter()
        .map(|&l| {
            let v = [a[0][1], l - a[0][0]];
            let n = (v[0] * v[0] + v[1] * v[1]).sqrt();
            [v[0] / n, v[1] / n]
        })
        .collect();
    // (I − Σ e^{−λt} v vᵀ) e₁
    let mut i = [1.0, 0.0];
    for (l, v) in lam.iter().zip(&vecs) {
        let e = (-l * t).exp();
        i[0] -= e * v[0] * v[0];
        i[1] -= e * v[1] * v[0];
    }
    i
}

#[test]
fn coupled_coils_carry_the_currents_of_the_closed_form() {
    let r = run("coupled_coils.toml", Method::DiscreteGradient, 1e-5, 0.02);
    assert_power_balance(&r, 1e-12);
    let (t, i1, i2) = (col(&r, "t"), col(&r, "i1.flow"), col(&r, "i2.flow"));
    let mut worst = 0.0f64;
    for k in (0..t.len()).step_by(50) {
        let e = coil_currents(t[k]);
        worst = worst.max((i1[k] - e[0]).abs()).max((i2[k] - e[1]).abs());
    }
    // second order at dt = 1e-5 s against time constants of 0.38 ms and 4.6 ms
    assert!(worst < 1e-4, "max current error {worst:e} A");
    // the mutual coupling pulls loop 2 the other way first
    assert!(i2.iter().copied().fold(0.0, f64::min) < -0.1);
}

/// The release-only table of the fields chapter: each method's error against the RK4
/// reference and its energy drift, on the double pendulum and the cart–pendulum.
const FIELDS_TABLE: &str = "book/src/measured/fields.md";

#[test]
#[ignore = "10⁵ steps per run and RK4 at 10 µs: run in release (`cargo test --release -- --ignored`)"]
fn the_methods_on_fields_error_and_drift_table() {
    let drift = |r: &SimulationResult| {
        let h = col(r, "H");
        h.iter().map(|v| (v - h[0]).abs()).fold(0.0, f64::max) / h[0]
    };
    let mut table = String::from(
        "| model | method | dt | max angle error at the compared times (rad) | max relative energy drift over the long run |\n|---|---|---:|---:|---:|\n",
    );
    // (file, the two compared columns, compared until, the long run, the compared times)
    type Case<'a> = (&'a str, [&'a str; 2], f64, f64, &'a [f64]);
    let cases: [Case<'_>; 2] = [
        ("double_pendulum.toml", ["arm.theta1", "arm.theta2"], 2.0, 100.0, &[0.5, 1.0, 2.0]),
        ("cart_pendulum.toml", ["body.x", "body.theta"], 10.0, 100.0, &[1.0, 5.0, 10.0]),
    ];
    for (file, names, t_cmp, t_long, times) in cases {
        let f: fn(&[f64; 4]) -> [f64; 4] = if file.starts_with("double") { double_pendulum } else { cart_pendulum };
        let x0 = if file.starts_with("double") { [1.2, -0.4, 0.0, 0.0] } else { [0.1, 1.0, 0.0, 0.0] };
        let reference = rk4(f, x0, t_cmp, (t_cmp * 1e5) as usize, times);
        for (method, dt) in [
            (Method::DiscreteGradient, 1e-3),
            (Method::DiscreteGradient, 1e-4),
            (Method::DiscreteGradient4, 1e-3),
            (Method::DiscreteGradient4, 1e-4),
            (Method::Midpoint, 1e-3),
            (Method::Gauss2, 1e-3),
        ] {
            let r = run(file, method, dt, t_cmp);
            let got = at_times(&r, names, times);
            let err = got
                .iter()
                .zip(&reference)
                .map(|(g, e)| (g[0] - e[0]).abs().max((g[1] - e[1]).abs()))
                .fold(0.0, f64::max);
            let long = if dt >= 1e-3 {
                format!("{:.1e} ({t_long} s)", drift(&run(file, method, dt, t_long)))
            } else {
                "–".into()
            };
            table.push_str(&format!("| `{file}` | `{method}` | {dt:e} | {err:.2e} | {long} |\n"));
            if matches!(method, Method::DiscreteGradient | Method::DiscreteGradient4) {
                assert_power_balance(&r, 1e-12);
            }
        }
    }
    eprintln!("{table}");
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(FIELDS_TABLE);
    if std::env::var_os("PHS_BLESS").is_some() {
        std::fs::write(&path, &table).unwrap();
    }
    let committed = std::fs::read_to_string(&path).expect("the table (run with PHS_BLESS=1 to write it)");
    assert_eq!(committed, table, "{FIELDS_TABLE} is out of date: rerun with PHS_BLESS=1");
}
