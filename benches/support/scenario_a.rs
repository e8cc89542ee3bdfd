//! Scenario A's closed loop written by hand: the 1 kg mass, the controller's position, the tank
//! `H = s²/2`, the law of eqs. (7)–(11) evaluated continuously (at the step's midpoint, as the
//! library's continuous mode does), the driver `u = −F_c/s` (the gate stays open in scenario
//! A), the discrete gradient (the midpoint on this quadratic `H`) solved by Newton on a Jacobian
//! of forward differences, to the library's tolerance; the step is the increment of the converged
//! rate, as the library books it.

use std::time::{Duration, Instant};

const M: f64 = 1.0;
const K_CO: f64 = 100.0;
const B_O: f64 = 20.0;
const E_MAX: f64 = 6.0;
const P_CMAX: f64 = 4.0;
const TOL: f64 = 1e-12;

/// The state `[p, q, s]` at the start: at rest, the tank at 6 J.
pub fn start() -> [f64; 3] {
    [0.0, 0.0, (2.0 * 6.0f64).sqrt()]
}

/// The minimum-jerk reference 0 → 1 m in 0.5 s.
fn reference(t: f64) -> f64 {
    let tau = (t / 0.5).clamp(0.0, 1.0);
    tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau)
}

/// The force of eqs. (7)–(11) at position `x`, velocity `v`, reference `x_d`.
fn law(x: f64, v: f64, x_d: f64) -> f64 {
    let x_e = x_d - x;
    let kin2 = M * v * v;
    let e_room = 2.0 * E_MAX - kin2;
    let k_c = (if K_CO * x_e * x_e > e_room { e_room / (x_e * x_e) } else { K_CO }).clamp(0.0, K_CO);
    let b = if (k_c * x_e - B_O * v) * v > P_CMAX { (k_c * x_e * v - P_CMAX) / (v * v) } else { B_O };
    k_c * x_e - b * v
}

/// The rate at the midpoint of `y` and `y1`, at time `t_mid`.
fn rate(y: &[f64; 3], y1: &[f64; 3], t_mid: f64) -> [f64; 3] {
    let (p, q, s) = (0.5 * (y[0] + y1[0]), 0.5 * (y[1] + y1[1]), 0.5 * (y[2] + y1[2]));
    let v = p / M;
    let f_c = law(q, v, reference(t_mid));
    let u = -f_c / s;
    [-u * s, v, u * v]
}

/// One discrete-gradient step from `y` at `t` (the last step's rate is Newton's first guess).
pub fn step(y: &mut [f64; 3], t: f64, h: f64) {
    let t_mid = t + 0.5 * h;
    let residual = |y1: &[f64; 3]| -> [f64; 3] {
        let f = rate(y, y1, t_mid);
        [y1[0] - y[0] - h * f[0], y1[1] - y[1] - h * f[1], y1[2] - y[2] - h * f[2]]
    };
    let mut y1 = *y;
    for _ in 0..50 {
        let r = residual(&y1);
        let scale = y1.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        if r.iter().fold(0.0f64, |m, v| m.max(v.abs())) <= TOL * scale {
            break;
        }
        // the Jacobian by forward differences, column by column
        let mut jac = [[0.0f64; 3]; 3];
        for j in 0..3 {
            let d = 1e-7 * y1[j].abs().max(1.0);
            let mut yp = y1;
            yp[j] += d;
            let rp = residual(&yp);
            for i in 0..3 {
                jac[i][j] = (rp[i] - r[i]) / d;
            }
        }
        let dx = solve3(jac, r);
        for i in 0..3 {
            y1[i] -= dx[i];
        }
    }
    let f = rate(y, &y1, t_mid);
    for i in 0..3 {
        y[i] += h * f[i];
    }
}

/// `a x = b` by Cramer's rule (a 3 × 3 Newton matrix, well conditioned: `I` plus `h` times a rate).
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&a);
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for i in 0..3 {
            m[i][k] = b[i];
        }
        *xk = det(&m) / d;
    }
    x
}

/// Times `iters` steps at `h` in runs of `restart` steps from the start.
pub fn time(h: f64, restart: u64, iters: u64) -> Duration {
    let (mut total, mut left) = (Duration::ZERO, iters);
    while left > 0 {
        let chunk = left.min(restart);
        let mut y = start();
        let begin = Instant::now();
        for k in 0..chunk {
            step(&mut y, k as f64 * h, h);
        }
        total += begin.elapsed();
        std::hint::black_box(y);
        left -= chunk;
    }
    total
}
