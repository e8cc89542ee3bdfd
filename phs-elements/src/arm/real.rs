//! The scalar the chain's algorithms are written over: `f64`, or a dual number that carries
//! derivatives along up to [`LANES`] directions, so that one pass of the same code gives a
//! value and its derivatives (the Hessian of the arm's energy from its gradient), and small
//! fixed-size vectors and matrices of it.
//!
//! nalgebra is the home of fixed-size geometry with `f64` (the description: origins, rotations,
//! inertia tensors); the algorithms need a scalar nalgebra's generic matrices would ask a dozen
//! traits of, so they use these three-element types, which ask four operations.

use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub, SubAssign};

/// The most directions a [`Dual`] carries at once (the arm's Hessian takes `n` joints a pass,
/// at most this many, in 2, 4 or 8 lanes).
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
    #[inline]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline]
    fn re(self) -> f64 {
        self
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// A dual number `re + Σₖ εₖ eps[k]` with `εₖ εⱼ = 0`: forward-mode derivatives along `L`
/// directions at once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const L: usize> {
    /// The value.
    pub re: f64,
    /// The derivative along each direction.
    pub eps: [f64; L],
}

impl<const L: usize> Dual<L> {
    /// `v` varying along direction `lane` with unit speed.
    #[inline]
    pub fn seed(v: f64, lane: usize) -> Self {
        let mut eps = [0.0; L];
        eps[lane] = 1.0;
        Self { re: v, eps }
    }

    #[inline]
    fn map(self, re: f64, slope: f64) -> Self {
        let mut eps = self.eps;
        for e in &mut eps {
            *e *= slope;
        }
        Self { re, eps }
    }
}

impl<const L: usize> Real for Dual<L> {
    #[inline]
    fn cst(v: f64) -> Self {
        Self { re: v, eps: [0.0; L] }
    }
    #[inline]
    fn re(self) -> f64 {
        self.re
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.map(s, c), self.map(c, -s))
    }
    #[inline]
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        self.map(r, 0.5 / r)
    }
}

impl<const L: usize> Add for Dual<L> {
    type Output = Self;
    #[inline]
    fn add(mut self, o: Self) -> Self {
        self.re += o.re;
        for (a, b) in self.eps.iter_mut().zip(o.eps) {
            *a += b;
        }
        self
    }
}

impl<const L: usize> Sub for Dual<L> {
    type Output = Self;
    #[inline]
    fn sub(mut self, o: Self) -> Self {
        self.re -= o.re;
        for (a, b) in self.eps.iter_mut().zip(o.eps) {
            *a -= b;
        }
        self
    }
}

impl<const L: usize> Mul for Dual<L> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        let mut eps = [0.0; L];
        for k in 0..L {
            eps[k] = self.eps[k] * o.re + self.re * o.eps[k];
        }
        Self { re: self.re * o.re, eps }
    }
}

impl<const L: usize> Div for Dual<L> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        let re = self.re * inv;
        let mut eps = [0.0; L];
        for k in 0..L {
            eps[k] = (self.eps[k] - re * o.eps[k]) * inv;
        }
        Self { re, eps }
    }
}

impl<const L: usize> Neg for Dual<L> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        self.map(-self.re, -1.0)
    }
}

impl<const L: usize> Mul<f64> for Dual<L> {
    type Output = Self;
    #[inline]
    fn mul(self, c: f64) -> Self {
        self.map(self.re * c, c)
    }
}

impl<const L: usize> AddAssign for Dual<L> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<const L: usize> SubAssign for Dual<L> {
    #[inline]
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
    #[inline]
    pub fn zero() -> Self {
        Self([S::cst(0.0); 3])
    }
    /// A constant vector.
    #[inline]
    pub fn cst(v: [f64; 3]) -> Self {
        Self([S::cst(v[0]), S::cst(v[1]), S::cst(v[2])])
    }
    /// `a · b`.
    #[inline]
    pub fn dot(self, o: Self) -> S {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    /// `a × b`.
    #[inline]
    pub fn cross(self, o: Self) -> Self {
        let (a, b) = (self.0, o.0);
        Self([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
    }
    /// `c a`.
    #[inline]
    pub fn scale(self, c: S) -> Self {
        Self([self.0[0] * c, self.0[1] * c, self.0[2] * c])
    }
    /// The values.
    #[inline]
    pub fn re(self) -> [f64; 3] {
        [self.0[0].re(), self.0[1].re(), self.0[2].re()]
    }
}

impl<S: Real> Add for V3<S> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}

impl<S: Real> Sub for V3<S> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}

impl<S: Real> AddAssign for V3<S> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<S: Real> M3<S> {
    /// Zero.
    #[inline]
    pub fn zero() -> Self {
        Self([[S::cst(0.0); 3]; 3])
    }
    /// The identity.
    #[inline]
    pub fn identity() -> Self {
        Self::cst(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    }
    /// A constant matrix.
    #[inline]
    pub fn cst(m: &[[f64; 3]; 3]) -> Self {
        Self(m.map(|r| r.map(S::cst)))
    }
    /// `A v`.
    #[inline]
    pub fn mul_v(&self, v: V3<S>) -> V3<S> {
        let r = &self.0;
        V3([
            r[0][0] * v.0[0] + r[0][1] * v.0[1] + r[0][2] * v.0[2],
            r[1][0] * v.0[0] + r[1][1] * v.0[1] + r[1][2] * v.0[2],
            r[2][0] * v.0[0] + r[2][1] * v.0[1] + r[2][2] * v.0[2],
        ])
    }
    /// `A v` with a constant `v`.
    #[inline]
    pub fn mul_vc(&self, v: [f64; 3]) -> V3<S> {
        let r = &self.0;
        V3([
            r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
            r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
            r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
        ])
    }
    /// `A C Aᵀ` with a constant symmetric `C` (a rotated inertia tensor), exactly symmetric.
    #[inline]
    pub fn congruence(&self, c: &[[f64; 3]; 3]) -> Self {
        let ac = self.mul_c(c);
        let mut out = Self::zero();
        for i in 0..3 {
            for j in i..3 {
                let v = ac.0[i][0] * self.0[j][0] + ac.0[i][1] * self.0[j][1] + ac.0[i][2] * self.0[j][2];
                out.0[i][j] = v;
                out.0[j][i] = v;
            }
        }
        out
    }
    /// `A B`.
    #[inline]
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
    #[inline]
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
    #[inline]
    pub fn transpose(&self) -> Self {
        let r = &self.0;
        Self([[r[0][0], r[1][0], r[2][0]], [r[0][1], r[1][1], r[2][1]], [r[0][2], r[1][2], r[2][2]]])
    }
    /// The rotation by `angle` about the unit axis `a` (Rodrigues).
    #[inline]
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
