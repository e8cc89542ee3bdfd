#!/usr/bin/env python3
"""Independent numerical reference: the four-particle benchmark with two rigid links of Kinon,
Morandin and Schulze (Appl. Numer. Math., 2025), as phs models it in
examples/models/four_particles.toml.

Written from the equations only (standard library Python 3, no numpy), with a different
formulation and a different integrator from phs's: Newton's equations with the multipliers
solved at the acceleration level (index 1), classical RK4 at a step 25 times smaller, and
after each step a projection of the positions and velocities back onto the constraints
(position: Gauss-Newton with the minimum-norm step; velocity: the component along the
constraint gradients removed, mass-weighted). Run from the repository root:

    python3 examples/reference/four_particles.py > examples/reference/four_particles.json

Model
-----
Masses m = (1, 3, 2.3, 1.7) kg at (0,0,0), (1,0,0), (0,1,0), (1,1,0) m.
Springs 0-2 (k = 50 N/m) and 1-3 (k = 500 N/m), rest length 1 m:
    V = 1/2 k (d - 1)^2, force on j: -k (d - 1) (q_j - q_i)/d.
Damper between 1 and 2 on the relative velocity: F_1 = -c (v_1 - v_2), F_2 = -F_1,
    c = c0 (1 + alpha d12^2), c0 = 1, alpha = 0.5 (the decision phs's model makes too).
Rigid links g_01 = |q_1 - q_0|^2 - 1 = 0, g_23 = |q_3 - q_2|^2 - 1 = 0.
    M qdd = F - C^T lam,  C = dg/dq,
    (C M^-1 C^T) lam = C M^-1 F + 2 |v_j - v_i|^2  (per link: d^2 g/dt^2 = 0).
Particle 3 starts with velocity 1.17647 m/s along z, the others at rest.
H = sum |p|^2/(2m) + V.  Output: H and the positions at t = 0, 1, ..., 10 s.
"""
import json
import math

M = [1.0, 3.0, 2.3, 1.7]
SPRINGS = [(0, 2, 50.0), (1, 3, 500.0)]
LINKS = [(0, 1), (2, 3)]
C0, ALPHA, REST, LINK = 1.0, 0.5, 1.0, 1.0
DT, T_END = 4e-4, 10.0


def sub(a, b):
    return [a[k] - b[k] for k in range(3)]


def dot(a, b):
    return sum(a[k] * b[k] for k in range(3))


def forces(q, v):
    f = [[0.0] * 3 for _ in range(4)]
    for i, j, k in SPRINGS:
        r = sub(q[j], q[i])
        d = math.sqrt(dot(r, r))
        s = -k * (d - REST) / d
        for a in range(3):
            f[j][a] += s * r[a]
            f[i][a] -= s * r[a]
    r = sub(q[2], q[1])
    c = C0 * (1.0 + ALPHA * dot(r, r))
    for a in range(3):
        fd = -c * (v[1][a] - v[2][a])
        f[1][a] += fd
        f[2][a] -= fd
    return f


def solve2(a, b):
    det = a[0][0] * a[1][1] - a[0][1] * a[1][0]
    return [(b[0] * a[1][1] - a[0][1] * b[1]) / det, (a[0][0] * b[1] - b[0] * a[1][0]) / det]


def gradients(q):
    """Each link's gradient as a list of four 3-vectors."""
    out = []
    for i, j in LINKS:
        r = sub(q[j], q[i])
        g = [[0.0] * 3 for _ in range(4)]
        for a in range(3):
            g[j][a] = 2.0 * r[a]
            g[i][a] = -2.0 * r[a]
        out.append(g)
    return out


def wdot(g, h):
    """sum_i g_i . h_i / m_i"""
    return sum(dot(g[i], h[i]) / M[i] for i in range(4))


def accel(q, v):
    f = forces(q, v)
    cs = gradients(q)
    a = [[wdot(cs[r], cs[s]) for s in range(2)] for r in range(2)]
    rhs = []
    for r, (i, j) in enumerate(LINKS):
        dv = sub(v[j], v[i])
        rhs.append(wdot(cs[r], f) + 2.0 * dot(dv, dv))
    lam = solve2(a, rhs)
    return [[(f[i][k] - sum(lam[r] * cs[r][i][k] for r in range(2))) / M[i] for k in range(3)] for i in range(4)]


def add(y, dy, h):
    return [[y[i][k] + h * dy[i][k] for k in range(3)] for i in range(len(y))]


def rk4(q, v, h):
    k1q, k1v = v, accel(q, v)
    q2, v2 = add(q, k1q, h / 2), add(v, k1v, h / 2)
    k2q, k2v = v2, accel(q2, v2)
    q3, v3 = add(q, k2q, h / 2), add(v, k2v, h / 2)
    k3q, k3v = v3, accel(q3, v3)
    q4, v4 = add(q, k3q, h), add(v, k3v, h)
    k4q, k4v = v4, accel(q4, v4)
    qn = [[q[i][k] + h / 6 * (k1q[i][k] + 2 * k2q[i][k] + 2 * k3q[i][k] + k4q[i][k]) for k in range(3)] for i in range(4)]
    vn = [[v[i][k] + h / 6 * (k1v[i][k] + 2 * k2v[i][k] + 2 * k3v[i][k] + k4v[i][k]) for k in range(3)] for i in range(4)]
    return qn, vn


def project(q, v):
    for _ in range(3):
        cs = gradients(q)
        g = [dot(sub(q[j], q[i]), sub(q[j], q[i])) - LINK**2 for i, j in LINKS]
        a = [[wdot(cs[r], cs[s]) for s in range(2)] for r in range(2)]
        mu = solve2(a, g)
        q = [[q[i][k] - sum(mu[r] * cs[r][i][k] for r in range(2)) / M[i] for k in range(3)] for i in range(4)]
    cs = gradients(q)
    a = [[wdot(cs[r], cs[s]) for s in range(2)] for r in range(2)]
    mu = solve2(a, [sum(dot(cs[r][i], v[i]) for i in range(4)) for r in range(2)])
    v = [[v[i][k] - sum(mu[r] * cs[r][i][k] for r in range(2)) / M[i] for k in range(3)] for i in range(4)]
    return q, v


def energy(q, v):
    h = sum(0.5 * M[i] * dot(v[i], v[i]) for i in range(4))
    for i, j, k in SPRINGS:
        r = sub(q[j], q[i])
        h += 0.5 * k * (math.sqrt(dot(r, r)) - REST) ** 2
    return h


def main():
    q = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]]
    v = [[0.0] * 3 for _ in range(4)]
    v[3][2] = 1.17647
    steps = round(T_END / DT)
    per_second = round(1.0 / DT)
    samples = [{"t": 0.0, "H": energy(q, v), "q": [c for p in q for c in p]}]
    worst = 0.0
    for s in range(1, steps + 1):
        q, v = rk4(q, v, DT)
        q, v = project(q, v)
        for i, j in LINKS:
            r = sub(q[j], q[i])
            worst = max(worst, abs(dot(r, r) - LINK**2))
        if s % per_second == 0:
            samples.append({"t": s * DT, "H": energy(q, v), "q": [c for p in q for c in p]})
    print(json.dumps({"dt": DT, "samples": samples, "max_constraint_residual": worst}, indent=1))


if __name__ == "__main__":
    main()
