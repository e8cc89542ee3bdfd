//! The discrete-gradient step written by hand, for a system of two coordinates and their
//! momenta (the fields and arms benches compare the library with it).

/// The relative residual the library's discrete gradient stops at on a field (a hundredth of
/// its default tolerance).
pub const TOL: f64 = 1e-14;

/// Gonzalez's discrete gradient step for `ẋ = J ∇H` of two coordinates and their momenta,
/// `J = [[0, I], [−I, 0]]`, by Newton on `I − h/2 J ∇²H(x̄)`, stopping at the library's tolerance
/// on a field ([`TOL`]). Plain ([`HandWritten::new`]), the step a user would write by hand:
/// Newton from `x`, the matrix refreshed at every iteration. With the library's policy
/// ([`HandWritten::with_library_policy`]): Newton from the last step's rate, `x + h ẋ`, the
/// matrix refreshed at the first iteration and when a residual is above a quarter of the last.
pub struct HandWritten {
    energy: fn(&[f64]) -> f64,
    gradient: fn(&[f64], &mut [f64]),
    hessian: fn(&[f64], &mut [f64]),
    dt: f64,
    z: [f64; 4],
    g: [f64; 4],
    hess: [f64; 16],
    /// The library's start and refresh policy
    library: bool,
    /// The last step's `(x' − x)/h` (`None` at a run's start)
    rate: Option<[f64; 4]>,
    /// The factored Newton matrix `[L\U | pivots]` of the library's policy
    lu: [[f64; 4]; 4],
    piv: [usize; 4],
}

impl HandWritten {
    /// The step of `H` (its closed-form energy, gradient and Hessian) at `dt`.
    pub fn new(
        energy: fn(&[f64]) -> f64,
        gradient: fn(&[f64], &mut [f64]),
        hessian: fn(&[f64], &mut [f64]),
        dt: f64,
    ) -> Self {
        Self {
            energy,
            gradient,
            hessian,
            dt,
            z: [0.0; 4],
            g: [0.0; 4],
            hess: [0.0; 16],
            library: false,
            rate: None,
            lu: [[0.0; 4]; 4],
            piv: [0; 4],
        }
    }

    /// The same step with the library's start and refresh policy (see [`HandWritten`]).
    pub fn with_library_policy(mut self) -> Self {
        self.library = true;
        self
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
            self.rate = None;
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
        if let (true, Some(rate)) = (self.library, self.rate) {
            for i in 0..4 {
                x1[i] += self.dt * rate[i];
            }
        }
        let (mut first, mut prev) = (true, f64::INFINITY);
        loop {
            self.discrete_gradient(x, &x1, h_x);
            let f = [self.z[2], self.z[3], -self.z[0], -self.z[1]];
            let r: [f64; 4] = std::array::from_fn(|i| x1[i] - x[i] - self.dt * f[i]);
            let norm = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let scale = x.iter().chain(&x1).fold(0.0f64, |m, v| m.max(v.abs()));
            if norm <= TOL * scale {
                // the increment from the converged discrete gradient, as the library books it
                self.rate = Some(f);
                for i in 0..4 {
                    x[i] += self.dt * f[i];
                }
                return;
            }
            if !self.library || first || norm > 0.25 * prev {
                self.factor(x, &x1);
            }
            (first, prev) = (false, norm);
            let dx = self.solve(r);
            for i in 0..4 {
                x1[i] -= dx[i];
            }
        }
    }

    /// Factors `M = I − h/2 J ∇²H(x̄)` (Gaussian elimination with partial pivoting).
    fn factor(&mut self, x: &[f64; 4], x1: &[f64; 4]) {
        let xbar: [f64; 4] = std::array::from_fn(|i| 0.5 * (x[i] + x1[i]));
        (self.hessian)(&xbar, &mut self.hess);
        let m = &mut self.lu;
        for i in 0..4 {
            for j in 0..4 {
                // (J ∇²H)_ij: rows 0,1 take rows 2,3 of ∇²H; rows 2,3 minus rows 0,1
                let jh = if i < 2 { self.hess[(i + 2) + 4 * j] } else { -self.hess[(i - 2) + 4 * j] };
                m[i][j] = f64::from(u8::from(i == j)) - 0.5 * self.dt * jh;
            }
        }
        for k in 0..4 {
            let p = (k..4).max_by(|&a, &b| m[a][k].abs().total_cmp(&m[b][k].abs())).unwrap_or(k);
            m.swap(k, p);
            self.piv[k] = p;
            for i in k + 1..4 {
                let l = m[i][k] / m[k][k];
                m[i][k] = l;
                for j in k + 1..4 {
                    m[i][j] -= l * m[k][j];
                }
            }
        }
    }

    /// Solves `M dx = r` with the factors.
    fn solve(&self, mut r: [f64; 4]) -> [f64; 4] {
        let m = &self.lu;
        // P r (the row interchanges moved the multipliers too: P A = L U), then L and U
        for k in 0..4 {
            r.swap(k, self.piv[k]);
        }
        for k in 0..4 {
            for i in k + 1..4 {
                r[i] -= m[i][k] * r[k];
            }
        }
        let mut dx = [0.0; 4];
        for i in (0..4).rev() {
            dx[i] = (r[i] - (i + 1..4).map(|j| m[i][j] * dx[j]).sum::<f64>()) / m[i][i];
        }
        dx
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
