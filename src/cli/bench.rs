//! `normfit bench [--quick] [--json FILE] [--with-gplearn]`: speed figures, measured in one run.

use normfit::bench;
use normfit::gp::{Columns, Params, SymbolicRegressor};
use normfit::grid::{self, Range, Spec};
use normfit::{Error, Result};
use serde_json::{Value, json};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Fewer sizes and shorter runs (under a minute).
    #[arg(long)]
    quick: bool,
    /// Also write every figure as JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Time real gplearn too (needs .venv from scripts/requirements.txt): generations scaled down
    /// and extrapolated linearly to the paper's 1000, labelled as such.
    #[arg(long)]
    with_gplearn: bool,
}

/// One line to stdout through the one writer (a closed pipe ends quietly).
macro_rules! say {
    ($($t:tt)*) => {
        super::write_output(std::path::Path::new("-"), &(format!($($t)*) + "\n"))?
    };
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
    let code = format!(
        "import numpy as np, time\nfrom gplearn.genetic import SymbolicRegressor\nd=np.loadtxt('{csv}', delimiter=',', skiprows=1)\nt=time.perf_counter()\nSymbolicRegressor(population_size={population}, generations={generations}, random_state=0).fit(d[:, :3], d[:, 3])\nprint(time.perf_counter()-t)\n"
    );
    let out = std::process::Command::new(py)
        .args(["-c", &code])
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

pub fn run(a: Args) -> Result<()> {
    if let Some(path) = &a.json
        && path.as_os_str() != "-"
    {
        normfit::io::check_writable(path)?;
    }
    let mut report: serde_json::Map<String, Value> = serde_json::Map::new();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    report.insert(
        "machine".into(),
        json!({"cores": cores, "arch": std::env::consts::ARCH}),
    );
    report.insert("quick".into(), json!(a.quick));

    // 1. Evaluation throughput by rows and threads.
    let progs = bench::programs(1000, 1);
    let mean_len = progs.iter().map(|p| p.len()).sum::<usize>() as f64 / progs.len() as f64;
    let sizes: Vec<usize> = if a.quick {
        vec![260, 10_000, 200_000]
    } else {
        vec![100, 260, 1_000, 10_000, 100_000, 200_000, 1_000_000]
    };
    let min_secs = if a.quick { 0.4 } else { 1.5 };
    let threads: Vec<usize> = if cores >= 2 { vec![1, 2] } else { vec![1] };
    say!(
        "Evaluation throughput: 1000 programs (gplearn's initial population, mean length {mean_len:.1})"
    );
    say!(
        "{:>9} {:>8} {:>22} {:>10}",
        "rows",
        "threads",
        "node-row evals / s",
        "speedup"
    );
    let mut evals = Vec::new();
    for &rows in &sizes {
        let cols = bench::columns(rows);
        let mut one = 0.0;
        for &t in &threads {
            let (rate, secs) = pool(t)?.install(|| bench::eval_throughput(&progs, &cols, min_secs));
            if t == 1 {
                one = rate;
            }
            say!("{rows:>9} {t:>8} {rate:>22.3e} {:>10.2}", rate / one);
            evals.push(
                json!({"rows": rows, "threads": t, "node_row_evals_per_s": rate, "seconds": secs}),
            );
            normfit::say_err!("normfit bench: evaluated {rows} rows with {t} threads");
        }
    }
    report.insert("eval".into(), json!(evals));

    // 2. Paper-settings fits.
    let generations = if a.quick {
        100
    } else {
        normfit::paper::GENERATIONS
    };
    say!(
        "\nPaper-settings fits ({generations} generations{}, seed 0, all threads)",
        if a.quick { ", quick" } else { "" }
    );
    say!(
        "{:>6} {:>11} {:>10} {:>14}",
        "range",
        "population",
        "wall (s)",
        "generations/s"
    );
    let mut fits = Vec::new();
    for (range, population) in [Range::Low, Range::High].map(|r| (r, normfit::paper::population(r)))
    {
        let (wall, fitness) = paper_fit(range, population, generations)?;
        say!(
            "{:>6} {population:>11} {wall:>10.3} {:>14.0}",
            range.name(),
            generations as f64 / wall
        );
        fits.push(json!({"range": range.name(), "population_size": population, "generations": generations,
                         "wall_s": wall, "generations_per_s": generations as f64 / wall, "raw_fitness": fitness}));
        normfit::say_err!("normfit bench: fitted the {} range", range.name());
    }

    // 2b. The constant optimizer (beyond gplearn).
    say!(
        "\nConstant optimizer: a 30-node program with 10 constants, 256 rows, <= 10 Levenberg-Marquardt iterations per call"
    );
    let mut lm = Vec::new();
    for (name, calls, evals) in bench::lm_speed(min_secs) {
        say!("{name:>34}: {calls:>10.0} calls/s ({evals:.3e} node-row-iterations/s)");
        lm.push(
            json!({"optimizer": name, "calls_per_s": calls, "node_row_iterations_per_s": evals}),
        );
    }
    report.insert("constant_optimizer".into(), json!(lm));

    // 3. Integrals.
    let pts: Vec<(f64, f64, f64)> = Spec::paper(Range::Low)
        .points()
        .into_iter()
        .chain(Spec::paper(Range::High).points())
        .collect();
    let real_k: Vec<(f64, f64, f64)> = grid::random_points(2000, 1);
    let t0 = Instant::now();
    let mut reps = 0;
    while t0.elapsed().as_secs_f64() < min_secs {
        grid::compute(&pts)?;
        reps += 1;
    }
    let grid_rate = (reps * pts.len()) as f64 / t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    grid::compute(&real_k)?;
    let real_rate = real_k.len() as f64 / t0.elapsed().as_secs_f64();
    say!(
        "\nIntegrals: the paper's grids (integer k, closed form) {grid_rate:.3e} / s; random real k (quadrature) {real_rate:.3e} / s"
    );
    report.insert(
        "integrals".into(),
        json!({"grid_per_s": grid_rate, "real_k_per_s": real_rate}),
    );

    // 4. Memory: population 1000 on 1e5 rows (skipped in quick mode).
    if !a.quick {
        let cols = bench::columns(100_000);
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
        let rss = peak_rss_mib();
        say!(
            "\nMemory: population 1000 x 1e5 rows, 3 generations in {:.2} s: peak resident {} MiB (the 3 x 1e5 input columns are 2.3 MiB)",
            t0.elapsed().as_secs_f64(),
            rss.map_or("?".into(), |m| format!("{m:.0}"))
        );
        report.insert(
            "memory".into(),
            json!({"population_size": 1000, "rows": 100000, "peak_rss_mib": rss}),
        );
    }

    // 5. gplearn, scaled down and extrapolated.
    if a.with_gplearn {
        let g_gens = if a.quick { 5 } else { 30 };
        say!(
            "\ngplearn 0.4.3 (n_jobs 1), {g_gens} generations, extrapolated linearly to {generations}: ESTIMATE"
        );
        for f in fits.iter_mut() {
            let range = f["range"].as_str().unwrap_or("low").to_string();
            let population = f["population_size"].as_u64().unwrap_or(300) as usize;
            let secs = gplearn_time(population, g_gens, &format!("data/grid_{range}.csv"))?;
            let extrapolated = secs * generations as f64 / g_gens as f64;
            let ratio = extrapolated / f["wall_s"].as_f64().unwrap_or(f64::NAN);
            say!(
                "{range:>6}: gplearn {secs:.2} s for {g_gens} generations -> about {extrapolated:.0} s for {generations}; normfit is {ratio:.0}x faster"
            );
            f["gplearn"] = json!({"generations_run": g_gens, "seconds": secs, "extrapolated_s": extrapolated,
                                  "extrapolated": true, "speedup": ratio});
        }
    }
    report.insert("fits".into(), json!(fits));
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&Value::Object(report))
            .map_err(|e| Error::data("bench", e))?
            + "\n";
        super::write_output(path, &text)?;
    }
    Ok(())
}
