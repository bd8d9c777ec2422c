//! Integral families: each a definition of named parameters (with their domains and default
//! levels), one or more outputs, derived inputs a fit may take, and the exact values with an
//! error bound. Every command serves a family through this one definition: `grid --family`
//! tabulates it, a fit's record names it, and `eval-program`, `formula`, `report` and `codegen`
//! take its parameters, derived inputs and outputs from here.
//!
//! * `lobe`: the paper's `coef(n, k, Q)` ([`crate::integral`]); its grids, records and reports
//!   are the ones normfit has always written (a record without a `family` key is a lobe fit).
//! * `ggx-dfg`: the split-sum environment BRDF's `A` and `B` ([`ggx`]);
//! * `ggx-albedo`: the directional albedo `E(mu, roughness)` of GGX with `F = 1`;
//! * `ggx-albedo-avg`: its cosine-weighted average `E_avg(roughness)`.

pub mod ggx;
pub mod lut;
pub mod measure;

use crate::error::{Error, Result};
use crate::io::fmt_f64;
pub use crate::quadrature::Estimate;
pub use ggx::Visibility;
use serde::{Deserialize, Serialize};

/// One parameter of a family.
#[derive(Debug, Clone, Copy)]
pub struct ParamDef {
    /// Its name (a CSV column, a generated function's argument).
    pub name: &'static str,
    /// Lower end of its domain.
    pub lo: f64,
    /// Whether `lo` itself is excluded.
    pub lo_open: bool,
    /// Upper end (included).
    pub hi: f64,
    /// The levels `grid` tabulates by default.
    pub levels: fn() -> Vec<f64>,
    /// What it is.
    pub about: &'static str,
}

impl ParamDef {
    /// Whether `v` lies in the domain.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && (v > self.lo || (!self.lo_open && v == self.lo)) && v <= self.hi
    }

    /// The domain in words: `0 < n_dot_v <= 1`.
    pub fn allowed(&self) -> String {
        format!(
            "{} {} {} <= {}",
            fmt_f64(self.lo),
            if self.lo_open { "<" } else { "<=" },
            self.name,
            fmt_f64(self.hi)
        )
    }

    /// A typed error unless `v` lies in the domain.
    pub fn check(&self, v: f64) -> Result<f64> {
        if self.contains(v) {
            Ok(v)
        } else {
            Err(Error::param(self.name, fmt_f64(v), &self.allowed()))
        }
    }
}

/// An input a fit may take beside the parameters, computed from them. Each is one list of
/// [`Step`]s ([`Derived::steps`]): its f64 and f32 values, the generated code's statements and
/// its operation count all come from that list. A step may read another derived input
/// (`alpha_share` reads `alpha`): generated code computes that one once and counts it once
/// ([`Family::derived_closure`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Derived {
    /// `alpha = roughness^2` (GGX's own roughness).
    Alpha,
    /// `1 - x` of the first parameter (`1 - n_dot_v`).
    OneMinus,
    /// `(1 - x)^5` of the first parameter: Schlick's Fresnel weight at normal incidence of
    /// the view (`pow5(1 - NoV)`, which renderers compute anyway).
    OneMinusPow5,
    /// `alpha / (alpha + x)` of the first parameter (`x` = NoV or mu): how wide GGX's lobe is
    /// against the view's cosine, in [0, 1). The albedo of a narrow lobe at grazing turns
    /// around alpha = mu (E(0.02, roughness) falls from 0.99 to 0.89 and rises again to 0.95
    /// as roughness goes from 0.05 to 0.3); in this input that turn sits at 1/2 for every mu.
    AlphaShare,
}

/// One operation of a derived input: on the family's parameters, the earlier steps and the
/// derived inputs it reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// `x * y`.
    Mul(Src, Src),
    /// `1 - x`.
    OneMinus(Src),
    /// `x + y`.
    Add(Src, Src),
    /// `x / max(y, 2^-126)`: a share of non-negative terms (`alpha / (alpha + mu)`), whose
    /// divisor is positive on the domain but underflows to 0 in f32 at its closed corner
    /// (NoV = roughness = 0): there the share is 0, not NaN. The same floor in f64 and f32, so
    /// grids, fits and generated code agree.
    Div(Src, Src),
}

impl Step {
    /// Operations it costs as the generated code writes it: one, two for a [`Step::Div`] (the
    /// floor's `max` and the division).
    pub fn ops(self) -> usize {
        match self {
            Step::Div(..) => 2,
            Step::Mul(..) | Step::OneMinus(..) | Step::Add(..) => 1,
        }
    }
}

/// An operand of a [`Step`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Src {
    /// The family's parameter of this name.
    Param(&'static str),
    /// The result of an earlier step (its index).
    Step(usize),
    /// Another derived input's value: computed once where several read it (`alpha` is
    /// `alpha_share`'s numerator), so the generated code shares it.
    Derived(Derived),
}

impl Derived {
    /// Its column name.
    pub fn name(self) -> &'static str {
        match self {
            Derived::Alpha => "alpha",
            Derived::OneMinus => "one_minus_mu",
            Derived::OneMinusPow5 => "one_minus_mu_5",
            Derived::AlphaShare => "alpha_share",
        }
    }

    /// Its steps, in the family's parameter names; the last one's result is its value.
    pub fn steps(self, family: &Family) -> Vec<Step> {
        let first = Src::Param(family.params[0].name);
        match self {
            Derived::Alpha => vec![Step::Mul(Src::Param("roughness"), Src::Param("roughness"))],
            Derived::OneMinus => vec![Step::OneMinus(first)],
            Derived::OneMinusPow5 => {
                let x = Src::Derived(Derived::OneMinus);
                vec![
                    Step::Mul(x, x),
                    Step::Mul(Src::Step(0), Src::Step(0)),
                    Step::Mul(Src::Step(1), x),
                ]
            }
            Derived::AlphaShare => {
                let alpha = Src::Derived(Derived::Alpha);
                vec![Step::Add(alpha, first), Step::Div(alpha, Src::Step(0))]
            }
        }
    }

    /// The derived inputs its steps read.
    pub fn reads(self, family: &Family) -> Vec<Derived> {
        let mut out = Vec::new();
        for step in self.steps(family) {
            let (x, y) = match step {
                Step::Mul(x, y) | Step::Add(x, y) | Step::Div(x, y) => (x, Some(y)),
                Step::OneMinus(x) => (x, None),
            };
            for s in std::iter::once(x).chain(y) {
                if let Src::Derived(d) = s
                    && !out.contains(&d)
                {
                    out.push(d);
                }
            }
        }
        out
    }

    /// Operations its own steps cost, as the generated code writes them (the derived inputs
    /// it reads counted apart: [`Family::derived_closure`]).
    pub fn own_ops(self, family: &Family) -> usize {
        self.steps(family).iter().map(|s| s.ops()).sum()
    }

    /// Its value at a point of the family's parameters, in the arithmetic of `T` (the
    /// parameters rounded to it first): f64 for grids and fits, f32 as a shader computes it.
    pub fn value_in<T: DerivedFloat>(self, family: &Family, point: &[f64]) -> T {
        let mut done: Vec<T> = Vec::new();
        for step in self.steps(family) {
            let get = |s: Src, done: &[T]| match s {
                Src::Param(name) => family
                    .param_index(name)
                    .and_then(|i| point.get(i))
                    .map_or(T::from_f64(f64::NAN), |v| T::from_f64(*v)),
                Src::Step(i) => done.get(i).copied().unwrap_or(T::from_f64(f64::NAN)),
                // One level: an input another reads reads only parameters (tested).
                Src::Derived(d) => d.value_in::<T>(family, point),
            };
            let v = match step {
                Step::Mul(x, y) => get(x, &done) * get(y, &done),
                Step::OneMinus(x) => T::from_f64(1.0) - get(x, &done),
                Step::Add(x, y) => get(x, &done) + get(y, &done),
                Step::Div(x, y) => get(x, &done) / get(y, &done).at_least(T::from_f64(DIV_FLOOR)),
            };
            done.push(v);
        }
        done.last().copied().unwrap_or(T::from_f64(f64::NAN))
    }

    /// Its value at a point of the family's parameters.
    pub fn value(self, family: &Family, point: &[f64]) -> f64 {
        self.value_in::<f64>(family, point)
    }
}

/// The floor of a [`Step::Div`]'s divisor: the smallest positive normal f32, 2^-126.
pub const DIV_FLOOR: f64 = f32::MIN_POSITIVE as f64;

/// The arithmetic a derived input is computed in (f64, f32).
pub trait DerivedFloat:
    Copy
    + std::ops::Mul<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Add<Output = Self>
    + std::ops::Div<Output = Self>
{
    /// `v` rounded to this type.
    fn from_f64(v: f64) -> Self;
    /// `lo` where this is below it, else this (a NaN stays NaN: a missing or invalid
    /// parameter never turns into a finite input).
    fn at_least(self, lo: Self) -> Self;
}

impl DerivedFloat for f64 {
    fn from_f64(v: f64) -> f64 {
        v
    }
    fn at_least(self, lo: f64) -> f64 {
        if self < lo { lo } else { self }
    }
}

impl DerivedFloat for f32 {
    fn from_f64(v: f64) -> f32 {
        v as f32
    }
    fn at_least(self, lo: f32) -> f32 {
        if self < lo { lo } else { self }
    }
}

/// A published approximation of a family's outputs, to compare fits against.
#[derive(Debug, Clone, Copy)]
pub struct Published {
    /// Who and where.
    pub name: &'static str,
    /// Scalar operations it takes (as counted for the fits: `+ - * /`, min, exp2 each one).
    pub ops: usize,
    /// Its values of the outputs at a point.
    pub eval: fn(&[f64]) -> Vec<f64>,
    /// The visibility it was made for.
    pub visibility: Visibility,
}

/// Which integral an output is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Lobe,
    Dfg,
    Albedo,
    AlbedoAvg,
}

/// An integral family.
#[derive(Debug, Clone, Copy)]
pub struct Family {
    /// Its name (`ggx-dfg`).
    pub name: &'static str,
    /// What it is, one line.
    pub about: &'static str,
    /// Its parameters, in the order generated functions take them.
    pub params: &'static [ParamDef],
    /// Its outputs (CSV columns after the parameters).
    pub outputs: &'static [&'static str],
    /// Inputs a fit may take beside the parameters.
    pub derived: &'static [Derived],
    /// Its default visibility (`None` where it has none).
    pub visibility: Option<Visibility>,
    /// A published approximation, where one exists.
    pub published: Option<Published>,
    /// The points over which `report` measures a fit: the domain renderers use.
    pub report_domain: &'static [(f64, f64)],
    kind: Kind,
}

/// `n` levels from `lo` to `hi`, evenly spaced (the furnace's levels too).
pub(crate) fn lin(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    // The last level is `hi` itself, not its rounding.
    (0..n)
        .map(|i| {
            if i + 1 == n {
                hi
            } else {
                lo + (hi - lo) * i as f64 / (n - 1) as f64
            }
        })
        .collect()
}

const NOV: ParamDef = ParamDef {
    name: "n_dot_v",
    lo: 0.0,
    lo_open: true,
    hi: 1.0,
    levels: || lin(0.02, 1.0, 50),
    about: "cosine of the view angle, NoV",
};
const MU: ParamDef = ParamDef {
    name: "mu",
    about: "cosine of the view angle",
    ..NOV
};
const ROUGHNESS: ParamDef = ParamDef {
    name: "roughness",
    lo: 0.0,
    lo_open: false,
    hi: 1.0,
    levels: || lin(0.05, 1.0, 39),
    about: "perceptual roughness (alpha = roughness^2)",
};
const ROUGHNESS_FINE: ParamDef = ParamDef {
    levels: || lin(0.05, 1.0, 96),
    ..ROUGHNESS
};

fn lobe_param(name: &'static str, lo: f64, hi: f64, levels: fn() -> Vec<f64>) -> ParamDef {
    ParamDef {
        name,
        lo,
        lo_open: true,
        hi,
        levels,
        about: "",
    }
}

impl Family {
    /// Whether this is the paper's lobe (`coef` of `n, k, Q`), whose fits every lobe command
    /// serves.
    pub fn is_lobe(&self) -> bool {
        matches!(self.kind, Kind::Lobe)
    }

    /// The code shapes this family offers beside one function per output.
    pub fn shapes(&self) -> &'static [CodeShape] {
        match self.kind {
            Kind::Dfg => &[CodeShape::SplitSum],
            _ => &[],
        }
    }
}

/// A shape of generated code a family offers beside one function per output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CodeShape {
    /// ggx-dfg's `F_AB(perceptual_roughness, NoV)`: both outputs in Bevy's shape, their inputs
    /// computed once (where both outputs' fits are given).
    SplitSum,
}

fn of_kind(kind: Kind) -> &'static Family {
    // Every kind has its family in `all()` (tested).
    all().iter().find(|f| f.kind == kind).unwrap_or(&all()[0])
}

/// The paper's lobe.
pub fn lobe() -> &'static Family {
    of_kind(Kind::Lobe)
}

/// GGX's directional albedo E(mu, roughness): what Kulla-Conty compensation reads.
pub fn albedo() -> &'static Family {
    of_kind(Kind::Albedo)
}

/// GGX's average albedo E_avg(roughness): the other table Kulla-Conty compensation reads.
pub fn albedo_avg() -> &'static Family {
    of_kind(Kind::AlbedoAvg)
}

/// The families, `lobe` first.
pub fn all() -> &'static [Family] {
    static ALL: std::sync::OnceLock<Vec<Family>> = std::sync::OnceLock::new();
    ALL.get_or_init(|| {
        static LOBE_PARAMS: std::sync::OnceLock<[ParamDef; 3]> = std::sync::OnceLock::new();
        let lobe = LOBE_PARAMS.get_or_init(|| {
            [
                lobe_param("n", 0.0, f64::MAX, || crate::grid::PAPER_N.to_vec()),
                lobe_param("k", 0.0, f64::MAX, || crate::grid::PAPER_K.to_vec()),
                lobe_param("Q", 0.0, 1.0, || {
                    crate::grid::LOW_Q
                        .iter()
                        .chain(&crate::grid::HIGH_Q)
                        .copied()
                        .collect()
                }),
            ]
        });
        vec![
            Family {
                name: "lobe",
                about: "the paper's coef(n, k, Q) of the lobe cos^k(a x)",
                params: lobe,
                outputs: &["coef"],
                derived: &[],
                visibility: None,
                published: None,
                report_domain: &[],
                kind: Kind::Lobe,
            },
            Family {
                name: "ggx-dfg",
                about: "the split-sum environment BRDF of GGX: F0 A + B (Karis 2013)",
                params: &[NOV, ROUGHNESS],
                outputs: &["A", "B"],
                derived: &[
                    Derived::Alpha,
                    Derived::OneMinus,
                    Derived::OneMinusPow5,
                    Derived::AlphaShare,
                ],
                visibility: Some(Visibility::Schlick),
                published: Some(Published {
                    name: "Karis 2014 (EnvBRDFApprox, Physically Based Shading on Mobile)",
                    ops: 18,
                    eval: |p| ggx::karis_2014(p[0], p[1]).to_vec(),
                    visibility: Visibility::Schlick,
                }),
                report_domain: &[(0.02, 1.0), (0.05, 1.0)],
                kind: Kind::Dfg,
            },
            Family {
                name: "ggx-albedo",
                about: "the directional albedo E(mu, roughness) of GGX with F = 1",
                params: &[MU, ROUGHNESS],
                outputs: &["E"],
                derived: &[Derived::Alpha, Derived::OneMinus, Derived::AlphaShare],
                visibility: Some(Visibility::SmithCorrelated),
                published: None,
                report_domain: &[(0.02, 1.0), (0.05, 1.0)],
                kind: Kind::Albedo,
            },
            Family {
                name: "ggx-albedo-avg",
                about: "the average albedo E_avg(roughness) = 2 int_0^1 E(mu) mu dmu of GGX",
                params: &[ROUGHNESS_FINE],
                outputs: &["E_avg"],
                derived: &[Derived::Alpha],
                visibility: Some(Visibility::SmithCorrelated),
                published: None,
                report_domain: &[(0.05, 1.0)],
                kind: Kind::AlbedoAvg,
            },
        ]
    })
}

/// The family named `name`; a typed error lists the names.
pub fn by_name(name: &str) -> Result<&'static Family> {
    all().iter().find(|f| f.name == name).ok_or_else(|| {
        Error::param(
            "family",
            crate::io::short(name),
            &all().iter().map(|f| f.name).collect::<Vec<_>>().join(", "),
        )
    })
}

/// How precisely [`FamilyRef::values_to`] integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tolerance {
    /// Relative 1e-12 per level (1e-9 for `E_avg`): training grids and references.
    Grid,
    /// Relative 1e-8 per level (1e-7 for `E_avg`): measuring a fit's error, which is 1e-4 or
    /// more.
    Measure,
}

/// What a fit record says of its family: its name and options (absent for a lobe fit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FamilyRef {
    /// The family's name.
    pub name: FamilyName,
    /// Its visibility term, where it has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub visibility: Option<Visibility>,
}

/// A family's name, checked when read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FamilyName(pub &'static Family);

impl Serialize for FamilyName {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(self.0.name)
    }
}

impl<'de> Deserialize<'de> for FamilyName {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        by_name(&s)
            .map(FamilyName)
            .map_err(serde::de::Error::custom)
    }
}

impl PartialEq for Family {
    fn eq(&self, other: &Family) -> bool {
        self.name == other.name
    }
}
impl Eq for Family {}

impl FamilyRef {
    /// The family with its options: `visibility` where it has one (its default unless given;
    /// refused for a family without one).
    pub fn new(family: &'static Family, visibility: Option<Visibility>) -> Result<FamilyRef> {
        if visibility.is_some() && family.visibility.is_none() {
            return Err(Error::param(
                "visibility",
                visibility.map_or("", |v| v.name()),
                &format!(
                    "none for family {} (it has no visibility term)",
                    family.name
                ),
            ));
        }
        Ok(FamilyRef {
            name: FamilyName(family),
            visibility: visibility.or(family.visibility),
        })
    }

    /// The family.
    pub fn family(&self) -> &'static Family {
        self.name.0
    }

    /// `ggx-dfg (visibility schlick)`.
    pub fn text(&self) -> String {
        match self.visibility {
            Some(v) => format!("{} (visibility {})", self.family().name, v.name()),
            None => self.family().name.to_string(),
        }
    }

    /// The exact outputs at a point (each with its error bound), the point checked.
    pub fn values(&self, point: &[f64]) -> Result<Vec<Estimate>> {
        self.values_to(point, Tolerance::Grid)
    }

    /// [`FamilyRef::values`] to a tolerance.
    pub fn values_to(&self, point: &[f64], tol: Tolerance) -> Result<Vec<Estimate>> {
        let (t, t_avg) = match tol {
            Tolerance::Grid => (1e-12, 1e-9),
            Tolerance::Measure => (1e-8, 1e-7),
        };
        let f = self.family();
        if point.len() != f.params.len() {
            return Err(Error::param(
                "point",
                point.len(),
                &format!("{} values", f.params.len()),
            ));
        }
        for (p, v) in f.params.iter().zip(point) {
            p.check(*v)?;
        }
        let vis = self.visibility.unwrap_or(Visibility::Schlick);
        let est = |value: f64, err: f64| Estimate {
            value,
            err,
            evals: 0,
        };
        Ok(match f.kind {
            Kind::Lobe => {
                let c = crate::integral::coef(point[0], point[1], point[2])?;
                vec![est(c.coef, c.coef_err)]
            }
            Kind::Dfg => {
                let alpha = point[1] * point[1];
                vec![
                    ggx::dfg_to(point[0], alpha, vis, ggx::Weight::Scale, t),
                    ggx::dfg_to(point[0], alpha, vis, ggx::Weight::Bias, t),
                ]
            }
            Kind::Albedo => vec![ggx::dfg_to(
                point[0],
                point[1] * point[1],
                vis,
                ggx::Weight::One,
                t,
            )],
            Kind::AlbedoAvg => vec![ggx::albedo_avg_to(point[0] * point[0], vis, t_avg)],
        })
    }
}

impl Family {
    /// The position of parameter `name`.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }

    /// The position of output `name`.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|p| *p == name)
    }

    /// The derived input named `name`.
    pub fn derived_named(&self, name: &str) -> Option<Derived> {
        self.derived.iter().copied().find(|d| d.name() == name)
    }

    /// The derived inputs among a fit's `columns` that its formula reads (`reads(i)` for
    /// column `i`), in column order.
    pub fn derived_read(&self, columns: &[String], reads: impl Fn(usize) -> bool) -> Vec<Derived> {
        columns
            .iter()
            .enumerate()
            .filter(|(i, _)| reads(*i))
            .filter_map(|(_, c)| self.derived_named(c))
            .collect()
    }

    /// The derived inputs that computing `used` takes: `used` and what they read, each once,
    /// in the family's order (every input after the ones it reads), so generated code computes
    /// `alpha` once for `alpha` and `alpha_share` both.
    pub fn derived_closure(&self, used: &[Derived]) -> Vec<Derived> {
        let mut need: Vec<Derived> = Vec::new();
        let mut todo: Vec<Derived> = used.to_vec();
        while let Some(d) = todo.pop() {
            if !need.contains(&d) {
                todo.extend(d.reads(self));
                need.push(d);
            }
        }
        self.derived
            .iter()
            .copied()
            .filter(|d| need.contains(d))
            .collect()
    }

    /// Operations computing the derived inputs `used` take, as the generated code writes
    /// them: each input of their closure ([`Family::derived_closure`]) once.
    pub fn derived_ops(&self, used: &[Derived]) -> usize {
        self.derived_closure(used)
            .iter()
            .map(|d| d.own_ops(self))
            .sum()
    }

    /// Whether `name` is a parameter or a derived input of the family.
    pub fn is_input(&self, name: &str) -> bool {
        self.param_index(name).is_some() || self.derived_named(name).is_some()
    }

    /// The value of input `name` (a parameter or a derived input) at `point`.
    pub fn input(&self, name: &str, point: &[f64]) -> Option<f64> {
        if let Some(i) = self.param_index(name) {
            return Some(point[i]);
        }
        self.derived_named(name).map(|d| d.value(self, point))
    }

    /// Inputs and outputs in words, for `--help` and refusals.
    pub fn columns_text(&self) -> String {
        let mut v: Vec<&str> = self.params.iter().map(|p| p.name).collect();
        v.extend(self.outputs);
        v.join(",")
    }

    /// The family whose parameters are all among `columns` and whose outputs include `target`
    /// (a lobe fit when none is).
    pub fn of_columns(columns: &[String], target: &str) -> Result<Option<&'static Family>> {
        Family::of_columns_in(&all()[1..], columns, target)
    }

    /// [`Family::of_columns`] among `families`: the one whose parameters are all columns and
    /// whose outputs include `target`; a typed error naming each where more than one fits (the
    /// caller names the family instead).
    pub fn of_columns_in<'a>(
        families: &'a [Family],
        columns: &[String],
        target: &str,
    ) -> Result<Option<&'a Family>> {
        let fits: Vec<&Family> = families
            .iter()
            .filter(|f| {
                f.output_index(target).is_some()
                    && f.params.iter().all(|p| columns.iter().any(|c| c == p.name))
            })
            .collect();
        match fits.as_slice() {
            [] => Ok(None),
            [one] => Ok(Some(one)),
            many => Err(Error::param(
                "family",
                "none given",
                &format!(
                    "one of {} (the data's columns and target '{}' fit each: name the family)",
                    many.iter().map(|f| f.name).collect::<Vec<_>>().join(", "),
                    crate::io::short(target)
                ),
            )),
        }
    }
}

/// Largest number of grid points of a family (each costs up to ~10^5 integrand evaluations).
pub const MAX_FAMILY_POINTS: usize = 1_000_000;

/// The points of a family's grid: the product of the levels of each parameter (its default
/// levels where `levels` has none), first parameter slowest.
pub fn grid_points(family: &Family, levels: &[(String, Vec<f64>)]) -> Result<Vec<Vec<f64>>> {
    for (name, _) in levels {
        if family.param_index(name).is_none() {
            return Err(Error::param(
                "levels",
                crate::io::short(name),
                &format!(
                    "PARAM=LIST with PARAM one of {}",
                    family
                        .params
                        .iter()
                        .map(|p| p.name)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        }
    }
    let axes: Vec<Vec<f64>> = family
        .params
        .iter()
        .map(|p| {
            let v = levels
                .iter()
                .rev()
                .find(|(n, _)| n == p.name)
                .map_or_else(|| (p.levels)(), |(_, v)| v.clone());
            v.iter().map(|x| p.check(*x)).collect::<Result<Vec<f64>>>()
        })
        .collect::<Result<_>>()?;
    let count = axes
        .iter()
        .try_fold(1usize, |acc, a| acc.checked_mul(a.len()))
        .filter(|c| *c <= MAX_FAMILY_POINTS)
        .ok_or_else(|| {
            Error::param(
                "levels",
                "their product",
                &format!("at most {MAX_FAMILY_POINTS} points"),
            )
        })?;
    let mut out = Vec::with_capacity(count);
    let mut idx = vec![0usize; axes.len()];
    if axes.iter().any(|a| a.is_empty()) {
        return Ok(out);
    }
    loop {
        out.push(idx.iter().zip(&axes).map(|(i, a)| a[*i]).collect());
        let mut d = axes.len();
        loop {
            if d == 0 {
                return Ok(out);
            }
            d -= 1;
            idx[d] += 1;
            if idx[d] < axes[d].len() {
                break;
            }
            idx[d] = 0;
        }
    }
}

/// `count` random points, each parameter uniform over its report domain (its full domain
/// where the family states none), reproducibly from `seed`.
pub fn random_points(family: &Family, count: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
    use rand::{Rng as _, SeedableRng as _};
    if count > MAX_FAMILY_POINTS {
        return Err(Error::param(
            "random",
            count,
            &format!("1 ..= {MAX_FAMILY_POINTS} points"),
        ));
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    Ok((0..count)
        .map(|_| {
            family
                .params
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    let (lo, hi) = family.report_domain.get(i).copied().unwrap_or((p.lo, p.hi));
                    rng.random_range(lo..=hi)
                })
                .collect()
        })
        .collect())
}

/// The exact outputs at every point, in parallel, each with its error bound; progress on
/// stderr for long grids.
pub fn compute(fam: &FamilyRef, points: &[Vec<f64>]) -> Result<Vec<Vec<(f64, f64)>>> {
    compute_to(fam, points, Tolerance::Grid)
}

/// [`compute`] to a tolerance.
pub fn compute_to(
    fam: &FamilyRef,
    points: &[Vec<f64>],
    tol: Tolerance,
) -> Result<Vec<Vec<(f64, f64)>>> {
    use rayon::prelude::*;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let started = std::time::Instant::now();
    let last = std::sync::Mutex::new(0u64);
    points
        .par_iter()
        .map(|p| {
            let v = fam.values_to(p, tol)?;
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            let secs = started.elapsed().as_secs();
            if secs >= 5
                && secs.is_multiple_of(5)
                && let Ok(mut l) = last.lock()
                && secs > *l
            {
                *l = secs;
                crate::say_err!("normfit: {} of {} points", d, points.len());
            }
            Ok(v.into_iter().map(|e| (e.value, e.err)).collect())
        })
        .collect()
}

/// The grid as CSV: the parameters, then (with `layout.derived`) the family's derived inputs,
/// then the outputs (with `layout.detail`, each output's error bound after it as
/// `<output>_err`).
pub fn to_csv(
    family: &Family,
    points: &[Vec<f64>],
    values: &[Vec<(f64, f64)>],
    layout: crate::grid::Layout,
) -> String {
    to_csv_with(family, points, values, layout, &[])
}

/// [`to_csv`] with more columns after the outputs, each a name and a value per point.
pub fn to_csv_with(
    family: &Family,
    points: &[Vec<f64>],
    values: &[Vec<(f64, f64)>],
    layout: crate::grid::Layout,
    more: &[(&str, &[f64])],
) -> String {
    let crate::grid::Layout { detail, derived } = layout;
    let extra: &[Derived] = if derived { family.derived } else { &[] };
    let mut head: Vec<String> = family.params.iter().map(|p| p.name.to_string()).collect();
    head.extend(extra.iter().map(|d| d.name().to_string()));
    for o in family.outputs {
        head.push(o.to_string());
        if detail {
            head.push(format!("{o}_err"));
        }
    }
    head.extend(more.iter().map(|(name, _)| name.to_string()));
    let mut s = head.join(",");
    s.push('\n');
    for (i, (p, v)) in points.iter().zip(values).enumerate() {
        let mut row: Vec<String> = p.iter().map(|x| fmt_f64(*x)).collect();
        row.extend(extra.iter().map(|d| fmt_f64(d.value(family, p))));
        for (value, err) in v {
            row.push(fmt_f64(*value));
            if detail {
                row.push(fmt_f64(*err));
            }
        }
        row.extend(
            more.iter()
                .map(|(_, c)| c.get(i).map_or(String::new(), |v| fmt_f64(*v))),
        );
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_kind_has_its_family_and_only_the_split_sum_offers_f_ab() {
        assert!(lobe().is_lobe() && std::ptr::eq(lobe(), &all()[0]));
        assert_eq!(albedo().outputs, ["E"]);
        assert_eq!(albedo_avg().outputs, ["E_avg"]);
        let shaped: Vec<String> = all()
            .iter()
            .filter(|f| f.shapes().contains(&CodeShape::SplitSum))
            .map(|f| f.outputs.join(","))
            .collect();
        assert_eq!(shaped, ["A,B"]);
    }

    #[test]
    fn data_whose_columns_fit_two_families_is_refused_naming_both_and_one_is_taken() {
        let albedo = *by_name("ggx-albedo").unwrap();
        let mut twin = albedo;
        twin.name = "twin-albedo";
        let cols: Vec<String> = ["mu", "roughness", "E"].map(String::from).to_vec();
        let (both, alone) = ([albedo, twin], [albedo]);
        let err = Family::of_columns_in(&both, &cols, "E").unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("ggx-albedo") && text.contains("twin-albedo"),
            "{text}"
        );
        assert_eq!(err.param_name(), Some("family"));
        let one = Family::of_columns_in(&alone, &cols, "E").unwrap();
        assert_eq!(one.map(|f| f.name), Some("ggx-albedo"));
        assert!(Family::of_columns_in(&alone, &cols, "A").unwrap().is_none());
        // Among the real families, such data names exactly one.
        assert_eq!(
            Family::of_columns(&cols, "E").unwrap().map(|f| f.name),
            Some("ggx-albedo")
        );
    }

    #[test]
    fn each_derived_input_is_its_steps_in_f64_and_f32_and_costs_the_operations_it_writes() {
        let dfg = by_name("ggx-dfg").unwrap();
        let input = |name: &str| dfg.derived_named(name).unwrap();
        for &(v, r) in &[(0.02, 0.05), (0.3, 0.5), (1.0, 1.0), (0.999, 0.0)] {
            let p = [v, r];
            assert_eq!(input("alpha").value(dfg, &p), r * r);
            assert_eq!(input("one_minus_mu").value(dfg, &p), 1.0 - v);
            let want = (1.0 - v).powi(5);
            let got = input("one_minus_mu_5").value(dfg, &p);
            assert!(
                (got - want).abs() <= 4.0 * f64::EPSILON * want,
                "{v}: {got} {want}"
            );
            let t = 1.0 - v as f32;
            let t2 = t * t;
            assert_eq!(
                input("one_minus_mu_5").value_in::<f32>(dfg, &p),
                t2 * t2 * t
            );
        }
        assert_eq!(dfg.derived_ops(&[input("alpha")]), 1);
        // 1 - NoV (its own input, one_minus_mu), then three products.
        assert_eq!(dfg.derived_ops(&[input("one_minus_mu_5")]), 4);
        // The albedo's first parameter is mu: its one_minus_mu is 1 - mu.
        let e = by_name("ggx-albedo").unwrap();
        assert_eq!(e.input("one_minus_mu", &[0.25, 0.5]), Some(0.75));
        assert!(e.derived_named("one_minus_mu_5").is_none());
        let share = e.derived_named("alpha_share").unwrap();
        for &(m, r) in &[(0.02, 0.05), (0.3, 0.5), (1.0, 1.0), (0.5, 0.0)] {
            let a = r * r;
            assert_eq!(share.value(e, &[m, r]), a / (a + m));
            let (m32, r32) = (m as f32, r as f32);
            let a32 = r32 * r32;
            assert_eq!(share.value_in::<f32>(e, &[m, r]), a32 / (a32 + m32));
        }
        // Its divisor underflows to 0 in f32 at the domain's corner: the share is 0, not NaN.
        assert_eq!(share.value_in::<f32>(e, &[0.0, 0.0]), 0.0);
        assert_eq!(share.value_in::<f32>(e, &[1e-46, 1e-30]), 0.0);
        assert_eq!(share.value(e, &[0.0, 0.0]), 0.0);
        assert_eq!(share.value(e, &[0.0, 0.5]), 1.0);
        // A NaN parameter gives NaN, never a finite share of a floored divisor.
        assert!(share.value(e, &[f64::NAN, 0.5]).is_nan());
        assert!(share.value_in::<f32>(e, &[f64::NAN, 0.5]).is_nan());
        // roughness^2 (alpha), the sum, the floor's max and the division.
        assert_eq!(e.derived_ops(&[share]), 4);
    }

    #[test]
    fn an_input_another_reads_is_computed_once_and_counted_once() {
        let dfg = by_name("ggx-dfg").unwrap();
        let input = |name: &str| dfg.derived_named(name).unwrap();
        let (alpha, omu) = (input("alpha"), input("one_minus_mu"));
        let (pow5, share) = (input("one_minus_mu_5"), input("alpha_share"));
        assert_eq!(share.reads(dfg), vec![alpha]);
        assert_eq!(pow5.reads(dfg), vec![omu]);
        assert!(alpha.reads(dfg).is_empty() && omu.reads(dfg).is_empty());
        // The closure holds what the inputs read, each once, every input after what it reads.
        assert_eq!(dfg.derived_closure(&[share]), vec![alpha, share]);
        assert_eq!(
            dfg.derived_closure(&[share, pow5, alpha]),
            vec![alpha, omu, pow5, share]
        );
        assert!(dfg.derived_closure(&[]).is_empty());
        // Every input another reads is in its family and reads only parameters, so values
        // recurse one level and the closure is complete.
        for fam in all() {
            for d in fam.derived {
                for r in d.reads(fam) {
                    assert!(fam.derived.contains(&r), "{}: {}", fam.name, r.name());
                    assert!(r.reads(fam).is_empty(), "{}: {}", fam.name, r.name());
                }
            }
        }
        // All four: alpha 1, 1 - NoV 1, the fifth power 3, the share 3 (it reads alpha): 8,
        // where each computing its own roughness^2 and 1 - NoV took 10.
        assert_eq!(dfg.derived_ops(&[alpha, omu, pow5, share]), 8);
        assert_eq!(dfg.derived_ops(&[share, alpha]), dfg.derived_ops(&[share]));
        for &(v, r) in &[(0.02, 0.05), (0.3, 0.5), (0.999, 1.0)] {
            let p = [v, r];
            let a = r * r;
            assert_eq!(share.value(dfg, &p), a / (a + v));
            let (v32, r32) = (v as f32, r as f32);
            assert_eq!(
                share.value_in::<f32>(dfg, &p),
                r32 * r32 / (r32 * r32 + v32)
            );
        }
    }
}
