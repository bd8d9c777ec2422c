//! `normfit bench` as a pipeline: evaluation throughput, the paper-settings fits, the constant
//! optimizer, integrals per second, memory, and optionally real gplearn's time, measured in one
//! run ([`run`]) into a typed [`Report`], then rendered as text ([`Report::text`]) or JSON (serde).
//! Figures are meant as ratios within one run (machines are shared and noisy).

use crate::error::{Error, Result};
use crate::gp::init::{InitMethod, Primitives, build_program};
use crate::gp::random::program_rng;
use crate::gp::{Columns, Evaluator, Function, Params, Program, SymbolicRegressor};
use crate::grid::{self, Range, Spec};
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write as _;
use std::time::Instant;

/// `count` random programs as gplearn's initial population makes them (half and half,
/// init_depth (2, 6), add/sub/mul/div, 3 features, constants in (-1, 1)).
pub fn programs(count: usize, seed: u64) -> Vec<Program> {
    let prims = Primitives {
        functions: vec![Function::Add, Function::Sub, Function::Mul, Function::Div],
        n_features: 3,
        const_range: Some((-1.0, 1.0)),
        weighted: false,
    };
    (0..count)
        .map(|i| {
            build_program(
                &prims,
                (2, 6),
                InitMethod::HalfAndHalf,
                &mut program_rng(seed, 0, i),
            )
        })
        .collect()
}

/// Deterministic pseudo-random feature columns in [0.5, 2).
pub fn columns(rows: usize) -> Vec<Vec<f64>> {
    (0..3)
        .map(|j| {
            (0..rows)
                .map(|i| {
                    let h =
                        (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (j as u64 * 0x632B_E59B);
                    0.5 + 1.5 * ((h >> 11) as f64 / (1u64 << 53) as f64)
                })
                .collect()
        })
        .collect()
}

/// Node-row evaluations per second of `progs` over `cols`, in the current rayon pool: each
/// program evaluated into a per-thread output buffer (as the engine does). Repeats until at
/// least `min_secs` have passed; returns (evaluations per second, seconds measured).
pub fn eval_throughput(progs: &[Program], cols: &[Vec<f64>], min_secs: f64) -> (f64, f64) {
    let rows = cols.first().map_or(0, Vec::len);
    let Ok(x) = Columns::new(cols, rows) else {
        return (0.0, 0.0);
    };
    let work: f64 = progs.iter().map(|p| (p.len() * rows) as f64).sum();
    let t0 = Instant::now();
    let mut reps = 0usize;
    let mut sink = 0.0;
    loop {
        sink += progs
            .par_iter()
            .map_init(
                || (Evaluator::new(), vec![0.0; rows]),
                |(ev, out), p| {
                    ev.eval_into(p, x, out);
                    out[rows / 2]
                },
            )
            .sum::<f64>();
        reps += 1;
        let secs = t0.elapsed().as_secs_f64();
        if secs >= min_secs {
            std::hint::black_box(sink);
            return (work * reps as f64 / secs, secs);
        }
    }
}

/// The constant optimizer's speed: calls of `optimize` (10 Levenberg-Marquardt iterations at
/// most) per second and Jacobian-row evaluations per second, on a 30-node program with 10
/// constants over 256 rows. Returns `(calls/s, node-row derivative evaluations/s)`.
pub fn lm_speed(min_secs: f64) -> Option<(f64, f64)> {
    let text = "add(mul(0.5, X0), add(div(1.2, add(X1, 0.3)), sub(mul(X2, 0.7), add(mul(0.2, \
                mul(X0, X1)), div(sub(X2, 0.9), add(1.1, add(mul(0.4, X0), mul(0.8, X2))))))))";
    let program = Program::parse(text, None).ok()?;
    let cols = columns(256);
    let x = Columns::new(&cols, 256).ok()?;
    let y: Vec<f64> = (0..256)
        .map(|i| (cols[0][i] * 1.3).sin() + cols[1][i] / (1.0 + cols[2][i]))
        .collect();
    let t0 = Instant::now();
    let mut calls = 0usize;
    while t0.elapsed().as_secs_f64() < min_secs {
        std::hint::black_box(crate::gp::optimize::optimize(&program, x, &y, None, 10));
        calls += 1;
    }
    let rate = calls as f64 / t0.elapsed().as_secs_f64();
    Some((rate, rate * (program.len() * 256 * 10) as f64))
}

/// What to measure.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Options {
    /// Fewer sizes and shorter runs (under a minute); no memory figure.
    pub quick: bool,
    /// Also time real gplearn (`.venv/bin/python`), scaled down and extrapolated.
    pub with_gplearn: bool,
}

/// Every figure of one `normfit bench` run (its JSON, keys in alphabetical order as before).
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The constant optimizer's speed.
    pub constant_optimizer: Vec<LmRow>,
    /// Evaluation throughput by rows and threads.
    pub eval: Vec<EvalRow>,
    /// The paper-settings fits.
    pub fits: Vec<FitRow>,
    /// Integrals per second.
    pub integrals: Integrals,
    /// The machine.
    pub machine: Machine,
    /// Peak memory of a large fit (not in quick mode).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub memory: Option<Memory>,
    /// Whether this was the quick run.
    pub quick: bool,
    /// The evaluated programs' mean length.
    #[serde(skip)]
    pub mean_length: f64,
    /// Generations of the paper-settings fits.
    #[serde(skip)]
    pub generations: usize,
}

/// One evaluation-throughput figure.
#[derive(Debug, Clone, Serialize)]
pub struct EvalRow {
    /// Node-row evaluations per second.
    pub node_row_evals_per_s: f64,
    /// Rows.
    pub rows: usize,
    /// Seconds measured.
    pub seconds: f64,
    /// Threads.
    pub threads: usize,
}

/// One paper-settings fit.
#[derive(Debug, Clone, Serialize)]
pub struct FitRow {
    /// Generations.
    pub generations: usize,
    /// Generations per second.
    pub generations_per_s: f64,
    /// gplearn's time for the same fit (with `with_gplearn`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gplearn: Option<GplearnTime>,
    /// Population.
    pub population_size: usize,
    /// `low` or `high`.
    pub range: &'static str,
    /// The final raw fitness.
    pub raw_fitness: f64,
    /// Wall seconds.
    pub wall_s: f64,
}

/// gplearn's time, scaled down and extrapolated linearly: an estimate, labelled as such.
#[derive(Debug, Clone, Serialize)]
pub struct GplearnTime {
    /// Always true: the figure is extrapolated.
    pub extrapolated: bool,
    /// The extrapolated seconds for the fit's generations.
    pub extrapolated_s: f64,
    /// Generations gplearn ran.
    pub generations_run: usize,
    /// Its seconds for those.
    pub seconds: f64,
    /// Extrapolated gplearn time over normfit's.
    pub speedup: f64,
}

/// The constant optimizer's figures.
#[derive(Debug, Clone, Serialize)]
pub struct LmRow {
    /// Calls per second.
    pub calls_per_s: f64,
    /// Node-row derivative evaluations per second.
    pub node_row_iterations_per_s: f64,
    /// Which optimizer.
    pub optimizer: &'static str,
}

/// Integrals per second.
#[derive(Debug, Clone, Serialize)]
pub struct Integrals {
    /// The paper's grids (integer k, closed form).
    pub grid_per_s: f64,
    /// Random real k (quadrature).
    pub real_k_per_s: f64,
}

/// Peak memory of a large fit.
#[derive(Debug, Clone, Serialize)]
pub struct Memory {
    /// Peak resident MiB (Linux only).
    pub peak_rss_mib: Option<f64>,
    /// Population.
    pub population_size: usize,
    /// Rows.
    pub rows: usize,
    /// Seconds of the fit.
    #[serde(skip)]
    pub seconds: f64,
}

/// The machine.
#[derive(Debug, Clone, Serialize)]
pub struct Machine {
    /// The architecture.
    pub arch: &'static str,
    /// Cores available.
    pub cores: usize,
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::param("threads", threads, &format!("a usable count ({e})")))
}

fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn paper_fit(range: Range, population: usize, generations: usize) -> Result<(f64, f64)> {
    let rows = grid::compute(&Spec::paper(range).points())?;
    let cols: Vec<Vec<f64>> = vec![
        rows.iter().map(|r| r.n).collect(),
        rows.iter().map(|r| r.k).collect(),
        rows.iter().map(|r| r.q).collect(),
    ];
    let y: Vec<f64> = rows.iter().map(|r| r.coef.coef).collect();
    let mut reg = SymbolicRegressor::new(Params {
        population_size: population,
        generations,
        random_state: Some(0),
        ..Params::default()
    });
    let t0 = Instant::now();
    reg.fit(Columns::new(&cols, y.len())?, &y, None)?;
    let wall = t0.elapsed().as_secs_f64();
    Ok((wall, reg.program()?.raw_fitness))
}

fn gplearn_time(population: usize, generations: usize, csv: &str) -> Result<f64> {
    let py = std::path::Path::new(".venv/bin/python");
    if !py.exists() {
        return Err(Error::io(
            py,
            "missing: create it with python3 scripts/check_gplearn.py or the README's venv line",
        ));
    }
    let out = std::process::Command::new(py)
        .arg("scripts/time_gplearn.py")
        .arg("--population")
        .arg(population.to_string())
        .arg("--generations")
        .arg(generations.to_string())
        .arg("--csv")
        .arg(csv)
        .output()
        .map_err(|e| Error::io(py, e))?;
    if !out.status.success() {
        return Err(Error::data(
            "gplearn",
            String::from_utf8_lossy(&out.stderr).trim(),
        ));
    }
    String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .map_err(|_| Error::data("gplearn", "no time printed"))
}

/// Generations gplearn runs for its estimate.
fn gplearn_generations(quick: bool) -> usize {
    if quick { 5 } else { 30 }
}

/// Measures everything `opts` asks for; `progress` hears each step as it finishes.
pub fn run(opts: Options, progress: &dyn Fn(&str)) -> Result<Report> {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let min_secs = if opts.quick { 0.4 } else { 1.5 };
    let (eval, mean_length) = eval_rows(opts.quick, cores, min_secs, progress)?;
    let generations = if opts.quick {
        100
    } else {
        crate::paper::GENERATIONS
    };
    let mut fits = paper_fits(generations, progress)?;
    // The constant optimizer (beyond gplearn).
    let constant_optimizer = lm_speed(min_secs)
        .map(|(calls, evals)| LmRow {
            calls_per_s: calls,
            node_row_iterations_per_s: evals,
            optimizer: "reverse-mode tape",
        })
        .into_iter()
        .collect();
    let integrals = integrals(min_secs)?;
    let memory = if opts.quick { None } else { Some(memory()?) };
    if opts.with_gplearn {
        time_gplearn(&mut fits, opts.quick, generations, progress)?;
    }
    Ok(Report {
        constant_optimizer,
        eval,
        fits,
        integrals,
        machine: Machine {
            arch: std::env::consts::ARCH,
            cores,
        },
        memory,
        quick: opts.quick,
        mean_length,
        generations,
    })
}

/// Evaluation throughput by rows and threads, and the mean length of the programs timed.
fn eval_rows(
    quick: bool,
    cores: usize,
    min_secs: f64,
    progress: &dyn Fn(&str),
) -> Result<(Vec<EvalRow>, f64)> {
    let progs = programs(1000, 1);
    let mean_length = progs.iter().map(|p| p.len()).sum::<usize>() as f64 / progs.len() as f64;
    let sizes: Vec<usize> = if quick {
        vec![260, 10_000, 200_000]
    } else {
        vec![100, 260, 1_000, 10_000, 100_000, 200_000, 1_000_000]
    };
    let threads: Vec<usize> = if cores >= 2 { vec![1, 2] } else { vec![1] };
    let mut eval = Vec::new();
    for &rows in &sizes {
        let cols = columns(rows);
        for &t in &threads {
            let (rate, secs) = pool(t)?.install(|| eval_throughput(&progs, &cols, min_secs));
            eval.push(EvalRow {
                node_row_evals_per_s: rate,
                rows,
                seconds: secs,
                threads: t,
            });
            progress(&format!("evaluated {rows} rows with {t} threads"));
        }
    }
    Ok((eval, mean_length))
}

/// The paper-settings fits of both ranges, `generations` generations each.
fn paper_fits(generations: usize, progress: &dyn Fn(&str)) -> Result<Vec<FitRow>> {
    let mut fits = Vec::new();
    for range in [Range::Low, Range::High] {
        let population = crate::paper::population(range);
        let (wall, fitness) = paper_fit(range, population, generations)?;
        fits.push(FitRow {
            generations,
            generations_per_s: generations as f64 / wall,
            gplearn: None,
            population_size: population,
            range: range.name(),
            raw_fitness: fitness,
            wall_s: wall,
        });
        progress(&format!("fitted the {} range", range.name()));
    }
    Ok(fits)
}

/// Integrals per second: the paper's grids (repeated for `min_secs`) and 2000 random points
/// with real k.
fn integrals(min_secs: f64) -> Result<Integrals> {
    let pts: Vec<crate::material::Material> = Spec::paper(Range::Low)
        .points()
        .into_iter()
        .chain(Spec::paper(Range::High).points())
        .collect();
    let real_k = grid::random_points(2000, 1);
    let t0 = Instant::now();
    let mut reps = 0;
    while t0.elapsed().as_secs_f64() < min_secs {
        grid::compute(&pts)?;
        reps += 1;
    }
    let grid_per_s = (reps * pts.len()) as f64 / t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    grid::compute(&real_k)?;
    Ok(Integrals {
        grid_per_s,
        real_k_per_s: real_k.len() as f64 / t0.elapsed().as_secs_f64(),
    })
}

/// Memory of a fit with population 1000 on 10^5 rows.
fn memory() -> Result<Memory> {
    let cols = columns(100_000);
    let y: Vec<f64> = (0..100_000)
        .map(|i| cols[0][i] * cols[1][i] + cols[2][i])
        .collect();
    let mut reg = SymbolicRegressor::new(Params {
        population_size: 1000,
        generations: 3,
        random_state: Some(0),
        ..Params::default()
    });
    let t0 = Instant::now();
    reg.fit(Columns::new(&cols, y.len())?, &y, None)?;
    Ok(Memory {
        peak_rss_mib: peak_rss_mib(),
        population_size: 1000,
        rows: 100_000,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// gplearn's time on each fit's range, scaled down to a few generations and extrapolated to
/// `generations`.
fn time_gplearn(
    fits: &mut [FitRow],
    quick: bool,
    generations: usize,
    progress: &dyn Fn(&str),
) -> Result<()> {
    let g = gplearn_generations(quick);
    for f in fits.iter_mut() {
        let secs = gplearn_time(f.population_size, g, &format!("data/grid_{}.csv", f.range))?;
        let extrapolated = secs * generations as f64 / g as f64;
        f.gplearn = Some(GplearnTime {
            extrapolated: true,
            extrapolated_s: extrapolated,
            generations_run: g,
            seconds: secs,
            speedup: extrapolated / f.wall_s,
        });
        progress(&format!("timed gplearn on the {} range", f.range));
    }
    Ok(())
}

impl Report {
    /// The report as the text `normfit bench` prints.
    pub fn text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Evaluation throughput: 1000 programs (gplearn's initial population, mean length {:.1})",
            self.mean_length
        );
        let _ = writeln!(
            s,
            "{:>9} {:>8} {:>22} {:>10}",
            "rows", "threads", "node-row evals / s", "speedup"
        );
        for e in &self.eval {
            let one = self
                .eval
                .iter()
                .find(|o| o.rows == e.rows && o.threads == 1)
                .map_or(f64::NAN, |o| o.node_row_evals_per_s);
            let _ = writeln!(
                s,
                "{:>9} {:>8} {:>22.3e} {:>10.2}",
                e.rows,
                e.threads,
                e.node_row_evals_per_s,
                e.node_row_evals_per_s / one
            );
        }
        let g = self.generations;
        let _ = writeln!(
            s,
            "\nPaper-settings fits ({g} generations{}, seed 0, all threads)",
            if self.quick { ", quick" } else { "" }
        );
        let _ = writeln!(
            s,
            "{:>6} {:>11} {:>10} {:>14}",
            "range", "population", "wall (s)", "generations/s"
        );
        for f in &self.fits {
            let _ = writeln!(
                s,
                "{:>6} {:>11} {:>10.3} {:>14.0}",
                f.range, f.population_size, f.wall_s, f.generations_per_s
            );
        }
        let _ = writeln!(
            s,
            "\nConstant optimizer: a 30-node program with 10 constants, 256 rows, <= 10 Levenberg-Marquardt iterations per call"
        );
        for l in &self.constant_optimizer {
            let _ = writeln!(
                s,
                "{:>34}: {:>10.0} calls/s ({:.3e} node-row-iterations/s)",
                l.optimizer, l.calls_per_s, l.node_row_iterations_per_s
            );
        }
        let _ = writeln!(
            s,
            "\nIntegrals: the paper's grids (integer k, closed form) {:.3e} / s; random real k (quadrature) {:.3e} / s",
            self.integrals.grid_per_s, self.integrals.real_k_per_s
        );
        if let Some(m) = &self.memory {
            let _ = writeln!(
                s,
                "\nMemory: population {} x 1e5 rows, 3 generations in {:.2} s: peak resident {} MiB (the 3 x 1e5 input columns are 2.3 MiB)",
                m.population_size,
                m.seconds,
                m.peak_rss_mib.map_or("?".into(), |v| format!("{v:.0}"))
            );
        }
        let timed: Vec<(&FitRow, &GplearnTime)> = self
            .fits
            .iter()
            .filter_map(|f| f.gplearn.as_ref().map(|t| (f, t)))
            .collect();
        if let Some((_, first)) = timed.first() {
            let _ = writeln!(
                s,
                "\ngplearn 0.4.3 (n_jobs 1), {} generations, extrapolated linearly to {g}: ESTIMATE",
                first.generations_run
            );
        }
        for (f, t) in timed {
            let _ = writeln!(
                s,
                "{:>6}: gplearn {:.2} s for {} generations -> about {:.0} s for {g}; normfit is {:.0}x faster",
                f.range, t.seconds, t.generations_run, t.extrapolated_s, t.speedup
            );
        }
        s
    }
}
