//! `normfit fit`, `eval-program` and `score` from the outside.

use crate::common;
use common::*;
use std::process::Command;

fn fit_with_threads(threads: &str, out: &std::path::Path) -> serde_json::Value {
    let o = Command::new(env!("CARGO_BIN_EXE_normfit"))
        .args([
            "fit",
            "--data",
            "data/grid_high.csv",
            "--population-size",
            "150",
        ])
        .args([
            "--generations",
            "25",
            "--random-state",
            "42",
            "--verbose",
            "0",
            "--out",
        ])
        .arg(out)
        .env("RAYON_NUM_THREADS", threads)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

#[test]
fn fit_is_deterministic_across_thread_counts_and_reports_true_r2() {
    let dir = temp_dir("fit");
    let a = fit_with_threads("1", &dir.join("a.json"));
    let b = fit_with_threads("2", &dir.join("b.json"));
    assert_eq!(a["threads"], 1);
    assert_eq!(b["threads"], 2);
    for key in [
        "program",
        "raw_fitness",
        "r2",
        "length",
        "depth",
        "random_state",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
    let strip = |v: &serde_json::Value| -> Vec<serde_json::Value> {
        v["log"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| {
                let mut l = l.clone();
                l.as_object_mut().unwrap().remove("elapsed_s");
                l.as_object_mut().unwrap().remove("generation_time");
                l
            })
            .collect()
    };
    assert_eq!(strip(&a), strip(&b));
    assert_eq!(a["log"].as_array().unwrap().len(), 25);
    for key in ["settings", "infix", "wall_s", "version"] {
        assert!(!a[key].is_null(), "{key}");
    }
    assert_eq!(a["settings"]["population_size"], 150);
    assert_eq!(a["settings"]["tournament_size"], 20);
    assert_eq!(
        a["settings"]["function_set"],
        serde_json::json!(["add", "sub", "mul", "div"])
    );
    assert_eq!(a["features"], serde_json::json!(["n", "k", "Q"]));

    // The reported r2 and raw fitness are what the program earns, scored independently.
    let prog = a["program"].as_str().unwrap();
    let o = normfit(&[
        "score",
        "--program",
        prog,
        "--data",
        "data/grid_high.csv",
        "--json",
    ]);
    assert!(o.status.success());
    let s: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(s["results"][0]["r2"], a["r2"]);
    assert_eq!(s["results"][0]["raw_fitness"], a["raw_fitness"]);
}

#[test]
fn eval_program_matches_the_tree_evaluator() {
    let dir = temp_dir("eval");
    let progs = dir.join("p.txt");
    let texts = [
        "add(mul(n, k), div(Q, sub(n, n)))",
        "log(inv(sqrt(abs(sin(X0)))))",
        "max(min(X1, X2), tan(cos(-0.5)))",
    ];
    std::fs::write(&progs, texts.join("\n") + "\n# comment\n").unwrap();
    let o = normfit(&[
        "eval-program",
        "--programs",
        progs.to_str().unwrap(),
        "--data",
        "data/grid_low.csv",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lines: Vec<Vec<f64>> = stdout(&o)
        .lines()
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(lines.len(), 3);
    let table = normfit::dataset::Table::read_csv(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/grid_low.csv"
    )))
    .unwrap();
    let names: Vec<String> = ["n", "k", "Q"].iter().map(|s| s.to_string()).collect();
    for (t, got) in texts.iter().zip(&lines) {
        let p = normfit::gp::Program::parse(t, Some(&names)).unwrap();
        assert_eq!(got.len(), table.n_rows());
        for (i, g) in got.iter().enumerate() {
            let row = [
                table.columns[0][i],
                table.columns[1][i],
                table.columns[2][i],
            ];
            assert_eq!(
                g.to_bits(),
                normfit::gp::eval::eval_row(&p, &row).to_bits(),
                "{t}"
            );
        }
    }
    // One program: one value per line; --json: a matrix.
    let o = normfit(&[
        "eval-program",
        "--program",
        "X0",
        "--data",
        "data/grid_low.csv",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(v["predictions"][0].as_array().unwrap().len(), 260);
}

#[test]
fn bad_parameters_exit_2_with_one_line() {
    let never = temp_dir("never").join("never.json");
    let base = [
        "fit",
        "--data",
        "data/grid_low.csv",
        "--out",
        never.to_str().unwrap(),
    ];
    let cases: &[(&[&str], &str)] = &[
        (&["--p-crossover", "0.98"], "total of 1.0"),
        (&["--p-point-replace", "2"], "p_point_replace"),
        (&["--init-depth", "5,2"], "init_depth"),
        (&["--init-depth", "5"], "init_depth"),
        (&["--function-set", "add,cube"], "function_set"),
        (&["--function-set", ""], "function_set"),
        (&["--metric", "r2"], "metric"),
        (
            &["--parsimony-coefficient", "lots"],
            "parsimony_coefficient",
        ),
        (&["--const-range", "1,-1"], "const_range"),
        (&["--max-samples", "0"], "max_samples"),
        (&["--population-size", "0"], "population_size"),
        (&["--generations", "-3"], "--generations"),
        (&["--init-method", "random"], "init_method"),
        (&["--features", "n,zeta"], "zeta"),
        (&["--n-jobs", "0"], "n_jobs"),
    ];
    for (extra, needle) in cases {
        let mut args: Vec<&str> = base.to_vec();
        args.extend_from_slice(extra);
        assert_usage_error(&normfit(&args), needle);
    }
    assert!(!never.exists());
    assert_usage_error(
        &normfit(&["fit", "--data", "no/such.csv", "--out", "/tmp/x.json"]),
        "no/such.csv",
    );
    assert_usage_error(
        &normfit(&[
            "score",
            "--program",
            "add(X0)",
            "--data",
            "data/grid_low.csv",
        ]),
        "program",
    );
    assert_usage_error(
        &normfit(&[
            "eval-program",
            "--program",
            "X7",
            "--data",
            "data/grid_low.csv",
        ]),
        "X7",
    );
    assert_usage_error(
        &normfit(&[
            "score",
            "--program",
            "X0",
            "--data",
            "data/grid_low.csv",
            "--metric",
            "bad",
        ]),
        "metric",
    );
}

#[test]
fn bench_quick_writes_its_figures() {
    let dir = temp_dir("bench");
    let json = dir.join("bench.json");
    let o = normfit(&["bench", "--quick", "--json", json.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // Figures are reported, not asserted against targets (timed tests would be flaky).
    let evals = v["eval"].as_array().unwrap();
    assert!(evals.len() >= 3);
    assert!(
        evals
            .iter()
            .all(|e| e["node_row_evals_per_s"].as_f64().unwrap() > 0.0)
    );
    assert_eq!(v["fits"].as_array().unwrap().len(), 2);
    assert!(v["integrals"]["grid_per_s"].as_f64().unwrap() > 0.0);
    assert!(stdout(&o).contains("node-row evals / s"));
}
