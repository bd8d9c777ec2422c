//! The normal form the simplifier computes in: a sum of terms `c * f1^e1 * f2^e2 ...` with
//! integer exponents, equal products collected. A factor is a feature, a sum that could not
//! be expanded (the product of two sums, or a denominator), or a kept engine function.
//!
//! Building it folds constants, collects like terms (`x + x` is `2 x`, `x - x` vanishes) and
//! cancels (`x * s / s` is `x`, `s` a feature or a sum): exactly, not within a tolerance. It
//! changes values only by rounding (a sum added in another order, `c1 * (c2 * x)` as
//! `(c1 c2) x`), and by the divisions it makes plain where the domain keeps the denominator
//! away from `|x| <= 0.001`, which is where gplearn's protected division returns 1 instead.

use super::expr::Expr;
use crate::gp::Function;
use std::cmp::Ordering;

/// A coefficient, ordered by [`f64::total_cmp`] (the normal form sorts by it).
#[derive(Debug, Clone, Copy)]
pub struct C(pub f64);

impl PartialEq for C {
    fn eq(&self, o: &C) -> bool {
        self.0.total_cmp(&o.0) == Ordering::Equal
    }
}
impl Eq for C {}
impl PartialOrd for C {
    fn partial_cmp(&self, o: &C) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for C {
    fn cmp(&self, o: &C) -> Ordering {
        self.0.total_cmp(&o.0)
    }
}

/// A factor of a term.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Factor {
    /// Feature `i`.
    Var(usize),
    /// A sum of at least two terms whose first non-constant term has coefficient 1 (the scale
    /// goes to the term, so that `2x + 2y` and `x + y` are one factor).
    Sum(Poly),
    /// A kept engine function of simplified arguments.
    Func(Function, Vec<Poly>),
}

impl Factor {
    /// Its size ([`Poly::size`]).
    pub fn size(&self) -> usize {
        match self {
            Factor::Var(_) => 1,
            Factor::Sum(p) => 1 + p.size(),
            Factor::Func(_, args) => 1 + args.iter().map(Poly::size).sum::<usize>(),
        }
    }
}

/// A product of factors with nonzero integer exponents, sorted by factor.
pub type Mono = Vec<(Factor, i32)>;

/// A sum of terms with nonzero coefficients, sorted by product (the constant term first).
#[derive(Debug, Clone, Default, PartialEq, Eq, PartialOrd, Ord)]
pub struct Poly(pub Vec<(Mono, C)>);

fn mono_mul(a: &Mono, b: &Mono) -> Mono {
    let mut out: Mono = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let ord = match (a.get(i), b.get(j)) {
            (Some(x), Some(y)) => x.0.cmp(&y.0),
            (Some(_), None) => Ordering::Less,
            _ => Ordering::Greater,
        };
        match ord {
            Ordering::Less => {
                out.push(a[i].clone());
                i += 1;
            }
            Ordering::Greater => {
                out.push(b[j].clone());
                j += 1;
            }
            Ordering::Equal => {
                let e = a[i].1.saturating_add(b[j].1);
                if e != 0 {
                    out.push((a[i].0.clone(), e));
                }
                i += 1;
                j += 1;
            }
        }
    }
    out
}

fn mono_recip(m: &Mono) -> Mono {
    m.iter()
        .map(|(f, e)| (f.clone(), e.saturating_neg()))
        .collect()
}

impl Poly {
    /// The constant `c` (no term for 0).
    pub fn constant(c: f64) -> Poly {
        if c == 0.0 {
            Poly(Vec::new())
        } else {
            Poly(vec![(Vec::new(), C(c))])
        }
    }

    /// The single factor `f`.
    pub fn factor(f: Factor) -> Poly {
        Poly(vec![(vec![(f, 1)], C(1.0))])
    }

    /// The value, if constant.
    pub fn as_constant(&self) -> Option<f64> {
        match self.0.as_slice() {
            [] => Some(0.0),
            [(m, c)] if m.is_empty() => Some(c.0),
            _ => None,
        }
    }

    fn from_terms(mut terms: Vec<(Mono, f64)>) -> Poly {
        terms.sort_by(|a, b| a.0.cmp(&b.0));
        let mut out: Vec<(Mono, C)> = Vec::with_capacity(terms.len());
        for (m, c) in terms {
            match out.last_mut() {
                Some(last) if last.0 == m => last.1 = C(last.1.0 + c),
                _ => out.push((m, C(c))),
            }
        }
        out.retain(|(_, c)| c.0 != 0.0);
        Poly(out)
    }

    /// `self + o`.
    pub fn add(&self, o: &Poly) -> Poly {
        Poly::from_terms(
            self.0
                .iter()
                .chain(&o.0)
                .map(|(m, c)| (m.clone(), c.0))
                .collect(),
        )
    }

    /// `self * c`.
    pub fn scale(&self, c: f64) -> Poly {
        Poly::from_terms(self.0.iter().map(|(m, k)| (m.clone(), k.0 * c)).collect())
    }

    /// `self / c`, each coefficient divided (not multiplied by `1 / c`).
    pub fn div_scalar(&self, c: f64) -> Poly {
        Poly::from_terms(self.0.iter().map(|(m, k)| (m.clone(), k.0 / c)).collect())
    }

    fn mul_term(&self, m: &Mono, c: f64) -> Poly {
        Poly::from_terms(
            self.0
                .iter()
                .map(|(a, k)| (mono_mul(a, m), k.0 * c))
                .collect(),
        )
    }

    /// Its size: terms, factors and nested polynomials, counted recursively (what building it
    /// cost, and what comparing or copying it costs).
    pub fn size(&self) -> usize {
        self.0
            .iter()
            .map(|(m, _)| 1 + m.iter().map(|(f, _)| f.size()).sum::<usize>())
            .sum()
    }

    /// `self * o`: expanded where one side is a single term, else the product of two sum
    /// factors (expanding two sums would lengthen the formula).
    pub fn mul(&self, o: &Poly) -> Poly {
        if let Some(c) = o.as_constant() {
            return self.scale(c);
        }
        if let Some(c) = self.as_constant() {
            return o.scale(c);
        }
        if let [(m, c)] = o.0.as_slice() {
            return self.mul_term(m, c.0);
        }
        if let [(m, c)] = self.0.as_slice() {
            return o.mul_term(m, c.0);
        }
        let (ca, fa) = self.as_factor();
        let (cb, fb) = o.as_factor();
        Poly::from_terms(vec![(mono_mul(&vec![(fa, 1)], &vec![(fb, 1)]), ca * cb)])
    }

    /// `(c, q)` with `self = c * q`, `q`'s first non-constant term with coefficient 1 (`c` is 1
    /// for a constant).
    pub fn monic(&self) -> (f64, Poly) {
        let lead = self
            .0
            .iter()
            .find(|(m, _)| !m.is_empty())
            .map_or(1.0, |(_, c)| c.0);
        (lead, self.div_scalar(lead))
    }

    /// `(c, F)` with `self = c * F`, `F` a sum factor (for a sum of at least two terms).
    fn as_factor(&self) -> (f64, Factor) {
        let (lead, q) = self.monic();
        (lead, Factor::Sum(q))
    }

    /// `self / d` for a nonconstant `d` that the caller proved away from zero.
    pub fn div(&self, d: &Poly) -> Poly {
        match d.0.as_slice() {
            [(m, c)] => self.mul_term(&mono_recip(m), 1.0).div_scalar(c.0),
            _ if self.exact_quotient(d).is_some() => self.exact_quotient(d).unwrap_or_default(),
            _ => {
                let (c, f) = d.as_factor();
                self.mul_term(&vec![(f, -1)], 1.0).div_scalar(c)
            }
        }
    }

    /// `q` with `self = q * d` for a single term `q`, coefficients equal to 12 digits (the
    /// expanded `n (k + 1)` over `k + 1` is `n`).
    fn exact_quotient(&self, d: &Poly) -> Option<Poly> {
        if self.0.len() != d.0.len() || d.0.len() > 64 {
            return None;
        }
        let (dm, dc) = d.0.first()?;
        self.0.iter().find_map(|(m, c)| {
            let q = Poly(vec![(mono_mul(m, &mono_recip(dm)), C(c.0 / dc.0))]);
            let back = d.mul(&q);
            let close = back.0.len() == self.0.len()
                && back.0.iter().zip(&self.0).all(|((bm, bc), (sm, sc))| {
                    bm == sm && (bc.0 - sc.0).abs() <= 1e-12 * sc.0.abs()
                });
            close.then_some(q)
        })
    }

    /// The formula: products of factors, sums with common factors pulled out where that saves
    /// operations (Horner's scheme in each variable is the special case).
    /// The search for common factors shares one budget over the whole formula, nested sums
    /// included ([`SEARCH_BUDGET`]); past it every sum is written flat, so the conversion stays
    /// linear in the normal form's size.
    pub fn to_expr(&self) -> Expr {
        self.expr_with(&mut SEARCH_BUDGET.clone())
    }

    fn expr_with(&self, budget: &mut usize) -> Expr {
        let terms: Vec<(Mono, f64)> = self.0.iter().map(|(m, c)| (m.clone(), c.0)).collect();
        sum_expr(&terms, budget)
    }
}

fn factor_expr(f: &Factor, budget: &mut usize) -> Expr {
    match f {
        Factor::Var(i) => Expr::Var(*i),
        Factor::Sum(p) => p.expr_with(budget),
        Factor::Func(g, args) => Expr::Func(*g, args.iter().map(|a| a.expr_with(budget)).collect()),
    }
}

fn power(f: &Factor, e: u32, budget: &mut usize) -> Expr {
    let x = factor_expr(f, budget);
    if e == 1 { x } else { Expr::Pow(Box::new(x), e) }
}

fn product(factors: &[(&Factor, u32)], budget: &mut usize) -> Option<Expr> {
    factors
        .iter()
        .map(|(f, e)| power(f, *e, budget))
        .reduce(|a, b| Expr::bin(Expr::Mul, a, b))
}

/// One term `c * m`, with `|c|` where `positive` (the sum subtracts it).
fn term_expr(m: &Mono, c: f64, budget: &mut usize) -> Expr {
    let num: Vec<(&Factor, u32)> = m
        .iter()
        .filter(|(_, e)| *e > 0)
        .map(|(f, e)| (f, e.unsigned_abs()))
        .collect();
    let den: Vec<(&Factor, u32)> = m
        .iter()
        .filter(|(_, e)| *e < 0)
        .map(|(f, e)| (f, e.unsigned_abs()))
        .collect();
    let top = match (product(&num, budget), c) {
        (None, c) => Expr::Const(c),
        (Some(p), 1.0) => p,
        (Some(p), -1.0) => Expr::Neg(Box::new(p)),
        (Some(p), c) => Expr::bin(Expr::Mul, Expr::Const(c), p),
    };
    match product(&den, budget) {
        None => top,
        Some(d) => Expr::bin(Expr::Div, top, d),
    }
}

/// A sum of terms, flat: a positive term first, the constant last, negative terms subtracted.
fn flat_sum(terms: &[(Mono, f64)], budget: &mut usize) -> Expr {
    let first = terms
        .iter()
        .position(|t| t.1 > 0.0 && !t.0.is_empty())
        .or_else(|| terms.iter().position(|t| t.1 > 0.0))
        .unwrap_or(0);
    let mut order: Vec<&(Mono, f64)> = terms.get(first).into_iter().collect();
    order.extend(
        terms
            .iter()
            .enumerate()
            .filter(|(i, t)| *i != first && !t.0.is_empty())
            .map(|(_, t)| t),
    );
    order.extend(
        terms
            .iter()
            .enumerate()
            .filter(|(i, t)| *i != first && t.0.is_empty())
            .map(|(_, t)| t),
    );
    let mut acc: Option<Expr> = None;
    for (m, c) in order {
        acc = Some(match acc {
            None => term_expr(m, *c, budget),
            Some(a) if *c < 0.0 => Expr::bin(Expr::Sub, a, term_expr(m, -*c, budget)),
            Some(a) => Expr::bin(Expr::Add, a, term_expr(m, *c, budget)),
        });
    }
    acc.unwrap_or(Expr::Const(0.0))
}

/// `a + b` where `b` is a sum: as `a - |b|` for a single negative term.
fn join(a: Expr, rest: &[(Mono, f64)], budget: &mut usize) -> Expr {
    match rest {
        [] => a,
        [(m, c)] if *c < 0.0 => Expr::bin(Expr::Sub, a, term_expr(m, -*c, budget)),
        _ => Expr::bin(Expr::Add, a, sum_expr(rest, budget)),
    }
}

/// Common factors tried at each level of [`sum_expr`] (those shared by the most terms).
const TRIES: usize = 3;
/// Sums [`sum_expr`] may write while searching one formula (nested sums included); past it,
/// sums are written flat.
pub const SEARCH_BUDGET: usize = 20_000;

/// A sum of terms, with a common factor pulled out wherever that is shorter than the flat
/// sum, recursively: of the factors (and signs of exponent) shared by the most terms, each is
/// tried and the shortest result kept.
pub fn sum_expr(terms: &[(Mono, f64)], budget: &mut usize) -> Expr {
    *budget = budget.saturating_sub(1);
    let flat = flat_sum(terms, budget);
    if terms.len() < 2 || *budget == 0 {
        return flat;
    }
    let mut cands: Vec<(&Factor, bool, usize)> = Vec::new();
    for (m, _) in terms {
        for (f, e) in m {
            let up = *e > 0;
            if cands.iter().any(|c| c.0 == f && c.1 == up) {
                continue;
            }
            let count = terms
                .iter()
                .filter(|(m2, _)| m2.iter().any(|(g, d)| g == f && (*d > 0) == up))
                .count();
            if count >= 2 {
                cands.push((f, up, count));
            }
        }
    }
    cands.sort_by_key(|c| std::cmp::Reverse(c.2));
    let mut best = flat;
    for &(f, up, _) in cands.iter().take(TRIES) {
        let (mut with, mut without) = (Vec::new(), Vec::new());
        for (m, c) in terms {
            match m.iter().position(|(g, d)| g == f && (*d > 0) == up) {
                Some(i) => {
                    let mut m = m.clone();
                    m[i].1 -= if up { 1 } else { -1 };
                    if m[i].1 == 0 {
                        m.remove(i);
                    }
                    with.push((m, *c));
                }
                None => without.push((m.clone(), *c)),
            }
        }
        let inner = sum_expr(&with, budget);
        let fx = factor_expr(f, budget);
        let pulled = if up {
            Expr::bin(Expr::Mul, fx, inner)
        } else {
            Expr::bin(Expr::Div, inner, fx)
        };
        let factored = join(pulled, &without, budget);
        if factored.ops() < best.ops() {
            best = factored;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x(i: usize) -> Poly {
        Poly::factor(Factor::Var(i))
    }

    #[test]
    fn like_terms_collect_and_opposites_vanish() {
        let p = x(0).add(&x(0)).add(&x(1).scale(3.0));
        assert_eq!(p.0.len(), 2);
        assert_eq!(p.0[0].1, C(2.0));
        assert_eq!(p.add(&p.scale(-1.0)), Poly::default());
    }

    #[test]
    fn a_factor_over_itself_cancels() {
        let s = x(0).add(&x(1)); // x0 + x1
        let p = x(2).mul(&s).div(&s);
        assert_eq!(p, x(2));
        let q = x(0).mul(&x(1)).div(&x(1));
        assert_eq!(q, x(0));
        // 2 s and s are one factor: (x0 + x1) / (2 x0 + 2 x1) = 1/2.
        assert_eq!(s.div(&s.scale(2.0)).as_constant(), Some(0.5));
    }

    #[test]
    fn products_of_sums_stay_factored() {
        let a = x(0).add(&Poly::constant(1.0));
        let b = x(1).add(&Poly::constant(2.0));
        let p = a.mul(&b);
        assert_eq!(p.0.len(), 1);
        assert_eq!(p.to_expr().ops(), 3);
        // A single term times a sum expands: 2 x0 (x1 + 2) = 2 x0 x1 + 4 x0.
        let q = x(0).scale(2.0).mul(&b);
        assert_eq!(q.0.len(), 2);
    }

    #[test]
    fn common_factors_are_pulled_out_horner_style() {
        // n + n k + n k^2 as n (1 + k (1 + k)): 4 operations instead of 6.
        let (n, k) = (x(0), x(1));
        let p = n.add(&n.mul(&k)).add(&n.mul(&k).mul(&k));
        let e = p.to_expr();
        assert_eq!(e.ops(), 4, "{e:?}");
        for (a, b) in [(2.0, 3.0), (0.5, -1.5)] {
            assert!((e.eval(&[a, b]) - (a + a * b + a * b * b)).abs() < 1e-12);
        }
        // A shared denominator: a/s + b/s as (a + b)/s.
        let s = Poly::factor(Factor::Var(2)).add(&Poly::constant(1.0));
        let q = n.div(&s).add(&k.div(&s));
        assert_eq!(q.to_expr().ops(), 3);
    }

    #[test]
    fn negative_terms_become_subtractions() {
        let p = x(0).add(&x(1).scale(-2.0));
        assert_eq!(p.to_expr().infix(&["a".into(), "b".into()]), "a - 2.0*b");
    }
}
