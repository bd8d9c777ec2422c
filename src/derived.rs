//! Per-material quantities that a fit may take as extra input columns (`normfit grid --derived`),
//! each defined once, in [`QUANTITIES`], as a small expression over n, k, Q and the quantities
//! before it. Everything else is derived from that one definition: the value ([`Table::value`]),
//! the operation count ([`Table::ops`]), the order a function computes them in
//! ([`Table::schedule`]), and, in codegen, the Rust and the shader statements.
//!
//! With `theta(m) = arccos(Q^(1/m)) = 2 asin(sqrt(-expm1(ln Q / m) / 2))` (see [`crate::lobe`]):
//!
//! | column | value | why |
//! |---|---|---|
//! | `a` | `theta(k) / theta(n)` | the lobe's angular scale |
//! | `a2` | `a^2` | coef grows like `A(k) a^2` for narrow lobes |
//! | `s` | `1 / a^2` | the expansion variable of `coef / a^2 = A(k) + B(k) s + ...` |
//! | `lnq` | `ln Q` | |
//! | `acos_k` | `theta(k)` | |
//! | `w_rel` | `1 / coef^2` | a sample weight that makes squared error relative (not a quantity of the material: it needs `coef`) |
//!
//! `hk` and `hn`, the half-angles `theta(k) / 2` and `theta(n) / 2`, are steps of the others,
//! not columns.
//!
//! The large-n behaviour: in the lobe's angle `u = a t`, `Int = J / (2a)` with
//! `J = integral_0^(pi/2) cos^k(u) sin(2u/a) du = (2/a) M1(k) + O(a^-3)`, `M1(k) = integral u cos^k u`,
//! so `coef = a / (pi J) = a^2 / (2 pi M1(k)) + O(1)`, and since `theta(n)^2 ~ -2 ln Q / n`, `coef` is
//! linear in `n` with slope `theta(k)^2 / (-4 pi M1(k) ln Q)`.

use crate::Result;
use crate::lobe::{check_k, check_n, check_q};
use crate::material::Material;

/// A parameter of the material.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Param {
    /// The Blinn-Phong exponent `n`.
    N,
    /// The lobe's degree `k`.
    K,
    /// The level `Q`.
    Q,
}

impl Param {
    /// The three, in the order generated functions take them.
    pub const ALL: [Param; 3] = [Param::N, Param::K, Param::Q];

    /// Its position in [`Param::ALL`].
    pub fn index(self) -> usize {
        match self {
            Param::N => 0,
            Param::K => 1,
            Param::Q => 2,
        }
    }

    /// Its name in generated code: `n`, `k`, `q`.
    pub fn name(self) -> &'static str {
        ["n", "k", "q"][self.index()]
    }

    /// Its column in data files and records: `n`, `k`, `Q`.
    pub fn column(self) -> &'static str {
        ["n", "k", "Q"][self.index()]
    }
}

/// The expression defining a quantity: operations of the parameters, literals and the
/// quantities defined before it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Expr {
    /// A parameter of the material.
    Param(Param),
    /// A literal.
    Lit(f64),
    /// Another quantity of the table, by name.
    Ref(&'static str),
    /// `ln x`.
    Ln(&'static Expr),
    /// `exp(x) - 1` without cancellation.
    Expm1(&'static Expr),
    /// `sqrt x`.
    Sqrt(&'static Expr),
    /// `asin x`.
    Asin(&'static Expr),
    /// `x + y`.
    Add(&'static Expr, &'static Expr),
    /// `x - y`.
    Sub(&'static Expr, &'static Expr),
    /// `x * y`.
    Mul(&'static Expr, &'static Expr),
    /// `x / y`.
    Quot(&'static Expr, &'static Expr),
}

impl Expr {
    /// Operations in it (parameters, literals and references are free).
    pub fn ops(&self) -> usize {
        match self {
            Expr::Param(_) | Expr::Lit(_) | Expr::Ref(_) => 0,
            Expr::Ln(x) | Expr::Expm1(x) | Expr::Sqrt(x) | Expr::Asin(x) => 1 + x.ops(),
            Expr::Add(x, y) | Expr::Sub(x, y) | Expr::Mul(x, y) | Expr::Quot(x, y) => {
                1 + x.ops() + y.ops()
            }
        }
    }

    /// Calls `f` on every quantity it references, left to right.
    pub fn refs(&self, f: &mut impl FnMut(&'static str)) {
        match self {
            Expr::Param(_) | Expr::Lit(_) => {}
            Expr::Ref(r) => f(r),
            Expr::Ln(x) | Expr::Expm1(x) | Expr::Sqrt(x) | Expr::Asin(x) => x.refs(f),
            Expr::Add(x, y) | Expr::Sub(x, y) | Expr::Mul(x, y) | Expr::Quot(x, y) => {
                x.refs(f);
                y.refs(f);
            }
        }
    }

    /// Calls `f` on every parameter it reads, left to right.
    pub fn params(&self, f: &mut impl FnMut(Param)) {
        match self {
            Expr::Param(p) => f(*p),
            Expr::Lit(_) | Expr::Ref(_) => {}
            Expr::Ln(x) | Expr::Expm1(x) | Expr::Sqrt(x) | Expr::Asin(x) => x.params(f),
            Expr::Add(x, y) | Expr::Sub(x, y) | Expr::Mul(x, y) | Expr::Quot(x, y) => {
                x.params(f);
                y.params(f);
            }
        }
    }

    /// Its f64 value, with `param` and `quantity` giving the values it reads.
    pub fn eval(&self, param: &impl Fn(Param) -> f64, quantity: &impl Fn(&str) -> f64) -> f64 {
        let e = |x: &Expr| x.eval(param, quantity);
        match self {
            Expr::Param(p) => param(*p),
            Expr::Lit(v) => *v,
            Expr::Ref(r) => quantity(r),
            Expr::Ln(x) => e(x).ln(),
            Expr::Expm1(x) => e(x).exp_m1(),
            Expr::Sqrt(x) => e(x).sqrt(),
            Expr::Asin(x) => e(x).asin(),
            Expr::Add(x, y) => e(x) + e(y),
            Expr::Sub(x, y) => e(x) - e(y),
            Expr::Mul(x, y) => e(x) * e(y),
            Expr::Quot(x, y) => e(x) / e(y),
        }
    }
}

/// One derived quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantity {
    /// Its name (a column of `grid --derived`, a variable of generated code).
    pub name: &'static str,
    /// Whether it is an input column a fit may use (`false`: a step of the others).
    pub column: bool,
    /// Its definition.
    pub def: Expr,
}

/// `asin(sqrt(-expm1(ln Q / m) / 2))`, half of `arccos(Q^(1/m))` (the factor 2 cancels in `a`).
macro_rules! half_angle {
    ($m:expr) => {
        Expr::Asin(&Expr::Sqrt(&Expr::Mul(
            &Expr::Expm1(&Expr::Quot(&Expr::Ref("lnq"), &Expr::Param($m))),
            &Expr::Lit(-0.5),
        )))
    };
}

/// The derived quantities: the columns in file order, then the steps. This table is their
/// only definition.
pub const QUANTITIES: &[Quantity] = &[
    Quantity {
        name: "a",
        column: true,
        def: Expr::Quot(&Expr::Ref("hk"), &Expr::Ref("hn")),
    },
    Quantity {
        name: "a2",
        column: true,
        def: Expr::Mul(&Expr::Ref("a"), &Expr::Ref("a")),
    },
    Quantity {
        name: "s",
        column: true,
        def: Expr::Quot(&Expr::Lit(1.0), &Expr::Ref("a2")),
    },
    Quantity {
        name: "lnq",
        column: true,
        def: Expr::Ln(&Expr::Param(Param::Q)),
    },
    Quantity {
        name: "acos_k",
        column: true,
        def: Expr::Mul(&Expr::Lit(2.0), &Expr::Ref("hk")),
    },
    Quantity {
        name: "hk",
        column: false,
        def: half_angle!(Param::K),
    },
    Quantity {
        name: "hn",
        column: false,
        def: half_angle!(Param::N),
    },
];

/// normfit's table of derived quantities.
pub const TABLE: Table<'static> = Table::new(QUANTITIES);

/// The sample-weight column of `grid --derived`, after the quantities.
pub const W_REL: &str = "w_rel";

/// A table of derived quantities ([`TABLE`], or a longer one in a test) and what follows from it.
#[derive(Debug, Clone, Copy)]
pub struct Table<'a> {
    quantities: &'a [Quantity],
}

impl<'a> Table<'a> {
    /// The table of `quantities` (a reference names one of them; see [`Table::check`]).
    pub const fn new(quantities: &'a [Quantity]) -> Table<'a> {
        Table { quantities }
    }

    /// Its quantities, in table order.
    pub fn quantities(&self) -> &'a [Quantity] {
        self.quantities
    }

    /// The position of `name` in the table.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.quantities.iter().position(|q| q.name == name)
    }

    /// The position of `name` if it is a column.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.index(name).filter(|&i| self.quantities[i].column)
    }

    /// The columns' names, in file order.
    pub fn columns(&self) -> Vec<&'a str> {
        self.quantities
            .iter()
            .filter(|q| q.column)
            .map(|q| q.name)
            .collect()
    }

    /// A description of the first broken reference: one naming no quantity, or a cycle.
    pub fn check(&self) -> std::result::Result<(), String> {
        for (i, q) in self.quantities.iter().enumerate() {
            let mut bad = None;
            q.def.refs(&mut |r| match self.index(r) {
                None => bad = Some(format!("{}: no quantity '{r}'", q.name)),
                Some(j) if self.depends_on(j, i) => {
                    bad = Some(format!("{}: '{r}' depends on it (a cycle)", q.name))
                }
                _ => {}
            });
            if let Some(b) = bad {
                return Err(b);
            }
        }
        Ok(())
    }

    /// Whether quantity `i` needs quantity `j` (directly or not).
    fn depends_on(&self, i: usize, j: usize) -> bool {
        let mut seen = vec![false; self.quantities.len()];
        let mut stack = vec![i];
        while let Some(x) = stack.pop() {
            self.quantities[x].def.refs(&mut |r| {
                if let Some(y) = self.index(r)
                    && !seen[y]
                {
                    seen[y] = true;
                    stack.push(y);
                }
            });
        }
        seen[j]
    }

    /// The quantities `wanted` (positions) and those they need, in the order to compute them:
    /// each after what it reads (the wanted in table order, each preceded by what it needs in the
    /// order its definition reads them). A reference to no quantity, or into a cycle, is left out.
    pub fn schedule(&self, wanted: impl IntoIterator<Item = usize>) -> Vec<usize> {
        // 0: not visited, 1: being visited, 2: scheduled.
        let mut state = vec![0u8; self.quantities.len()];
        let mut out = Vec::new();
        let mut wanted: Vec<usize> = wanted
            .into_iter()
            .filter(|&i| i < self.quantities.len())
            .collect();
        wanted.sort_unstable();
        wanted.dedup();
        for w in wanted {
            self.visit(w, &mut state, &mut out);
        }
        out
    }

    fn visit(&self, i: usize, state: &mut [u8], out: &mut Vec<usize>) {
        if state[i] != 0 {
            return;
        }
        state[i] = 1;
        let mut refs = Vec::new();
        self.quantities[i].def.refs(&mut |r| refs.push(r));
        for r in refs {
            if let Some(j) = self.index(r) {
                self.visit(j, state, out);
            }
        }
        state[i] = 2;
        out.push(i);
    }

    /// Operations to compute the quantities named in `names` (other names ignored), the steps
    /// they share counted once.
    pub fn ops<S: AsRef<str>>(&self, names: &[S]) -> usize {
        let wanted = names.iter().filter_map(|n| self.index(n.as_ref()));
        self.schedule(wanted)
            .into_iter()
            .map(|i| self.quantities[i].def.ops())
            .sum()
    }

    /// The f64 values of the scheduled quantities `order` at `(n, k, q)`, by position (NaN where
    /// not computed).
    pub fn values(&self, order: &[usize], n: f64, k: f64, q: f64) -> Vec<f64> {
        let plan = self.compile(order);
        let mut v = vec![f64::NAN; self.quantities.len()];
        run(&plan, [n, k, q], &mut v);
        v
    }

    /// `order` with every reference resolved to a position, for evaluation at many points.
    fn compile(&self, order: &[usize]) -> Vec<(usize, Compiled)> {
        order
            .iter()
            .map(|&i| (i, self.compile_expr(&self.quantities[i].def)))
            .collect()
    }

    fn compile_expr(&self, e: &Expr) -> Compiled {
        let c = |x: &Expr| Box::new(self.compile_expr(x));
        let un = |f: fn(f64) -> f64, x: &Expr| Compiled::Un(f, c(x));
        let bin = |f: fn(f64, f64) -> f64, x: &Expr, y: &Expr| Compiled::Bin(f, c(x), c(y));
        match e {
            Expr::Param(p) => Compiled::Param(p.index()),
            Expr::Lit(v) => Compiled::Lit(*v),
            Expr::Ref(r) => self
                .index(r)
                .map_or(Compiled::Lit(f64::NAN), Compiled::Slot),
            Expr::Ln(x) => un(f64::ln, x),
            Expr::Expm1(x) => un(f64::exp_m1, x),
            Expr::Sqrt(x) => un(f64::sqrt, x),
            Expr::Asin(x) => un(f64::asin, x),
            Expr::Add(x, y) => bin(|a, b| a + b, x, y),
            Expr::Sub(x, y) => bin(|a, b| a - b, x, y),
            Expr::Mul(x, y) => bin(|a, b| a * b, x, y),
            Expr::Quot(x, y) => bin(|a, b| a / b, x, y),
        }
    }

    /// The column `name` at `(n, k, q)`; `None` for a name that is no column.
    pub fn value(&self, name: &str, n: f64, k: f64, q: f64) -> Option<f64> {
        let i = self.column_index(name)?;
        Some(self.values(&self.schedule([i]), n, k, q)[i])
    }

    /// The columns `names` at every material of `points`, computed together (the steps they
    /// share once per point); `None` if a name is no column.
    pub fn columns_at(&self, names: &[&str], points: &[Material]) -> Option<Vec<Vec<f64>>> {
        let at: Vec<usize> = names
            .iter()
            .map(|n| self.column_index(n))
            .collect::<Option<_>>()?;
        let plan = self.compile(&self.schedule(at.iter().copied()));
        let mut v = vec![f64::NAN; self.quantities.len()];
        let mut out = vec![Vec::with_capacity(points.len()); at.len()];
        for m in points {
            run(&plan, [m.n, m.k, m.q], &mut v);
            for (col, &i) in out.iter_mut().zip(&at) {
                col.push(v[i]);
            }
        }
        Some(out)
    }
}

/// A definition with its references resolved: what [`Table::values`] runs (the same operations
/// in the same order as [`Expr::eval`]).
enum Compiled {
    Param(usize),
    Lit(f64),
    Slot(usize),
    Un(fn(f64) -> f64, Box<Compiled>),
    Bin(fn(f64, f64) -> f64, Box<Compiled>, Box<Compiled>),
}

impl Compiled {
    fn eval(&self, p: [f64; 3], v: &[f64]) -> f64 {
        match self {
            Compiled::Param(i) => p[*i],
            Compiled::Lit(x) => *x,
            Compiled::Slot(j) => v[*j],
            Compiled::Un(f, x) => f(x.eval(p, v)),
            Compiled::Bin(f, x, y) => f(x.eval(p, v), y.eval(p, v)),
        }
    }
}

/// Runs `plan` at the parameters `p`, writing each quantity's value into `v` by position.
fn run(plan: &[(usize, Compiled)], p: [f64; 3], v: &mut [f64]) {
    for (i, c) in plan {
        v[*i] = c.eval(p, v);
    }
}

/// The names of `grid --derived`'s columns, in file order: the quantities' columns, then
/// [`W_REL`].
pub fn column_names() -> Vec<&'static str> {
    let mut v = TABLE.columns();
    v.push(W_REL);
    v
}

/// Every derived column for one row (`coef` for `w_rel`), validated, in [`column_names`] order.
pub fn row(n: f64, k: f64, q: f64, coef: f64) -> Result<Vec<f64>> {
    let (n, k, q) = (check_n(n)?, check_k(k)?, check_q(q)?);
    let all: Vec<usize> = (0..QUANTITIES.len()).collect();
    let v = TABLE.values(&TABLE.schedule(all), n, k, q);
    let mut out: Vec<f64> = QUANTITIES
        .iter()
        .zip(v)
        .filter(|(q, _)| q.column)
        .map(|(_, v)| v)
        .collect();
    out.push(1.0 / (coef * coef));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_match_the_lobe() {
        let l = crate::lobe::Lobe::new(50.0, 3.0, 0.5).unwrap();
        let r = row(50.0, 3.0, 0.5, 2.0).unwrap();
        assert!((r[0] / l.a - 1.0).abs() < 1e-15);
        assert!((r[1] * r[2] - 1.0).abs() < 1e-15);
        assert!((r[4] - l.acos_k).abs() < 1e-15);
        assert_eq!(r[5], 0.25);
        assert_eq!(column_names(), ["a", "a2", "s", "lnq", "acos_k", "w_rel"]);
    }

    #[test]
    fn the_table_is_well_formed_and_broken_tables_are_named() {
        assert_eq!(TABLE.check(), Ok(()));
        let cyclic = [
            Quantity {
                name: "x",
                column: true,
                def: Expr::Ref("y"),
            },
            Quantity {
                name: "y",
                column: true,
                def: Expr::Add(&Expr::Ref("x"), &Expr::Lit(1.0)),
            },
        ];
        let t = Table::new(&cyclic);
        assert!(t.check().unwrap_err().contains("cycle"));
        // A cycle does not recurse for ever: the value is NaN, not a stack overflow.
        assert!(t.value("x", 1.0, 1.0, 0.5).unwrap().is_nan());
        let dangling = [Quantity {
            name: "x",
            column: true,
            def: Expr::Ref("nothing"),
        }];
        assert!(
            Table::new(&dangling)
                .check()
                .unwrap_err()
                .contains("no quantity")
        );
    }

    #[test]
    fn the_schedule_computes_each_step_once_after_what_it_reads() {
        let names =
            |v: Vec<usize>| -> Vec<&str> { v.into_iter().map(|i| QUANTITIES[i].name).collect() };
        let all = TABLE.schedule(0..QUANTITIES.len());
        assert_eq!(names(all), ["lnq", "hk", "hn", "a", "a2", "s", "acos_k"]);
        let acos = TABLE.schedule([TABLE.index("acos_k").unwrap()]);
        assert_eq!(names(acos), ["lnq", "hk", "acos_k"]);
        // Operations: ln 1, each half-angle 5, a's quotient 1, a2 1, s 1, acos_k 1.
        assert_eq!(TABLE.ops(&["lnq"]), 1);
        assert_eq!(TABLE.ops(&["a"]), 12);
        assert_eq!(TABLE.ops(&["k", "a2", "s"]), 14);
        assert_eq!(TABLE.ops(&["acos_k"]), 7);
        assert_eq!(TABLE.ops(&["a", "acos_k"]), 13);
        // Steps are not columns.
        assert_eq!(TABLE.value("hk", 50.0, 3.0, 0.5), None);
    }
}
