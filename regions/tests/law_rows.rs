//! A region's rows hold their digits where `G_i K - S_i` nearly cancels.
//!
//! On a generated 5-parameter problem (`empc example random --variables 10
//! --rows 25 --parameters 5 --seed 8`) the region of the active set
//! {2, 3, 4, 6, 9, 10, 14, 16, 21, 22} is a needle of radius 6e-9 along the
//! parameter box of 660. Its primal rows are 3e-7 to 7e-6 of their terms;
//! formed from K in double precision alone they came out 2.4e-10 off their
//! direction, which at |theta| ~ 660 moved them by 1.6e-7, thirty times the
//! needle's radius: the stored polytope overlapped its neighbours. Here
//! every primal row is held against the row of the exact KKT solution
//! (rational arithmetic on the problem's floats).

use empc::generators::{random_mpqp, RandomMpqpSize};
use empc::kkt::HessianFactor;
use empc::{ActiveSet, Tolerances};
use empc_regions::{CriticalRegion, RowOrigin};
use num_rational::BigRational;
use num_traits::{ToPrimitive, Zero};

fn rat(x: f64) -> BigRational {
    BigRational::from_float(x).expect("finite")
}

/// Solves the square system `m x = rhs` (columns of rhs at once) by Gauss-
/// Jordan elimination in rationals.
fn solve(mut m: Vec<Vec<BigRational>>, mut rhs: Vec<Vec<BigRational>>) -> Vec<Vec<BigRational>> {
    let size = m.len();
    for col in 0..size {
        let pivot = (col..size)
            .find(|&r| !m[r][col].is_zero())
            .expect("regular");
        m.swap(col, pivot);
        rhs.swap(col, pivot);
        let p = m[col][col].clone();
        for r in 0..size {
            if r == col || m[r][col].is_zero() {
                continue;
            }
            let f = &m[r][col] / &p;
            for j in col..size {
                let v = &f * &m[col][j];
                m[r][j] -= v;
            }
            for j in 0..rhs[r].len() {
                let v = &f * &rhs[col][j];
                rhs[r][j] -= v;
            }
        }
    }
    (0..size)
        .map(|r| rhs[r].iter().map(|v| v / &m[r][r]).collect())
        .collect()
}

#[test]
fn rows_of_a_needle_are_exact_to_round_off() {
    let size = RandomMpqpSize {
        variables: 10,
        rows: 25,
        parameters: 5,
        seed: 8,
    };
    let (qp, _) = random_mpqp(size).unwrap();
    let tol = Tolerances::default();
    let hf = HessianFactor::new(&qp);
    let active = ActiveSet::from_rows([2, 3, 4, 6, 9, 10, 14, 16, 21, 22]);
    let built = CriticalRegion::candidate(&qp, &hf, &active, &tol).expect("a region");
    let region = &built.region;
    // The exact law: [H G_A'; G_A 0] [K k; L l] = [-F -f; S_A w_A].
    let (n, p) = (qp.n(), qp.p());
    let rows = active.rows();
    let k = rows.len();
    let mut m = vec![vec![BigRational::zero(); n + k]; n + k];
    let mut rhs = vec![vec![BigRational::zero(); p + 1]; n + k];
    for i in 0..n {
        for j in 0..n {
            m[i][j] = rat(qp.h()[(i, j)]);
        }
        for (r, &a) in rows.iter().enumerate() {
            m[i][n + r] = rat(qp.g()[(a, i)]);
            m[n + r][i] = rat(qp.g()[(a, i)]);
        }
        for c in 0..p {
            rhs[i][c] = -rat(qp.f_theta()[(i, c)]);
        }
        rhs[i][p] = -rat(qp.f()[i]);
    }
    for (r, &a) in rows.iter().enumerate() {
        for c in 0..p {
            rhs[n + r][c] = rat(qp.s_theta()[(a, c)]);
        }
        rhs[n + r][p] = rat(qp.w()[a]);
    }
    let x = solve(m, rhs);
    let mut checked = 0;
    for (row, origin) in region.polytope.origins.iter().enumerate() {
        let RowOrigin::Primal(i) = *origin else {
            continue;
        };
        // a = G_i K - S_i, b = w_i - G_i k, exactly; then to floats.
        let exact: Vec<f64> = (0..=p)
            .map(|c| {
                let mut s = BigRational::zero();
                for (j, xj) in x.iter().enumerate().take(n) {
                    s += rat(qp.g()[(i, j)]) * &xj[c];
                }
                let v = if c < p {
                    s - rat(qp.s_theta()[(i, c)])
                } else {
                    rat(qp.w()[i]) - s
                };
                v.to_f64().unwrap()
            })
            .collect();
        let norm = exact[..p].iter().map(|v| v * v).sum::<f64>().sqrt();
        for c in 0..p {
            let error = (region.polytope.a[(row, c)] - exact[c] / norm).abs();
            assert!(
                error < 1e-14,
                "row {row} ({origin:?}), entry {c}: off by {error:e}"
            );
        }
        let error = (region.polytope.b[row] - exact[p] / norm).abs();
        assert!(
            error < 1e-14 * region.polytope.b[row].abs().max(1.0),
            "row {row} ({origin:?}), offset: off by {error:e}"
        );
        checked += 1;
    }
    assert!(checked >= 10, "{checked} primal rows");
}
