//! The scalar the chain's algorithms are written over: `f64`, or a dual number that carries
//! derivatives along up to [`LANES`] directions, so that one pass of the same code gives a
//! value and its derivatives (the Hessian of the arm's energy from its gradient), and small
//! fixed-size vectors and matrices of it.
//!
//! nalgebra is the home of fixed-size geometry with `f64` (the description: origins, rotations,
//! inertia tensors); the algorithms need a scalar nalgebra's generic matrices would ask a dozen
//! traits of, so they use these three-element types, which ask four operations.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// Directions a [`Dual`] carries at once.
pub const LANES: usize = 8;

/// What the algorithms need of a scalar.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + Mul<f64, Output = Self>
    + std::fmt::Debug
{
    /// A constant.
    fn cst(v: f64) -> Self;
    /// The value (the real part).
    fn re(self) -> f64;
    /// `(sin, cos)`.
    fn sin_cos(self) -> (Self, Self);
    /// The square root.
    fn sqrt(self) -> Self;
}

impl Real for f64 {
    fn cst(v: f64) -> Self {
        v
    }
    fn re(self) -> f64 {
        self
    }
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// A dual number `re + Σₖ εₖ eps[k]` with `εₖ εⱼ = 0`: forward-mode derivatives along
/// [`LANES`] directions at once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    /// The value.
    pub re: f64,
    /// The derivative along each direction.
    pub eps: [f64; LANES],
}

impl Dual {
    /// `v` varying along direction `lane` with unit speed.
    pub fn seed(v: f64, lane: usize) -> Self {
        let mut eps = [0.0; LANES];
        eps[lane] = 1.0;
        Self { re: v, eps }
    }

    fn map(self, re: f64, slope: f64) -> Self {
        let mut eps = self.eps;
        for e in &mut eps {
            *e *= slope;
        }
        Self { re, eps }
    }
}

impl Real for Dual {
    fn cst(v: f64) -> Self {
        Self { re: v, eps: [0.0; LANES] }
    }
    fn re(self) -> f64 {
        self.re
    }
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.map(s, c), self.map(c, -s))
    }
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        self.map(r, 0.5 / r)
    }
}

impl Add for Dual {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.re += o.re;
        for (a, b) in self.eps.iter_mut().zip(o.eps) {
            *a += b;
        }
        self
    }
}

impl Sub for Dual {
    type Output = Self;
    fn sub(mut self, o: Self) -> Self {
        self.re -= o.re;
        for (a, b) in self.eps.iter_mut().zip(o.eps) {
            *a -= b;
        }
        self
    }
}

impl Mul for Dual {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let mut eps = [0.0; LANES];
        for k in 0..LANES {
            eps[k] = self.eps[k] * o.re + self.re * o.eps[k];
        }
        Self { re: self.re * o.re, eps }
    }
}

impl Div for Dual {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        let re = self.re * inv;
        let mut eps = [0.0; LANES];
        for k in 0..LANES {
            eps[k] = (self.eps[k] - re * o.eps[k]) * inv;
        }
        Self { re, eps }
    }
}

impl Neg for Dual {
    type Output = Self;
    fn neg(self) -> Self {
        self.map(-self.re, -1.0)
    }
}

impl Mul<f64> for Dual {
    type Output = Self;
    fn mul(self, c: f64) -> Self {
        self.map(self.re * c, c)
    }
}

impl AddAssign for Dual {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl SubAssign for Dual {
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

/// A 3-vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V3<S>(pub [S; 3]);

/// A 3 × 3 matrix by rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct M3<S>(pub [[S; 3]; 3]);

impl<S: Real> V3<S> {
    /// Zero.
    pub fn zero() -> Self {
        Self([S::cst(0.0); 3])
    }
    /// A constant vector.
    pub fn cst(v: [f64; 3]) -> Self {
        Self([S::cst(v[0]), S::cst(v[1]), S::cst(v[2])])
    }
    /// `a · b`.
    pub fn dot(self, o: Self) -> S {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    /// `a × b`.
    pub fn cross(self, o: Self) -> Self {
        let (a, b) = (self.0, o.0);
        Self([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
    }
    /// `c a`.
    pub fn scale(self, c: S) -> Self {
        Self([self.0[0] * c, self.0[1] * c, self.0[2] * c])
    }
    /// The values.
    pub fn re(self) -> [f64; 3] {
        [self.0[0].re(), self.0[1].re(), self.0[2].re()]
    }
}

impl<S: Real> Add for V3<S> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}

impl<S: Real> Sub for V3<S> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}

impl<S: Real> AddAssign for V3<S> {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<S: Real> M3<S> {
    /// Zero.
    pub fn zero() -> Self {
        Self([[S::cst(0.0); 3]; 3])
    }
    /// The identity.
    pub fn identity() -> Self {
        Self::cst(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    }
    /// A constant matrix.
    pub fn cst(m: &[[f64; 3]; 3]) -> Self {
        Self(m.map(|r| r.map(S::cst)))
    }
    /// `A v`.
    pub fn mul_v(&self, v: V3<S>) -> V3<S> {
        let r = &self.0;
        V3([
            r[0][0] * v.0[0] + r[0][1] * v.0[1] + r[0][2] * v.0[2],
            r[1][0] * v.0[0] + r[1][1] * v.0[1] + r[1][2] * v.0[2],
            r[2][0] * v.0[0] + r[2][1] * v.0[1] + r[2][2] * v.0[2],
        ])
    }
    /// `A B`.
    pub fn mul_m(&self, b: &Self) -> Self {
        let mut out = Self::zero();
        for i in 0..3 {
            for j in 0..3 {
                out.0[i][j] = self.0[i][0] * b.0[0][j] + self.0[i][1] * b.0[1][j] + self.0[i][2] * b.0[2][j];
            }
        }
        out
    }
    /// `A B` with a constant `B`.
    pub fn mul_c(&self, b: &[[f64; 3]; 3]) -> Self {
        let mut out = Self::zero();
        for i in 0..3 {
            for j in 0..3 {
                out.0[i][j] = self.0[i][0] * b[0][j] + self.0[i][1] * b[1][j] + self.0[i][2] * b[2][j];
            }
        }
        out
    }
    /// `Aᵀ`.
    pub fn transpose(&self) -> Self {
        let r = &self.0;
        Self([[r[0][0], r[1][0], r[2][0]], [r[0][1], r[1][1], r[2][1]], [r[0][2], r[1][2], r[2][2]]])
    }
    /// The rotation by `angle` about the unit axis `a` (Rodrigues).
    pub fn rotation(a: [f64; 3], angle: S) -> Self {
        let (s, c) = angle.sin_cos();
        let one_c = S::cst(1.0) - c;
        let [x, y, z] = a;
        Self([
            [c + one_c * (x * x), one_c * (x * y) - s * z, one_c * (x * z) + s * y],
            [one_c * (y * x) + s * z, c + one_c * (y * y), one_c * (y * z) - s * x],
            [one_c * (z * x) - s * y, one_c * (z * y) + s * x, c + one_c * (z * z)],
        ])
    }
}
