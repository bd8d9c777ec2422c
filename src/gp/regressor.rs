//! gplearn's `SymbolicRegressor`: the evolutionary loop.
//!
//! One generation, as in gplearn's `_parallel_evolve`: for every program slot `i`, a child from
//! [`GplearnVariation`] (tournaments, crossover and mutations), then the optional
//! [`OffspringStep`](super::variation::OffspringStep)s. The child is scored on its in-bag rows (`max_samples < 1`: a random
//! subset of `floor(max_samples * n)` rows, the rest give the out-of-bag fitness). Then the
//! parsimony coefficient (fixed, or `auto`: `cov(length, fitness) / var(length)` of the new
//! generation), the penalized fitness `raw - c * length * sign` used by the next tournaments,
//! and the generation's log. The run stops early once the best raw fitness reaches
//! `stopping_criteria`; the result is the program with the best raw fitness of the last
//! generation (with the optional [`Polish`](super::polish::Polish) step after the last
//! generation: the polished program with the smallest largest residual).
//!
//! Beyond gplearn, without changing its semantics: slots are made in parallel (rayon), each
//! from its own random stream derived from `(random_state, generation, i)`, so the result is
//! identical for any thread count; children identical to their parent on the same rows
//! (reproduction, or a point mutation that drew no node, with `max_samples = 1`) keep the
//! parent's fitness instead of being evaluated again.

use super::archive::{FrontEntry, ParetoArchive};
use super::console;
use super::eval::{Columns, Evaluator};
use super::fitness::{self, Metric, Scratch, np_sum};
use super::init::{Primitives, build_program};
use super::params::{Params, Parsimony};
use super::polish::Polished;
use super::problem::Problem;
use super::program::Program;
use super::random::{Rng, program_rng};
use super::variation::{GplearnVariation, offspring_steps};
use crate::error::{Error, Result};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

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
    /// With linear scaling: the `(alpha, beta)` it was scored with.
    pub scale: Option<(f64, f64)>,
}

impl Individual {
    /// The program as it predicts: with linear scaling, `add(alpha, mul(beta, program))`.
    pub fn scaled_program(&self) -> Program {
        match self.scale {
            Some(s) => super::scaling::wrap(&self.program, s),
            None => self.program.clone(),
        }
    }
}

/// Why a fit stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// It ran every generation asked for.
    #[default]
    Generations,
    /// The best raw fitness reached `stopping_criteria`.
    StoppingCriteria,
    /// `max_time` ran out.
    MaxTime,
    /// The stop flag was set (Ctrl-C).
    Interrupted,
}

/// One generation's record, as gplearn's `run_details_`; in a fit record's `log` (non-finite
/// numbers are written as `null` and read back as NaN).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenLog {
    /// Generation index from 0.
    #[serde(rename = "gen")]
    pub generation: usize,
    /// Mean program length.
    pub avg_length: f64,
    /// Mean raw fitness (over programs with finite fitness).
    #[serde(deserialize_with = "crate::io::nullable_f64")]
    pub avg_fitness: f64,
    /// Length of the best program (best raw fitness).
    pub best_length: usize,
    /// Its raw fitness.
    #[serde(deserialize_with = "crate::io::nullable_f64")]
    pub best_fitness: f64,
    /// Its out-of-bag fitness (`max_samples < 1` only).
    pub best_oob_fitness: Option<f64>,
    /// It, in gplearn syntax with full-precision constants.
    pub best_program: String,
    /// The parsimony coefficient used for this generation's penalized fitness.
    #[serde(deserialize_with = "crate::io::nullable_f64")]
    pub parsimony_coefficient: f64,
    /// Seconds this generation took.
    pub generation_time: f64,
    /// Seconds since the fit started (across warm starts: since the first fit).
    pub elapsed_s: f64,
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
    stopped_by: StopReason,
    threads: usize,
    /// The Pareto archive (with `pareto`).
    archive: Option<ParetoArchive>,
    front: Vec<FrontEntry>,
    /// The polish of the last fit (with `polish`).
    polished: Option<Polished>,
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
        self.fit_problem(&Problem::new(x, y, sample_weight)?, Hooks::default())
    }

    /// [`fit`](Self::fit) with hooks (stop flag, per-generation callback).
    pub fn fit_with(
        &mut self,
        x: Columns<'_>,
        y: &[f64],
        sample_weight: Option<&[f64]>,
        hooks: Hooks<'_>,
    ) -> Result<()> {
        self.fit_problem(&Problem::new(x, y, sample_weight)?, hooks)
    }

    /// [`fit`](Self::fit) on a checked [`Problem`], with hooks.
    pub fn fit_problem(&mut self, problem: &Problem<'_>, hooks: Hooks<'_>) -> Result<()> {
        let p = &self.params;
        p.validate()?;
        let (n, n_cols) = (problem.n_rows(), problem.x().n_cols());
        if let Some(names) = &p.feature_names
            && names.len() != n_cols
        {
            return Err(Error::param(
                "feature_names",
                names.len(),
                &format!("exactly {n_cols} names, one per feature"),
            ));
        }
        if ((p.max_samples * n as f64) as usize) < 1 {
            return Err(Error::param(
                "max_samples",
                crate::io::fmt_f64(p.max_samples),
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
            Some(pool) => pool.install(|| self.evolve(problem, hooks)),
            None => self.evolve(problem, hooks),
        }
    }

    fn evolve(&mut self, problem: &Problem<'_>, hooks: Hooks<'_>) -> Result<()> {
        let p = self.params.clone();
        if let Some(polish) = p.polish {
            polish.check(problem)?;
        }
        let (x, y, sample_weight) = (problem.x(), problem.y(), problem.w());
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
                stopped_by: StopReason::Generations,
                threads: 1,
                archive: p.pareto.then(ParetoArchive::new),
                front: Vec::new(),
                polished: None,
            },
        };
        state.threads = rayon::current_num_threads();
        let prims = Primitives {
            functions: p.function_set.clone(),
            n_features: x.n_cols(),
            const_range: p.const_range,
        };
        let variation = GplearnVariation::new(&p, &prims);
        let scaler = p.linear_scaling.then_some(LinearScaling);
        let steps = offspring_steps(&p);
        let n = x.n_rows();
        let n_in = (p.max_samples * n as f64) as usize;
        let metric = p.metric;
        if p.verbose > 0 && state.next_gen == 0 {
            crate::io::stderr_text(&console::verbose_header());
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
                    variation.breed(parents, &pen, &mut rng)
                };
                for step in &steps {
                    if step.apply(&mut program, problem, &mut rng) {
                        reuse = None;
                    }
                }
                match reuse {
                    Some(parent) if n_in == n => Individual {
                        program,
                        raw_fitness: parent.raw_fitness,
                        oob_fitness: None,
                        fitness: 0.0,
                        scale: parent.scale,
                    },
                    _ => score(
                        w,
                        &program,
                        metric,
                        (x, y, sample_weight),
                        n_in,
                        scaler,
                        &mut rng,
                    )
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
                best_length: pop[best].scaled_program().len(),
                best_fitness: pop[best].raw_fitness,
                best_oob_fitness: pop[best].oob_fitness,
                best_program: pop[best]
                    .scaled_program()
                    .to_gplearn(p.feature_names.as_deref()),
                parsimony_coefficient: c,
                generation_time,
                elapsed_s: elapsed0 + start.elapsed().as_secs_f64(),
            };
            if p.verbose > 0 {
                crate::io::stderr_text(&console::verbose_line(
                    &log,
                    p.generations,
                    p.max_samples < 1.0,
                ));
            }
            if let Some(cb) = hooks.on_generation {
                cb(&log);
            }
            let bf = log.best_fitness;
            if let Some(archive) = state.archive.as_mut() {
                archive.observe(&pop, metric);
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
                state.stopped_by = StopReason::StoppingCriteria;
            }
            if hooks.stop.is_some_and(|s| s.load(Ordering::SeqCst)) {
                state.stopped_by = StopReason::Interrupted;
                break;
            }
            if p.max_time
                .is_some_and(|t| elapsed0 + start.elapsed().as_secs_f64() >= t)
                && generation < p.generations
                && !state.stopped_early
            {
                state.stopped_by = StopReason::MaxTime;
                break;
            }
        }
        if let Some(archive) = &state.archive {
            state.front = archive.front(problem, metric, p.optimize_constants, p.linear_scaling);
        }
        state.polished = match p.polish {
            Some(polish) => {
                let c = state.log.last().map_or(0.0, |l| l.parsimony_coefficient);
                polish.run(&state.population, state.best, problem, metric, c)
            }
            None => None,
        };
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

    /// The final program: best raw fitness of the last generation, or with `polish` the
    /// polished program.
    pub fn program(&self) -> Result<&Individual> {
        let s = self.state()?;
        Ok(s.polished
            .as_ref()
            .map_or(&s.population[s.best], |p| &p.individual))
    }

    /// What the polish of the last fit did (with `polish`).
    pub fn polished(&self) -> Option<&Polished> {
        self.state.as_ref().and_then(|s| s.polished.as_ref())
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

    /// Why the last fit stopped.
    pub fn stopped_by(&self) -> StopReason {
        self.state
            .as_ref()
            .map_or_else(StopReason::default, |s| s.stopped_by)
    }

    /// Threads used by the last fit.
    pub fn threads(&self) -> usize {
        self.state.as_ref().map_or(0, |s| s.threads)
    }

    /// Predictions of the final program.
    pub fn predict(&self, x: Columns<'_>) -> Result<Vec<f64>> {
        let prog = self.program()?.scaled_program();
        check_features(&prog, x.n_cols())?;
        Ok(Evaluator::new().eval(&prog, x))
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

struct Scored {
    raw: f64,
    oob: Option<f64>,
    scale: Option<(f64, f64)>,
}

impl Scored {
    fn into_individual(self, program: Program) -> Individual {
        Individual {
            program,
            raw_fitness: self.raw,
            oob_fitness: self.oob,
            fitness: 0.0,
            scale: self.scale,
        }
    }
}

/// The linear-scaling step of scoring (beyond gplearn): present only when asked for.
#[derive(Debug, Clone, Copy)]
struct LinearScaling;

impl LinearScaling {
    /// Scales `pred` in place by the least-squares `(alpha, beta)` on the weights `w`.
    fn apply(self, pred: &mut [f64], y: &[f64], w: Option<&[f64]>) -> Option<(f64, f64)> {
        let s = super::scaling::fit(pred, y, w)?;
        super::scaling::apply(pred, s);
        Some(s)
    }
}

/// Raw (and out-of-bag) fitness of one program. With `n_in < n`, the out-of-bag rows are a
/// uniform random subset of `n - n_in` rows (gplearn's `sample_without_replacement`), given
/// weight 0 in the in-bag fitness and the only weight in the out-of-bag one.
fn score(
    w: &mut Worker,
    program: &Program,
    metric: Metric,
    (x, y, sample_weight): (Columns<'_>, &[f64], Option<&[f64]>),
    n_in: usize,
    scaler: Option<LinearScaling>,
    rng: &mut Rng,
) -> Scored {
    let n = x.n_rows();
    w.eval.eval_into(program, x, &mut w.pred);
    if n_in == n {
        let scale = scaler.and_then(|s| s.apply(&mut w.pred, y, sample_weight));
        let raw = metric.raw(y, &w.pred, sample_weight, &mut w.scratch);
        return Scored {
            raw,
            oob: None,
            scale,
        };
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
    // Scaled on the in-bag rows only; the out-of-bag rows see the same alpha, beta.
    let scale = scaler.and_then(|s| s.apply(&mut w.pred, y, Some(&w.w_in)));
    let raw = metric.raw(y, &w.pred, Some(&w.w_in), &mut w.scratch);
    let oob = metric.raw(y, &w.pred, Some(&w.w_oob), &mut w.scratch);
    Scored {
        raw,
        oob: Some(oob),
        scale,
    }
}

/// gplearn's `auto` parsimony over the programs with finite fitness
/// ([`fitness::covariant_parsimony`]).
fn auto_parsimony(pop: &[Individual]) -> f64 {
    let (len, fit): (Vec<f64>, Vec<f64>) = pop
        .iter()
        .filter(|i| i.raw_fitness.is_finite())
        .map(|i| (i.program.len() as f64, i.raw_fitness))
        .unzip();
    fitness::covariant_parsimony(&len, &fit)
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
