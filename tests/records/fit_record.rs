//! The fit record at the centre: every option of `fit` writes a record that every consumer
//! accepts; records round-trip byte for byte; paths resolve from the record's folder; bad
//! requests are refused before any work.

use crate::common;
use common::*;
use normfit::record::{Fit, FitRecord};
use std::path::Path;
use std::process::Command;

/// A small fit of data/grid_low.csv (or `data`) with `extra` flags, written to `out`.
fn small_fit(data: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "fit",
        "--data",
        s(data),
        "--population-size",
        "120",
        "--generations",
        "6",
        "--random-state",
        "3",
        "--verbose",
        "0",
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    let o = normfit(&args);
    assert!(
        o.status.success(),
        "fit {extra:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Every consumer of a record: report, codegen, coef --fit, score --fit, eval-program --fit.
fn consume(fit: &Path, dir: &Path, tag: &str) {
    let fit_s = s(fit);
    let rep = dir.join(format!("report_{tag}"));
    let rs = dir.join(format!("{tag}.rs"));
    let runs: Vec<Vec<&str>> = vec![
        vec![
            "report",
            "--fits",
            fit_s,
            "--out",
            s(&rep),
            "--gplearn-check",
            "none.json",
            "--engines",
            "none.json",
        ],
        vec!["codegen", "--fits", fit_s, "--out", s(&rs)],
        vec![
            "coef", "--fit", fit_s, "--n", "50", "--k", "2", "--Q", "0.3",
        ],
        vec!["score", "--fit", fit_s],
        vec!["eval-program", "--fit", fit_s, "--json"],
    ];
    for args in runs {
        let o = normfit(&args);
        assert!(
            o.status.success(),
            "{tag}: {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    assert!(rep.join("report.md").exists());
    assert!(
        std::fs::read_to_string(&rs)
            .unwrap()
            .contains("pub fn coef_")
    );
}

/// save, load and save again: the same bytes.
fn assert_round_trip(fit: &Path) {
    let bytes = std::fs::read_to_string(fit).unwrap();
    let rec = FitRecord::load(fit).unwrap();
    assert_eq!(rec.to_text(fit).unwrap(), bytes, "{}", fit.display());
}

#[test]
fn every_fit_option_writes_a_record_every_consumer_accepts() {
    let dir = temp_dir("record-options");
    let grid = root().join("data/grid_low.csv");
    // A weighted copy of the grid: w = 1 / coef^2 (relative error).
    let text = std::fs::read_to_string(&grid).unwrap();
    let mut weighted = String::from("n,k,Q,w,coef\n");
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let c: f64 = f[3].parse().unwrap();
        weighted += &format!("{},{},{},{},{}\n", f[0], f[1], f[2], 1.0 / (c * c), f[3]);
    }
    let wpath = dir.join("weighted.csv");
    std::fs::write(&wpath, weighted).unwrap();
    let cases: Vec<(&str, &Path, Vec<&str>)> = vec![
        ("plain", &grid, vec![]),
        ("names", &grid, vec!["--feature-names", "x,y,z"]),
        ("weights", &wpath, vec!["--sample-weight", "w"]),
        (
            "domain",
            &grid,
            vec!["--domain", "n=1:1000,k=1:5,Q=0.1:0.4"],
        ),
        (
            "pareto",
            &grid,
            vec!["--pareto", "--pareto-max-length", "9"],
        ),
        (
            "optimize",
            &grid,
            vec![
                "--optimize-constants",
                "--optimize-probability",
                "0.5",
                "--optimize-iterations",
                "3",
            ],
        ),
        ("samples", &grid, vec!["--max-samples", "0.7"]),
    ];
    for (tag, data, extra) in &cases {
        let out = dir.join(format!("{tag}.json"));
        small_fit(data, &out, extra);
        assert_round_trip(&out);
        consume(&out, &dir, tag);
    }
    // The renamed fit: the program in the new names, each mapped to its data column.
    let rec = FitRecord::load(&dir.join("names.json")).unwrap();
    assert_eq!(rec.features, ["x", "y", "z"]);
    assert_eq!(rec.columns, ["n", "k", "Q"]);
    let names: Vec<String> = rec.features.clone();
    let p = normfit::gp::Program::parse(&rec.program, Some(&names)).unwrap();
    assert_eq!(p.to_gplearn(None), rec.program_x);
    assert!(p.max_feature().is_some(), "{}", rec.program);
    // The domain asked for is the one recorded.
    let rec = FitRecord::load(&dir.join("domain.json")).unwrap();
    assert_eq!(rec.domain["n"], [1.0, 1000.0]);
    // The Pareto pick is no longer than asked.
    let rec = FitRecord::load(&dir.join("pareto.json")).unwrap();
    assert!(rec.length <= 9 && rec.front.is_some());
    let rec = FitRecord::load(&dir.join("weights.json")).unwrap();
    assert_eq!(rec.sample_weight.as_deref(), Some("w"));
    // score --fit scores with the record's weights: it reproduces the recorded raw fitness.
    let o = normfit(&["score", "--fit", s(&dir.join("weights.json")), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        v["results"][0]["raw_fitness"].as_f64(),
        Some(rec.raw_fitness)
    );
}

#[test]
fn committed_records_round_trip_byte_for_byte() {
    for f in ["paper_low", "paper_high", "best_full"] {
        assert_round_trip(&root().join(format!("fits/{f}.json")));
    }
}

#[test]
fn score_with_a_fit_prints_the_recorded_r2_exactly() {
    let rec = FitRecord::load(&root().join("fits/paper_low.json")).unwrap();
    let o = normfit(&[
        "score",
        "--fit",
        "fits/paper_low.json",
        "--data",
        "data/grid_low.csv",
    ]);
    assert!(o.status.success());
    let out = stdout(&o);
    let row: Vec<&str> = out.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[2].parse::<f64>().unwrap(), rec.r2);
    assert_eq!(row[0].parse::<f64>().unwrap(), rec.raw_fitness);
}

#[test]
fn a_record_read_from_another_folder_finds_its_data() {
    let dir = temp_dir("record-elsewhere");
    let fit = root().join("fits/paper_low.json");
    let o = Command::new(env!("CARGO_BIN_EXE_normfit"))
        .args(["report", "--fits", s(&fit), "--out", "rep"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("rep/report.md").exists());
    // The data path is stored relative to the record's folder, and resolves from there.
    let text = std::fs::read_to_string(&fit).unwrap();
    assert!(text.contains("\"data\": \"../data/grid_low.csv\""));
    let loaded = Fit::load(&fit).unwrap();
    assert_eq!(loaded.data_path(), root().join("data/grid_low.csv"));
    // A record written into another folder points back at the same data.
    let moved = dir.join("sub/fit.json");
    std::fs::create_dir_all(moved.parent().unwrap()).unwrap();
    loaded.record.save(&moved).unwrap();
    assert_eq!(
        Fit::load(&moved).unwrap().data_path(),
        root().join("data/grid_low.csv")
    );
    // --data overrides a record whose data has moved away.
    let mut lost = loaded.record.clone();
    lost.data = dir.join("gone.csv").display().to_string();
    let lost_path = dir.join("lost.json");
    lost.save(&lost_path).unwrap();
    let o = normfit(&[
        "report",
        "--fits",
        s(&lost_path),
        "--out",
        s(&dir.join("r2")),
    ]);
    assert_usage_error(&o, "its data");
    let o = normfit(&[
        "report",
        "--fits",
        s(&lost_path),
        "--out",
        s(&dir.join("r3")),
        "--data",
        "data/grid_low.csv",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn coef_with_a_fit_enforces_its_domain() {
    let o = normfit(&[
        "coef",
        "--fit",
        "fits/paper_low.json",
        "--n",
        "50",
        "--k",
        "3",
        "--Q",
        "0.3",
        "--json",
    ]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let fit = Fit::load(&root().join("fits/paper_low.json")).unwrap();
    assert_eq!(
        v["coef"].as_f64().unwrap(),
        fit.eval(&[(50.0, 3.0, 0.3).into()]).unwrap()[0]
    );
    let o = normfit(&[
        "coef",
        "--fit",
        "fits/paper_low.json",
        "--n",
        "50",
        "--k",
        "3",
        "--Q",
        "0.6",
    ]);
    assert_usage_error(&o, "Q <= 0.4");
    let o = normfit(&[
        "coef",
        "--fit",
        "fits/best_full.json",
        "--n",
        "2",
        "--k",
        "3",
        "--Q",
        "0.6",
    ]);
    assert_usage_error(&o, "k + 1 <= n");
}

#[test]
fn eval_program_with_a_fit_evaluates_its_program_on_its_columns() {
    let o = normfit(&["eval-program", "--fit", "fits/best_full.json", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let preds = v["predictions"][0].as_array().unwrap();
    let fit = Fit::load(&root().join("fits/best_full.json")).unwrap();
    assert_eq!(preds.len(), fit.record.n_rows);
}

#[test]
fn bad_headers_and_names_are_refused_naming_the_column() {
    let dir = temp_dir("record-headers");
    let body = "1,1,0.1,0.5\n2,1,0.1,0.9\n3,2,0.2,1.4\n";
    for (header, needle) in [
        ("n,n,Q,coef", "'n' (twice)"),
        ("1,2,3,coef", "name 1 (starts with a digit)"),
        ("n,k,add,coef", "'add' (a function name)"),
        ("n,k,Q q,coef", "name 3 (not a word)"),
        ("n,k(x),Q,coef", "name 2 (not a word)"),
        ("n,,Q,coef", "'' (empty)"),
    ] {
        let p = dir.join("bad.csv");
        std::fs::write(&p, format!("{header}\n{body}")).unwrap();
        let o = normfit(&["fit", "--data", s(&p), "--out", s(&dir.join("x.json"))]);
        assert_usage_error(&o, needle);
        assert_usage_error(&o, "bad.csv");
    }
    let o = normfit(&[
        "fit",
        "--data",
        "data/grid_low.csv",
        "--feature-names",
        "a,a,b",
        "--out",
        s(&dir.join("x.json")),
    ]);
    assert_usage_error(&o, "feature_names");
    let o = normfit(&[
        "fit",
        "--data",
        "data/grid_low.csv",
        "--feature-names",
        "X1,X0,b",
        "--out",
        s(&dir.join("x.json")),
    ]);
    assert_usage_error(&o, "X<j> only");
    assert!(!dir.join("x.json").exists());
}

#[test]
fn fit_refuses_bad_requests_before_evolving() {
    let dir = temp_dir("record-early");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--out", "/no/such/folder/fit.json"], "does not exist"),
        (vec!["--out", s(&dir)], "is a directory"),
        (
            vec!["--const-range", "-1e400,1", "--out", "x.json"],
            "const_range",
        ),
        (
            vec!["--const-range", "0,inf", "--out", "x.json"],
            "const_range",
        ),
        (vec!["--domain", "n=-inf:inf", "--out", "x.json"], "domain"),
        (
            vec!["--domain", "n=1:2", "--out", "x.json"],
            "contains the data's",
        ),
        (
            vec!["--domain", "w=1:2", "--out", "x.json"],
            "a feature or n, k, Q",
        ),
        (
            vec!["--optimize-iterations", "3", "--out", "x.json"],
            "only with --optimize-constants",
        ),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["fit", "--data", "data/grid_low.csv", "--verbose", "1"];
        args.extend(extra);
        let o = normfit(&args);
        assert_usage_error(&o, needle);
        // Nothing was evolved: gplearn's table never started.
        assert!(!String::from_utf8_lossy(&o.stderr).contains("Population Average"));
    }
    assert!(!root().join("x.json").exists());
}

#[test]
fn score_takes_auto_parsimony_like_fit() {
    let dir = temp_dir("record-auto");
    let p = dir.join("progs.txt");
    std::fs::write(&p, "add(n, k)\nmul(n, add(k, Q))\nn\n").unwrap();
    let o = normfit(&[
        "score",
        "--programs",
        s(&p),
        "--data",
        "data/grid_low.csv",
        "--parsimony-coefficient",
        "auto",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = v["parsimony_coefficient"].as_f64().unwrap();
    // gplearn's cov(length, fitness) / var(length) of the three programs, computed here.
    let raw: Vec<f64> = v["results"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["raw_fitness"].as_f64().unwrap())
        .collect();
    let len = [3.0, 5.0, 1.0];
    let ml = len.iter().sum::<f64>() / 3.0;
    let mf = raw.iter().sum::<f64>() / 3.0;
    let cov = len
        .iter()
        .zip(&raw)
        .map(|(l, f)| (l - ml) * (f - mf))
        .sum::<f64>()
        / 2.0;
    let var = len.iter().map(|l| (l - ml).powi(2)).sum::<f64>() / 3.0;
    assert!((c - cov / var).abs() <= 1e-12 * (cov / var).abs(), "{c}");
}

#[test]
fn the_library_builds_without_clap_plotters_or_ctrlc() {
    let o = Command::new(env!("CARGO"))
        .args([
            "tree",
            "-e",
            "normal",
            "--no-default-features",
            "--prefix",
            "none",
            "--offline",
        ])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let tree = String::from_utf8_lossy(&o.stdout);
    for dep in ["clap", "plotters", "ctrlc"] {
        assert!(
            !tree.lines().any(|l| l.starts_with(&format!("{dep} "))),
            "{dep} in:\n{tree}"
        );
    }
    assert!(tree.lines().any(|l| l.starts_with("rayon ")));
}
