//! gplearn 0.4.3's `SymbolicRegressor` parameters: names, defaults, validation.
//!
//! [`Params`] is the only place a default lives. Its serde form is the `settings` object of a
//! fit record; the CLI derives its `fit` flags from it (each flag overrides one field) and its
//! help text prints these defaults. Validation mirrors the `ValueError`s of gplearn's `fit`.

use super::fitness::Metric;
use super::functions::Function;
use super::init::InitMethod;
use super::optimize::ConstOpt;
use super::polish::Polish;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// The parsimony coefficient: a fixed value or gplearn's `auto`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Parsimony {
    /// A fixed coefficient.
    Fixed(f64),
    /// `cov(length, fitness) / var(length)` of each generation (Poli and McPhee's covariant
    /// parsimony pressure).
    Auto,
}

/// gplearn's `SymbolicRegressor` parameters with gplearn's names and defaults.
///
/// This is the one parameter list: [`Default`] holds every default, serde gives the `settings`
/// object of a fit record (gplearn's names and value spellings; a missing key takes its
/// default, an unknown key is an error), and the command line's flags are derived from it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Params {
    /// Programs per generation (1000).
    pub population_size: usize,
    /// Generations to evolve (20).
    pub generations: usize,
    /// Contenders per tournament (20).
    pub tournament_size: usize,
    /// Stop once the best raw fitness is at least this good (0.0).
    pub stopping_criteria: f64,
    /// Range of random constants, or `None` for no constants ((-1, 1)).
    pub const_range: Option<(f64, f64)>,
    /// Range of initial tree depths, inclusive ((2, 6)).
    pub init_depth: (usize, usize),
    /// Initialization method (half and half).
    pub init_method: InitMethod,
    /// Function set (add, sub, mul, div).
    pub function_set: Vec<Function>,
    /// Fitness metric (mean absolute error).
    pub metric: Metric,
    /// Parsimony coefficient (0.001).
    pub parsimony_coefficient: Parsimony,
    /// Probability of crossover (0.9).
    pub p_crossover: f64,
    /// Probability of subtree mutation (0.01).
    pub p_subtree_mutation: f64,
    /// Probability of hoist mutation (0.01).
    pub p_hoist_mutation: f64,
    /// Probability of point mutation (0.01).
    pub p_point_mutation: f64,
    /// Probability that point mutation replaces a node (0.05).
    pub p_point_replace: f64,
    /// Fraction of rows each program is scored on (1.0).
    pub max_samples: f64,
    /// Names of the features for printing programs (`None`: X0, X1, ...).
    pub feature_names: Option<Vec<String>>,
    /// Continue from the previous fit's last generation when fitting again (false).
    pub warm_start: bool,
    /// Threads: `None` uses rayon's global pool (`RAYON_NUM_THREADS`, else every core); `-1`
    /// every core; `n > 0` that many. The result does not depend on it. (gplearn's default is 1
    /// because joblib pays per process; rayon does not.)
    pub n_jobs: Option<i64>,
    /// 0: quiet; 1: gplearn's per-generation table on stderr.
    pub verbose: u32,
    /// Seed of the run (`None`: drawn from the clock, and recorded in the result).
    pub random_state: Option<u64>,
    /// Beyond gplearn (off by default): Levenberg-Marquardt on the constants of offspring, with
    /// a probability, and of the final front.
    pub optimize_constants: Option<ConstOpt>,
    /// Beyond gplearn (off by default): keep the best program of every length seen and return
    /// the non-dominated front of error against length.
    pub pareto: bool,
    /// Beyond gplearn (off by default): score every program as `alpha + beta f` with the
    /// closed-form least-squares `alpha`, `beta` (the engine's `scaling` module); the result
    /// carries them.
    pub linear_scaling: bool,
    /// Beyond gplearn (none by default): an offspring longer than this is replaced by its parent
    /// (the initial population is gplearn's; linear scaling's 4 nodes are outside the limit).
    pub max_length: Option<usize>,
    /// Beyond gplearn (none by default): stop after the generation during which this many
    /// seconds have passed (the result then depends on the machine's speed).
    pub max_time: Option<f64>,
    /// Beyond gplearn (off by default): after the last generation, the best programs' constants
    /// tuned for the smallest largest residual ([`super::polish`]); the result is the polished
    /// program with the smallest one.
    pub polish: Option<Polish>,
    /// Beyond gplearn (off by default): every variable a program draws carries its own weight
    /// (Operon's weighted variables: `mul(w, Xi)` as one node, `w` tuned by the constant
    /// optimizer).
    #[serde(skip_serializing_if = "is_false")]
    pub weighted_variables: bool,
    /// Beyond gplearn (none by default): the search scores programs on this many evenly spaced
    /// rows (every row when there are fewer); the final program, its polish and its record
    /// use every row.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub batch_rows: Option<usize>,
    /// Beyond gplearn (off by default): NSGA-II on (raw fitness, operations as evaluated)
    /// instead of gplearn's generational replacement ([`super::nsga2`]): survivors from parents
    /// and children by non-dominated rank and crowding, the tournament on that rank, the Pareto
    /// archive by operations, and the fit's program a member of the final front
    /// ([`super::nsga2::choose`]); with `polish`, every front member is polished.
    #[serde(skip_serializing_if = "is_false")]
    pub nsga2: bool,
}

fn is_false(b: &bool) -> bool {
    !*b
}

impl Default for Params {
    fn default() -> Params {
        Params {
            population_size: 1000,
            generations: 20,
            tournament_size: 20,
            stopping_criteria: 0.0,
            const_range: Some((-1.0, 1.0)),
            init_depth: (2, 6),
            init_method: InitMethod::HalfAndHalf,
            function_set: vec![Function::Add, Function::Sub, Function::Mul, Function::Div],
            metric: Metric::MeanAbsoluteError,
            parsimony_coefficient: Parsimony::Fixed(0.001),
            p_crossover: 0.9,
            p_subtree_mutation: 0.01,
            p_hoist_mutation: 0.01,
            p_point_mutation: 0.01,
            p_point_replace: 0.05,
            max_samples: 1.0,
            feature_names: None,
            warm_start: false,
            n_jobs: None,
            verbose: 0,
            random_state: None,
            optimize_constants: None,
            pareto: false,
            linear_scaling: false,
            max_length: None,
            max_time: None,
            polish: None,
            weighted_variables: false,
            batch_rows: None,
            nsga2: false,
        }
    }
}

impl Parsimony {
    /// `auto`, or the number.
    pub fn name(self) -> String {
        match self {
            Parsimony::Auto => "auto".into(),
            Parsimony::Fixed(c) => crate::text::fmt_f64(c),
        }
    }
}

impl FromStr for Parsimony {
    type Err = Error;
    /// A finite number, or `auto`.
    fn from_str(s: &str) -> Result<Parsimony> {
        let t = s.trim();
        if t == "auto" {
            return Ok(Parsimony::Auto);
        }
        match t.parse::<f64>() {
            Ok(c) if c.is_finite() => Ok(Parsimony::Fixed(c)),
            _ => Err(Error::param(
                "parsimony_coefficient",
                crate::text::short(s),
                "a finite number or auto",
            )),
        }
    }
}

impl Serialize for Parsimony {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            Parsimony::Fixed(c) => s.serialize_f64(*c),
            Parsimony::Auto => s.serialize_str("auto"),
        }
    }
}

impl<'de> Deserialize<'de> for Parsimony {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        use crate::text::NumberOrText;
        match NumberOrText::deserialize(d)? {
            NumberOrText::Num(c) => Ok(Parsimony::Fixed(c)),
            NumberOrText::Text(t) if t == "auto" => Ok(Parsimony::Auto),
            NumberOrText::Text(t) => Err(serde::de::Error::custom(format!(
                "parsimony_coefficient '{t}': expected a number or \"auto\""
            ))),
        }
    }
}

fn check_prob(name: &str, p: f64) -> Result<()> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(Error::param(name, crate::text::fmt_f64(p), "0 <= p <= 1"))
    }
}

/// Most programs per generation (a documented cap: 10^7).
pub const MAX_POPULATION: usize = 10_000_000;
/// Most generations (10^7).
pub const MAX_GENERATIONS: usize = 10_000_000;
/// Most memory a run's populations may be estimated to need (8 GiB), less where the machine
/// has less available.
pub const MAX_POPULATION_BYTES: u64 = 8 << 30;

/// Deepest initial trees.
pub const MAX_INIT_DEPTH: usize = 64;
/// Most rows of a batch (10^9).
pub const MAX_BATCH_ROWS: usize = 1_000_000_000;
/// Most iterations of the constant optimizer.
pub const MAX_OPTIMIZE_ITERATIONS: usize = 1000;
/// Most threads.
pub const MAX_JOBS: i64 = 4096;

/// `v` in `1 ..= max`, or the error naming `name` and that range.
fn check_count(name: &str, v: usize, max: usize) -> Result<()> {
    if (1..=max).contains(&v) {
        Ok(())
    } else {
        Err(Error::param(name, v, &format!("1 ..= {max}")))
    }
}

/// Bytes of one program node.
const NODE_BYTES: u64 = std::mem::size_of::<super::program::Node>() as u64;

impl Params {
    /// Checks every parameter, as gplearn's `fit` does (its `ValueError`s are typed errors here).
    pub fn validate(&self) -> Result<()> {
        if let Some(names) = &self.feature_names {
            super::program::check_feature_names(names, "feature_names")?;
            super::program::check_positional_names(names, "feature_names")?;
        }
        self.check_sizes()?;
        self.check_programs()?;
        self.check_probabilities()?;
        self.check_beyond_gplearn()?;
        self.check_memory()
    }

    /// The population, generations, tournament and the stopping criterion.
    fn check_sizes(&self) -> Result<()> {
        check_count("population_size", self.population_size, MAX_POPULATION)?;
        check_count("generations", self.generations, MAX_GENERATIONS)?;
        check_count("tournament_size", self.tournament_size, MAX_POPULATION)?;
        if !self.stopping_criteria.is_finite() {
            return Err(Error::param(
                "stopping_criteria",
                crate::text::fmt_f64(self.stopping_criteria),
                "a finite number",
            ));
        }
        Ok(())
    }

    /// What the programs are made of: constants, initial depths, functions.
    fn check_programs(&self) -> Result<()> {
        if let Some((lo, hi)) = self.const_range
            && !(lo.is_finite() && hi.is_finite() && lo <= hi && (hi - lo).is_finite())
        {
            return Err(Error::ConstRange { lo, hi });
        }
        let (d0, d1) = self.init_depth;
        if d0 > d1 {
            return Err(Error::InitDepthOrder { min: d0, max: d1 });
        }
        if d1 > MAX_INIT_DEPTH {
            return Err(Error::param(
                "init_depth",
                format!("({d0}, {d1})"),
                &format!("max_depth <= {MAX_INIT_DEPTH}"),
            ));
        }
        if self.function_set.is_empty() {
            return Err(Error::EmptyFunctionSet);
        }
        Ok(())
    }

    /// The variation's probabilities, the bagging share and the parsimony coefficient.
    fn check_probabilities(&self) -> Result<()> {
        for (name, p) in [
            ("p_crossover", self.p_crossover),
            ("p_subtree_mutation", self.p_subtree_mutation),
            ("p_hoist_mutation", self.p_hoist_mutation),
            ("p_point_mutation", self.p_point_mutation),
            ("p_point_replace", self.p_point_replace),
        ] {
            check_prob(name, p)?;
        }
        let total = self.method_probs()[3];
        if total > 1.0 {
            return Err(Error::MethodTotal { total });
        }
        if !(self.max_samples > 0.0 && self.max_samples <= 1.0) {
            return Err(Error::param(
                "max_samples",
                crate::text::fmt_f64(self.max_samples),
                "0 < max_samples <= 1",
            ));
        }
        if let Parsimony::Fixed(c) = self.parsimony_coefficient
            && !c.is_finite()
        {
            return Err(Error::param(
                "parsimony_coefficient",
                crate::text::fmt_f64(c),
                "a finite number or auto",
            ));
        }
        Ok(())
    }

    /// The options beyond gplearn (each absent in the gplearn mode).
    fn check_beyond_gplearn(&self) -> Result<()> {
        if let Some(b) = self.batch_rows {
            check_count("batch_rows", b, MAX_BATCH_ROWS)?;
        }
        if let Some(o) = self.optimize_constants {
            check_prob("optimize_probability", o.probability)?;
            check_count("optimize_iterations", o.iterations, MAX_OPTIMIZE_ITERATIONS)?;
        }
        if let Some(n) = self.n_jobs
            && n != -1
            && !(1..=MAX_JOBS).contains(&n)
        {
            return Err(Error::param(
                "n_jobs",
                n,
                &format!("-1 (every core) or a count 1 ..= {MAX_JOBS}"),
            ));
        }
        if let Some(m) = self.max_length
            && m < 1
        {
            return Err(Error::param("max_length", m, ">= 1"));
        }
        if let Some(t) = self.max_time
            && !(t.is_finite() && t > 0.0)
        {
            return Err(Error::param(
                "max_time",
                crate::text::fmt_f64(t),
                "a finite number of seconds > 0",
            ));
        }
        match self.polish {
            Some(polish) => polish.validate(),
            None => Ok(()),
        }
    }

    /// The estimated memory of a generation's programs: two populations (parents and children)
    /// of programs as large as the initial depth allows (a full tree of the widest function).
    pub fn population_bytes(&self) -> u64 {
        let arity = self
            .function_set
            .iter()
            .map(|f| f.arity())
            .max()
            .unwrap_or(1) as u32;
        let depth = self.init_depth.1 as u32;
        let nodes: u64 = if arity >= 2 {
            1u64.checked_shl(depth + 1).map_or(u64::MAX, |v| v - 1)
        } else {
            depth as u64 + 1
        };
        nodes
            .saturating_mul(NODE_BYTES)
            .saturating_mul(self.population_size as u64)
            .saturating_mul(2)
    }

    /// Refuses a request whose populations cannot fit ([`MAX_POPULATION_BYTES`], or the
    /// machine's available memory), naming the parameter that makes them so large.
    fn check_memory(&self) -> Result<()> {
        let limit = super::memory::available()
            .map_or(MAX_POPULATION_BYTES, |a| a.min(MAX_POPULATION_BYTES));
        let need = self.population_bytes();
        if need <= limit {
            return Ok(());
        }
        let gib = |b: u64| format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64);
        let (name, value) = if self.init_depth.1 > 16 {
            (
                "init_depth",
                format!("({}, {})", self.init_depth.0, self.init_depth.1),
            )
        } else {
            ("population_size", self.population_size.to_string())
        };
        Err(Error::param(
            name,
            value,
            &format!(
                "a population that fits in memory: {} programs of up to 2^{} nodes need about {} (limit {})",
                self.population_size,
                self.init_depth.1 + 1,
                gib(need),
                gib(limit)
            ),
        ))
    }

    /// Cumulative method probabilities: crossover, subtree, hoist, point (gplearn's
    /// `_method_probs`).
    pub fn method_probs(&self) -> [f64; 4] {
        let mut c = [
            self.p_crossover,
            self.p_subtree_mutation,
            self.p_hoist_mutation,
            self.p_point_mutation,
        ];
        for i in 1..4 {
            c[i] += c[i - 1];
        }
        c
    }
}

/// serde and `FromStr` through gplearn's names (`name()` / `from_name()`), so settings read
/// `"mean absolute error"`, `"half and half"`, `"add"` as gplearn spells them.
macro_rules! by_name {
    ($t:ty) => {
        impl FromStr for $t {
            type Err = Error;
            fn from_str(s: &str) -> Result<$t> {
                <$t>::from_name(s.trim())
            }
        }
        impl Serialize for $t {
            fn serialize<S: serde::Serializer>(
                &self,
                s: S,
            ) -> std::result::Result<S::Ok, S::Error> {
                s.serialize_str(self.name())
            }
        }
        impl<'de> Deserialize<'de> for $t {
            fn deserialize<D: serde::Deserializer<'de>>(
                d: D,
            ) -> std::result::Result<Self, D::Error> {
                let s = String::deserialize(d)?;
                <$t>::from_name(&s).map_err(serde::de::Error::custom)
            }
        }
    };
}
by_name!(Metric);
by_name!(InitMethod);
by_name!(Function);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_gplearns() {
        let p = Params::default();
        assert_eq!(p.population_size, 1000);
        assert_eq!(p.generations, 20);
        assert_eq!(p.tournament_size, 20);
        assert_eq!(p.init_depth, (2, 6));
        assert_eq!(p.parsimony_coefficient, Parsimony::Fixed(0.001));
        assert_eq!(p.method_probs(), [0.9, 0.91, 0.92, 0.93]);
        p.validate().unwrap();
    }

    #[test]
    fn invalid_parameters_are_typed_errors() {
        let bad: Vec<(Params, &str)> = vec![
            (
                Params {
                    p_crossover: 0.98,
                    ..Params::default()
                },
                "total of 1.0",
            ),
            (
                Params {
                    init_depth: (5, 2),
                    ..Params::default()
                },
                "init_depth",
            ),
            (
                Params {
                    function_set: vec![],
                    ..Params::default()
                },
                "function_set",
            ),
            (
                Params {
                    population_size: 0,
                    ..Params::default()
                },
                "population_size",
            ),
            (
                Params {
                    max_samples: 0.0,
                    ..Params::default()
                },
                "max_samples",
            ),
            (
                Params {
                    p_point_replace: 1.5,
                    ..Params::default()
                },
                "p_point_replace",
            ),
            (
                Params {
                    const_range: Some((1.0, -1.0)),
                    ..Params::default()
                },
                "const_range",
            ),
            (
                Params {
                    n_jobs: Some(0),
                    ..Params::default()
                },
                "n_jobs",
            ),
            (
                Params {
                    parsimony_coefficient: Parsimony::Fixed(f64::NAN),
                    ..Params::default()
                },
                "parsimony_coefficient",
            ),
        ];
        for (p, needle) in bad {
            let e = p.validate().unwrap_err().to_string();
            assert!(e.contains(needle), "{e}");
        }
    }
}
