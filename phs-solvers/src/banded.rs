//! A banded LU for Newton matrices whose pattern has a small bandwidth once reordered: chains,
//! transmission lines, spatially discretized strings and beams.
//!
//! The pattern is reordered by reverse Cuthill–McKee (a breadth-first numbering from a
//! peripheral state, which keeps neighbours close), and when the lower and upper bandwidths of
//! the reordered pattern are small ([`MAX_BANDWIDTH`]), the matrix is factored in LAPACK's band
//! storage with partial pivoting (the algorithm of `dgbtf2`): the fill of pivoting stays inside
//! `kl` extra super-diagonals, so storage is `(2 kl + ku + 1) n` and a solve is two passes over
//! the band, whose only index array is the renumbering. A chain (tridiagonal after
//! reordering) has its own unrolled elimination and a solve on packed factors that costs what
//! the Thomas algorithm costs; a general sparse LU pays for row indices, supernodes and two
//! permutations per solve.

/// Patterns whose reordered lower and upper bandwidths are both at most this use the band LU.
pub const MAX_BANDWIDTH: usize = 8;

/// LU with partial pivoting of a band matrix, on a fixed pattern, in a reordered numbering.
#[derive(Debug)]
pub(crate) struct BandedLu {
    n: usize,
    kl: usize,
    ku: usize,
    /// Rows per column of the band storage: `2 kl + ku + 1`.
    ldab: usize,
    ab: Vec<f64>,
    /// Band position of each pattern entry.
    pos: Vec<usize>,
    /// Pivot row of each column (in the reordered numbering).
    piv: Vec<usize>,
    /// `1/uⱼⱼ`: a solve multiplies (a division in the back substitution's dependency chain
    /// costs as much as the rest of the row).
    inv_diag: Vec<f64>,
    /// `perm[a]`: the original index of reordered index `a`.
    perm: Vec<u32>,
    work: Vec<f64>,
    /// A tridiagonal factorization packed for its solve, which is bound by memory traffic at
    /// 10⁵ states and more, and by the dependency from one row to the next: per row `(l, 1/uⱼⱼ)`
    /// for the forward pass (which scales each row of `U` and its right-hand side by the
    /// reciprocal pivot as it goes) and whether the row was interchanged; per column the two
    /// entries above the diagonal of the row-scaled `U`, `(u_{j−1,j}/u_{j−1,j−1},
    /// u_{j−2,j}/u_{j−2,j−2})`, so that the back substitution's chain from one unknown to the
    /// next is one multiply and one subtraction (unscaled, a second multiply by the pivot's
    /// reciprocal sat in it).
    tri_l: Vec<[f64; 2]>,
    tri_swap: Vec<bool>,
    tri_u: Vec<[f64; 2]>,
}

impl BandedLu {
    /// The band's width, `kl + ku + 1`.
    pub fn width(&self) -> usize {
        self.kl + self.ku + 1
    }

    /// The band LU of an `n × n` pattern, or `None` when its reordered bandwidth exceeds
    /// [`MAX_BANDWIDTH`].
    pub fn try_new(n: usize, pattern: &[(usize, usize)]) -> Option<Self> {
        if u32::try_from(n).is_err() {
            return None;
        }
        let perm = reverse_cuthill_mckee(n, pattern);
        let mut iperm = vec![0; n];
        for (a, &i) in perm.iter().enumerate() {
            iperm[i] = a;
        }
        let (mut kl, mut ku) = (0usize, 0usize);
        for &(i, j) in pattern {
            let (a, b) = (iperm[i], iperm[j]);
            if a > b {
                kl = kl.max(a - b);
            } else {
                ku = ku.max(b - a);
            }
            if kl > MAX_BANDWIDTH || ku > MAX_BANDWIDTH {
                return None;
            }
        }
        let ldab = 2 * kl + ku + 1;
        let tridiagonal = kl == 1 && ku == 1;
        let idx = |i: usize, j: usize| j * ldab + kl + ku + i - j;
        let pos = pattern.iter().map(|&(i, j)| idx(iperm[i], iperm[j])).collect();
        Some(Self {
            n,
            kl,
            ku,
            ldab,
            ab: vec![0.0; ldab * n],
            pos,
            piv: vec![0; n],
            inv_diag: vec![0.0; n],
            perm: perm.iter().map(|&i| i as u32).collect(),
            work: vec![0.0; n],
            tri_l: if tridiagonal { vec![[0.0; 2]; n] } else { Vec::new() },
            tri_swap: if tridiagonal { vec![false; n] } else { Vec::new() },
            tri_u: if tridiagonal { vec![[0.0; 2]; n] } else { Vec::new() },
        })
    }

    #[inline]
    fn at(&self, i: usize, j: usize) -> usize {
        j * self.ldab + self.kl + self.ku + i - j
    }

    /// Factors the matrix with `values` (in pattern order, duplicates summed). False if
    /// singular or not finite.
    pub fn factor(&mut self, values: &[f64]) -> bool {
        self.ab.fill(0.0);
        for (&p, &v) in self.pos.iter().zip(values) {
            self.ab[p] += v;
        }
        // 0·v is 0 for a finite v and NaN otherwise: one check for the whole band, summed in
        // lanes (one running sum would be a chain of additions, each waiting for the last)
        if crate::sums::sum(self.ab.len(), 0.0, |i| self.ab[i] * 0.0).is_nan() {
            return false;
        }
        if self.kl == 1 && self.ku == 1 { self.factor_tridiagonal() } else { self.factor_band() }
    }

    /// `dgbtf2` on the band as filled by [`factor`](Self::factor).
    fn factor_band(&mut self) -> bool {
        let (n, kl, ku) = (self.n, self.kl, self.ku);
        // the last column that the row interchanges so far have reached
        let mut ju = 0;
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            let mut p = 0;
            let mut best = self.ab[self.at(j, j)].abs();
            for r in 1..=km {
                let v = self.ab[self.at(j + r, j)].abs();
                if v > best {
                    best = v;
                    p = r;
                }
            }
            self.piv[j] = j + p;
            if best == 0.0 {
                return false;
            }
            ju = ju.max((j + ku + p).min(n - 1));
            if p != 0 {
                for c in j..=ju {
                    let (a, b) = (self.at(j, c), self.at(j + p, c));
                    self.ab.swap(a, b);
                }
            }
            let inv = 1.0 / self.ab[self.at(j, j)];
            self.inv_diag[j] = inv;
            let col = self.at(j, j);
            for r in 1..=km {
                self.ab[col + r] *= inv;
            }
            for c in j + 1..=ju {
                let a = self.ab[self.at(j, c)];
                if a != 0.0 {
                    let dst = self.at(j, c);
                    for r in 1..=km {
                        self.ab[dst + r] -= self.ab[col + r] * a;
                    }
                }
            }
        }
        true
    }

    /// `kl = ku = 1`: the same elimination, unrolled (band rows: the fill `u₂` at 0, `u₁` at
    /// 1, the diagonal at 2, `l` at 3; a pivot is row `j` or `j + 1`, and its interchange
    /// reaches column `j + 2` at most), packing the factors for the solve as it goes.
    ///
    /// The entries one column's elimination hands to the next (the next diagonal, and the
    /// next row's entry in the column after) stay in registers: read back from the band, each
    /// column waited for the store of the one before (sampled with `perf`, the factorization's
    /// share of the hardening chain's step at ten masses fell from 16% to 11% with them in
    /// registers and the finiteness check in lanes). The band is still written, as the general
    /// elimination leaves it, and the factors are packed for the solve in the same pass.
    fn factor_tridiagonal(&mut self) -> bool {
        let n = self.n;
        let ab = &mut self.ab[..4 * n];
        let (piv, inv_diag) = (&mut self.piv[..n], &mut self.inv_diag[..n]);
        let (tri_l, tri_swap, tri_u) = (&mut self.tri_l[..n], &mut self.tri_swap[..n], &mut self.tri_u[..n]);
        // column j's diagonal and row j's entry in column j + 1, as the columns before left them
        let (mut diag, mut right) = (ab[2], if n > 1 { ab[5] } else { 0.0 });
        // the pivots' reciprocals of columns j − 1 and j − 2
        let (mut inv1, mut inv2) = (0.0, 0.0);
        for j in 0..n {
            let c = 4 * j;
            let (next, after) = (j + 1 < n, j + 2 < n);
            let below = if next { ab[c + 3] } else { 0.0 };
            let swap = below.abs() > diag.abs();
            piv[j] = j + usize::from(swap);
            // rows j and j + 1 of columns j, j + 1 and j + 2
            let (mut pivot, mut lower) = (diag, below);
            let (mut a1, mut b1) = (right, if next { ab[c + 6] } else { 0.0 });
            let (mut a2, mut b2) = if after { (ab[c + 8], ab[c + 9]) } else { (0.0, 0.0) };
            if swap {
                std::mem::swap(&mut pivot, &mut lower);
                std::mem::swap(&mut a1, &mut b1);
                std::mem::swap(&mut a2, &mut b2);
            }
            if pivot == 0.0 {
                return false;
            }
            let inv = 1.0 / pivot;
            inv_diag[j] = inv;
            ab[c + 2] = pivot;
            let mut l = ab[c + 3];
            if next {
                l = lower * inv;
                ab[c + 3] = l;
                ab[c + 5] = a1;
                diag = b1 - l * a1;
                ab[c + 6] = diag;
                if after {
                    ab[c + 8] = a2;
                    right = b2 - l * a2;
                    ab[c + 9] = right;
                }
            }
            // column j is final: its multiplier and pivot, and its entries above the diagonal
            // scaled by their rows' pivots
            tri_l[j] = [l, inv];
            tri_swap[j] = swap;
            tri_u[j] = [if j >= 1 { ab[c + 1] * inv1 } else { 0.0 }, if j >= 2 { ab[c] * inv2 } else { 0.0 }];
            (inv2, inv1) = (inv1, inv);
        }
        true
    }

    /// Solves in place with the last factorization (`rhs` in the original numbering).
    pub fn solve(&mut self, rhs: &mut [f64]) {
        if self.is_tridiagonal() {
            self.solve_tridiagonal(rhs);
            return;
        }
        let mut b = std::mem::take(&mut self.work);
        for (v, &i) in b.iter_mut().zip(&self.perm) {
            *v = rhs[i as usize];
        }
        self.solve_band(&mut b);
        for (&v, &i) in b.iter().zip(&self.perm) {
            rhs[i as usize] = v;
        }
        self.work = b;
    }

    /// Any band: L with the row interchanges in the order they were made, then U (of
    /// bandwidth `kl + ku`).
    fn solve_band(&self, b: &mut [f64]) {
        let (n, kl, ku, ldab) = (self.n, self.kl, self.ku, self.ldab);
        let diag = kl + ku;
        for j in 0..n {
            let p = self.piv[j];
            if p != j {
                b.swap(j, p);
            }
            let bj = b[j];
            if bj != 0.0 {
                let km = kl.min(n - 1 - j);
                let col = &self.ab[j * ldab + diag + 1..j * ldab + diag + 1 + km];
                for (x, &l) in b[j + 1..=j + km].iter_mut().zip(col) {
                    *x -= l * bj;
                }
            }
        }
        for j in (0..n).rev() {
            let bj = b[j] * self.inv_diag[j];
            b[j] = bj;
            let lm = diag.min(j);
            let col = &self.ab[j * ldab + diag - lm..j * ldab + diag];
            for (x, &u) in b[j - lm..j].iter_mut().zip(col) {
                *x -= u * bj;
            }
        }
    }

    /// `kl = ku = 1` (a chain): the same passes on the packed factors, with the running
    /// entries in registers (the general loops store and reload them, a dependency through
    /// memory at every row), reading the right-hand side through the numbering in the forward
    /// pass and writing the solution back through it in the backward one.
    fn solve_tridiagonal(&mut self, rhs: &mut [f64]) {
        // the forward pass reads all of `rhs` before the backward pass writes any of it
        self.tridiagonal_forward(rhs);
        let n = self.n;
        let (perm, u, b) = (&self.perm[..n], &self.tri_u[..n], &self.work[..n]);
        tridiagonal_backward(u, b, |j, x| rhs[perm[j] as usize] = x);
    }

    /// True for a band of one sub- and one super-diagonal (a chain), which has its own
    /// elimination and solve ([`solve_tridiagonal_mapped`](Self::solve_tridiagonal_mapped)).
    pub fn is_tridiagonal(&self) -> bool {
        self.kl == 1 && self.ku == 1
    }

    /// For a [tridiagonal](Self::is_tridiagonal) band: solves `M y = src` and writes
    /// `dst[i] = map(i, y[i])`, reading `src` and writing `dst` in the two passes of the solve
    /// (no copy of the right-hand side, no pass for `map`).
    pub fn solve_tridiagonal_mapped(&mut self, src: &[f64], dst: &mut [f64], mut map: impl FnMut(usize, f64) -> f64) {
        debug_assert!(self.is_tridiagonal());
        self.tridiagonal_forward(src);
        let n = self.n;
        let (perm, u, b) = (&self.perm[..n], &self.tri_u[..n], &self.work[..n]);
        tridiagonal_backward(u, b, |j, x| {
            let i = perm[j] as usize;
            dst[i] = map(i, x);
        });
    }

    /// The forward pass (L, with its row interchanges) of the tridiagonal solve, reading the
    /// right-hand side through the numbering, into `work`.
    fn tridiagonal_forward(&mut self, rhs: &[f64]) {
        let n = self.n;
        let (perm, factors, swap) = (&self.perm[..n], &self.tri_l[..n], &self.tri_swap[..n]);
        let b = &mut self.work[..n];
        let mut carry = rhs[perm[0] as usize];
        for j in 0..n - 1 {
            let next = rhs[perm[j + 1] as usize];
            // the pivot of column j is row j or j + 1
            let (bj, below) = if swap[j] { (next, carry) } else { (carry, next) };
            let [l, inv] = factors[j];
            b[j] = bj * inv;
            carry = below - l * bj;
        }
        b[n - 1] = carry * factors[n - 1][1];
    }
}

/// The backward pass (the row-scaled U, unit diagonal, two super-diagonals) of the
/// tridiagonal solve on the forward pass's scaled `b`; `put(j, x)` receives the solution's
/// `j`-th entry in the renumbered order.
#[inline(always)]
fn tridiagonal_backward(u: &[[f64; 2]], b: &[f64], mut put: impl FnMut(usize, f64)) {
    let n = b.len();
    let (mut row, mut above) = (b[n - 1], if n >= 2 { b[n - 2] } else { 0.0 });
    for j in (0..n).rev() {
        let [u1, u2] = u[j];
        let x = row;
        put(j, x);
        if j >= 1 {
            row = above - u1 * x;
            above = if j >= 2 { b[j - 2] - u2 * x } else { 0.0 };
        }
    }
}

/// The reverse Cuthill–McKee numbering of the symmetrized pattern: `perm[a]` is the original
/// index of the `a`-th state. Each connected component is numbered breadth-first from a
/// pseudo-peripheral state (the far end of a breadth-first search from a state of least
/// degree), neighbours in order of increasing degree; the whole numbering is then reversed.
fn reverse_cuthill_mckee(n: usize, pattern: &[(usize, usize)]) -> Vec<usize> {
    // adjacency in compressed rows, without self-loops or duplicates
    let mut deg = vec![0usize; n + 1];
    for &(i, j) in pattern {
        if i != j {
            deg[i] += 1;
            deg[j] += 1;
        }
    }
    let mut start = vec![0usize; n + 1];
    for i in 0..n {
        start[i + 1] = start[i] + deg[i];
    }
    let mut fill = start.clone();
    let mut adj = vec![0usize; start[n]];
    for &(i, j) in pattern {
        if i != j {
            adj[fill[i]] = j;
            fill[i] += 1;
            adj[fill[j]] = i;
            fill[j] += 1;
        }
    }
    let mut degree = vec![0usize; n];
    for i in 0..n {
        let row = &mut adj[start[i]..start[i + 1]];
        row.sort_unstable();
        let mut k = 0;
        for r in 0..row.len() {
            if r == 0 || row[r] != row[r - 1] {
                row[k] = row[r];
                k += 1;
            }
        }
        degree[i] = k;
    }
    let neighbours = |i: usize| &adj[start[i]..start[i] + degree[i]];
    let mut order = Vec::with_capacity(n);
    let mut seen = vec![false; n];
    // breadth-first from `root`; returns the last state reached
    let bfs = |root: usize, seen: &mut [bool], out: &mut Vec<usize>| {
        let first = out.len();
        seen[root] = true;
        out.push(root);
        let mut head = first;
        let mut next: Vec<usize> = Vec::new();
        while head < out.len() {
            let i = out[head];
            head += 1;
            next.clear();
            next.extend(neighbours(i).iter().copied().filter(|&j| !seen[j]));
            next.sort_unstable_by_key(|&j| (degree[j], j));
            for &j in &next {
                seen[j] = true;
                out.push(j);
            }
        }
        out[out.len() - 1]
    };
    let mut by_degree: Vec<usize> = (0..n).collect();
    by_degree.sort_unstable_by_key(|&i| (degree[i], i));
    let mut probe = Vec::new();
    let mut probe_seen = vec![false; n];
    for &root in &by_degree {
        if seen[root] {
            continue;
        }
        // the far end of a search from the least-degree state is a pseudo-peripheral state
        probe.clear();
        let far = bfs(root, &mut probe_seen, &mut probe);
        bfs(far, &mut seen, &mut order);
    }
    order.reverse();
    order
}

#[cfg(test)]
mod tests {
    use super::{BandedLu, MAX_BANDWIDTH, reverse_cuthill_mckee};

    /// A shuffled tridiagonal pattern is recognised as band 1 and solved: with pivoting (a
    /// diagonal small against the off-diagonals) to a round-off residual, and exactly when the
    /// matrix is well conditioned.
    #[test]
    fn shuffled_tridiagonal_with_pivoting() {
        let n = 300;
        // a fixed scramble of 0..n
        let shuffle: Vec<usize> = (0..n).map(|i| (i * 7 + 3) % n).collect();
        for d in [1e-3, 10.0] {
            let mut pattern = Vec::new();
            let mut values = Vec::new();
            let mut dense = vec![0.0; n * n];
            for i in 0..n {
                for (j, v) in [(i.wrapping_sub(1), 2.0 + i as f64 * 0.01), (i, d), (i + 1, -3.0)] {
                    if j < n {
                        let (a, b) = (shuffle[i], shuffle[j]);
                        pattern.push((a, b));
                        values.push(v);
                        dense[a * n + b] += v;
                    }
                }
            }
            let mut lu = BandedLu::try_new(n, &pattern).expect("a band pattern");
            assert_eq!((lu.kl, lu.ku), (1, 1));
            // the unrolled elimination is the general one
            assert!(lu.factor(&values));
            let (ab, piv) = (lu.ab.clone(), lu.piv.clone());
            lu.ab.fill(0.0);
            for (&p, &v) in lu.pos.iter().zip(&values) {
                lu.ab[p] += v;
            }
            assert!(lu.factor_band());
            assert_eq!(lu.piv, piv);
            for (a, b) in lu.ab.iter().zip(&ab) {
                assert!((a - b).abs() <= 1e-15 * a.abs().max(1.0));
            }
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let mul =
                |v: &[f64]| -> Vec<f64> { (0..n).map(|i| (0..n).map(|j| dense[i * n + j] * v[j]).sum()).collect() };
            let rhs = mul(&x);
            let mut b = rhs.clone();
            lu.solve(&mut b);
            // the general band loops agree with the tridiagonal ones (which scale U's rows by
            // the pivots: the same to round-off where the matrix is well conditioned, and
            // either solves the system to a round-off residual)
            let mut general: Vec<f64> = lu.perm.iter().map(|&i| rhs[i as usize]).collect();
            lu.solve_band(&mut general);
            let mut unpermuted = vec![0.0; n];
            for (a, &i) in lu.perm.iter().enumerate() {
                unpermuted[i as usize] = general[a];
                if d > 1.0 {
                    let i = i as usize;
                    assert!((general[a] - b[i]).abs() <= 1e-14 * b[i].abs().max(1.0), "row {i}");
                }
            }
            let residual = mul(&unpermuted).iter().zip(&rhs).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(residual < 1e-12, "d = {d}: residual of the band loops {residual:e}");
            let residual = mul(&b).iter().zip(&rhs).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(residual < 1e-12, "d = {d}: residual {residual:e}");
            // the solve from one vector into another, mapped, is the in-place solve (bit for
            // bit), and leaves its source alone
            let mut mapped = vec![f64::NAN; n];
            lu.solve_tridiagonal_mapped(&rhs, &mut mapped, |i, y| 2.0 * y - x[i]);
            assert_eq!(rhs, mul(&x));
            for i in 0..n {
                assert_eq!(mapped[i].to_bits(), (2.0 * b[i] - x[i]).to_bits(), "row {i}");
            }
            if d > 1.0 {
                let err = b.iter().zip(&x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                assert!(err < 1e-13, "d = {d}: error {err:e}");
            }
        }
    }

    #[test]
    fn wide_patterns_are_left_to_the_sparse_lu() {
        // a star: one state coupled to all others has no small band in any numbering
        let n = 200;
        let mut pattern: Vec<(usize, usize)> = (0..n).map(|i| (i, i)).collect();
        pattern.extend((1..n).flat_map(|i| [(0, i), (i, 0)]));
        assert!(BandedLu::try_new(n, &pattern).is_none());
        assert!(MAX_BANDWIDTH < n / 2);
    }

    /// The factors packed for the solve as the elimination goes are those the band it leaves
    /// gives (as they were once packed, in a pass after it), for chains of 2 to 6 unknowns
    /// with and without row interchanges; an infinite or NaN entry is refused.
    #[test]
    fn the_packed_factors_are_the_eliminated_bands() {
        for n in 2usize..=6 {
            for d in [1e-3, 10.0] {
                let mut pattern = Vec::new();
                let mut values = Vec::new();
                for i in 0..n {
                    for (j, v) in [(i.wrapping_sub(1), 2.0 + i as f64), (i, d * (1.0 + 0.1 * i as f64)), (i + 1, -3.0)]
                    {
                        if j < n {
                            pattern.push((i, j));
                            values.push(v);
                        }
                    }
                }
                let mut lu = BandedLu::try_new(n, &pattern).expect("a band pattern");
                assert!(lu.is_tridiagonal(), "n = {n}");
                assert!(lu.factor(&values), "n = {n}, d = {d}");
                for j in 0..n {
                    let (c, inv) = (4 * j, &lu.inv_diag);
                    let above = |k: usize, v: f64| if j >= k { v * inv[j - k] } else { 0.0 };
                    assert_eq!(lu.tri_l[j], [lu.ab[c + 3], inv[j]], "n = {n}, d = {d}, column {j}");
                    assert_eq!(lu.tri_swap[j], lu.piv[j] != j, "n = {n}, d = {d}, column {j}");
                    assert_eq!(
                        lu.tri_u[j],
                        [above(1, lu.ab[c + 1]), above(2, lu.ab[c])],
                        "n = {n}, d = {d}, column {j}"
                    );
                }
                for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
                    let mut v = values.clone();
                    v[values.len() / 2] = bad;
                    assert!(!lu.factor(&v), "n = {n}: {bad} is refused");
                }
            }
        }
    }

    #[test]
    fn singular_matrices_are_reported() {
        let pattern = [(0, 0), (0, 1), (1, 0), (1, 1)];
        let mut lu = BandedLu::try_new(2, &pattern).unwrap();
        assert!(!lu.factor(&[1.0, 2.0, 2.0, 4.0]));
        assert!(!lu.factor(&[1.0, f64::NAN, 0.0, 1.0]));
        assert!(lu.factor(&[0.0, 1.0, 1.0, 0.0]), "pivoting handles a zero diagonal");
    }

    #[test]
    fn the_numbering_is_a_permutation_over_several_components() {
        let pattern = [(0, 3), (3, 5), (1, 4), (2, 2)];
        let mut p = reverse_cuthill_mckee(6, &pattern);
        p.sort_unstable();
        assert_eq!(p, (0..6).collect::<Vec<_>>());
    }
}
