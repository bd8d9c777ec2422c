//! gplearn's `SymbolicRegressor`: the evolutionary loop.
//!
//! The loop composes the run's [`Steps`] (Operon's shape): the creator makes the first
//! generation; after it, one generation is, as in gplearn's `_parallel_evolve`: for every
//! program slot `i`, a child from the variation (gplearn's: tournaments, crossover and
//! mutations), then the local-search steps, then the evaluator. The child is scored on its
//! in-bag rows (`max_samples < 1`: a random subset of `floor(max_samples * n)` rows, the rest
//! give the out-of-bag fitness). Then the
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

use super::archive::{FrontEntry, ParetoArchive, Size};
use super::budget::{Stop, TimeSpent, deadlines};
use super::console;
use super::eval::{Columns, Evaluator};
use super::fitness::{self, Metric, np_sum};
pub use super::individual::{GenLog, Individual, StopReason};
use super::params::Params;
use super::polish::{Polish, Polished};
use super::problem::{Batch, Problem};
use super::program::Program;
use super::random::program_rng;
use super::score::{Buffers, Scorer};
use super::steps::Steps;
use super::survivors::Survived;
use crate::error::{Error, Result};
use rayon::prelude::*;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Hooks into a running fit.
#[derive(Default, Clone, Copy)]
pub struct Hooks<'a> {
    /// Checked after every generation; when set, the fit stops there (the result is the best
    /// program of the last completed generation).
    pub stop: Option<&'a AtomicBool>,
    /// Called after every generation.
    pub on_generation: Option<&'a (dyn Fn(&GenLog) + Sync)>,
    /// Called once before the first generation with the steps built from the parameters
    /// ([`Steps::from_params`]); may replace or add steps (a selector, a local search).
    pub steps: Option<&'a (dyn Fn(&mut Steps) + Sync)>,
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
    /// With `nsga2`: the front member the fit returns ([`crate::nsga2::choose`]).
    chosen: Option<Individual>,
    /// The polish of the last fit (with `polish`).
    polished: Option<Polished>,
    /// How the last fit's time was spent (with `max_time`).
    time: Option<TimeSpent>,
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
                crate::text::fmt_f64(p.max_samples),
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

    /// The run: its state (fresh or warm), the composed steps, the generations, then the final
    /// steps on every row (the batch's best rescored, the Pareto front, the polish).
    fn evolve(&mut self, full: &Problem<'_>, hooks: Hooks<'_>) -> Result<()> {
        let p = self.params.clone();
        if let Some(polish) = p.polish {
            polish.check(full)?;
        }
        // With `batch_rows`, the generations see evenly spaced rows; the end sees them all.
        let batch = p
            .batch_rows
            .filter(|&b| b < full.n_rows())
            .map(|b| Batch::of(full.x(), full.y(), full.w(), b));
        let batch_cols = batch.as_ref().and_then(Batch::columns);
        let sub = match (&batch, batch_cols) {
            (Some(b), Some(cols)) => Some(Problem::new(cols, &b.y, b.w.as_deref())?),
            _ => None,
        };
        let problem = sub.as_ref().unwrap_or(full);
        let start = Instant::now();
        let mut state = self.start_state(&p)?;
        state.threads = rayon::current_num_threads();
        let mut steps = Steps::from_params(&p, problem.x().n_cols());
        if let Some(customize) = hooks.steps {
            customize(&mut steps);
        }
        if p.verbose > 0 && state.next_gen == 0 {
            crate::text::stderr_text(&console::verbose_header());
        }
        let elapsed0 = state.elapsed;
        let longest = p.max_length.unwrap_or(64) + 8;
        // With `nsga2` every front member is polished: at most one per operation count.
        let polish_estimate = p.polish.map(|pl| {
            let candidates = if p.nsga2 { longest } else { pl.candidates };
            Polish { candidates, ..pl }.estimate(full.n_rows(), longest, state.threads)
        });
        let (search_deadline, final_deadline) =
            deadlines(start, elapsed0, p.max_time, polish_estimate);
        let search_stop = Stop::new(hooks.stop, search_deadline);
        let final_stop = Stop::new(hooks.stop, final_deadline);
        let breeder = Breeder {
            steps: &steps,
            problem,
            n_in: (p.max_samples * problem.n_rows() as f64) as usize,
            seed: state.seed,
            stop: &search_stop,
        };
        let clock = (start, elapsed0);
        while state.next_gen < p.generations && !state.stopped_early {
            if !self.generation(&p, &breeder, &mut state, clock, hooks) {
                break;
            }
        }
        if sub.is_some() {
            rescore_best(&mut state, full, steps.evaluator);
        }
        let total = final_steps(&p, &mut state, full, steps.evaluator, start, &final_stop);
        state.elapsed = elapsed0 + total;
        self.state = Some(state);
        Ok(())
    }

    /// The state a fit starts from: the previous fit's with `warm_start` (refused when it has
    /// more generations than asked for, and kept), else a fresh one.
    fn start_state(&mut self, p: &Params) -> Result<State> {
        match self.state.take() {
            Some(s) if p.warm_start => {
                if p.generations < s.next_gen {
                    let n = s.next_gen;
                    self.state = Some(s);
                    return Err(Error::WarmStart {
                        generations: p.generations,
                        fitted: n,
                    });
                }
                Ok(s)
            }
            _ => Ok(State {
                seed: p.random_state.unwrap_or_else(clock_seed),
                population: Vec::new(),
                next_gen: 0,
                log: Vec::new(),
                best: 0,
                elapsed: 0.0,
                stopped_early: false,
                stopped_by: StopReason::Generations,
                threads: 1,
                archive: (p.pareto || p.nsga2)
                    .then(|| ParetoArchive::new(if p.nsga2 { Size::Ops } else { Size::Nodes })),
                front: Vec::new(),
                chosen: None,
                polished: None,
                time: None,
            }),
        }
    }

    /// One generation: its children made in parallel, the parsimony coefficient and the
    /// penalized fitness, its log (console, callback, archive), the stopping tests. Returns
    /// whether the loop goes on.
    fn generation(
        &self,
        p: &Params,
        breeder: &Breeder<'_, '_>,
        state: &mut State,
        (start, elapsed0): (Instant, f64),
        hooks: Hooks<'_>,
    ) -> bool {
        let t0 = Instant::now();
        let generation = state.next_gen;
        // The first generation keeps what it made when stopped (at least its first
        // programs); a later one is dropped whole (the last complete one is the result).
        let first = state.population.is_empty();
        let made = breeder.generation(&state.population, generation, p.population_size);
        let cut = made.iter().any(Option::is_none);
        if cut && !first {
            state.stopped_by = stop_reason(breeder.stop);
            return false;
        }
        let children: Vec<Individual> = made.into_iter().flatten().collect();
        let metric = p.metric;
        let parents = std::mem::take(&mut state.population);
        let Survived {
            population: pop,
            parsimony: c,
        } = breeder.steps.survivors.survive(parents, children, metric);
        let best = best_index(&pop, metric);
        let generation_time = t0.elapsed().as_secs_f64();
        let elapsed_s = elapsed0 + start.elapsed().as_secs_f64();
        let log = generation_log(p, &pop, best, generation, c, (generation_time, elapsed_s));
        if p.verbose > 0 {
            let by_generations =
                (p.generations.saturating_sub(generation + 1)) as f64 * generation_time;
            let left = p.max_time.map_or(by_generations, |t| {
                by_generations.min((t - elapsed_s).max(0.0))
            });
            crate::text::stderr_text(&console::verbose_line(&log, left, p.max_samples < 1.0));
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
        state.next_gen = generation + 1;
        let reached = if metric.greater_is_better() {
            bf >= p.stopping_criteria
        } else {
            bf <= p.stopping_criteria
        };
        if reached {
            state.stopped_early = true;
            state.stopped_by = StopReason::StoppingCriteria;
        }
        let stop = breeder.stop;
        if cut || (stop.now() && state.next_gen < p.generations && !state.stopped_early) {
            state.stopped_by = stop_reason(stop);
            return false;
        }
        true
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
    /// polished program, or with `nsga2` the chosen member of the front.
    pub fn program(&self) -> Result<&Individual> {
        let s = self.state()?;
        if let Some(c) = &s.chosen {
            return Ok(c);
        }
        Ok(s.polished
            .as_ref()
            .map_or(&s.population[s.best], |p| &p.individual))
    }

    /// How the last fit's time was spent (with `max_time`).
    pub fn time_spent(&self) -> Option<TimeSpent> {
        self.state.as_ref().and_then(|s| s.time)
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

/// What a generation's slots are made from: the composed steps, the rows they are scored on
/// (`n_in` of them in-bag), the run's seed and the search's stop.
struct Breeder<'a, 'p> {
    steps: &'a Steps,
    problem: &'a Problem<'p>,
    n_in: usize,
    seed: u64,
    stop: &'a Stop<'a>,
}

impl Breeder<'_, '_> {
    /// Every slot of generation `generation` from `parents` (none for the first), in
    /// parallel; `None` for a slot not made because the search was stopped.
    fn generation(
        &self,
        parents: &[Individual],
        generation: usize,
        size: usize,
    ) -> Vec<Option<Individual>> {
        let pen: Vec<f64> = parents.iter().map(|i| i.fitness).collect();
        (0..size)
            .into_par_iter()
            .map_init(Buffers::default, |b, i| {
                self.child(b, parents, &pen, generation, i)
            })
            .collect()
    }

    /// Slot `i`: created (first generation) or bred, then the local-search steps, then scored
    /// (or the parent's fitness kept when it is the parent on the same rows), from its own
    /// random stream.
    fn child(
        &self,
        b: &mut Buffers,
        parents: &[Individual],
        pen: &[f64],
        generation: usize,
        i: usize,
    ) -> Option<Individual> {
        let first = parents.is_empty();
        if self.stop.now() && !(first && i < MIN_FIRST) {
            return None;
        }
        let steps = self.steps;
        let mut rng = program_rng(self.seed, generation, i);
        let (mut program, mut reuse, lineage) = if first {
            (steps.creator.create(&mut rng), None, None)
        } else {
            let c = steps.variation.breed(parents, pen, &mut rng);
            (c.program, c.reuse, Some(c.lineage))
        };
        for step in &steps.local_search {
            if step.apply(&mut program, self.problem, &mut rng) {
                reuse = None;
            }
        }
        let (x, y, w) = (self.problem.x(), self.problem.y(), self.problem.w());
        let mut child = match reuse {
            Some(parent) if self.n_in == x.n_rows() => Individual {
                program,
                raw_fitness: parent.raw_fitness,
                oob_fitness: None,
                fitness: 0.0,
                scale: parent.scale,
                lineage: None,
            },
            _ => {
                let s = steps
                    .evaluator
                    .score_bagged(b, &program, (x, y, w), self.n_in, &mut rng);
                Individual {
                    program,
                    raw_fitness: s.raw,
                    oob_fitness: s.oob,
                    fitness: 0.0,
                    scale: s.scale,
                    lineage: None,
                }
            }
        };
        child.lineage = lineage;
        Some(child)
    }
}

/// The log of a generation `pop` whose best is `best`, with its parsimony coefficient and
/// (its time, the fit's time so far).
fn generation_log(
    p: &Params,
    pop: &[Individual],
    best: usize,
    generation: usize,
    c: f64,
    (generation_time, elapsed_s): (f64, f64),
) -> GenLog {
    let lengths: Vec<f64> = pop.iter().map(|i| i.program.len() as f64).collect();
    let finite: Vec<f64> = pop
        .iter()
        .map(|i| i.raw_fitness)
        .filter(|v| v.is_finite())
        .collect();
    GenLog {
        generation,
        avg_length: np_sum(&lengths) / lengths.len() as f64,
        avg_fitness: if finite.is_empty() {
            f64::NAN
        } else {
            np_sum(&finite) / finite.len() as f64
        },
        best_length: pop[best].length(),
        best_fitness: pop[best].raw_fitness,
        best_oob_fitness: pop[best].oob_fitness,
        best_program: pop[best]
            .scaled_program()
            .to_gplearn(p.feature_names.as_deref()),
        parsimony_coefficient: c,
        generation_time,
        elapsed_s,
    }
}

/// The final steps on every row of `full`, after the search, scored by the run's evaluator
/// `scorer` (the one the generations used, a custom one included): the Pareto front (with
/// `pareto` or `nsga2`), then the polish (with `polish`; with `nsga2` of every front member,
/// and the member the fit returns chosen), each until `stop`; and with `max_time` how the
/// time went.
/// Returns the seconds since `start`.
fn final_steps(
    p: &Params,
    state: &mut State,
    full: &Problem<'_>,
    scorer: Scorer,
    start: Instant,
    stop: &Stop<'_>,
) -> f64 {
    let search = start.elapsed().as_secs_f64();
    if let Some(archive) = &state.archive {
        state.front = archive.front(full, scorer, p.optimize_constants, stop);
    }
    if p.nsga2 {
        if let Some(polish) = p.polish {
            state.front = polish.front(std::mem::take(&mut state.front), full, scorer, stop);
        }
        state.chosen = super::nsga2::choose(&state.front, scorer.metric).map(|i| {
            let e = &state.front[i];
            Individual {
                program: e.program.clone(),
                raw_fitness: e.raw_fitness,
                oob_fitness: None,
                fitness: e.raw_fitness,
                scale: None,
                lineage: None,
            }
        });
    }
    let front = start.elapsed().as_secs_f64() - search;
    state.polished = match p.polish {
        // With `nsga2` the front was polished instead.
        Some(_) if p.nsga2 => None,
        Some(polish) => {
            let c = state.log.last().map_or(0.0, |l| l.parsimony_coefficient);
            polish.run(&state.population, state.best, full, scorer, c, stop)
        }
        None => None,
    };
    let total = start.elapsed().as_secs_f64();
    state.time = p.max_time.map(|budget| TimeSpent {
        budget,
        search,
        front,
        polish: total - search - front,
        total,
    });
    if stop.interrupted() {
        state.stopped_by = StopReason::Interrupted;
    }
    total
}

/// The best program of the last generation scored afresh on every row of `full` (after a search
/// on a batch of rows): its raw fitness, and with linear scaling its scale, as the result.
fn rescore_best(state: &mut State, full: &Problem<'_>, scorer: Scorer) {
    let Some(ind) = state.population.get_mut(state.best) else {
        return;
    };
    let s = scorer.score(
        &mut Buffers::default(),
        &ind.program,
        (full.x(), full.y(), full.w()),
    );
    ind.raw_fitness = s.raw;
    ind.scale = s.scale;
}

/// Programs of the first generation made even when the fit is stopped during it (so that a fit
/// always has a result).
const MIN_FIRST: usize = 16;

/// Why `stop` stopped the search: the flag, else the time.
fn stop_reason(stop: &Stop<'_>) -> StopReason {
    if stop.interrupted() {
        StopReason::Interrupted
    } else {
        StopReason::MaxTime
    }
}

fn clock_seed() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64 & 0x7FFF_FFFF)
        .unwrap_or(0)
}
