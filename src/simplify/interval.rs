//! Interval arithmetic over a box of feature ranges, for one question: can a denominator reach
//! `|x| <= 0.001` (where gplearn's protected division returns 1) anywhere in the domain?
//!
//! Round-to-nearest arithmetic, not directed rounding: a bound is off by a few ulps at most,
//! against the margin of 0.001 that the question asks about. The bounds of a sum of terms are
//! loose (each term is bounded on its own), so [`proves_away_from_zero`] bisects the box until
//! every piece is decided or its budget runs out (then it answers no: the division stays
//! protected).

/// A closed interval `[lo, hi]`; `lo = -inf, hi = inf` where nothing is known.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Interval {
    /// Everything.
    pub const WHOLE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// `[lo, hi]`, or [`Interval::WHOLE`] where a bound is NaN.
    pub fn new(lo: f64, hi: f64) -> Interval {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            Interval::WHOLE
        } else {
            Interval { lo, hi }
        }
    }

    /// The single value `c`.
    pub fn point(c: f64) -> Interval {
        Interval::new(c, c)
    }

    /// `self + o`.
    pub fn plus(self, o: Interval) -> Interval {
        Interval::new(self.lo + o.lo, self.hi + o.hi)
    }

    /// `self * o`.
    pub fn times(self, o: Interval) -> Interval {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        if p.iter().any(|v| v.is_nan()) {
            return Interval::WHOLE;
        }
        Interval::new(
            p.iter().copied().fold(f64::INFINITY, f64::min),
            p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    }

    /// `1 / self`; everything where `self` holds 0.
    pub fn recip(self) -> Interval {
        if self.lo > 0.0 || self.hi < 0.0 {
            Interval::new(1.0 / self.hi, 1.0 / self.lo)
        } else {
            Interval::WHOLE
        }
    }

    /// `self^e` for an integer `e` (negative: of the reciprocal).
    pub fn powi(self, e: i32) -> Interval {
        if e < 0 {
            return self.powi(e.saturating_neg()).recip();
        }
        if e == 0 {
            return Interval::point(1.0);
        }
        let (a, b) = (self.lo.powi(e), self.hi.powi(e));
        if e % 2 == 1 || self.lo >= 0.0 {
            Interval::new(a, b)
        } else if self.hi <= 0.0 {
            Interval::new(b, a)
        } else {
            Interval::new(0.0, a.max(b))
        }
    }

    /// `|self|`.
    pub fn abs(self) -> Interval {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            Interval::new(-self.hi, -self.lo)
        } else {
            Interval::new(0.0, self.hi.max(-self.lo))
        }
    }

    /// Whether every value is farther than `margin` from 0.
    pub fn away_from_zero(self, margin: f64) -> bool {
        self.lo > margin || self.hi < -margin
    }
}

/// Whether `bound(piece)` is farther than `margin` from 0 on every piece of `domain`, bisecting
/// its widest side (relative to the domain's) up to `budget` evaluations; `budget` is left
/// with what was not spent.
pub fn proves_away_from_zero(
    domain: &[Interval],
    margin: f64,
    budget: &mut usize,
    bound: &dyn Fn(&[Interval]) -> Interval,
) -> bool {
    let left = budget;
    let mut stack = vec![domain.to_vec()];
    while let Some(piece) = stack.pop() {
        if *left == 0 {
            return false;
        }
        *left -= 1;
        if bound(&piece).away_from_zero(margin) {
            continue;
        }
        let widest = (0..piece.len())
            .filter(|&i| domain[i].hi > domain[i].lo && piece[i].hi > piece[i].lo)
            .max_by(|&i, &j| {
                let w = |k: usize| (piece[k].hi - piece[k].lo) / (domain[k].hi - domain[k].lo);
                w(i).total_cmp(&w(j))
            });
        let Some(i) = widest else {
            return false;
        };
        let mid = 0.5 * (piece[i].lo + piece[i].hi);
        if !(mid > piece[i].lo && mid < piece[i].hi) {
            return false;
        }
        let (mut a, mut b) = (piece.clone(), piece);
        a[i].hi = mid;
        b[i].lo = mid;
        stack.push(a);
        stack.push(b);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_and_powers_bound_every_value() {
        let x = Interval::new(-2.0, 3.0);
        assert_eq!(x.times(x), Interval::new(-6.0, 9.0));
        assert_eq!(x.powi(2), Interval::new(0.0, 9.0));
        assert_eq!(x.powi(3), Interval::new(-8.0, 27.0));
        assert_eq!(Interval::new(2.0, 4.0).powi(-1), Interval::new(0.25, 0.5));
        assert_eq!(x.recip(), Interval::WHOLE);
        assert_eq!(Interval::new(-3.0, -1.0).abs(), Interval::new(1.0, 3.0));
        assert_eq!(
            Interval::new(0.0, f64::INFINITY).times(Interval::point(0.0)),
            Interval::WHOLE
        );
    }

    #[test]
    fn bisection_decides_what_one_interval_cannot() {
        // x - x^2/4 on [1, 3]: one interval gives [1 - 9/4, 3 - 1/4], which holds 0; the true
        // range is [0.75, 1].
        let dom = [Interval::new(1.0, 3.0)];
        let f = |b: &[Interval]| b[0].plus(b[0].powi(2).times(Interval::point(-0.25)));
        assert!(!f(&dom).away_from_zero(0.001));
        let mut budget = 10_000;
        assert!(proves_away_from_zero(&dom, 0.001, &mut budget, &f));
        assert!(budget < 10_000 - 1);
        // x - 2 on [1, 3] reaches 0: never proven, whatever the budget.
        let g = |b: &[Interval]| b[0].plus(Interval::point(-2.0));
        assert!(!proves_away_from_zero(&dom, 0.001, &mut 10_000, &g));
        // An exhausted budget proves nothing.
        assert!(!proves_away_from_zero(&dom, 0.001, &mut 0, &f));
    }
}
