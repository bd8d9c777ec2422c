//! The search beyond gplearn: linear scaling, the length limit, the time budget and
//! the minimax polish and the `fast` and `accurate` presets, each opt-in; the same seed gives the
//! same result for any thread count.

use crate::common;
use common::*;
use normfit::gp::Program;
use normfit::gp::regressor::StopReason;
use normfit::record::FitRecord;
use std::path::Path;
use std::process::Command;

/// A short fit of the lobe's coefficient on the committed full-domain data (population 200, 12
/// generations, seed 4) with `extra` flags on `threads` threads, and its record.
pub(crate) fn fit(out: &Path, threads: &str, extra: &[&str]) -> FitRecord {
    let o = Command::new(env!("CARGO_BIN_EXE_normfit"))
        .args([
            "fit",
            "--data",
            "data/train_full.csv",
            "--features",
            "k,a2,s",
            "--target",
            "coef",
            "--population-size",
            "200",
            "--generations",
            "12",
            "--random-state",
            "4",
            "--verbose",
            "0",
            "--out",
            s(out),
        ])
        .args(extra)
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    FitRecord::load(out).unwrap()
}

#[test]
fn the_beyond_gplearn_steps_are_deterministic_for_any_thread_count() {
    let dir = temp_dir("search-threads");
    for extra in [
        vec!["--linear-scaling"],
        vec!["--preset", "fast"],
        vec!["--preset", "accurate"],
        vec!["--preset", "accurate", "--pareto", "--max-length", "25"],
        vec!["--preset", "front"],
        vec![
            "--weighted-variables",
            "--optimize-constants",
            "--linear-scaling",
        ],
        vec!["--batch-rows", "100", "--linear-scaling"],
        vec!["--function-set", "add,mul,exp,pow", "--metric", "mse"],
    ] {
        let a = fit(&dir.join("a.json"), "1", &extra);
        let b = fit(&dir.join("b.json"), "2", &extra);
        assert_eq!(a.program, b.program, "{extra:?}");
        assert_eq!(a.raw_fitness, b.raw_fitness, "{extra:?}");
        let bests = |r: &FitRecord| {
            r.log
                .iter()
                .map(|l| l.best_program.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(bests(&a), bests(&b), "{extra:?}");
    }
}

#[test]
fn linear_scaling_is_in_the_recorded_program_every_consumer_evaluates() {
    let dir = temp_dir("search-scaling");
    let out = dir.join("ls.json");
    let rec = fit(&out, "2", &["--linear-scaling", "--metric", "mse"]);
    assert!(rec.program.starts_with("add("), "{}", rec.program);
    assert!(rec.settings.linear_scaling);
    // score --fit recomputes the recorded raw fitness from the recorded program alone.
    let o = normfit(&["score", "--fit", s(&out), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let raw = v["results"][0]["raw_fitness"].as_f64().unwrap();
    assert!(
        (raw - rec.raw_fitness).abs() <= 1e-12 * rec.raw_fitness.abs().max(1e-300),
        "{raw} vs {}",
        rec.raw_fitness
    );
    // It beats the same search without scaling (the target's offset and scale come free).
    let plain = fit(&dir.join("plain.json"), "2", &["--metric", "mse"]);
    assert!(
        rec.raw_fitness < plain.raw_fitness,
        "{} vs {}",
        rec.raw_fitness,
        plain.raw_fitness
    );
}

#[test]
fn max_time_stops_after_the_generation_it_ran_out_in() {
    let dir = temp_dir("search-time");
    let out = dir.join("t.json");
    let o = normfit(&[
        "fit",
        "--data",
        "data/grid_low.csv",
        "--population-size",
        "100",
        "--generations",
        "10000000",
        "--max-time",
        "0.3",
        "--random-state",
        "0",
        "--verbose",
        "0",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = FitRecord::load(&out).unwrap();
    assert_eq!(rec.stopped_by, normfit::gp::regressor::StopReason::MaxTime);
    assert!(rec.generations_run >= 1 && rec.generations_run < 10_000_000);
    assert_eq!(rec.log.len(), rec.generations_run);
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("\"stopped_by\": \"max_time\"")
    );
    // Without a budget the run ends by its generations.
    let rec = fit(&dir.join("g.json"), "2", &[]);
    assert_eq!(
        rec.stopped_by,
        normfit::gp::regressor::StopReason::Generations
    );
}

#[test]
fn max_length_bounds_every_offspring() {
    let dir = temp_dir("search-length");
    let rec = fit(
        &dir.join("l.json"),
        "2",
        &[
            "--init-depth",
            "1,3",
            "--max-length",
            "15",
            "--p-subtree-mutation",
            "0.05",
        ],
    );
    assert!(
        rec.log.iter().all(|l| l.best_length <= 15),
        "{:?}",
        rec.log.iter().map(|l| l.best_length).collect::<Vec<_>>()
    );
    assert_eq!(rec.settings.max_length, Some(15));
    let o = normfit(&[
        "fit",
        "--data",
        "data/grid_low.csv",
        "--max-length",
        "0",
        "--out",
        s(&dir.join("x.json")),
    ]);
    assert_usage_error(&o, "max_length");
    let o = normfit(&[
        "fit",
        "--data",
        "data/grid_low.csv",
        "--max-time",
        "-1",
        "--out",
        s(&dir.join("x.json")),
    ]);
    assert_usage_error(&o, "max_time");
}

#[test]
fn a_preset_sets_its_fields_and_explicit_flags_override_it() {
    let dir = temp_dir("search-preset");
    let fast = fit(&dir.join("f.json"), "1", &["--preset", "fast"]);
    let p = &fast.settings;
    assert!(p.linear_scaling && p.optimize_constants.is_none());
    assert_eq!(p.max_length, Some(40));
    assert_eq!(p.metric, normfit::gp::fitness::Metric::Mse);
    assert_eq!(p.polish.map(|q| (q.candidates, q.rounds)), Some((1, 10)));
    assert!(fast.polish.is_some());
    let acc = fit(
        &dir.join("a.json"),
        "1",
        &[
            "--preset",
            "accurate",
            "--max-length",
            "30",
            "--metric",
            "rmse",
        ],
    );
    let p = &acc.settings;
    assert!(p.linear_scaling);
    // The preset's population gives way to an explicit --population-size.
    assert_eq!(p.population_size, 200);
    assert_eq!(p.optimize_constants.map(|c| c.iterations), Some(3));
    assert_eq!(p.max_length, Some(30));
    assert_eq!(p.metric, normfit::gp::fitness::Metric::Rmse);
    assert_eq!(p.polish, Some(normfit::gp::Polish::default()));
    // The limit holds for every bred program; linear scaling's add(alpha, mul(beta, f)) adds
    // 4 nodes outside it, and generation 0 is gplearn's initialization (the preset's depths
    // (2, 4): at most 31 nodes), whose programs may survive unchanged.
    assert_eq!(p.init_depth, (2, 4));
    assert!(acc.log[1..].iter().all(|l| l.best_length <= 31 + 4));
    let o = normfit(&["fit", "--data", "data/grid_low.csv", "--preset", "quick"]);
    assert_usage_error(&o, "preset");
}

/// The training rows of data/train_full.csv: (k, a2, s) and coef.
fn training_rows() -> (Vec<[f64; 3]>, Vec<f64>) {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("data/train_full.csv"))
            .unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (k, a2, sc, coef) = (at("k"), at("a2"), at("s"), at("coef"));
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for l in lines.filter(|l| !l.trim().is_empty()) {
        let v: Vec<f64> = l.split(',').map(|t| t.parse().unwrap()).collect();
        x.push([v[k], v[a2], v[sc]]);
        y.push(v[coef]);
    }
    (x, y)
}

#[test]
fn the_polish_records_its_evidence_and_the_recorded_program_has_the_recorded_largest_residual() {
    let dir = temp_dir("search-polish");
    let out = dir.join("p.json");
    let rec = fit(&out, "2", &["--preset", "fast", "--polish-relative"]);
    let polish = rec.polish.clone().expect("a polish record");
    assert_eq!(rec.settings.polish.map(|p| p.relative), Some(true));
    assert!(polish.candidates >= 1 && polish.rank < polish.candidates);
    assert!(
        polish.max_residual <= polish.max_residual_before,
        "{polish:?}"
    );
    // The largest relative residual of the recorded program, recomputed here from its
    // predictions on the training rows.
    let o = normfit(&[
        "eval-program",
        "--fit",
        s(&out),
        "--data",
        "data/train_full.csv",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pred: Vec<f64> = stdout(&o)
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    let (_, coef) = training_rows();
    assert_eq!(pred.len(), coef.len());
    let max = pred
        .iter()
        .zip(&coef)
        .map(|(p, c)| (p / c - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        (max - polish.max_residual).abs() <= 1e-9 * max,
        "{max} vs {}",
        polish.max_residual
    );
    // Off by default: a gplearn-mode record has no polish key.
    let plain = fit(&dir.join("g.json"), "1", &[]);
    assert!(plain.polish.is_none() && plain.settings.polish.is_none());
    let text = std::fs::read_to_string(dir.join("g.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v.get("polish").is_none());
}

#[test]
fn polish_flags_are_checked_once_with_the_parameter_named() {
    let dir = temp_dir("search-polish-flags");
    let out = dir.join("o.json");
    let base = [
        "fit",
        "--data",
        "data/grid_low.csv",
        "--generations",
        "1",
        "--out",
        s(&out),
    ];
    let run = |extra: &[&str]| normfit(&[&base[..], extra].concat());
    assert_usage_error(&run(&["--polish-rounds", "3"]), "polish_rounds");
    assert_usage_error(&run(&["--polish-relative"]), "polish_relative");
    assert_usage_error(
        &run(&["--polish", "--polish-candidates", "0"]),
        "polish_candidates",
    );
    assert_usage_error(
        &run(&["--polish", "--polish-iterations", "-1"]),
        "polish_iterations",
    );
    // Relative residuals need a nonzero target: the file's row is named, before any search.
    let csv = dir.join("zero.csv");
    std::fs::write(&csv, "x,y\n1,2\n2,0\n3,4\n").unwrap();
    let o = normfit(&[
        "fit",
        "--data",
        s(&csv),
        "--target",
        "y",
        "--polish",
        "--polish-relative",
        "--out",
        s(&dir.join("z.json")),
    ]);
    assert_usage_error(&o, "row 2");
    assert!(!dir.join("z.json").exists());
}

#[test]
fn a_time_budget_covers_the_whole_fit_and_a_preset_spends_it() {
    let dir = temp_dir("search-budget");
    let out = dir.join("b.json");
    let o = normfit(&[
        "fit",
        "--data",
        "data/train_full.csv",
        "--features",
        "k,a2,s",
        "--target",
        "coef",
        "--preset",
        "accurate",
        "--max-time",
        "1",
        "--random-state",
        "1",
        "--verbose",
        "0",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec: FitRecord = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let t = rec.time.expect("a budget records how its time was spent");
    assert_eq!(t.budget, 1.0);
    // The search, the front and the polish are parts of the whole, which the budget bounds
    // (a generous margin: a loaded machine may run a last polish round late).
    assert!(
        (t.search + t.front + t.polish - t.total).abs() < 1e-9,
        "{t:?}"
    );
    assert!(t.total <= 1.5 && t.polish > 0.0, "{t:?}");
    assert_eq!(rec.stopped_by, StopReason::MaxTime);
    // No --generations: the preset searched past gplearn's 20 until the time was spent.
    assert_eq!(rec.settings.generations, 10_000_000);
    assert!(rec.generations_run > 0 && rec.polish.is_some());
    // Without a budget there is no `time`, and an explicit --generations is kept.
    let plain = fit(
        &dir.join("p.json"),
        "1",
        &["--preset", "fast", "--max-time", "5"],
    );
    assert_eq!(plain.settings.generations, 12);
    assert!(fit(&dir.join("q.json"), "1", &[]).time.is_none());
}

#[test]
fn weighted_variables_and_batches_leave_plain_records_every_consumer_reads() {
    let dir = temp_dir("search-weighted");
    for (name, extra) in [
        (
            "w",
            vec![
                "--weighted-variables",
                "--optimize-constants",
                "--metric",
                "mse",
            ],
        ),
        ("b", vec!["--batch-rows", "64", "--metric", "mse"]),
    ] {
        let out = dir.join(format!("{name}.json"));
        let rec = fit(&out, "2", &extra);
        // The recorded program parses as plain gplearn syntax; score --fit (every row)
        // recomputes the recorded raw fitness from it.
        Program::parse(&rec.program, Some(&rec.features)).unwrap();
        let o = normfit(&["score", "--fit", s(&out), "--json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let raw = v["results"][0]["raw_fitness"].as_f64().unwrap();
        assert!(
            (raw - rec.raw_fitness).abs() <= 1e-12 * raw.abs().max(1e-300),
            "{name}: {raw} vs {}",
            rec.raw_fitness
        );
        if name == "w" {
            assert!(rec.settings.weighted_variables);
            assert!(rec.program.contains("mul("), "{}", rec.program);
        }
    }
    // The settings stay as they were for a record without them (no new keys).
    let plain = std::fs::read_to_string("fits/paper_low.json").unwrap();
    assert!(!plain.contains("weighted_variables") && !plain.contains("batch_rows"));
}

/// `fit --data DATA --preset fast` for 5 generations of 200 (seed 1, one thread) with `extra`,
/// into `out`: the run's stderr (it must succeed) and its record.
fn fast_fit(out: &Path, data: &str, extra: &[&str]) -> (String, serde_json::Value) {
    let mut args = vec![
        "fit",
        "--data",
        data,
        "--preset",
        "fast",
        "--generations",
        "5",
        "--population-size",
        "200",
        "--random-state",
        "1",
        "--n-jobs",
        "1",
        "--verbose",
        "0",
        "--out",
        s(out),
    ];
    args.extend(extra);
    let o = normfit(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap();
    (String::from_utf8_lossy(&o.stderr).into_owned(), v)
}

/// The record's predictions on its training rows, beside the last column of `data` (the target).
fn predictions_and_targets(out: &Path, data: &str) -> Vec<(f64, f64)> {
    let pred: Vec<f64> = stdout(&normfit(&["eval-program", "--fit", s(out)]))
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    let grid = std::fs::read_to_string(data).unwrap();
    let y: Vec<f64> = grid
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(pred.len(), y.len());
    pred.into_iter().zip(y).collect()
}

/// The raw fitness `score --fit` gives the record.
fn scored_raw_fitness(out: &Path) -> f64 {
    let sc = stdout(&normfit(&["score", "--fit", s(out)]));
    sc.lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn a_preset_fits_a_coefficient_in_relative_terms_and_the_polish_never_returns_worse() {
    let dir = temp_dir("relative");
    let out = dir.join("rel.json");
    let (stderr, v) = fast_fit(&out, "data/grid_low.csv", &[]);
    assert!(stderr.contains("relative residuals"));
    assert_eq!(v["residuals"], "relative");
    let p = &v["polish"];
    assert!(p["max_residual"].as_f64().unwrap() <= p["max_residual_before"].as_f64().unwrap());
    assert!(["polished", "search"].contains(&p["kept"].as_str().unwrap()));
    // The record's raw fitness is the relative one, and `score --fit` reproduces it.
    assert_eq!(scored_raw_fitness(&out), v["raw_fitness"].as_f64().unwrap());
    // The largest relative residual on the training rows is the polish's own measure.
    let worst = predictions_and_targets(&out, "data/grid_low.csv")
        .into_iter()
        .map(|(p, y)| ((p - y) / y).abs())
        .fold(0.0f64, f64::max);
    assert!((worst - p["max_residual"].as_f64().unwrap()).abs() <= 1e-9 * worst.max(1.0));
    // gplearn's mode keeps gplearn's residuals, and the opt-out is honoured.
    let abs = dir.join("abs.json");
    let (_, v) = fast_fit(&abs, "data/grid_low.csv", &["--residuals", "absolute"]);
    assert!(v.get("residuals").is_none(), "{}", v["residuals"]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn loss_residuals_measure_an_albedo_against_the_energy_it_loses_and_the_polish_bounds_that() {
    let dir = temp_dir("loss");
    let out = dir.join("loss.json");
    let data = "data/grid_albedo_avg.csv";
    let (_, v) = fast_fit(&out, data, &["--target", "E_avg", "--residuals", "loss"]);
    assert_eq!(v["residuals"], "loss");
    // The polish's measure is the residual over the loss 1 - E_avg held in [1e-4, 1e-2]: at
    // low roughness (loss 4e-5 to 1e-2) relative, above it absolute over 1e-2.
    let rows = predictions_and_targets(&out, data);
    let measure = |floor: f64, cap: f64| {
        rows.iter()
            .map(|(f, y)| (f - y).abs() / (1.0 - y).clamp(floor, cap))
            .fold(0.0f64, f64::max)
    };
    let worst = measure(1e-4, 1e-2);
    let p = &v["polish"];
    assert!((worst - p["max_residual"].as_f64().unwrap()).abs() <= 1e-9 * worst.max(1.0));
    // ... which is not the absolute residual.
    assert!((measure(1.0, 1.0) - worst).abs() > 1e-6 * worst);
    // `score --fit` scores the record in its own residuals: the record's raw fitness.
    assert_eq!(scored_raw_fitness(&out), v["raw_fitness"].as_f64().unwrap());
    // With --polish-relative the two measures would conflict: exit 2, naming the parameter.
    let o = normfit(&[
        "fit",
        "--data",
        "data/grid_albedo_avg.csv",
        "--target",
        "E_avg",
        "--residuals",
        "loss",
        "--polish",
        "--polish-relative",
        "--out",
        s(&dir.join("x.json")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("polish_relative"));
    let _ = std::fs::remove_dir_all(&dir);
}
