//! Random kinematic trees for the arm's property tests: random joint kinds (a third prismatic),
//! parents, origins, axes, masses, centres of mass, and inertia tensors (principal moments that
//! satisfy the triangle inequality, in a random frame), a tip on the last link.

use phs_elements::arm::{Chain, Joint, JointKind, Link, Tip};

use crate::random::Xorshift;

fn rotation(r: &mut Xorshift) -> [[f64; 3]; 3] {
    // z–y–x Euler angles: any rotation, not uniformly distributed (which no test needs)
    let (a, b, c) = (r.uniform(-3.0, 3.0), r.uniform(-1.5, 1.5), r.uniform(-3.0, 3.0));
    let (sa, ca, sb, cb, sc, cc) = (a.sin(), a.cos(), b.sin(), b.cos(), c.sin(), c.cos());
    [
        [ca * cb, ca * sb * sc - sa * cc, ca * sb * cc + sa * sc],
        [sa * cb, sa * sb * sc + ca * cc, sa * sb * cc - ca * sc],
        [-sb, cb * sc, cb * cc],
    ]
}

fn product(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    std::array::from_fn(|i| std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

/// A random tree of `n` joints with gravity mostly down `−z`, validated.
pub fn random_chain(r: &mut Xorshift, n: usize) -> Chain {
    let joints = (0..n)
        .map(|i| {
            let (a, b) = (r.uniform(0.01, 0.2), r.uniform(0.01, 0.2));
            let c = r.uniform((a - b).abs() + 0.001, a + b);
            let f = rotation(r);
            let ft: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| f[j][i]));
            let inertia = product(&product(&f, &[[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]]), &ft);
            Joint {
                name: format!("j{i}"),
                kind: if r.uniform(0.0, 1.0) < 0.3 { JointKind::Prismatic } else { JointKind::Revolute },
                parent: if i == 0 { None } else { Some((r.uniform(0.0, i as f64) as usize).min(i - 1)) },
                rotation: rotation(r),
                origin: [r.uniform(-0.5, 0.5), r.uniform(-0.5, 0.5), r.uniform(-0.5, 0.5)],
                axis: [r.uniform(-1.0, 1.0), r.uniform(-1.0, 1.0), r.uniform(-1.0, 1.0)],
                link: Link {
                    name: format!("l{i}"),
                    mass: r.uniform(0.2, 3.0),
                    com: [r.uniform(-0.3, 0.3), r.uniform(-0.3, 0.3), r.uniform(-0.3, 0.3)],
                    inertia,
                },
                limits: None,
            }
        })
        .collect();
    let mut c = Chain {
        joints,
        gravity: [r.uniform(-3.0, 3.0), r.uniform(-3.0, 3.0), -9.81],
        base: "base".into(),
        tip: Some(Tip { joint: n - 1, offset: [0.1, 0.2, -0.1], axes: vec![0, 1, 2] }),
    };
    c.validate().expect("a random chain is physical by construction");
    c
}
