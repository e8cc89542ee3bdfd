//! The chain's algorithms against independent computations: the 2-link arm's closed-form
//! `M(q)`, `M(q)` of random trees as a sum over links of `m J_vᵀ J_v + J_ωᵀ I J_ω` with
//! Jacobians by finite differences of the forward kinematics, and the gradient and Hessian of
//! `H` against finite differences of the energy and the gradient.

use std::sync::Arc;

use phs_core::Hamiltonian;

use super::chain::{Chain, IDENTITY, Joint, JointKind, Link, Tip};
use super::dynamics::{self, Work};
use super::energy::ArmEnergy;

/// A deterministic generator of numbers in [0, 1).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

fn rotation(r: &mut Lcg) -> [[f64; 3]; 3] {
    let m = nalgebra::Rotation3::from_euler_angles(r.range(-3.0, 3.0), r.range(-1.5, 1.5), r.range(-3.0, 3.0));
    let m = m.matrix();
    [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]]
}

/// A random tree of `n` joints (a third prismatic), each link with a random inertia.
fn random_chain(r: &mut Lcg, n: usize) -> Chain {
    let joints = (0..n)
        .map(|i| {
            // principal moments satisfying the triangle inequality, in a random frame
            let (a, b) = (r.range(0.01, 0.2), r.range(0.01, 0.2));
            let c = r.range((a - b).abs() + 0.001, a + b);
            let frame = rotation(r);
            let rot = nalgebra::Matrix3::from_fn(|i, j| frame[i][j]);
            let i_c = rot * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(a, b, c)) * rot.transpose();
            Joint {
                name: format!("j{i}"),
                kind: if r.next() < 0.3 { JointKind::Prismatic } else { JointKind::Revolute },
                parent: if i == 0 { None } else { Some((r.next() * i as f64) as usize) },
                rotation: rotation(r),
                origin: [r.range(-0.5, 0.5), r.range(-0.5, 0.5), r.range(-0.5, 0.5)],
                axis: [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)],
                link: Link {
                    name: format!("l{i}"),
                    mass: r.range(0.2, 3.0),
                    com: [r.range(-0.3, 0.3), r.range(-0.3, 0.3), r.range(-0.3, 0.3)],
                    inertia: [
                        [i_c[(0, 0)], i_c[(0, 1)], i_c[(0, 2)]],
                        [i_c[(1, 0)], i_c[(1, 1)], i_c[(1, 2)]],
                        [i_c[(2, 0)], i_c[(2, 1)], i_c[(2, 2)]],
                    ],
                },
            }
        })
        .collect();
    let mut c = Chain {
        joints,
        gravity: [r.range(-3.0, 3.0), r.range(-3.0, 3.0), -9.81],
        base: "base".into(),
        tip: Some(Tip { joint: n - 1, offset: [0.1, 0.2, -0.1], axes: vec![0, 1, 2] }),
    };
    c.validate().unwrap();
    c
}

/// Each link's centre of mass and rotation at `q` (the forward kinematics only).
fn frames(chain: &Chain, q: &[f64]) -> Vec<([f64; 3], nalgebra::Matrix3<f64>)> {
    let mut w = Work::<f64>::new(chain.dof());
    dynamics::kinematics(chain, q, &mut w);
    chain
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let r = nalgebra::Matrix3::from_fn(|a, b| w.rot[i].0[a][b]);
            let c = nalgebra::Vector3::from(w.pos[i].re()) + r * nalgebra::Vector3::from(j.link.com);
            ([c.x, c.y, c.z], r)
        })
        .collect()
}

/// `M(q) = Σ m J_vᵀ J_v + J_ωᵀ I_w J_ω`, the Jacobians by central differences of the forward
/// kinematics (`J_ω` from `Ṙ Rᵀ`).
fn mass_by_jacobians(chain: &Chain, q: &[f64]) -> Vec<f64> {
    let n = chain.dof();
    let d = 1e-6;
    let mut m = vec![0.0; n * n];
    let at = frames(chain, q);
    let cols: Vec<Vec<([f64; 3], [f64; 3])>> = (0..n)
        .map(|k| {
            let (mut a, mut b) = (q.to_vec(), q.to_vec());
            a[k] += d;
            b[k] -= d;
            let (fa, fb) = (frames(chain, &a), frames(chain, &b));
            (0..n)
                .map(|l| {
                    let v = [0, 1, 2].map(|x| (fa[l].0[x] - fb[l].0[x]) / (2.0 * d));
                    let rdot = (fa[l].1 - fb[l].1) / (2.0 * d);
                    let s = rdot * at[l].1.transpose();
                    (v, [s[(2, 1)], s[(0, 2)], s[(1, 0)]])
                })
                .collect()
        })
        .collect();
    for (l, j) in chain.joints.iter().enumerate() {
        let r = at[l].1;
        let i_c = nalgebra::Matrix3::from_fn(|a, b| j.link.inertia[a][b]);
        let i_w = r * i_c * r.transpose();
        for a in 0..n {
            for b in 0..n {
                let (va, wa) = cols[a][l];
                let (vb, wb) = cols[b][l];
                let lin: f64 = (0..3).map(|x| va[x] * vb[x]).sum();
                let ang = (nalgebra::Vector3::from(wa).transpose() * i_w * nalgebra::Vector3::from(wb))[(0, 0)];
                m[a * n + b] += j.link.mass * lin + ang;
            }
        }
    }
    m
}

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
    let (t, v) = e.parts(&[0.3, 0.5, 0.0, 0.0]).unwrap();
    let h = m * lc * 0.3f64.sin() + m * (l * 0.3f64.sin() + lc * 0.8f64.sin());
    assert_eq!(t, 0.0);
    assert!((v - 9.81 * h).abs() < 1e-14, "{v}");
}

#[test]
fn random_trees_have_the_mass_matrix_of_their_link_jacobians() {
    let mut r = Lcg(7);
    for n in [1, 2, 4, 7, 9] {
        let c = random_chain(&mut r, n);
        let e = ArmEnergy::new(Arc::new(c.clone()));
        for _ in 0..3 {
            let q: Vec<f64> = (0..n).map(|_| r.range(-2.0, 2.0)).collect();
            let m = e.mass_matrix(&q);
            let want = mass_by_jacobians(&c, &q);
            let scale = want.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for (x, y) in m.iter().zip(&want) {
                assert!((x - y).abs() < 1e-8 * scale, "n = {n}: {x} vs {y}");
            }
            for a in 0..n {
                for b in 0..n {
                    assert_eq!(m[a * n + b], m[b * n + a], "symmetric");
                }
            }
            let mut w = Work::<f64>::new(n);
            dynamics::kinematics(&c, &q, &mut w);
            dynamics::mass_matrix(&c, &mut w);
            assert!(dynamics::factor(&mut w), "M ≻ 0");
        }
    }
}

#[test]
fn the_gradient_and_hessian_are_those_of_the_energy() {
    let mut r = Lcg(11);
    for n in [1, 3, 7, 10] {
        let e = ArmEnergy::new(Arc::new(random_chain(&mut r, n)));
        let dim = 2 * n;
        let x: Vec<f64> = (0..dim).map(|_| r.range(-1.5, 1.5)).collect();
        let mut g = vec![0.0; dim];
        let mut hh = vec![0.0; dim * dim];
        e.gradient(&x, &mut g);
        e.hessian(&x, &mut hh);
        let d = 1e-6;
        for i in 0..dim {
            let (mut a, mut b) = (x.clone(), x.clone());
            a[i] += d;
            b[i] -= d;
            let fd = (e.energy(&a) - e.energy(&b)) / (2.0 * d);
            assert!((g[i] - fd).abs() < 1e-6 * (1.0 + fd.abs()), "n = {n}, ∂{i}: {} vs {fd}", g[i]);
            let (mut ga, mut gb) = (vec![0.0; dim], vec![0.0; dim]);
            e.gradient(&a, &mut ga);
            e.gradient(&b, &mut gb);
            for j in 0..dim {
                let fd = (ga[j] - gb[j]) / (2.0 * d);
                assert!(
                    (hh[j + i * dim] - fd).abs() < 1e-5 * (1.0 + fd.abs()),
                    "n = {n}, ∂{i}∂{j}: {} vs {fd}",
                    hh[j + i * dim]
                );
                assert_eq!(hh[j + i * dim], hh[i + j * dim], "symmetric");
            }
        }
    }
}

#[test]
fn the_tip_jacobian_is_the_derivative_of_the_tip_position() {
    let mut r = Lcg(5);
    let c = random_chain(&mut r, 6);
    let e = ArmEnergy::new(Arc::new(c));
    let q: Vec<f64> = (0..6).map(|_| r.range(-2.0, 2.0)).collect();
    let (_, jac) = e.tip(&q);
    let d = 1e-6;
    for k in 0..6 {
        let (mut a, mut b) = (q.clone(), q.clone());
        a[k] += d;
        b[k] -= d;
        let (xa, xb) = (e.tip(&a).0, e.tip(&b).0);
        for ax in 0..3 {
            let fd = (xa[ax] - xb[ax]) / (2.0 * d);
            assert!((jac[ax * 6 + k] - fd).abs() < 1e-8, "{ax},{k}: {} vs {fd}", jac[ax * 6 + k]);
        }
    }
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
    assert!(c.validate().unwrap_err().contains("not positive definite"), "definite");
    c.joints[0].link.inertia = IDENTITY;
    c.joints[0].axis = [0.0; 3];
    assert!(c.validate().unwrap_err().contains("axis"), "axis");
}
