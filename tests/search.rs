//! The search beyond gplearn (issue 14): linear scaling, the length limit, the time budget and
//! the `fast` and `accurate` presets, each opt-in; the same seed gives the same result for any thread count.

mod common;
use common::*;
use normfit::record::FitRecord;
use std::path::Path;
use std::process::Command;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn fit(out: &Path, threads: &str, extra: &[&str]) -> FitRecord {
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
    assert_eq!(p.optimize_constants.map(|c| c.iterations), Some(3));
    assert_eq!(p.max_length, Some(30));
    assert_eq!(p.metric, normfit::gp::fitness::Metric::Rmse);
    // The limit holds for every bred program; linear scaling's add(alpha, mul(beta, f)) adds
    // 4 nodes outside it, and generation 0 is gplearn's initialization.
    assert!(acc.log[1..].iter().all(|l| l.best_length <= 30 + 4));
    let o = normfit(&["fit", "--data", "data/grid_low.csv", "--preset", "quick"]);
    assert_usage_error(&o, "preset");
}
