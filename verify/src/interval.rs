//! Outward-rounded interval arithmetic on f64: the fast proof path of the
//! certificates in [`crate::exact`].
//!
//! IEEE 754 binary64 arithmetic rounds each `+`, `*` and `sqrt` to the
//! nearest float, so the exact result lies between the computed float's
//! neighbours: `next_down(fl(x)) <= x <= next_up(fl(x))`, underflow
//! included. Rust's f64 operations are IEEE 754 binary64 on the targets
//! this project builds for (x86-64 with SSE2, aarch64; not the 32-bit x87
//! targets, whose excess precision Rust documents), and Rust never
//! contracts `a * b + c` into a fused operation. An [`Interval`] keeps `lo <= true value <= hi` through every operation,
//! so a bound read off its `hi` is as rigorous as the rational re-check,
//! and far cheaper. A non-finite end proves nothing: callers fall
//! back to the rationals.

/// The next float above `f` (`f64::next_up` is above this crate's MSRV).
pub fn next_up(f: f64) -> f64 {
    if f.is_nan() || f == f64::INFINITY {
        return f;
    }
    if f == 0.0 {
        return f64::from_bits(1);
    }
    let bits = f.to_bits();
    f64::from_bits(if f > 0.0 { bits + 1 } else { bits - 1 })
}

/// The next float below `f`.
pub fn next_down(f: f64) -> f64 {
    -next_up(-f)
}

/// A closed interval `[lo, hi]` that contains a real number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };

    /// An exact float.
    pub fn point(x: f64) -> Self {
        Interval { lo: x, hi: x }
    }

    /// Both ends finite.
    pub fn is_finite(&self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    /// `x * y` for exact floats.
    pub fn product(x: f64, y: f64) -> Interval {
        let p = x * y;
        Interval {
            lo: next_down(p),
            hi: next_up(p),
        }
    }

    /// `sqrt` of the nonnegative part (a lower end below 0 is taken as 0).
    pub fn sqrt(self) -> Interval {
        Interval {
            lo: next_down(self.lo.max(0.0).sqrt()).max(0.0),
            hi: next_up(self.hi.max(0.0).sqrt()),
        }
    }

    /// An upper bound on `self / den` for `den` of positive lower end.
    pub fn div_up(self, den: Interval) -> Option<f64> {
        if den.lo.is_nan() || den.lo <= 0.0 || !self.is_finite() || !den.hi.is_finite() {
            return None;
        }
        // hi / w is largest at w = lo when hi >= 0, at w = hi when hi < 0.
        let w = if self.hi >= 0.0 { den.lo } else { den.hi };
        let q = next_up(self.hi / w);
        q.is_finite().then_some(q)
    }
}

impl std::ops::Add for Interval {
    type Output = Interval;
    fn add(self, o: Interval) -> Interval {
        Interval {
            lo: next_down(self.lo + o.lo),
            hi: next_up(self.hi + o.hi),
        }
    }
}

impl std::ops::Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl std::ops::Sub for Interval {
    type Output = Interval;
    fn sub(self, o: Interval) -> Interval {
        self + -o
    }
}

impl std::ops::Mul for Interval {
    type Output = Interval;
    fn mul(self, o: Interval) -> Interval {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        if p.iter().any(|v| v.is_nan()) {
            return Interval {
                lo: f64::NAN,
                hi: f64::NAN,
            };
        }
        let (lo, hi) = p
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
                (l.min(v), h.max(v))
            });
        Interval {
            lo: next_down(lo),
            hi: next_up(hi),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_bigint::BigInt;
    use num_rational::BigRational;
    use proptest::prelude::*;

    fn rat(x: f64) -> BigRational {
        BigRational::from_float(x).unwrap()
    }

    fn contains(i: Interval, r: &BigRational) -> bool {
        rat(i.lo) <= *r && *r <= rat(i.hi)
    }

    fn float() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e6f64..1e6,
            (-1.0f64..1.0).prop_map(|x| x * 1e-300),
            (-1.0f64..1.0).prop_map(|x| x * 1e300),
            Just(0.0),
            Just(1.0 / 3.0),
        ]
    }

    proptest! {
        // Rationals are the oracle: every operation keeps the exact value.
        #[test]
        fn operations_enclose_the_exact_value(x in float(), y in float(), z in float()) {
            let (ix, iy, iz) = (Interval::point(x), Interval::point(y), Interval::point(z));
            let (rx, ry, rz) = (rat(x), rat(y), rat(z));
            let s = ix * iy + iz;
            if s.is_finite() {
                prop_assert!(contains(s, &(&rx * &ry + &rz)));
            }
            let d = Interval::product(x, y) - iz * iz;
            if d.is_finite() {
                prop_assert!(contains(d, &(&rx * &ry - &rz * &rz)));
            }
            let one = BigRational::from_integer(BigInt::from(1));
            let den = iy * iy + Interval::point(1.0);
            if let Some(q) = s.div_up(den) {
                prop_assert!(rat(q) >= (&rx * &ry + &rz) / (&ry * &ry + one));
            }
        }

        #[test]
        fn sqrt_encloses(x in 0.0f64..1e12) {
            let r = Interval::point(x).sqrt();
            prop_assert!(r.lo * r.lo <= x || r.lo == 0.0);
            // hi^2 >= x, checked exactly.
            prop_assert!(rat(r.hi) * rat(r.hi) >= rat(x));
            prop_assert!(rat(r.lo) * rat(r.lo) <= rat(x));
        }
    }

    #[test]
    fn rounding_is_outward_at_the_edges() {
        assert!(next_up(0.0) > 0.0 && next_down(0.0) < 0.0);
        assert_eq!(next_up(f64::MAX), f64::INFINITY);
        let third = Interval::point(1.0).div_up(Interval::point(3.0)).unwrap();
        assert!(rat(third) > BigRational::new(BigInt::from(1), BigInt::from(3)));
        assert!(Interval::point(1.0).div_up(Interval::ZERO).is_none());
        assert!(!Interval::product(f64::MAX, 2.0).is_finite());
        // A negative numerator: the bound uses the largest denominator.
        let q = Interval::point(-1.0)
            .div_up(Interval { lo: 1.0, hi: 2.0 })
            .unwrap();
        assert!(q >= -0.5);
    }
}
