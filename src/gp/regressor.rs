//! gplearn's `SymbolicRegressor`: parameters, defaults, validation and the evolutionary loop.
//!
//! One generation, as in gplearn's `_parallel_evolve`: for every program slot `i`, a method draw
//! `u`; a parent by tournament; then crossover (with a second tournament for the donor) if
//! `u < p_crossover`, else subtree, hoist or point mutation by the cumulative probabilities,
//! else reproduction. The child is scored on its in-bag rows (`max_samples < 1`: a random
//! subset of `floor(max_samples * n)` rows, the rest give the out-of-bag fitness). Then the
//! parsimony coefficient (fixed, or `auto`: `cov(length, fitness) / var(length)` of the new
//! generation), the penalized fitness `raw - c * length * sign` used by the next tournaments,
//! and the generation's log. The run stops early once the best raw fitness reaches
//! `stopping_criteria`; the result is the program with the best raw fitness of the last
//! generation.
//!
//! Beyond gplearn, without changing its semantics: slots are made in parallel (rayon), each
//! from its own random stream derived from `(random_state, generation, i)`, so the result is
//! identical for any thread count; children identical to their parent on the same rows
//! (reproduction, or a point mutation that drew no node, with `max_samples = 1`) keep the
//! parent's fitness instead of being evaluated again.

use super::eval::{Columns, Evaluator};
use super::fitness::{self, Metric, Scratch, np_sum};
use super::functions::Function;
use super::init::{InitMethod, Primitives, build_program};
use super::operators::{crossover, hoist_mutation, point_mutation, subtree_mutation};
use super::optimize::{ConstOpt, optimize};
use super::program::Program;
use super::random::{Rng, program_rng};
use super::selection::tournament;
use crate::error::{Error, Result};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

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
#[derive(Debug, Clone, PartialEq)]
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
        }
    }
}

fn check_prob(name: &str, p: f64) -> Result<()> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(Error::param(name, p, "0 <= p <= 1"))
    }
}

impl Params {
    /// Checks every parameter, as gplearn's `fit` does (its `ValueError`s are typed errors here).
    pub fn validate(&self) -> Result<()> {
        if self.population_size < 1 {
            return Err(Error::param(
                "population_size",
                self.population_size,
                ">= 1",
            ));
        }
        if self.generations < 1 {
            return Err(Error::param("generations", self.generations, ">= 1"));
        }
        if self.tournament_size < 1 {
            return Err(Error::param(
                "tournament_size",
                self.tournament_size,
                ">= 1",
            ));
        }
        if !self.stopping_criteria.is_finite() {
            return Err(Error::param(
                "stopping_criteria",
                self.stopping_criteria,
                "a finite number",
            ));
        }
        if let Some((lo, hi)) = self.const_range
            && !(lo.is_finite() && hi.is_finite() && lo <= hi)
        {
            return Err(Error::param(
                "const_range",
                format!("({lo}, {hi})"),
                "two finite numbers lo <= hi, or none",
            ));
        }
        let (d0, d1) = self.init_depth;
        if d0 > d1 {
            return Err(Error::param(
                "init_depth",
                format!("({d0}, {d1})"),
                "(min_depth, max_depth) in increasing order",
            ));
        }
        if d1 > 64 {
            return Err(Error::param(
                "init_depth",
                format!("({d0}, {d1})"),
                "max_depth <= 64",
            ));
        }
        if self.function_set.is_empty() {
            return Err(Error::param(
                "function_set",
                "(empty)",
                "at least one function",
            ));
        }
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
            return Err(Error::param(
                "p_crossover + p_subtree_mutation + p_hoist_mutation + p_point_mutation",
                total,
                "a total of 1.0 or less",
            ));
        }
        if !(self.max_samples > 0.0 && self.max_samples <= 1.0) {
            return Err(Error::param(
                "max_samples",
                self.max_samples,
                "0 < max_samples <= 1",
            ));
        }
        if let Parsimony::Fixed(c) = self.parsimony_coefficient
            && !c.is_finite()
        {
            return Err(Error::param(
                "parsimony_coefficient",
                c,
                "a finite number or auto",
            ));
        }
        if let Some(o) = self.optimize_constants {
            check_prob("optimize_probability", o.probability)?;
            if o.iterations == 0 || o.iterations > 1000 {
                return Err(Error::param(
                    "optimize_iterations",
                    o.iterations,
                    "1 ..= 1000",
                ));
            }
        }
        if let Some(n) = self.n_jobs
            && (n == 0 || n < -1)
        {
            return Err(Error::param("n_jobs", n, "-1 (every core) or a count >= 1"));
        }
        Ok(())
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

    /// Every parameter as JSON, with gplearn's names and value spellings.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "population_size": self.population_size,
            "generations": self.generations,
            "tournament_size": self.tournament_size,
            "stopping_criteria": self.stopping_criteria,
            "const_range": self.const_range.map(|(a, b)| vec![a, b]),
            "init_depth": [self.init_depth.0, self.init_depth.1],
            "init_method": self.init_method.name(),
            "function_set": self.function_set.iter().map(|f| f.name()).collect::<Vec<_>>(),
            "metric": self.metric.name(),
            "parsimony_coefficient": match self.parsimony_coefficient {
                Parsimony::Fixed(c) => serde_json::json!(c),
                Parsimony::Auto => serde_json::json!("auto"),
            },
            "p_crossover": self.p_crossover,
            "p_subtree_mutation": self.p_subtree_mutation,
            "p_hoist_mutation": self.p_hoist_mutation,
            "p_point_mutation": self.p_point_mutation,
            "p_point_replace": self.p_point_replace,
            "max_samples": self.max_samples,
            "feature_names": self.feature_names,
            "warm_start": self.warm_start,
            "n_jobs": self.n_jobs,
            "verbose": self.verbose,
            "random_state": self.random_state,
            "optimize_constants": self.optimize_constants.map(|o| serde_json::json!({
                "probability": o.probability, "iterations": o.iterations,
            })),
            "pareto": self.pareto,
        })
    }
}

/// One program of a population with its fitness.
#[derive(Debug, Clone, PartialEq)]
pub struct Individual {
    /// The program.
    pub program: Program,
    /// Raw fitness on its in-bag rows.
    pub raw_fitness: f64,
    /// Raw fitness on its out-of-bag rows (`max_samples < 1` only).
    pub oob_fitness: Option<f64>,
    /// Penalized fitness, used by tournaments.
    pub fitness: f64,
}

/// One generation's record, as gplearn's `run_details_`.
#[derive(Debug, Clone, PartialEq)]
pub struct GenLog {
    /// Generation index from 0.
    pub generation: usize,
    /// Mean program length.
    pub avg_length: f64,
    /// Mean raw fitness (over programs with finite fitness).
    pub avg_fitness: f64,
    /// Length of the best program (best raw fitness).
    pub best_length: usize,
    /// Its raw fitness.
    pub best_fitness: f64,
    /// Its out-of-bag fitness (`max_samples < 1` only).
    pub best_oob_fitness: Option<f64>,
    /// It, in gplearn syntax with full-precision constants.
    pub best_program: String,
    /// The parsimony coefficient used for this generation's penalized fitness.
    pub parsimony_coefficient: f64,
    /// Seconds this generation took.
    pub generation_time: f64,
    /// Seconds since the fit started (across warm starts: since the first fit).
    pub elapsed_s: f64,
}

impl GenLog {
    /// As JSON (non-finite numbers as null).
    pub fn to_json(&self) -> serde_json::Value {
        let num = |v: f64| {
            if v.is_finite() {
                serde_json::json!(v)
            } else {
                serde_json::Value::Null
            }
        };
        serde_json::json!({
            "gen": self.generation,
            "avg_length": self.avg_length,
            "avg_fitness": num(self.avg_fitness),
            "best_length": self.best_length,
            "best_fitness": num(self.best_fitness),
            "best_oob_fitness": self.best_oob_fitness.map(num),
            "best_program": self.best_program,
            "parsimony_coefficient": num(self.parsimony_coefficient),
            "generation_time": self.generation_time,
            "elapsed_s": self.elapsed_s,
        })
    }
}

/// Hooks into a running fit.
#[derive(Default, Clone, Copy)]
pub struct Hooks<'a> {
    /// Checked after every generation; when set, the fit stops there (the result is the best
    /// program of the last completed generation).
    pub stop: Option<&'a AtomicBool>,
    /// Called after every generation.
    pub on_generation: Option<&'a (dyn Fn(&GenLog) + Sync)>,
}

/// The regressor: parameters, and after `fit` the evolved state.
#[derive(Debug, Clone)]
pub struct SymbolicRegressor {
    /// The parameters (may be changed between fits, e.g. more generations for a warm start).
    pub params: Params,
    state: Option<State>,
}

#[derive(Debug, Clone)]
struct State {
    seed: u64,
    population: Vec<Individual>,
    next_gen: usize,
    log: Vec<GenLog>,
    best: usize,
    elapsed: f64,
    stopped_early: bool,
    threads: usize,
    /// Best program of each length seen (with `pareto`).
    hof: std::collections::BTreeMap<usize, Individual>,
    front: Vec<FrontEntry>,
}

/// One member of the Pareto front: no shorter program has a better raw fitness.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontEntry {
    /// The program.
    pub program: Program,
    /// Raw fitness on all rows.
    pub raw_fitness: f64,
    /// R^2 on all rows.
    pub r2: f64,
}

/// Per-thread working memory.
struct Worker {
    eval: Evaluator,
    pred: Vec<f64>,
    scratch: Scratch,
    w_in: Vec<f64>,
    w_oob: Vec<f64>,
}

impl SymbolicRegressor {
    /// A regressor with `params` (validated at `fit`).
    pub fn new(params: Params) -> SymbolicRegressor {
        SymbolicRegressor {
            params,
            state: None,
        }
    }

    /// Evolves programs for `y` from the features `x` (optionally with sample weights). With
    /// `warm_start` and a previous fit, continues from its last generation up to
    /// `params.generations`.
    pub fn fit(&mut self, x: Columns<'_>, y: &[f64], sample_weight: Option<&[f64]>) -> Result<()> {
        self.fit_with(x, y, sample_weight, Hooks::default())
    }

    /// [`fit`](Self::fit) with hooks (stop flag, per-generation callback).
    pub fn fit_with(
        &mut self,
        x: Columns<'_>,
        y: &[f64],
        sample_weight: Option<&[f64]>,
        hooks: Hooks<'_>,
    ) -> Result<()> {
        let p = &self.params;
        p.validate()?;
        let n = x.n_rows();
        if n == 0 || y.len() != n {
            return Err(Error::data(
                "data",
                format!("{} target values for {n} rows", y.len()),
            ));
        }
        if x.n_cols() == 0 {
            return Err(Error::data("data", "no feature columns"));
        }
        if let Some(w) = sample_weight
            && (w.len() != n || w.iter().any(|v| !v.is_finite() || *v < 0.0) || np_sum(w) <= 0.0)
        {
            return Err(Error::param(
                "sample_weight",
                "(given)",
                "one finite weight >= 0 per row, with a positive sum",
            ));
        }
        if let Some(names) = &p.feature_names
            && names.len() != x.n_cols()
        {
            return Err(Error::param(
                "feature_names",
                names.len(),
                &format!("exactly {} names, one per feature", x.n_cols()),
            ));
        }
        if ((p.max_samples * n as f64) as usize) < 1 {
            return Err(Error::param(
                "max_samples",
                p.max_samples,
                &format!("at least 1 row of {n}: max_samples >= {}", 1.0 / n as f64),
            ));
        }
        let pool = match p.n_jobs {
            None => None,
            Some(j) => {
                let threads = if j == -1 { 0 } else { j as usize };
                Some(
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .map_err(|e| Error::param("n_jobs", j, &format!("a usable count ({e})")))?,
                )
            }
        };
        match pool {
            Some(pool) => pool.install(|| self.evolve(x, y, sample_weight, hooks)),
            None => self.evolve(x, y, sample_weight, hooks),
        }
    }

    fn evolve(
        &mut self,
        x: Columns<'_>,
        y: &[f64],
        sample_weight: Option<&[f64]>,
        hooks: Hooks<'_>,
    ) -> Result<()> {
        let p = self.params.clone();
        let start = Instant::now();
        let mut state = match self.state.take() {
            Some(s) if p.warm_start => {
                if p.generations < s.next_gen {
                    let n = s.next_gen;
                    self.state = Some(s);
                    return Err(Error::param(
                        "generations",
                        p.generations,
                        &format!(">= the {n} generations already fitted (warm_start)"),
                    ));
                }
                s
            }
            _ => State {
                seed: p.random_state.unwrap_or_else(clock_seed),
                population: Vec::new(),
                next_gen: 0,
                log: Vec::new(),
                best: 0,
                elapsed: 0.0,
                stopped_early: false,
                threads: 1,
                hof: Default::default(),
                front: Vec::new(),
            },
        };
        state.threads = rayon::current_num_threads();
        let prims = Primitives {
            functions: p.function_set.clone(),
            n_features: x.n_cols(),
            const_range: p.const_range,
        };
        let n = x.n_rows();
        let n_in = (p.max_samples * n as f64) as usize;
        let probs = p.method_probs();
        let metric = p.metric;
        if p.verbose > 0 && state.next_gen == 0 {
            eprint!("{}", verbose_header());
        }
        let elapsed0 = state.elapsed;
        let mut generation = state.next_gen;
        while generation < p.generations && !state.stopped_early {
            let t0 = Instant::now();
            let parents = &state.population;
            let pen: Vec<f64> = parents.iter().map(|i| i.fitness).collect();
            let make = |w: &mut Worker, i: usize| -> Individual {
                let mut rng = program_rng(state.seed, generation, i);
                let (mut program, mut reuse) = if parents.is_empty() {
                    (
                        build_program(&prims, p.init_depth, p.init_method, &mut rng),
                        None,
                    )
                } else {
                    breed(&p, &prims, parents, &pen, probs, &mut rng)
                };
                // Beyond gplearn: the draw is made only when enabled, so gplearn-mirror runs
                // keep their random streams.
                if let Some(opt) = p.optimize_constants
                    && super::random::unit(&mut rng) < opt.probability
                {
                    program = optimize(&program, x, y, sample_weight, opt.iterations);
                    reuse = None;
                }
                match reuse {
                    Some(parent) if n_in == n => Individual {
                        program,
                        raw_fitness: parent.raw_fitness,
                        oob_fitness: None,
                        fitness: 0.0,
                    },
                    _ => score(w, &program, metric, x, y, sample_weight, n_in, &mut rng)
                        .into_individual(program),
                }
            };
            let mut pop: Vec<Individual> = (0..p.population_size)
                .into_par_iter()
                .map_init(
                    || Worker {
                        eval: Evaluator::new(),
                        pred: vec![0.0; n],
                        scratch: Scratch::default(),
                        w_in: Vec::new(),
                        w_oob: Vec::new(),
                    },
                    make,
                )
                .collect();
            let c = match p.parsimony_coefficient {
                Parsimony::Fixed(c) => c,
                Parsimony::Auto => auto_parsimony(&pop),
            };
            for ind in &mut pop {
                ind.fitness = metric.penalized(ind.raw_fitness, c, ind.program.len());
            }
            let best = best_index(&pop, metric);
            let lengths: Vec<f64> = pop.iter().map(|i| i.program.len() as f64).collect();
            let finite: Vec<f64> = pop
                .iter()
                .map(|i| i.raw_fitness)
                .filter(|v| v.is_finite())
                .collect();
            let generation_time = t0.elapsed().as_secs_f64();
            let log = GenLog {
                generation,
                avg_length: np_sum(&lengths) / lengths.len() as f64,
                avg_fitness: if finite.is_empty() {
                    f64::NAN
                } else {
                    np_sum(&finite) / finite.len() as f64
                },
                best_length: pop[best].program.len(),
                best_fitness: pop[best].raw_fitness,
                best_oob_fitness: pop[best].oob_fitness,
                best_program: pop[best].program.to_gplearn(p.feature_names.as_deref()),
                parsimony_coefficient: c,
                generation_time,
                elapsed_s: elapsed0 + start.elapsed().as_secs_f64(),
            };
            if p.verbose > 0 {
                eprint!("{}", verbose_line(&log, p.generations, p.max_samples < 1.0));
            }
            if let Some(cb) = hooks.on_generation {
                cb(&log);
            }
            let bf = log.best_fitness;
            if p.pareto {
                for ind in pop.iter().filter(|i| i.raw_fitness.is_finite()) {
                    let slot = state
                        .hof
                        .entry(ind.program.len())
                        .or_insert_with(|| ind.clone());
                    if metric.better(ind.raw_fitness, slot.raw_fitness) {
                        *slot = ind.clone();
                    }
                }
            }
            state.log.push(log);
            state.population = pop;
            state.best = best;
            generation += 1;
            state.next_gen = generation;
            let reached = if metric.greater_is_better() {
                bf >= p.stopping_criteria
            } else {
                bf <= p.stopping_criteria
            };
            if reached {
                state.stopped_early = true;
            }
            if hooks.stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
                break;
            }
        }
        if p.pareto {
            state.front = pareto_front(&state.hof, &p, x, y, sample_weight);
        }
        state.elapsed = elapsed0 + start.elapsed().as_secs_f64();
        self.state = Some(state);
        Ok(())
    }

    /// The Pareto front of error against length (with `pareto`), shortest first.
    pub fn front(&self) -> &[FrontEntry] {
        self.state.as_ref().map_or(&[], |s| &s.front)
    }

    fn state(&self) -> Result<&State> {
        self.state
            .as_ref()
            .ok_or_else(|| Error::data("regressor", "not fitted yet"))
    }

    /// The final program: best raw fitness of the last generation.
    pub fn program(&self) -> Result<&Individual> {
        let s = self.state()?;
        Ok(&s.population[s.best])
    }

    /// The per-generation log.
    pub fn log(&self) -> &[GenLog] {
        self.state.as_ref().map_or(&[], |s| &s.log)
    }

    /// The last population.
    pub fn population(&self) -> &[Individual] {
        self.state.as_ref().map_or(&[], |s| &s.population)
    }

    /// The seed the run used (the given `random_state`, or the one drawn from the clock).
    pub fn seed(&self) -> Option<u64> {
        self.state.as_ref().map(|s| s.seed)
    }

    /// Seconds spent fitting (all warm starts together).
    pub fn wall_s(&self) -> f64 {
        self.state.as_ref().map_or(0.0, |s| s.elapsed)
    }

    /// Threads used by the last fit.
    pub fn threads(&self) -> usize {
        self.state.as_ref().map_or(0, |s| s.threads)
    }

    /// Predictions of the final program.
    pub fn predict(&self, x: Columns<'_>) -> Result<Vec<f64>> {
        let prog = &self.program()?.program;
        check_features(prog, x.n_cols())?;
        Ok(Evaluator::new().eval(prog, x))
    }

    /// R^2 of the final program on `(x, y)` (scikit-learn's `score`).
    pub fn score(&self, x: Columns<'_>, y: &[f64]) -> Result<f64> {
        Ok(fitness::r2_score(y, &self.predict(x)?, None))
    }
}

/// A typed error if `program` reads a feature beyond `n_features` columns.
pub fn check_features(program: &Program, n_features: usize) -> Result<()> {
    match program.max_feature() {
        Some(j) if j as usize >= n_features => Err(Error::data(
            "program",
            format!("uses X{j} but the data has {n_features} feature columns"),
        )),
        _ => Ok(()),
    }
}

/// The non-dominated programs of the hall of fame, their constants optimized (with
/// `optimize_constants`, five times the offspring budget) and rescored on all rows.
fn pareto_front(
    hof: &std::collections::BTreeMap<usize, Individual>,
    p: &Params,
    x: Columns<'_>,
    y: &[f64],
    w: Option<&[f64]>,
) -> Vec<FrontEntry> {
    let metric = p.metric;
    let mut scratch = Scratch::default();
    let mut eval = Evaluator::new();
    let mut scored: Vec<FrontEntry> = hof
        .values()
        .map(|ind| {
            let program = match p.optimize_constants {
                Some(o) => optimize(&ind.program, x, y, w, 5 * o.iterations),
                None => ind.program.clone(),
            };
            let pred = eval.eval(&program, x);
            FrontEntry {
                raw_fitness: metric.raw(y, &pred, w, &mut scratch),
                r2: fitness::r2_score(y, &pred, None),
                program,
            }
        })
        .collect();
    scored.sort_by_key(|e| e.program.len());
    let mut front: Vec<FrontEntry> = Vec::new();
    for e in scored {
        if front
            .last()
            .is_none_or(|l| metric.better(e.raw_fitness, l.raw_fitness))
        {
            front.push(e);
        }
    }
    front
}

/// One child from the previous generation; `Some(parent)` when it equals that parent.
fn breed<'p>(
    p: &Params,
    prims: &Primitives,
    parents: &'p [Individual],
    pen: &[f64],
    probs: [f64; 4],
    rng: &mut Rng,
) -> (Program, Option<&'p Individual>) {
    let gib = p.metric.greater_is_better();
    let method = super::random::unit(rng);
    let parent = &parents[tournament(pen, p.tournament_size, gib, rng)];
    if method < probs[0] {
        let donor = &parents[tournament(pen, p.tournament_size, gib, rng)];
        (crossover(&parent.program, &donor.program, rng), None)
    } else if method < probs[1] {
        let child = subtree_mutation(&parent.program, prims, p.init_depth, p.init_method, rng);
        (child, None)
    } else if method < probs[2] {
        (hoist_mutation(&parent.program, rng), None)
    } else if method < probs[3] {
        let (child, changed) = point_mutation(&parent.program, prims, p.p_point_replace, rng);
        (child, (!changed).then_some(parent))
    } else {
        (parent.program.clone(), Some(parent))
    }
}

struct Scored {
    raw: f64,
    oob: Option<f64>,
}

impl Scored {
    fn into_individual(self, program: Program) -> Individual {
        Individual {
            program,
            raw_fitness: self.raw,
            oob_fitness: self.oob,
            fitness: 0.0,
        }
    }
}

/// Raw (and out-of-bag) fitness of one program. With `n_in < n`, the out-of-bag rows are a
/// uniform random subset of `n - n_in` rows (gplearn's `sample_without_replacement`), given
/// weight 0 in the in-bag fitness and the only weight in the out-of-bag one.
#[allow(clippy::too_many_arguments)]
fn score(
    w: &mut Worker,
    program: &Program,
    metric: Metric,
    x: Columns<'_>,
    y: &[f64],
    sample_weight: Option<&[f64]>,
    n_in: usize,
    rng: &mut Rng,
) -> Scored {
    let n = x.n_rows();
    w.eval.eval_into(program, x, &mut w.pred);
    if n_in == n {
        let raw = metric.raw(y, &w.pred, sample_weight, &mut w.scratch);
        return Scored { raw, oob: None };
    }
    let base = |i: usize| sample_weight.map_or(1.0, |s| s[i]);
    w.w_in.clear();
    w.w_in.extend((0..n).map(base));
    w.w_oob.clear();
    w.w_oob.resize(n, 0.0);
    for i in rand::seq::index::sample(rng, n, n - n_in) {
        w.w_oob[i] = w.w_in[i];
        w.w_in[i] = 0.0;
    }
    let raw = metric.raw(y, &w.pred, Some(&w.w_in), &mut w.scratch);
    let oob = metric.raw(y, &w.pred, Some(&w.w_oob), &mut w.scratch);
    Scored {
        raw,
        oob: Some(oob),
    }
}

/// gplearn's `auto` parsimony: `np.cov(length, fitness)[1, 0] / np.var(length)` (sample
/// covariance over population variance), over the programs with finite fitness; 0 where it
/// is undefined.
fn auto_parsimony(pop: &[Individual]) -> f64 {
    let (len, fit): (Vec<f64>, Vec<f64>) = pop
        .iter()
        .filter(|i| i.raw_fitness.is_finite())
        .map(|i| (i.program.len() as f64, i.raw_fitness))
        .unzip();
    let m = len.len();
    if m < 2 {
        return 0.0;
    }
    let ml = np_sum(&len) / m as f64;
    let mf = np_sum(&fit) / m as f64;
    let prod: Vec<f64> = len
        .iter()
        .zip(&fit)
        .map(|(l, f)| (l - ml) * (f - mf))
        .collect();
    let cov = np_sum(&prod) / (m - 1) as f64;
    let sq: Vec<f64> = len.iter().map(|l| (l - ml).powi(2)).collect();
    let var = np_sum(&sq) / m as f64;
    let c = cov / var;
    if c.is_finite() { c } else { 0.0 }
}

/// Index of the best raw fitness (first on ties, as numpy's argmin / argmax).
fn best_index(pop: &[Individual], metric: Metric) -> usize {
    let mut best = 0;
    for (i, ind) in pop.iter().enumerate().skip(1) {
        if metric.better(ind.raw_fitness, pop[best].raw_fitness) {
            best = i;
        }
    }
    best
}

fn clock_seed() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64 & 0x7FFF_FFFF)
        .unwrap_or(0)
}

/// gplearn's verbose header.
pub fn verbose_header() -> String {
    format!(
        "    |{:^25}|{:^42}|\n{} {} {} {}\n{:>4} {:>8} {:>16} {:>8} {:>16} {:>16} {:>10}\n",
        "Population Average",
        "Best Individual",
        "-".repeat(4),
        "-".repeat(25),
        "-".repeat(42),
        "-".repeat(10),
        "Gen",
        "Length",
        "Fitness",
        "Length",
        "Fitness",
        "OOB Fitness",
        "Time Left"
    )
}

/// One line of gplearn's verbose table.
pub fn verbose_line(log: &GenLog, generations: usize, oob: bool) -> String {
    let remaining = (generations.saturating_sub(log.generation + 1)) as f64 * log.generation_time;
    let left = if remaining > 60.0 {
        format!("{:.2}m", remaining / 60.0)
    } else {
        format!("{remaining:.2}s")
    };
    let oob = match (oob, log.best_oob_fitness) {
        (true, Some(v)) => fmt_g(v),
        _ => "N/A".into(),
    };
    format!(
        "{:>4} {:>8.2} {:>16} {:>8} {:>16} {:>16} {:>10}\n",
        log.generation,
        log.avg_length,
        fmt_g(log.avg_fitness),
        log.best_length,
        fmt_g(log.best_fitness),
        oob,
        left
    )
}

/// Python's `'{:g}'` (6 significant digits, trailing zeros removed).
pub fn fmt_g(v: f64) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "nan".into()
        } else if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v:.5e}");
    let (mant, e) = s.split_once('e').expect("exponent form");
    let e: i32 = e.parse().expect("exponent");
    if (-4..6).contains(&e) {
        let decimals = (5 - e).max(0) as usize;
        let f = format!("{v:.decimals$}");
        trim_zeros(&f)
    } else {
        format!(
            "{}e{}{:02}",
            trim_zeros(mant),
            if e < 0 { '-' } else { '+' },
            e.abs()
        )
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn g_format_like_python() {
        assert_eq!(fmt_g(0.123456789), "0.123457");
        assert_eq!(fmt_g(1234567.0), "1.23457e+06");
        assert_eq!(fmt_g(0.0001), "0.0001");
        assert_eq!(fmt_g(0.00001234), "1.234e-05");
        assert_eq!(fmt_g(2.5), "2.5");
        assert_eq!(fmt_g(100.0), "100");
    }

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
