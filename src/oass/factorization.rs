//! The updated KKT factorization of the online solver.
//!
//! Goldfarb and Idnani (1983, Math. Prog. 27), in the form of Powell's
//! implementation: with `H = L L'` (Cholesky) and the active rows as columns
//! `N = G_A'`, keep an `n x n` matrix `J = L^-T Q` (Q orthogonal) and an upper
//! triangular `R` (k x k, k = |A|) with
//!
//! ```text
//! J' H J = I,        J' N = [ R ; 0 ].
//! ```
//!
//! Write `J = [J1 J2]` (k and n - k columns). The equality-constrained QP
//! `min 1/2 z'Hz + g'z  s.t.  N'z = b_A` then has the solution
//! `z = J1 R'^-1 b_A - J2 J2' g`, `lambda = -R^-1 (R'^-1 b_A + J1' g)`, which
//! costs O(n^2). Adding a row computes `d = J'a` and rotates columns k..n of J
//! with Givens rotations so that `d[k+1..] = 0` (O(n (n - k))); removing a row
//! deletes a column of R and restores the triangle with rotations of
//! neighbouring rows of R and columns of J (O(n k)). `|d[k..]|` is the part of
//! the new row outside the span of the active rows, measured in the metric of
//! `H^-1`, and serves as the linear-independence test.

use nalgebra::{DMatrix, DVector};

/// The factorization and its workspace. Rows are referred to by the caller's
/// row index; positions (0..k) are the order in which rows entered.
#[derive(Debug, Clone)]
pub struct KktFactor {
    n: usize,
    /// `L^-T`, the starting J (upper triangular).
    linv_t: DMatrix<f64>,
    j: DMatrix<f64>,
    /// Upper-left k x k block is R; the rest is scratch.
    r: DMatrix<f64>,
    /// Row of G at each position.
    rows: Vec<usize>,
    /// Scratch of the same capacity as `rows`, for [`KktFactor::refactorize`].
    rebuild_rows: Vec<usize>,
    /// `J' a` of the last projected row.
    d: DVector<f64>,
    /// Givens rotations applied since construction.
    rotations: usize,
}

/// The result of projecting a candidate row on the active rows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// `|d[k..]|`: the row's component outside the span of the active rows.
    pub residual: f64,
    /// `|d| = |L^-1 a|`: the row's norm in the same metric.
    pub norm: f64,
}

impl KktFactor {
    /// Factors H (must be positive definite; `None` otherwise) and starts with
    /// no active rows.
    pub fn new(h: &DMatrix<f64>) -> Option<Self> {
        let n = h.nrows();
        let chol = nalgebra::Cholesky::new(h.clone())?;
        let lt = chol.l().transpose();
        let linv_t = lt.solve_upper_triangular(&DMatrix::identity(n, n))?;
        Some(Self {
            n,
            j: linv_t.clone(),
            linv_t,
            r: DMatrix::zeros(n, n),
            rows: Vec::with_capacity(n),
            rebuild_rows: Vec::with_capacity(n),
            d: DVector::zeros(n),
            rotations: 0,
        })
    }

    /// Drops every active row (J back to `L^-T`), O(n^2).
    pub fn reset(&mut self) {
        self.j.copy_from(&self.linv_t);
        self.rows.clear();
    }

    /// Rebuilds J and R from `L^-T` for the active rows, re-added in factor
    /// order (their columns of `gt`, which is G'): discards the drift of the
    /// updates. O(k n^2) and allocation-free (the rows move to a scratch list
    /// of the same capacity and back).
    pub fn refactorize(&mut self, gt: &DMatrix<f64>) {
        std::mem::swap(&mut self.rows, &mut self.rebuild_rows);
        self.reset();
        for pos in 0..self.rebuild_rows.len() {
            let row = self.rebuild_rows[pos];
            self.project(gt.column(row).as_slice());
            self.add_projected(row);
        }
        self.rebuild_rows.clear();
    }

    /// Number of active rows k.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Rows of G in factor order.
    pub fn rows(&self) -> &[usize] {
        &self.rows
    }

    /// Givens rotations applied so far (the work counter of the updates).
    pub fn rotations(&self) -> usize {
        self.rotations
    }

    /// Position of a row, if active.
    pub fn position(&self, row: usize) -> Option<usize> {
        self.rows.iter().position(|&r| r == row)
    }

    /// Computes `d = J' a` for a candidate row `a` (a column of G'), keeps it
    /// for [`KktFactor::add_projected`] and [`KktFactor::dependence`].
    pub fn project(&mut self, a: &[f64]) -> Projection {
        let k = self.rows.len();
        for c in 0..self.n {
            self.d[c] = dot(self.j.column(c).as_slice(), a);
        }
        let residual = self.d.rows(k, self.n - k).norm();
        Projection {
            residual,
            norm: self.d.norm(),
        }
    }

    /// For a projected row that depends on the active rows, its coefficients
    /// `alpha` with `a = N alpha` (factor order): `R alpha = d[..k]`.
    pub fn dependence(&self, alpha: &mut DVector<f64>) {
        let k = self.rows.len();
        for i in (0..k).rev() {
            let mut v = self.d[i];
            for l in (i + 1)..k {
                v -= self.r[(i, l)] * alpha[l];
            }
            alpha[i] = v / self.r[(i, i)];
        }
    }

    /// Appends the last projected row as `row` (call only when it is
    /// independent). Rotates columns k..n of J so that `J'a` has a single
    /// nonzero below position k.
    pub fn add_projected(&mut self, row: usize) {
        let k = self.rows.len();
        debug_assert!(k < self.n);
        for l in ((k + 1)..self.n).rev() {
            let (x, y) = (self.d[l - 1], self.d[l]);
            if y == 0.0 {
                continue;
            }
            let rho = x.hypot(y);
            let (c, s) = (x / rho, y / rho);
            self.d[l - 1] = rho;
            self.d[l] = 0.0;
            rotate_columns(&mut self.j, l - 1, l, c, s);
            self.rotations += 1;
        }
        for i in 0..=k {
            self.r[(i, k)] = self.d[i];
        }
        self.rows.push(row);
    }

    /// Removes the row at `pos`: drops column `pos` of R and restores the
    /// triangle with rotations of rows (l, l + 1) of R and columns of J.
    pub fn remove(&mut self, pos: usize) {
        let k = self.rows.len();
        for c in pos..(k - 1) {
            for i in 0..=(c + 1) {
                self.r[(i, c)] = self.r[(i, c + 1)];
            }
        }
        for l in pos..(k - 1) {
            let (x, y) = (self.r[(l, l)], self.r[(l + 1, l)]);
            if y != 0.0 {
                let rho = x.hypot(y);
                let (c, s) = (x / rho, y / rho);
                self.r[(l, l)] = rho;
                self.r[(l + 1, l)] = 0.0;
                for col in (l + 1)..(k - 1) {
                    let (u, v) = (self.r[(l, col)], self.r[(l + 1, col)]);
                    self.r[(l, col)] = c * u + s * v;
                    self.r[(l + 1, col)] = -s * u + c * v;
                }
                rotate_columns(&mut self.j, l, l + 1, c, s);
                self.rotations += 1;
            }
        }
        self.rows.remove(pos);
    }

    /// Solves `min 1/2 z'Hz + g'z s.t. a_i'z = b_a[i]` for the active rows
    /// (b_a in factor order): z and the multipliers (factor order). `jg` and
    /// `y` are workspace of length n.
    pub fn solve(
        &self,
        g: &DVector<f64>,
        b_a: &DVector<f64>,
        z: &mut DVector<f64>,
        lambda: &mut DVector<f64>,
        jg: &mut DVector<f64>,
        y: &mut DVector<f64>,
    ) {
        let k = self.rows.len();
        // 1. jg = J' g.
        jg.gemv_tr(1.0, &self.j, g, 0.0);
        // 2. y1 = R'^-1 b_A (forward substitution), y2 = -J2' g.
        for i in 0..k {
            let col = self.r.column(i);
            let v = b_a[i] - dot(&col.as_slice()[..i], &y.as_slice()[..i]);
            y[i] = v / self.r[(i, i)];
        }
        for i in k..self.n {
            y[i] = -jg[i];
        }
        // 3. z = J y.
        z.gemv(1.0, &self.j, y, 0.0);
        // 4. lambda = -R^-1 (y1 + J1' g) (back substitution).
        for i in (0..k).rev() {
            let mut v = -(y[i] + jg[i]);
            for l in (i + 1)..k {
                v -= self.r[(i, l)] * lambda[l];
            }
            lambda[i] = v / self.r[(i, i)];
        }
    }

    /// Largest entry of `|J'HJ - I|` and of `|J'N - [R; 0]|` for the active
    /// rows taken from `gt` (G', one column per row): how far the updated
    /// factors are from reconstructing the KKT matrix. O(n^3); for tests and
    /// diagnostics.
    pub fn reconstruction_error(&self, h: &DMatrix<f64>, gt: &DMatrix<f64>) -> f64 {
        let k = self.rows.len();
        let jhj = self.j.transpose() * h * &self.j;
        let mut err = (jhj - DMatrix::<f64>::identity(self.n, self.n)).amax();
        for (pos, &row) in self.rows.iter().enumerate() {
            let col = self.j.transpose() * gt.column(row);
            for i in 0..self.n {
                let expected = if i <= pos { self.r[(i, pos)] } else { 0.0 };
                err = err.max((col[i] - expected).abs());
            }
        }
        debug_assert!(k <= self.n);
        err
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Columns (p, q) of J <- (c p + s q, -s p + c q).
fn rotate_columns(j: &mut DMatrix<f64>, p: usize, q: usize, c: f64, s: f64) {
    let n = j.nrows();
    let data = j.as_mut_slice();
    let (left, right) = data.split_at_mut(q * n);
    let cp = &mut left[p * n..(p + 1) * n];
    let cq = &mut right[..n];
    for (u, v) in cp.iter_mut().zip(cq.iter_mut()) {
        let (a, b) = (*u, *v);
        *u = c * a + s * b;
        *v = -s * a + c * b;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use empc_testkit::Rng;

    /// A seeded matrix, entries uniform in [-1, 1) (empc-testkit's generator
    /// only: its fixtures are of another build of this crate).
    fn random_matrix(rows: usize, cols: usize, seed: u64) -> DMatrix<f64> {
        let mut rng = empc_testkit::rng(seed);
        DMatrix::from_fn(rows, cols, |_, _| rng.random_range(-1.0..1.0))
    }

    fn spd(n: usize, seed: u64) -> DMatrix<f64> {
        let m = random_matrix(n, n, seed);
        m.transpose() * &m + DMatrix::identity(n, n) * 0.5
    }

    #[test]
    fn updates_reconstruct_the_kkt_matrix() {
        let n = 7;
        let h = spd(n, 1);
        let gt = random_matrix(n, 10, 2);
        let mut f = KktFactor::new(&h).unwrap();
        for (row, remove) in [
            (0, None),
            (3, None),
            (5, None),
            (1, Some(1)),
            (9, None),
            (2, Some(0)),
            (4, None),
        ] {
            let a: Vec<f64> = gt.column(row).iter().copied().collect();
            let proj = f.project(&a);
            assert!(proj.residual > 1e-6 * proj.norm);
            f.add_projected(row);
            if let Some(pos) = remove {
                f.remove(pos);
            }
            let err = f.reconstruction_error(&h, &gt);
            assert!(err < 1e-12, "after row {row}: {err}");
        }
        assert_eq!(f.rows(), &[5, 1, 9, 2, 4]);
        // A rebuild keeps the rows and their order and gives the factors of
        // a fresh factorization that adds them in that order.
        f.refactorize(&gt);
        assert_eq!(f.rows(), &[5, 1, 9, 2, 4]);
        let mut fresh = KktFactor::new(&h).unwrap();
        for row in [5, 1, 9, 2, 4] {
            fresh.project(gt.column(row).as_slice());
            fresh.add_projected(row);
        }
        assert_eq!(f.j, fresh.j);
        assert_eq!(f.r.view((0, 0), (5, 5)), fresh.r.view((0, 0), (5, 5)));
        assert!(f.reconstruction_error(&h, &gt) < 1e-12);
    }

    #[test]
    fn solve_matches_dense_kkt() {
        let n = 6;
        let h = spd(n, 3);
        let gt = random_matrix(n, 3, 4);
        let g = DVector::from_fn(n, |i, _| i as f64 - 2.0);
        let b = DVector::from_vec(vec![0.3, -0.2, 1.0]);
        let mut f = KktFactor::new(&h).unwrap();
        for row in 0..3 {
            let a: Vec<f64> = gt.column(row).iter().copied().collect();
            f.project(&a);
            f.add_projected(row);
        }
        let (mut z, mut lam, mut jg, mut y) = (
            DVector::zeros(n),
            DVector::zeros(n),
            DVector::zeros(n),
            DVector::zeros(n),
        );
        f.solve(&g, &b, &mut z, &mut lam, &mut jg, &mut y);
        // Dense KKT: [H N; N' 0] [z; lambda] = [-g; b].
        let mut kkt = DMatrix::zeros(n + 3, n + 3);
        kkt.view_mut((0, 0), (n, n)).copy_from(&h);
        kkt.view_mut((0, n), (n, 3)).copy_from(&gt);
        kkt.view_mut((n, 0), (3, n)).copy_from(&gt.transpose());
        let mut rhs = DVector::zeros(n + 3);
        rhs.rows_mut(0, n).copy_from(&(-&g));
        rhs.rows_mut(n, 3).copy_from(&b);
        let sol = kkt.lu().solve(&rhs).unwrap();
        assert!((sol.rows(0, n) - &z).amax() < 1e-10);
        assert!((sol.rows(n, 3) - lam.rows(0, 3)).amax() < 1e-10);
    }

    #[test]
    fn dependent_row_has_no_residual_and_known_coefficients() {
        let n = 4;
        let h = spd(n, 5);
        let gt = random_matrix(n, 2, 6);
        let mut f = KktFactor::new(&h).unwrap();
        for row in 0..2 {
            let a: Vec<f64> = gt.column(row).iter().copied().collect();
            f.project(&a);
            f.add_projected(row);
        }
        let combo: Vec<f64> = (0..n)
            .map(|i| 2.0 * gt[(i, 0)] - 0.5 * gt[(i, 1)])
            .collect();
        let proj = f.project(&combo);
        assert!(proj.residual < 1e-12 * proj.norm);
        let mut alpha = DVector::zeros(n);
        f.dependence(&mut alpha);
        assert!((alpha[0] - 2.0).abs() < 1e-12 && (alpha[1] + 0.5).abs() < 1e-12);
    }
}
