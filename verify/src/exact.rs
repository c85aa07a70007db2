//! Exact re-checks of LP certificates in binary-rational arithmetic.
//!
//! Every f64 of the file is an exact binary rational `m 2^e` (a
//! [`Dyadic`]); the claims of the certified checks are statements about
//! these numbers, and the certificates below prove them without rounding.
//! Sums and products of dyadics are dyadic, so the arithmetic needs no gcd
//! (num-bigint mantissas); the one division, of a bound by a positive
//! weight, is kept as a fraction ([`Bound`]) and compared by
//! cross-multiplication. The LP solver only proposes the certificate.
//!
//! 1. An upper bound `max { q'x : A x <= b } <= beta` (containment of a facet
//!    or a region in a half-space; a bounding box): multipliers y >= 0 with
//!    `A'y = q` give `q'x = y'A x <= b'y` (weak LP duality). The rows y
//!    supports are solved exactly for y (fraction-free Gauss-Jordan
//!    elimination on integers); when that fails (a degenerate or inexact
//!    dual) the float y is kept, its residual `e = q - A'y` is computed
//!    exactly and bounded over an exactly certified bounding box of the set:
//!    `q'x <= b'y + max_box e'x`.
//! 2. No ball of radius R in `{A x <= b}` (two regions do not overlap;
//!    the Chebyshev radius is not larger than claimed): y >= 0 with `A'y = 0`
//!    gives, for a ball (x, r) inside, `r sum_i y_i |a_i| <= b'y`, so
//!    `r <= b'y / sum_i y_i l_i` with dyadic lower bounds `l_i <= |a_i|`
//!    (Motzkin's transposition theorem, as a Farkas-type ray).
//! 3. A ball inside `{A x <= b}` (a region is full-dimensional): for each row
//!    `b_i - a_i c >= 0` and `(b_i - a_i c)^2 >= r^2 |a_i|^2`, no square root.
//! 4. A point outside `{A x <= b}`: one row with `a_i x > b_i`.
//!
//! Items 1 and 2 are first evaluated in outward-rounded intervals
//! ([`crate::interval`]) on the float multipliers: the same inequalities,
//! with every rounding error inside the bound, so a claim they prove is
//! proven. Only when the interval bound misses the claim (a loose residual,
//! an overflow, no box) do the rationals above run.

use std::cmp::Ordering;
use std::ops::{Add, Mul, Neg, Sub};

use empc::kkt::AffineLaw;
use empc::{ActiveSet, Mpqp, RowKind};
use nalgebra::{DMatrix, DVector};
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{Signed, ToPrimitive, Zero};

use crate::interval::{next_up, Interval};

/// An exact binary rational `m 2^e`.
#[derive(Debug, Clone)]
pub struct Dyadic {
    m: BigInt,
    e: i64,
}

impl Dyadic {
    pub fn zero() -> Self {
        Dyadic {
            m: BigInt::zero(),
            e: 0,
        }
    }

    pub fn one() -> Self {
        Dyadic {
            m: BigInt::from(1),
            e: 0,
        }
    }

    /// The exact value of a finite f64 (`None` for NaN and infinities).
    pub fn from_f64(x: f64) -> Option<Self> {
        if !x.is_finite() {
            return None;
        }
        if x == 0.0 {
            return Some(Self::zero());
        }
        let bits = x.to_bits();
        let biased = ((bits >> 52) & 0x7ff) as i64;
        let fraction = bits & ((1u64 << 52) - 1);
        let (mut mantissa, mut e) = if biased == 0 {
            (fraction, -1074)
        } else {
            (fraction | (1u64 << 52), biased - 1075)
        };
        let tz = mantissa.trailing_zeros();
        mantissa >>= tz;
        e += i64::from(tz);
        let m = BigInt::from(mantissa);
        Some(Dyadic {
            m: if x < 0.0 { -m } else { m },
            e,
        })
    }

    pub fn is_zero(&self) -> bool {
        self.m.is_zero()
    }

    pub fn is_negative(&self) -> bool {
        self.m.is_negative()
    }

    pub fn is_positive(&self) -> bool {
        self.m.is_positive()
    }

    /// A float near the value (not rounded in a known direction).
    pub fn to_f64(&self) -> f64 {
        scaled_f64(&self.m, self.e)
    }

    /// The integer `m 2^(e - base)` for `base <= e`.
    fn integer_at(&self, base: i64) -> BigInt {
        &self.m << usize::try_from(self.e - base).unwrap_or(0)
    }
}

/// `m 2^e` as a float, without overflow in the intermediate steps.
fn scaled_f64(m: &BigInt, e: i64) -> f64 {
    let bits = m.bits() as i64;
    let shift = (bits - 64).max(0);
    let top = (m >> usize::try_from(shift).unwrap_or(0))
        .to_f64()
        .unwrap_or(0.0);
    let mut k = e + shift;
    let mut f = top;
    while k > 1000 && f.is_finite() && f != 0.0 {
        f *= 2f64.powi(1000);
        k -= 1000;
    }
    while k < -1000 && f != 0.0 {
        f *= 2f64.powi(-1000);
        k += 1000;
    }
    f * 2f64.powi(k as i32)
}

impl Add for &Dyadic {
    type Output = Dyadic;
    fn add(self, o: &Dyadic) -> Dyadic {
        if self.m.is_zero() {
            return o.clone();
        }
        if o.m.is_zero() {
            return self.clone();
        }
        let e = self.e.min(o.e);
        Dyadic {
            m: self.integer_at(e) + o.integer_at(e),
            e,
        }
    }
}

impl Sub for &Dyadic {
    type Output = Dyadic;
    fn sub(self, o: &Dyadic) -> Dyadic {
        self + &(-o)
    }
}

impl Mul for &Dyadic {
    type Output = Dyadic;
    fn mul(self, o: &Dyadic) -> Dyadic {
        if self.m.is_zero() || o.m.is_zero() {
            return Dyadic::zero();
        }
        Dyadic {
            m: &self.m * &o.m,
            e: self.e + o.e,
        }
    }
}

impl Neg for &Dyadic {
    type Output = Dyadic;
    fn neg(self) -> Dyadic {
        Dyadic {
            m: -&self.m,
            e: self.e,
        }
    }
}

impl PartialEq for Dyadic {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}

impl Eq for Dyadic {}

impl PartialOrd for Dyadic {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Dyadic {
    fn cmp(&self, o: &Self) -> Ordering {
        let d = self - o;
        if d.m.is_positive() {
            Ordering::Greater
        } else if d.m.is_negative() {
            Ordering::Less
        } else {
            Ordering::Equal
        }
    }
}

/// `sum_i x_i y_i`.
fn dot<'a>(x: impl Iterator<Item = &'a Dyadic>, y: impl Iterator<Item = &'a Dyadic>) -> Dyadic {
    x.zip(y).fold(Dyadic::zero(), |s, (a, b)| &s + &(a * b))
}

/// The exact values of floats (`None` if one is not finite).
pub fn dyadics(v: impl IntoIterator<Item = f64>) -> Option<Vec<Dyadic>> {
    v.into_iter().map(Dyadic::from_f64).collect()
}

fn row_of(a: &DMatrix<f64>, i: usize) -> Option<Vec<Dyadic>> {
    dyadics((0..a.ncols()).map(|j| a[(i, j)]))
}

/// An exact value `num / den` with `den > 0`: a bound proven by a
/// certificate.
#[derive(Debug, Clone)]
pub struct Bound {
    num: Dyadic,
    den: Dyadic,
}

impl From<Dyadic> for Bound {
    fn from(num: Dyadic) -> Self {
        Bound {
            num,
            den: Dyadic::one(),
        }
    }
}

impl Bound {
    /// `num / den`; `None` unless `den > 0`.
    fn ratio(num: Dyadic, den: Dyadic) -> Option<Self> {
        den.is_positive().then_some(Bound { num, den })
    }

    /// A float `>= ` the value, within a few ulps (`None` when it overflows).
    pub fn up(&self) -> Option<f64> {
        let mut f = self.num.to_f64() / self.den.to_f64();
        if !f.is_finite() {
            let e = self.num.e - self.den.e;
            f = scaled_f64(&self.num.m, e) / self.den.m.to_f64().unwrap_or(f64::NAN);
        }
        for _ in 0..64 {
            if !f.is_finite() {
                return None;
            }
            if at_most(self, f) {
                return Some(f);
            }
            f = next_up(f);
        }
        None
    }
}

/// `x <= y` for a bound and a finite f64.
pub fn at_most(x: &Bound, y: f64) -> bool {
    Dyadic::from_f64(y).is_some_and(|y| x.num <= &y * &x.den)
}

/// A box `lo <= x <= hi` proven to contain a set; its corners are floats
/// (exact dyadics), rounded outward from the certified bounds.
#[derive(Debug, Clone)]
pub struct ExactBox {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl ExactBox {
    /// An interval that holds `max { e'x : lo <= x <= hi }` for every e in
    /// the intervals: per coordinate, `max_x e_j x_j` lies in the product
    /// of `e_j` and `[lo_j, hi_j]`.
    pub fn support_enclosed(&self, e: &[Interval]) -> Interval {
        e.iter().enumerate().fold(Interval::ZERO, |s, (j, &ej)| {
            s + ej
                * Interval {
                    lo: self.lo[j],
                    hi: self.hi[j],
                }
        })
    }

    /// `max { e'x : lo <= x <= hi }`, exactly.
    pub fn support_of(&self, e: &[Dyadic]) -> Dyadic {
        let mut s = Dyadic::zero();
        for (j, ej) in e.iter().enumerate() {
            let corner = if ej.is_positive() {
                self.hi[j]
            } else if ej.is_negative() {
                self.lo[j]
            } else {
                continue;
            };
            // The corners were finite when the box was made.
            if let Some(c) = Dyadic::from_f64(corner) {
                s = &s + &(ej * &c);
            }
        }
        s
    }
}

/// Solves `M y = t` (M given by columns, each of length k) exactly by
/// fraction-free Gauss-Jordan elimination (Bareiss): each equation is
/// scaled to integers, every entry stays an integer minor of the system, and
/// the division by the previous pivot is exact. Columns without pivot get
/// y = 0. Returns the numerators and the common denominator (> 0); `None`
/// when the system has no solution.
fn solve_columns(columns: &[Vec<Dyadic>], t: &[Dyadic]) -> Option<(Vec<BigInt>, BigInt)> {
    let solution = solve_system(columns, std::slice::from_ref(&t.to_vec()))?;
    let y = solution.numerators.into_iter().next()?;
    Some((y, solution.denominator))
}

/// The exact solution of `M Y = T` for several right-hand sides at once.
struct Solution {
    /// Per right-hand side, the numerators of y (columns without pivot: 0).
    numerators: Vec<Vec<BigInt>>,
    /// The common denominator (> 0).
    denominator: BigInt,
    /// The number of pivots: `columns.len()` when M has full column rank.
    rank: usize,
}

/// [`solve_columns`] for the right-hand sides `ts` (each of length k) at
/// once: one elimination, one common denominator. `None` when one of them
/// has no solution.
fn solve_system(columns: &[Vec<Dyadic>], ts: &[Vec<Dyadic>]) -> Option<Solution> {
    let k = ts.first().map_or(0, Vec::len);
    let s = columns.len();
    let width = s + ts.len();
    let mut m: Vec<Vec<BigInt>> = (0..k)
        .map(|r| {
            let entries: Vec<&Dyadic> = columns
                .iter()
                .map(|c| &c[r])
                .chain(ts.iter().map(|t| &t[r]))
                .collect();
            let base = entries
                .iter()
                .filter(|v| !v.is_zero())
                .map(|v| v.e)
                .min()
                .unwrap_or(0);
            entries.iter().map(|v| v.integer_at(base)).collect()
        })
        .collect();
    let mut pivots: Vec<(usize, usize)> = Vec::new();
    let mut previous = BigInt::from(1);
    let mut row = 0;
    for col in 0..s {
        if row == k {
            break;
        }
        let Some(r) = (row..k).find(|&r| !m[r][col].is_zero()) else {
            continue;
        };
        m.swap(row, r);
        let p = m[row][col].clone();
        for r in 0..k {
            if r == row {
                continue;
            }
            let f = m[r][col].clone();
            for j in 0..width {
                let v = &p * &m[r][j] - &f * &m[row][j];
                let (q, rem) = v.div_rem(&previous);
                if !rem.is_zero() {
                    return None; // cannot happen in exact arithmetic
                }
                m[r][j] = q;
            }
        }
        previous = p;
        pivots.push((row, col));
        row += 1;
    }
    if (row..k).any(|r| (s..width).any(|j| !m[r][j].is_zero())) {
        return None;
    }
    let negative = previous.is_negative();
    let numerators = (s..width)
        .map(|j| {
            let mut y = vec![BigInt::zero(); s];
            for &(r, c) in &pivots {
                y[c] = if negative { -&m[r][j] } else { m[r][j].clone() };
            }
            y
        })
        .collect();
    Some(Solution {
        numerators,
        denominator: if negative { -previous } else { previous },
        rank: pivots.len(),
    })
}

/// `num / den` (den > 0) as the nearest float or one ulp beside it.
fn ratio_f64(num: &BigInt, den: &BigInt) -> f64 {
    if num.is_zero() {
        return 0.0;
    }
    // A quotient of at least 64 significant bits, then one rounding.
    let shift = 64 + den.bits() as i64 - num.bits() as i64;
    let q = if shift >= 0 {
        (num << usize::try_from(shift).unwrap_or(0)) / den
    } else {
        (num >> usize::try_from(-shift).unwrap_or(0)) / den
    };
    scaled_f64(&q, -shift)
}

/// A linear system by columns (each a vector of exact dyadics), or its
/// right-hand sides.
type Columns = Vec<Vec<Dyadic>>;

/// The KKT matrix of `active` by columns and its p + 1 right-hand sides
/// `[-F; S_A]` (one per parameter) and `[-f; w_A]`, as exact dyadics.
fn kkt_system(qp: &Mpqp, active: &ActiveSet) -> Option<(Columns, Columns)> {
    let (n, p) = (qp.n(), qp.p());
    let rows = active.rows();
    let k = rows.len();
    let mut columns: Vec<Vec<Dyadic>> = Vec::with_capacity(n + k);
    for j in 0..n {
        let upper = (0..n).map(|i| qp.h()[(i, j)]);
        let lower = rows.iter().map(|&a| qp.g()[(a, j)]);
        columns.push(dyadics(upper.chain(lower))?);
    }
    for &a in rows {
        let upper = (0..n).map(|i| qp.g()[(a, i)]);
        columns.push(dyadics(upper.chain(std::iter::repeat_n(0.0, k)))?);
    }
    let side = |c: Option<usize>| {
        let upper = (0..n).map(move |i| -c.map_or(qp.f()[i], |c| qp.f_theta()[(i, c)]));
        let lower = rows
            .iter()
            .map(move |&a| c.map_or(qp.w()[a], |c| qp.s_theta()[(a, c)]));
        dyadics(upper.chain(lower))
    };
    let sides = (0..p)
        .map(Some)
        .chain([None])
        .map(side)
        .collect::<Option<Vec<_>>>()?;
    Some((columns, sides))
}

/// The affine law of `active` solved exactly on the file's data (Bareiss,
/// then each entry rounded once to a float), for active sets whose float
/// KKT system is too ill-conditioned to judge (`crate::kkt::affine_law`
/// calls them dependent). `None` when the rows are linearly dependent in
/// exact arithmetic, so that the set has no unique law.
pub fn exact_law(qp: &Mpqp, active: &ActiveSet) -> Option<AffineLaw> {
    let (n, p) = (qp.n(), qp.p());
    let k = active.len();
    if active.rows().iter().any(|&r| r >= qp.m()) {
        return None;
    }
    let (columns, sides) = kkt_system(qp, active)?;
    let solution = solve_system(&columns, &sides)?;
    if solution.rank < n + k {
        return None;
    }
    let den = &solution.denominator;
    let entry = |c: usize, i: usize| ratio_f64(&solution.numerators[c][i], den);
    Some(AffineLaw {
        gain: DMatrix::from_fn(n, p, |j, c| entry(c, j)),
        offset: DVector::from_fn(n, |j, _| entry(p, j)),
        dual_gain: DMatrix::from_fn(k, p, |i, c| entry(c, n + i)),
        dual_offset: DVector::from_fn(k, |i, _| entry(p, n + i)),
    })
}

/// The optimum of QP(theta) proven in exact arithmetic (see [`exact_optimum`]).
#[derive(Debug, Clone)]
pub struct ExactOptimum {
    /// Per row of G, the sign of its slack at the optimum (`Equal`: on its
    /// bound).
    pub slack_signs: Vec<Ordering>,
    /// The optimizer, each entry rounded once to a float.
    pub z: DVector<f64>,
    /// One multiplier per row of G (zero off the active set), rounded once.
    pub lambda_full: DVector<f64>,
}

/// The exact KKT point of `active` at theta, on the file's data: z and
/// lambda solve `H z + G_A' lambda = -(f + F theta)`, `G_A z = w_A + S_A
/// theta` exactly (Bareiss). When that point is feasible and its
/// inequality multipliers are nonnegative it is the QP's optimum (KKT is
/// sufficient for a convex QP, and H > 0 makes the optimum unique); then
/// the optimizer and the sign of every row's slack there. `None` when the
/// system has no solution or the point is not optimal.
pub fn exact_optimum(qp: &Mpqp, theta: &DVector<f64>, active: &ActiveSet) -> Option<ExactOptimum> {
    let (n, p, m) = (qp.n(), qp.p(), qp.m());
    let rows = active.rows();
    let k = rows.len();
    if theta.len() != p || rows.iter().any(|&r| r >= m) {
        return None;
    }
    let exact = Dyadic::from_f64;
    let th = dyadics(theta.iter().copied())?;
    let affine = |constant: f64, coefficients: &mut dyn Iterator<Item = f64>| {
        let mut s = exact(constant)?;
        for (c, v) in coefficients.enumerate() {
            s = &s + &(&exact(v)? * &th[c]);
        }
        Some(s)
    };
    let (columns, sides) = kkt_system(qp, active)?;
    // t = [-(f + F theta); w_A + S_A theta], from the p + 1 sides.
    let t: Vec<Dyadic> = (0..n + k)
        .map(|r| (0..p).fold(sides[p][r].clone(), |s, c| &s + &(&sides[c][r] * &th[c])))
        .collect();
    let (y, den) = solve_columns(&columns, &t)?;
    for (r, &a) in rows.iter().enumerate() {
        if qp.row_kind(a) != RowKind::Equality && y[n + r].is_negative() {
            return None;
        }
    }
    let den = integer(&den);
    let z: Vec<Dyadic> = y[..n].iter().map(integer).collect();
    let mut signs = Vec::with_capacity(m);
    for i in 0..m {
        // den * slack = den (w_i + s_i theta) - g_i (den z).
        let bound = affine(qp.w()[i], &mut (0..p).map(|c| qp.s_theta()[(i, c)]))?;
        let g = dyadics((0..n).map(|j| qp.g()[(i, j)]))?;
        let slack = &(&bound * &den) - &dot(g.iter(), z.iter());
        let sign = slack.cmp(&Dyadic::zero());
        let feasible = match qp.row_kind(i) {
            RowKind::Equality => sign == Ordering::Equal,
            _ => sign != Ordering::Less,
        };
        if !feasible {
            return None;
        }
        signs.push(sign);
    }
    let den = &den.m;
    let mut lambda_full = DVector::zeros(m);
    for (r, &a) in rows.iter().enumerate() {
        lambda_full[a] = ratio_f64(&y[n + r], den);
    }
    Some(ExactOptimum {
        slack_signs: signs,
        z: DVector::from_fn(n, |j, _| ratio_f64(&z[j].m, den)),
        lambda_full,
    })
}

fn integer(i: &BigInt) -> Dyadic {
    Dyadic { m: i.clone(), e: 0 }
}

/// Rows the multipliers support, largest first (at most `limit`).
fn support(duals: &DVector<f64>, limit: usize) -> Vec<usize> {
    let top = duals.amax();
    let mut rows: Vec<usize> = (0..duals.len())
        .filter(|&i| duals[i] > 0.0 && duals[i] >= top * 1e-12)
        .collect();
    rows.sort_by(|&i, &j| duals[j].total_cmp(&duals[i]));
    rows.truncate(limit);
    rows
}

/// Item 1 of the module docs: an exact upper bound on `max q'x` over
/// `{A x <= b}` from the LP's multipliers, or `None` when they certify
/// nothing (then the claim holds only within the LP's tolerance).
pub fn linear_bound(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    q: &DVector<f64>,
    duals: &DVector<f64>,
    bounding_box: Option<&ExactBox>,
) -> Option<Bound> {
    let d = a.ncols();
    let qd = dyadics(q.iter().copied())?;
    let rows = support(duals, 2 * d);
    let columns: Vec<Vec<Dyadic>> = rows.iter().map(|&i| row_of(a, i)).collect::<Option<_>>()?;
    let rhs = dyadics(rows.iter().map(|&i| b[i]))?;
    // Exact multipliers on the support: y = nums / den.
    if let Some((nums, den)) = solve_columns(&columns, &qd) {
        if nums.iter().all(|v| !v.is_negative()) {
            let value = dot(
                nums.iter().map(integer).collect::<Vec<_>>().iter(),
                rhs.iter(),
            );
            return Bound::ratio(value, integer(&den));
        }
    }
    // The float multipliers, their exact residual bounded over the box.
    let bx = bounding_box?;
    let y = dyadics(rows.iter().map(|&i| duals[i]))?;
    let mut e = qd;
    for (yi, col) in y.iter().zip(&columns) {
        for j in 0..d {
            e[j] = &e[j] - &(yi * &col[j]);
        }
    }
    Some((&dot(y.iter(), rhs.iter()) + &bx.support_of(&e)).into())
}

/// An exactly certified bounding box of `{A x <= b}` from the 2d LPs of its
/// coordinates (`duals[2j]` of `max x_j`, `duals[2j+1]` of `max -x_j`).
pub fn bounding_box(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    duals: &[DVector<f64>],
) -> Option<ExactBox> {
    let d = a.ncols();
    let mut lo = Vec::with_capacity(d);
    let mut hi = Vec::with_capacity(d);
    for j in 0..d {
        let mut e = DVector::zeros(d);
        e[j] = 1.0;
        hi.push(linear_bound(a, b, &e, &duals[2 * j], None)?.up()?);
        lo.push(-linear_bound(a, b, &(-e), &duals[2 * j + 1], None)?.up()?);
    }
    Some(ExactBox { lo, hi })
}

/// A dyadic `l <= sqrt(s)`, within a few ulps of it.
fn sqrt_below(s: &Dyadic) -> Dyadic {
    let mut f = s.to_f64().max(0.0).sqrt();
    while f > 0.0 && f.is_finite() {
        let Some(l) = Dyadic::from_f64(f) else { break };
        if &l * &l <= *s {
            return l;
        }
        f *= 1.0 - 4.0 * f64::EPSILON;
    }
    Dyadic::zero()
}

/// Item 2 of the module docs: an exact upper bound on the radius of every
/// ball inside `{A x <= b}`, from the multipliers of its Chebyshev LP
/// (`duals` over the rows of A, then the radius cap row with bound `cap`).
/// `None` when they certify nothing.
pub fn radius_bound(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    cap: f64,
    duals: &DVector<f64>,
    bounding_box: Option<&ExactBox>,
) -> Option<Bound> {
    let (m, d) = a.shape();
    let rows = support(duals, 2 * (d + 1));
    // Columns (a_i, 1) for the rows of A, (0, 1) for the cap.
    let mut columns = Vec::with_capacity(rows.len());
    let mut lower_norms = Vec::with_capacity(rows.len());
    let mut rhs = Vec::with_capacity(rows.len());
    for &i in &rows {
        if i < m {
            let mut col = row_of(a, i)?;
            lower_norms.push(sqrt_below(&dot(col.iter(), col.iter())));
            col.push(Dyadic::one());
            columns.push(col);
            rhs.push(Dyadic::from_f64(b[i])?);
        } else {
            let mut col = vec![Dyadic::zero(); d];
            col.push(Dyadic::one());
            columns.push(col);
            lower_norms.push(Dyadic::one());
            rhs.push(Dyadic::from_f64(cap)?);
        }
    }
    let mut target = vec![Dyadic::zero(); d];
    target.push(Dyadic::one());
    if let Some((nums, _)) = solve_columns(&columns, &target) {
        if nums.iter().all(|v| !v.is_negative()) {
            // The common denominator cancels in value / weight.
            let y: Vec<Dyadic> = nums.iter().map(integer).collect();
            return Bound::ratio(dot(y.iter(), rhs.iter()), dot(y.iter(), lower_norms.iter()));
        }
    }
    // Float multipliers: A'y = e (should be 0); sum y_i a_i x = e'x, so the
    // bound gains max_box(-e'x).
    let bx = bounding_box?;
    let y = dyadics(rows.iter().map(|&i| duals[i]))?;
    let mut e = vec![Dyadic::zero(); d];
    for (yi, col) in y.iter().zip(&columns) {
        for j in 0..d {
            e[j] = &e[j] - &(yi * &col[j]);
        }
    }
    let value = &dot(y.iter(), rhs.iter()) + &bx.support_of(&e);
    Bound::ratio(value, dot(y.iter(), lower_norms.iter()))
}

/// `max { q'x : A x <= b } <= beta`, proven by the interval path
/// ([`fast_linear_bound`]) or else by [`linear_bound`].
pub fn linear_at_most(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    q: &DVector<f64>,
    duals: &DVector<f64>,
    bounding_box: Option<&ExactBox>,
    beta: f64,
) -> bool {
    bounding_box
        .and_then(|bx| fast_linear_bound(a, b, q, duals, bx))
        .is_some_and(|u| u <= beta)
        || linear_bound(a, b, q, duals, bounding_box).is_some_and(|u| at_most(&u, beta))
}

/// No ball of radius above `limit` lies in `{A x <= b}`, proven by the
/// interval path ([`fast_radius_bound`]) or else by [`radius_bound`].
pub fn radius_at_most(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    cap: f64,
    duals: &DVector<f64>,
    bounding_box: Option<&ExactBox>,
    limit: f64,
) -> bool {
    bounding_box
        .and_then(|bx| fast_radius_bound(a, b, cap, duals, bx))
        .is_some_and(|u| u <= limit)
        || radius_bound(a, b, cap, duals, bounding_box).is_some_and(|u| at_most(&u, limit))
}

/// Item 1 in intervals: an upper bound on `max { q'x : A x <= b }` from the
/// float multipliers (those below 0 taken as 0) with their residual
/// `q - A'y` bounded over the box; the rounding of every operation is in
/// the bound. `None` when an end overflows.
pub fn fast_linear_bound(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    q: &DVector<f64>,
    duals: &DVector<f64>,
    bx: &ExactBox,
) -> Option<f64> {
    let m = a.nrows();
    let mut e: Vec<Interval> = q.iter().map(|&v| Interval::point(v)).collect();
    let mut value = Interval::ZERO;
    for (i, &yi) in duals.iter().enumerate().take(m) {
        if yi > 0.0 {
            for (j, ej) in e.iter_mut().enumerate() {
                *ej = *ej - Interval::product(yi, a[(i, j)]);
            }
            value = value + Interval::product(yi, b[i]);
        }
    }
    let value = value + bx.support_enclosed(&e);
    value.is_finite().then_some(value.hi)
}

/// Item 2 in intervals: an upper bound on the radius of every ball inside
/// `{A x <= b}` from the float multipliers of its Chebyshev LP (rows of A,
/// then the cap row), those below 0 taken as 0, with the residual `A'y`
/// bounded over the box and `|a_i|` bounded from below; the rounding of
/// every operation is in the bound. `None` when an end overflows or the
/// weight is not proven positive.
pub fn fast_radius_bound(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    cap: f64,
    duals: &DVector<f64>,
    bx: &ExactBox,
) -> Option<f64> {
    let (m, d) = a.shape();
    // e = -sum_i y_i a_i, value = b'y + max_box e'x, weight = sum_i y_i |a_i|.
    let mut e = vec![Interval::ZERO; d];
    let mut value = Interval::ZERO;
    let mut weight = Interval::ZERO;
    for (i, &yi) in duals.iter().enumerate() {
        if yi.is_nan() || yi <= 0.0 {
            continue;
        }
        if i < m {
            let mut square = Interval::ZERO;
            for (j, ej) in e.iter_mut().enumerate() {
                let aij = a[(i, j)];
                *ej = *ej - Interval::product(yi, aij);
                square = square + Interval::product(aij, aij);
            }
            value = value + Interval::product(yi, b[i]);
            weight = weight + Interval::point(yi) * square.sqrt();
        } else {
            value = value + Interval::product(yi, cap);
            weight = weight + Interval::point(yi);
        }
    }
    let value = value + bx.support_enclosed(&e);
    value.div_up(weight)
}

/// Item 3 of the module docs: the ball (center, radius) lies in `{A x <= b}`.
pub fn ball_inside(a: &DMatrix<f64>, b: &DVector<f64>, center: &DVector<f64>, radius: f64) -> bool {
    let (m, d) = a.shape();
    let (Some(c), Some(r)) = (dyadics(center.iter().copied()), Dyadic::from_f64(radius)) else {
        return false;
    };
    if r.is_negative() || center.len() != d {
        return false;
    }
    let r2 = &r * &r;
    (0..m).all(|i| {
        let (Some(row), Some(bi)) = (row_of(a, i), Dyadic::from_f64(b[i])) else {
            return false;
        };
        let slack = &bi - &dot(row.iter(), c.iter());
        !slack.is_negative() && &slack * &slack >= &r2 * &dot(row.iter(), row.iter())
    })
}
/// Item 4 of the module docs: the point lies strictly beyond row `i` of
/// `{A x <= b}` (`a_i x > b_i` exactly), so outside the polytope.
pub fn beyond_row(a: &DMatrix<f64>, b: &DVector<f64>, i: usize, x: &DVector<f64>) -> bool {
    let (Some(row), Some(bi), Some(x)) = (
        row_of(a, i),
        Dyadic::from_f64(b[i]),
        dyadics(x.iter().copied()),
    ) else {
        return false;
    };
    x.len() == a.ncols() && dot(row.iter(), x.iter()) > bi
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_rational::BigRational;
    use proptest::prelude::*;

    #[test]
    fn the_exact_optimum_names_its_active_rows() {
        // z = min(theta, 1) componentwise.
        let qp = crate::point::tests::qp();
        let theta = DVector::from_vec(vec![2.0, 0.5]);
        // {0}: z = (1, 0.5), lambda_0 = 1; row 1 has slack 0.5.
        let optimum = exact_optimum(&qp, &theta, &ActiveSet::from_rows([0])).unwrap();
        assert_eq!(
            optimum.slack_signs,
            vec![Ordering::Equal, Ordering::Greater]
        );
        assert_eq!(optimum.z, DVector::from_vec(vec![1.0, 0.5]));
        // {}: z = theta violates row 0; {0, 1}: lambda_1 = -0.5.
        assert!(exact_optimum(&qp, &theta, &ActiveSet::empty()).is_none());
        assert!(exact_optimum(&qp, &theta, &ActiveSet::from_rows([0, 1])).is_none());
        // On the bound exactly: theta_1 = 1 makes row 0 tight with lambda 0.
        let edge = DVector::from_vec(vec![1.0, 0.5]);
        let optimum = exact_optimum(&qp, &edge, &ActiveSet::empty()).unwrap();
        assert_eq!(
            optimum.slack_signs,
            vec![Ordering::Equal, Ordering::Greater]
        );
        // Rows beyond G and a theta of the wrong length have no optimum.
        assert!(exact_optimum(&qp, &edge, &ActiveSet::from_rows([7])).is_none());
        assert!(exact_optimum(&qp, &DVector::zeros(3), &ActiveSet::empty()).is_none());
    }

    /// z = theta under rows `g0 z <= w0`, `g1 z <= w1`.
    fn two_rows(g1: [f64; 2], w1: f64) -> Mpqp {
        let data = empc::MpqpData {
            h: DMatrix::identity(2, 2),
            f: DVector::zeros(2),
            f_theta: -DMatrix::identity(2, 2),
            g: DMatrix::from_row_slice(2, 2, &[1.0, 0.0, g1[0], g1[1]]),
            w: DVector::from_vec(vec![1.0, w1]),
            s_theta: DMatrix::zeros(2, 2),
            equalities: vec![],
            theta_a: DMatrix::from_row_slice(4, 2, &[1., 0., -1., 0., 0., 1., 0., -1.]),
            theta_b: DVector::from_element(4, 5.0),
        };
        Mpqp::new(data, &empc::Tolerances::default()).unwrap()
    }

    #[test]
    fn the_exact_law_of_nearly_parallel_rows_is_their_law() {
        // Rows at 2^-20 rad: the float test calls them dependent (sigma_min^2
        // ~ 2e-13 sigma_max^2), yet the law is unique. With z = (1, 1):
        // lambda_1 = 2^20 (theta_1 - 1), lambda_0 = theta_0 - 1 - lambda_1.
        let e = 2f64.powi(-20);
        let qp = two_rows([1.0, e], 1.0 + e);
        let both = ActiveSet::from_rows([0, 1]);
        let tol = empc::Tolerances::default();
        let hf = crate::kkt::HessianFactor::new(&qp);
        assert!(crate::kkt::affine_law(&qp, &hf, &both, &tol).is_err());
        let law = exact_law(&qp, &both).unwrap();
        let big = 2f64.powi(20);
        assert_eq!(law.gain, DMatrix::zeros(2, 2));
        assert_eq!(law.offset, DVector::from_vec(vec![1.0, 1.0]));
        assert_eq!(
            law.dual_gain,
            DMatrix::from_row_slice(2, 2, &[1.0, -big, 0.0, big])
        );
        assert_eq!(law.dual_offset, DVector::from_vec(vec![big - 1.0, -big]));
        // It agrees with the float law where that one is well-posed.
        let one = ActiveSet::from_rows([1]);
        let float = crate::kkt::affine_law(&qp, &hf, &one, &tol).unwrap();
        let exact = exact_law(&qp, &one).unwrap();
        assert!((float.gain - exact.gain).amax() < 1e-15);
        assert!((float.dual_offset - exact.dual_offset).amax() < 1e-15);
    }

    #[test]
    fn parallel_rows_have_no_exact_law() {
        // Row 1 is twice row 0, consistent (w1 = 2) or not (w1 = 3).
        for w1 in [2.0, 3.0] {
            let qp = two_rows([2.0, 0.0], w1);
            assert!(exact_law(&qp, &ActiveSet::from_rows([0, 1])).is_none());
        }
    }

    #[test]
    fn ratios_round_to_the_float_nearby() {
        let cases: [(i64, i64); 4] = [(1, 3), (-22, 7), (1 << 62, 3), (5, 1 << 40)];
        for (n, d) in cases {
            let r = ratio_f64(&BigInt::from(n), &BigInt::from(d));
            let want = n as f64 / d as f64;
            assert!(
                (r - want).abs() <= 2.0 * f64::EPSILON * want.abs(),
                "{n}/{d}"
            );
        }
        assert_eq!(ratio_f64(&BigInt::zero(), &BigInt::from(7)), 0.0);
    }

    fn square() -> (DMatrix<f64>, DVector<f64>) {
        let a = DMatrix::from_row_slice(4, 2, &[1., 0., 0., 1., -1., 0., 0., -1.]);
        (a, DVector::from_vec(vec![2., 2., 0., 0.]))
    }

    fn rational(d: &Dyadic) -> BigRational {
        let two = BigRational::from_integer(BigInt::from(2));
        let scale = num_traits::pow::Pow::pow(&two, d.e as i32);
        BigRational::from_integer(d.m.clone()) * scale
    }

    fn float() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e3..1e3f64,
            (-1.0..1.0f64, -300..300i32).prop_map(|(m, e)| m * 2f64.powi(e)),
            Just(0.0),
            Just(f64::MIN_POSITIVE / 8.0),
        ]
    }

    proptest! {
        // num-rational (with gcd) is the independent oracle of the dyadic
        // arithmetic.
        #[test]
        fn dyadic_arithmetic_is_exact(x in float(), y in float(), z in float()) {
            let (dx, dy, dz) = (
                Dyadic::from_f64(x).unwrap(),
                Dyadic::from_f64(y).unwrap(),
                Dyadic::from_f64(z).unwrap(),
            );
            let (rx, ry, rz) = (
                BigRational::from_float(x).unwrap(),
                BigRational::from_float(y).unwrap(),
                BigRational::from_float(z).unwrap(),
            );
            prop_assert_eq!(rational(&dx), rx.clone());
            let d = &(&dx * &dy) - &(&dz + &dx);
            let r = &rx * &ry - (&rz + &rx);
            prop_assert_eq!(rational(&d), r.clone());
            prop_assert_eq!(dx.cmp(&dy), rx.cmp(&ry));
            let b = Bound::ratio(d.clone(), &(&dy * &dy) + &Dyadic::one()).unwrap();
            let exact = r / (&ry * &ry + BigRational::from_integer(BigInt::from(1)));
            let up = b.up().unwrap();
            prop_assert!(BigRational::from_float(up).unwrap() >= exact);
            prop_assert!(at_most(&b, up));
        }

        // Fraction-free elimination against a float solve of a random
        // nonsingular system (entries small integers over powers of two).
        #[test]
        fn elimination_solves_exactly(entries in proptest::collection::vec(-8i32..8, 12), shift in -40i32..40) {
            let v = |i: usize| f64::from(entries[i]) * 2f64.powi(shift);
            let columns: Vec<Vec<Dyadic>> = (0..3)
                .map(|c| (0..3).map(|r| Dyadic::from_f64(v(3 * c + r) + if r == c { 20.0 * 2f64.powi(shift) } else { 0.0 }).unwrap()).collect())
                .collect();
            let t: Vec<Dyadic> = (9..12).map(|i| Dyadic::from_f64(v(i)).unwrap()).collect();
            let (nums, den) = solve_columns(&columns, &t).expect("nonsingular");
            prop_assert!(den.is_positive());
            // M (nums / den) = t, exactly: M nums = den t.
            for r in 0..3 {
                let lhs = dot(columns.iter().map(|c| &c[r]), nums.iter().map(integer).collect::<Vec<_>>().iter());
                prop_assert_eq!(lhs, &integer(&den) * &t[r]);
            }
        }
    }

    /// Rows of exactly known norm: integer directions of integer length
    /// times an integer times a power of two (every product exact).
    fn exact_norm_rows() -> impl Strategy<Value = Vec<(Vec<f64>, f64)>> {
        let directions: [([f64; 3], f64); 5] = [
            ([3., 4., 0.], 5.),
            ([0., -3., 4.], 5.),
            ([1., 2., -2.], 3.),
            ([-2., 3., 6.], 7.),
            ([0., 0., -1.], 1.),
        ];
        proptest::collection::vec((0..5usize, 1..1000i32, -300..300i32), 2..7).prop_map(
            move |rows| {
                rows.into_iter()
                    .map(|(k, mult, exp)| {
                        let (dir, n) = directions[k];
                        let s = f64::from(mult) * 2f64.powi(exp);
                        (dir.iter().map(|v| v * s).collect(), n * s)
                    })
                    .collect()
            },
        )
    }

    fn rat(x: f64) -> BigRational {
        BigRational::from_float(x).unwrap()
    }

    /// `max e'x` over the box, exactly.
    fn box_support(e: &[BigRational], bx: &ExactBox) -> BigRational {
        e.iter()
            .enumerate()
            .map(|(j, ej)| (ej * rat(bx.hi[j])).max(ej * rat(bx.lo[j])))
            .fold(BigRational::from_integer(BigInt::from(0)), |s, v| s + v)
    }

    proptest! {
        // The interval bounds hold against the same formula in rationals
        // (item 2 with exact row norms, item 1), and are tight.
        #[test]
        fn interval_bounds_enclose_the_rational_ones(
            rows in exact_norm_rows(),
            rhs in proptest::collection::vec(float(), 7),
            y in proptest::collection::vec(prop_oneof![float(), 0.0..1.0f64], 8),
            q in proptest::collection::vec(float(), 3),
            corners in proptest::collection::vec(-1e3..1e3f64, 6),
        ) {
            let m = rows.len();
            let a = DMatrix::from_fn(m, 3, |i, j| rows[i].0[j]);
            let b = DVector::from_fn(m, |i, _| rhs[i]);
            let cap = 1e3;
            let duals = DVector::from_fn(m + 1, |i, _| y[i]);
            let bx = ExactBox {
                lo: (0..3).map(|j| corners[j].min(corners[j + 3])).collect(),
                hi: (0..3).map(|j| corners[j].max(corners[j + 3])).collect(),
            };
            let zero = BigRational::from_integer(BigInt::from(0));
            let yp: Vec<BigRational> = (0..=m).map(|i| rat(duals[i].max(0.0))).collect();
            let mut e = vec![zero.clone(); 3];
            let (mut value, mut weight, mut size) = (zero.clone(), zero.clone(), zero.clone());
            let corner = rat(corners.iter().fold(0.0, |c, v| c.max(v.abs())));
            for i in 0..m {
                for (j, ej) in e.iter_mut().enumerate() {
                    *ej -= &yp[i] * rat(a[(i, j)]);
                    size += (&yp[i] * rat(a[(i, j)])).abs() * &corner;
                }
                value += &yp[i] * rat(b[i]);
                size += (&yp[i] * rat(b[i])).abs();
                weight += &yp[i] * rat(rows[i].1);
            }
            value += &yp[m] * rat(cap);
            size += &yp[m] * rat(cap);
            weight += &yp[m];
            let value = value + box_support(&e, &bx);
            if let Some(up) = fast_radius_bound(&a, &b, cap, &duals, &bx) {
                prop_assert!(weight > zero);
                prop_assert!(rat(up) * &weight >= value, "not an upper bound");
                let exact = value.clone() / &weight;
                // Round-off is relative to the terms' size, not their sum;
                // subnormal terms carry no relative precision.
                if weight > rat(1e-290) {
                    let slack = &size / &weight * rat(1e-12) + rat(1e-290);
                    prop_assert!(rat(up) <= exact + slack, "loose: {up}");
                }
            }
            // Item 1 with the same multipliers.
            let mut e1: Vec<BigRational> = q.iter().map(|&v| rat(v)).collect();
            let mut v1 = zero.clone();
            for i in 0..m {
                for (j, ej) in e1.iter_mut().enumerate() {
                    *ej -= &yp[i] * rat(a[(i, j)]);
                }
                v1 += &yp[i] * rat(b[i]);
            }
            let v1 = v1 + box_support(&e1, &bx);
            let qv = DVector::from_vec(q.clone());
            if let Some(up) = fast_linear_bound(&a, &b, &qv, &duals, &bx) {
                prop_assert!(rat(up) >= v1);
            }
        }
    }

    #[test]
    fn dependent_and_inconsistent_systems() {
        let d = |x: f64| Dyadic::from_f64(x).unwrap();
        // Columns (1, 2) and (2, 4): rank 1; t = (3, 6) solvable, (3, 7) not.
        let columns = vec![vec![d(1.0), d(2.0)], vec![d(2.0), d(4.0)]];
        let (y, den) = solve_columns(&columns, &[d(3.0), d(6.0)]).unwrap();
        assert_eq!(y[1], BigInt::zero());
        assert_eq!(&integer(&y[0]), &(&integer(&den) * &d(3.0)));
        assert!(solve_columns(&columns, &[d(3.0), d(7.0)]).is_none());
    }

    #[test]
    fn exact_and_residual_bounds() {
        let (a, b) = square();
        let q = DVector::from_vec(vec![1.0, 1.0]);
        let y = DVector::from_vec(vec![1.0, 1.0, 0.0, 0.0]);
        assert!(at_most(&linear_bound(&a, &b, &q, &y, None).unwrap(), 4.0));
        assert!(!at_most(
            &linear_bound(&a, &b, &q, &y, None).unwrap(),
            3.999
        ));
        // Negative multipliers certify nothing without a box ...
        let bad = DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0]);
        assert!(linear_bound(&a, &b, &q, &bad, None).is_none());
        // ... and with one, the residual (0, 1) is bounded by the box.
        let bx = ExactBox {
            lo: vec![0.0; 2],
            hi: vec![2.0; 2],
        };
        assert!(at_most(
            &linear_bound(&a, &b, &q, &bad, Some(&bx)).unwrap(),
            4.0
        ));
    }

    #[test]
    fn radius_and_ball() {
        let (a, b) = square();
        // Rows 0 and 2 (x <= 2, -x <= 0) with y = 1/2 each: r <= 1.
        let y = DVector::from_vec(vec![0.5, 0.0, 0.5, 0.0, 0.0]);
        let r = radius_bound(&a, &b, 1e6, &y, None).unwrap();
        assert!(at_most(&r, 1.0) && !at_most(&r, 0.999));
        // The interval path proves the same, within a few ulps.
        let bx = ExactBox {
            lo: vec![0.0; 2],
            hi: vec![2.0; 2],
        };
        let fast = fast_radius_bound(&a, &b, 1e6, &y, &bx).unwrap();
        assert!((1.0..1.0 + 1e-14).contains(&fast), "{fast}");
        let q = DVector::from_vec(vec![1.0, 1.0]);
        let y1 = DVector::from_vec(vec![1.0, 1.0, 0.0, 0.0]);
        let fast = fast_linear_bound(&a, &b, &q, &y1, &bx).unwrap();
        assert!((4.0..4.0 + 1e-14).contains(&fast), "{fast}");
        let c = DVector::from_vec(vec![1.0, 1.0]);
        assert!(ball_inside(&a, &b, &c, 1.0));
        assert!(!ball_inside(&a, &b, &c, 1.0 + 1e-15));
        let off = DVector::from_vec(vec![1.0 + 1e-15, 1.0]);
        assert!(!ball_inside(&a, &b, &off, 1.0));
    }

    #[test]
    fn bounding_box_rounds_outward() {
        // x <= 1/3 in floats: the box's hi is a float >= the exact bound.
        let a = DMatrix::from_row_slice(2, 1, &[3.0, -1.0]);
        let b = DVector::from_vec(vec![1.0, 0.0]);
        let hi = DVector::from_vec(vec![1.0 / 3.0, 0.0]);
        let lo = DVector::from_vec(vec![0.0, 1.0]);
        let bx = bounding_box(&a, &b, &[hi, lo]).unwrap();
        let exact = BigRational::new(BigInt::from(1), BigInt::from(3));
        assert!(BigRational::from_float(bx.hi[0]).unwrap() >= exact);
        assert!(bx.hi[0] - 1.0 / 3.0 < 1e-15);
        assert_eq!(bx.lo[0], 0.0);
    }
}
