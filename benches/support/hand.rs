//! The discrete-gradient step written by hand, for a system of two coordinates and their
//! momenta (the fields and arms benches compare the library with it).

/// The relative residual the library's discrete gradient stops at on a field (a hundredth of
/// its default tolerance).
pub const TOL: f64 = 1e-14;

/// Gonzalez's discrete gradient step for `ẋ = J ∇H` of two coordinates and their momenta,
/// `J = [[0, I], [−I, 0]]`, by Newton on `I − h/2 J ∇²H(x̄)` refreshed at every iteration, as
/// the library does, stopping at the library's tolerance on a field ([`TOL`]): the step a user
/// would write by hand.
pub struct HandWritten {
    energy: fn(&[f64]) -> f64,
    gradient: fn(&[f64], &mut [f64]),
    hessian: fn(&[f64], &mut [f64]),
    dt: f64,
    z: [f64; 4],
    g: [f64; 4],
    hess: [f64; 16],
}

impl HandWritten {
    /// The step of `H` (its closed-form energy, gradient and Hessian) at `dt`.
    pub fn new(
        energy: fn(&[f64]) -> f64,
        gradient: fn(&[f64], &mut [f64]),
        hessian: fn(&[f64], &mut [f64]),
        dt: f64,
    ) -> Self {
        Self { energy, gradient, hessian, dt, z: [0.0; 4], g: [0.0; 4], hess: [0.0; 16] }
    }

    fn discrete_gradient(&mut self, x: &[f64; 4], x1: &[f64; 4], h_x: f64) {
        let xbar: [f64; 4] = std::array::from_fn(|i| 0.5 * (x[i] + x1[i]));
        (self.gradient)(&xbar, &mut self.g);
        let d: [f64; 4] = std::array::from_fn(|i| x1[i] - x[i]);
        let dd: f64 = d.iter().map(|v| v * v).sum();
        let scale = x.iter().chain(x1).fold(1.0f64, |m, v| m.max(v.abs()));
        if dd.sqrt() > 6.055454452393343e-6 * scale {
            let dot: f64 = self.g.iter().zip(&d).map(|(a, b)| a * b).sum();
            let c = ((self.energy)(x1) - h_x - dot) / dd;
            for i in 0..4 {
                self.z[i] = self.g[i] + c * d[i];
            }
        } else {
            self.z = self.g;
        }
    }

    /// Times `iters` steps from `x0`, in runs of at most `restart` steps (as
    /// `support::time_library` does for the library).
    pub fn time(&mut self, x0: &[f64; 4], restart: u64, iters: u64) -> std::time::Duration {
        let (mut total, mut left) = (std::time::Duration::ZERO, iters);
        while left > 0 {
            let chunk = left.min(restart);
            let mut y = *x0;
            let start = std::time::Instant::now();
            for _ in 0..chunk {
                self.step(&mut y);
            }
            total += start.elapsed();
            left -= chunk;
        }
        total
    }

    /// One step from `x`.
    pub fn step(&mut self, x: &mut [f64; 4]) {
        let h_x = (self.energy)(x);
        let mut x1 = *x;
        loop {
            self.discrete_gradient(x, &x1, h_x);
            let f = [self.z[2], self.z[3], -self.z[0], -self.z[1]];
            let r: [f64; 4] = std::array::from_fn(|i| x1[i] - x[i] - self.dt * f[i]);
            let norm = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let scale = x.iter().chain(&x1).fold(0.0f64, |m, v| m.max(v.abs()));
            if norm <= TOL * scale {
                // the increment from the converged discrete gradient, as the library books it
                for i in 0..4 {
                    x[i] += self.dt * f[i];
                }
                return;
            }
            // M = I − h/2 J ∇²H(x̄)
            let xbar: [f64; 4] = std::array::from_fn(|i| 0.5 * (x[i] + x1[i]));
            (self.hessian)(&xbar, &mut self.hess);
            let mut m = [[0.0f64; 5]; 4];
            for i in 0..4 {
                for j in 0..4 {
                    // (J ∇²H)_ij: rows 0,1 take rows 2,3 of ∇²H; rows 2,3 minus rows 0,1
                    let jh = if i < 2 { self.hess[(i + 2) + 4 * j] } else { -self.hess[(i - 2) + 4 * j] };
                    m[i][j] = f64::from(u8::from(i == j)) - 0.5 * self.dt * jh;
                }
                m[i][4] = r[i];
            }
            // Gaussian elimination with partial pivoting
            for k in 0..4 {
                let p = (k..4).max_by(|&a, &b| m[a][k].abs().total_cmp(&m[b][k].abs())).unwrap_or(k);
                m.swap(k, p);
                for i in k + 1..4 {
                    let l = m[i][k] / m[k][k];
                    for j in k..5 {
                        m[i][j] -= l * m[k][j];
                    }
                }
            }
            let mut dx = [0.0; 4];
            for i in (0..4).rev() {
                dx[i] = (m[i][4] - (i + 1..4).map(|j| m[i][j] * dx[j]).sum::<f64>()) / m[i][i];
            }
            for i in 0..4 {
                x1[i] -= dx[i];
            }
        }
    }
}

/// `∇²H` of four states by central differences of `gradient` (column-major 4×4), made exactly
/// symmetric.
pub fn hessian_by_differences(gradient: fn(&[f64], &mut [f64]), x: &[f64], out: &mut [f64]) {
    let (mut a, mut b, mut ga, mut gb) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
    for j in 0..4 {
        let d = 1e-6 * x[j].abs().max(1.0);
        a.copy_from_slice(&x[..4]);
        b.copy_from_slice(&x[..4]);
        a[j] += d;
        b[j] -= d;
        gradient(&a, &mut ga);
        gradient(&b, &mut gb);
        for i in 0..4 {
            out[i + 4 * j] = (ga[i] - gb[i]) / (2.0 * d);
        }
    }
    // exactly symmetric
    for i in 0..4 {
        for j in 0..i {
            let m = 0.5 * (out[i + 4 * j] + out[j + 4 * i]);
            out[i + 4 * j] = m;
            out[j + 4 * i] = m;
        }
    }
}
