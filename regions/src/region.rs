//! The critical region of an active set (Bemporad, Morari, Dua,
//! Pistikopoulos 2002, Theorem 2).
//!
//! For a linearly independent active set A the KKT system gives the affine
//! laws `z(theta) = K theta + k` and `lambda_A(theta) = L theta + l`
//! ([`empc::kkt::affine_law`]). The law is optimal exactly where it is
//! primal feasible for the other rows and dual feasible for the active
//! inequality rows:
//!
//! ```text
//! Primal(i), i not in A:  (G_i K - S_i) theta <= w_i - G_i k
//! Dual(i),   i in A:      -L_i theta <= l_i          (inequality rows only)
//! ParamSet(j):            theta_A_j theta <= theta_b_j
//! ```
//!
//! Rows are scaled to unit norm, so slacks are distances in parameter space.
//! A row that vanishes identically (a weakly active constraint that stays
//! tight on the whole region, or a multiplier that is zero on the whole
//! region) is dropped; with a negative right-hand side it empties the region.
//! The region is kept when its Chebyshev radius exceeds `tol.min_radius`, and
//! its polytope is reduced to the facet rows.

use nalgebra::{DMatrix, DVector};

use empc::kkt::{self, AffineLaw, HessianFactor};
use empc::{ActiveSet, Mpqp, RowKind, Tolerances};

use crate::polytope::{Facet, Polytope, RowOrigin};

/// A full-dimensional critical region.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalRegion {
    /// Index in the partition.
    pub id: usize,
    /// The active set (equality rows included), linearly independent.
    pub active_set: ActiveSet,
    /// The region, facet rows only, each of unit norm.
    pub polytope: Polytope,
    /// `z = K theta + k`, `lambda_A = L theta + l`.
    pub law: AffineLaw,
    /// Per polytope row: the region across that facet, `None` on the
    /// boundary of the feasible parameter set.
    pub neighbors: Vec<Option<usize>>,
    pub chebyshev_center: DVector<f64>,
    pub chebyshev_radius: f64,
}

/// Why an active set gives no full-dimensional region.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rejection {
    /// The active rows are linearly dependent.
    Dependent,
    /// The region is empty or has no interior.
    NotFullDimensional,
}

/// A freshly built region with the facet data the explorer needs.
#[derive(Debug, Clone)]
pub struct BuiltRegion {
    pub region: CriticalRegion,
    /// Facets, `row` indexing `region.polytope`.
    pub facets: Vec<Facet>,
    /// Rows that are tight on the whole region: the active set plus weakly
    /// active rows whose primal row vanished. Two regions with the same key
    /// have the same law.
    pub tight_rows: ActiveSet,
    /// LPs solved to build it.
    pub lps: usize,
    /// True once the polytope is reduced to its facets.
    pub finished: bool,
}

impl CriticalRegion {
    /// z at theta.
    pub fn primal(&self, theta: &DVector<f64>) -> DVector<f64> {
        self.law.primal(theta)
    }

    /// lambda_A at theta, ordered like the active set.
    pub fn dual(&self, theta: &DVector<f64>) -> DVector<f64> {
        self.law.dual(theta)
    }

    /// Builds the region of an active set (equality rows must be included),
    /// its polytope reduced to the facet rows.
    pub fn build(
        qp: &Mpqp,
        hf: &HessianFactor,
        active: &ActiveSet,
        tol: &Tolerances,
    ) -> Result<BuiltRegion, Rejection> {
        let mut built = Self::candidate(qp, hf, active, tol)?;
        built.finish(tol);
        Ok(built)
    }

    /// The law, the full (unreduced) polytope and its Chebyshev ball, without
    /// the facet LPs: enough to decide whether a proposal is a new region.
    /// [`BuiltRegion::finish`] completes it.
    pub fn candidate(
        qp: &Mpqp,
        hf: &HessianFactor,
        active: &ActiveSet,
        tol: &Tolerances,
    ) -> Result<BuiltRegion, Rejection> {
        // Rows of the polytope come from the law and its rounding error,
        // each summed in twice the working precision: a row G_i K - S_i
        // can be 1e-6 of its terms (see `kkt::affine_law_refined`).
        let refined =
            kkt::affine_law_refined(qp, hf, active, tol).map_err(|_| Rejection::Dependent)?;
        let law = refined.rounded();
        let (high, low) = (&refined.high, &refined.low);
        let p = qp.p();
        let n = qp.n();
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut rhs: Vec<f64> = Vec::new();
        let mut origins: Vec<RowOrigin> = Vec::new();
        let mut tight = active.rows().to_vec();
        let gain_scale = 1.0_f64.max(law.gain.amax());
        let dual_scale = 1.0_f64.max(law.dual_gain.amax());
        let mut push =
            |row: Vec<f64>, b: f64, scale: f64, origin: RowOrigin| -> Result<bool, Rejection> {
                let norm = row.iter().map(|x| x * x).sum::<f64>().sqrt();
                if norm <= tol.linear_independence * scale {
                    // Vanishing row: 0 <= b holds everywhere or nowhere.
                    if tol.is_violated(b, Tolerances::row_scale(0.0, b)) {
                        return Err(Rejection::NotFullDimensional);
                    }
                    return Ok(false);
                }
                rows.push(row.iter().map(|x| x / norm).collect());
                rhs.push(b / norm);
                origins.push(origin);
                Ok(true)
            };
        for i in 0..qp.m() {
            match qp.row_kind(i) {
                RowKind::AlwaysTrue => {}
                RowKind::Equality => {}
                _ if active.contains(i) => {
                    let k = active.position(i).expect("row is active");
                    let row: Vec<f64> = (0..p).map(|j| -law.dual_gain[(k, j)]).collect();
                    push(row, law.dual_offset[k], dual_scale, RowOrigin::Dual(i))?;
                }
                _ => {
                    let gi = qp.g().row(i);
                    let row: Vec<f64> = (0..p)
                        .map(|j| {
                            kkt::dot2(
                                (0..n)
                                    .flat_map(|l| {
                                        [(gi[l], high.gain[(l, j)]), (gi[l], low.gain[(l, j)])]
                                    })
                                    .chain([(-qp.s_theta()[(i, j)], 1.0)]),
                            )
                        })
                        .collect();
                    let b = kkt::dot2(
                        (0..n)
                            .flat_map(|l| [(-gi[l], high.offset[l]), (-gi[l], low.offset[l])])
                            .chain([(qp.w()[i], 1.0)]),
                    );
                    let scale = gain_scale * gi.iter().map(|x| x.abs()).sum::<f64>()
                        + qp.s_theta().row(i).iter().map(|x| x.abs()).sum::<f64>();
                    if !push(row, b, 1.0_f64.max(scale), RowOrigin::Primal(i))? {
                        tight.push(i);
                    }
                }
            }
        }
        for j in 0..qp.q() {
            let row: Vec<f64> = (0..p).map(|c| qp.theta_a()[(j, c)]).collect();
            push(row, qp.theta_b()[j], 1.0, RowOrigin::ParamSet(j))?;
        }
        let count = rows.len();
        let a = DMatrix::from_fn(count, p, |i, j| rows[i][j]);
        let b = DVector::from_vec(rhs);
        let full = Polytope::new(a, b, origins);
        let (center, radius) = full.chebyshev(tol).ok_or(Rejection::NotFullDimensional)?;
        if !tol.is_full_dimensional(radius) {
            return Err(Rejection::NotFullDimensional);
        }
        Ok(BuiltRegion {
            region: CriticalRegion {
                id: 0,
                active_set: active.clone(),
                polytope: full,
                law,
                neighbors: Vec::new(),
                chebyshev_center: center,
                chebyshev_radius: radius,
            },
            facets: Vec::new(),
            tight_rows: ActiveSet::from_rows(tight),
            lps: 1,
            finished: false,
        })
    }
}

impl BuiltRegion {
    /// Reduces the polytope to its facet rows and records the facets (the
    /// LP-heavy step; idempotent).
    pub fn finish(&mut self, tol: &Tolerances) -> usize {
        if self.finished {
            return 0;
        }
        let mut lps = 0;
        let facets = self.region.polytope.facets(tol, &mut lps);
        if facets.is_empty() && !self.region.polytope.is_empty() {
            // At the full-dimensionality threshold the reduction's own LP
            // can find no interior: the rows stay (reduced to none, the
            // polytope would be the whole space and hold every parameter,
            // as a region of radius 1.09e-9 of a generated problem did), and
            // with no facet to cross the verifier sees what is beyond them.
            self.region.neighbors = vec![None; self.region.polytope.len()];
            self.lps += lps;
            self.finished = true;
            return lps;
        }
        let kept: Vec<usize> = facets.iter().map(|f| f.row).collect();
        self.region.polytope = self.region.polytope.select_rows(&kept);
        self.facets = facets
            .into_iter()
            .enumerate()
            .map(|(k, f)| Facet { row: k, ..f })
            .collect();
        self.region.neighbors = vec![None; self.region.polytope.len()];
        self.lps += lps;
        self.finished = true;
        lps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use empc::MpqpData;

    /// min 1/2 z^2 - theta z s.t. z <= 1, z <= 1 (a duplicate), theta in [-2, 2].
    fn duplicate_rows() -> Mpqp {
        let data = MpqpData {
            h: DMatrix::identity(1, 1),
            f: DVector::zeros(1),
            f_theta: DMatrix::from_row_slice(1, 1, &[-1.0]),
            g: DMatrix::from_row_slice(2, 1, &[1.0, 1.0]),
            w: DVector::from_vec(vec![1.0, 1.0]),
            s_theta: DMatrix::zeros(2, 1),
            equalities: vec![],
            theta_a: DMatrix::from_row_slice(2, 1, &[1.0, -1.0]),
            theta_b: DVector::from_vec(vec![2.0, 2.0]),
        };
        Mpqp::new(data, &Tolerances::default()).unwrap()
    }

    #[test]
    fn regions_of_a_duplicate_row_problem() {
        let tol = Tolerances::default();
        let qp = duplicate_rows();
        let hf = HessianFactor::new(&qp);
        // Nothing active: theta in [-2, 1], facets Primal(0) (Primal(1) is the same hyperplane) and ParamSet(1).
        let free = CriticalRegion::build(&qp, &hf, &ActiveSet::empty(), &tol).unwrap();
        assert_eq!(
            free.region.polytope.origins,
            vec![RowOrigin::Primal(0), RowOrigin::ParamSet(1)]
        );
        assert!((free.region.chebyshev_radius - 1.5).abs() < 1e-9);
        // Row 0 active: z = 1, lambda = theta - 1 >= 0; row 1 is tight on the whole region.
        let one = CriticalRegion::build(&qp, &hf, &ActiveSet::from_rows([0]), &tol).unwrap();
        assert_eq!(one.tight_rows, ActiveSet::from_rows([0, 1]));
        assert!((one.region.chebyshev_center[0] - 1.5).abs() < 1e-9);
        // Both rows active: dependent.
        assert_eq!(
            CriticalRegion::build(&qp, &hf, &ActiveSet::from_rows([0, 1]), &tol).unwrap_err(),
            Rejection::Dependent
        );
    }
}
