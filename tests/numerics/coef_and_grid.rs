//! `normfit coef` and `normfit grid` from the outside.

use crate::common;
use common::*;

#[test]
fn coef_json_is_one_object_with_the_contract_keys() {
    let out = normfit(&["coef", "--n", "50", "--k", "5", "--Q", "0.5", "--json"]);
    assert!(out.status.success());
    let text = stdout(&out);
    assert_eq!(text.trim().lines().count(), 1);
    let v: serde_json::Value = serde_json::from_str(text.trim()).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|s| s.as_str()).collect();
    keys.sort();
    assert_eq!(keys, ["Q", "coef", "int", "int_err", "k", "method", "n"]);
    assert_eq!(v["method"], "exact");
    let (coef, int) = (v["coef"].as_f64().unwrap(), v["int"].as_f64().unwrap());
    assert!((coef * 2.0 * std::f64::consts::PI * int - 1.0).abs() < 1e-15);
    assert!(v["int_err"].as_f64().unwrap() < 1e-12 * int);

    let out = normfit(&[
        "coef", "--n", "50", "--k", "5", "--Q", "0.5", "--method", "paper", "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(stdout(&out).trim()).unwrap();
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|s| s.as_str()).collect();
    keys.sort();
    assert_eq!(keys, ["Q", "coef", "k", "method", "n"]);
    assert_eq!(
        v["coef"].as_f64().unwrap(),
        normfit::paper::coef_high(50.0, 5.0, 0.5)
    );
}

#[test]
fn bad_input_exits_2_naming_the_parameter() {
    let cases: &[(&[&str], &str)] = &[
        (&["coef", "--n", "50", "--k", "5", "--Q", "1"], "0 < Q < 1"),
        (&["coef", "--n", "50", "--k", "5", "--Q", "0"], "0 < Q < 1"),
        (
            &["coef", "--n", "50", "--k", "5", "--Q", "-0.5"],
            "0 < Q < 1",
        ),
        (&["coef", "--n", "0", "--k", "5", "--Q", "0.5"], "n = 0"),
        (&["coef", "--n", "-3", "--k", "5", "--Q", "0.5"], "0 < n"),
        (&["coef", "--n", "50", "--k", "0", "--Q", "0.5"], "0 < k"),
        (&["coef", "--n", "NaN", "--k", "5", "--Q", "0.5"], "0 < n"),
        (&["coef", "--n", "inf", "--k", "5", "--Q", "0.5"], "0 < n"),
        (&["coef", "--n", "50", "--k", "-inf", "--Q", "0.5"], "0 < k"),
        (
            &["coef", "--n", "fifty", "--k", "5", "--Q", "0.5"],
            "n = fifty",
        ),
        (
            &["coef", "--n", "50", "--k", "5", "--Q", "nan"],
            "0 < Q < 1",
        ),
        (&["coef", "--n", "50", "--k", "5"], "--Q"),
        (
            &[
                "coef", "--n", "50", "--k", "5", "--Q", "0.45", "--method", "paper",
            ],
            "0.1 <= Q <= 0.4 or 0.5 <= Q <= 0.9",
        ),
        (
            &[
                "coef", "--n", "50", "--k", "5", "--Q", "0.95", "--method", "paper",
            ],
            "0.5 <= Q <= 0.9",
        ),
        (&["grid", "--n", "1,x"], "n = 1,x"),
        (&["grid", "--range", "low", "--q", "0.2,1.5"], "0 < Q < 1"),
        (&["grid", "--range", "middle"], "--range"),
        (
            &["grid", "--range", "low", "--out", "/nonexistent-dir/g.csv"],
            "/nonexistent-dir/g.csv",
        ),
        (&["grid", "--range", "low", "--out", "/"], "/"),
        (
            &["coef", "--n", "1e307", "--k", "1e300", "--Q", "0.999999999"],
            "n = 1e307",
        ),
    ];
    for (args, needle) in cases {
        assert_usage_error(&normfit(args), needle);
    }
}

#[test]
fn grid_regenerates_the_committed_files_byte_for_byte() {
    let dir = temp_dir("grid");
    for range in ["low", "high"] {
        let out = dir.join(format!("{range}.csv"));
        let o = normfit(&["grid", "--range", range, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        common::golden(
            &format!("data/grid_{range}.csv"),
            &std::fs::read(&out).unwrap(),
            &format!("normfit grid --range {range}"),
        );
    }
    // No temporary file is left behind.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 2);
}

#[test]
fn grid_detail_and_custom_lists() {
    let o = normfit(&[
        "grid",
        "--n",
        "10,1e6",
        "--k",
        "2.5",
        "--q",
        "1e-6,0.999999999",
        "--detail",
    ]);
    assert!(o.status.success());
    let text = stdout(&o);
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("n,k,Q,coef,int,int_err"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 4);
    for r in &rows {
        assert!((r[3] * 2.0 * std::f64::consts::PI * r[4] - 1.0).abs() < 1e-14);
        assert!(r[5] > 0.0 && r[5] < 1e-12 * r[4]);
    }
    assert_eq!(rows[2][0], 1e6);
}

#[test]
fn random_grids_are_reproducible_and_derived_columns_consistent() {
    let a = normfit(&["grid", "--random", "50", "--seed", "3", "--derived"]);
    let b = normfit(&["grid", "--random", "50", "--seed", "3", "--derived"]);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
    let text = stdout(&a);
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("n,k,Q,a,a2,s,lnq,acos_k,w_rel,coef"));
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let (n, k, q) = (v[0], v[1], v[2]);
        assert!(
            (1.0..=5.0).contains(&k) && (0.1..=0.9).contains(&q) && n >= k + 1.0 && n <= 1000.0
        );
        let lobe = normfit::lobe::Lobe::new(n, k, q).unwrap();
        assert!((v[3] / lobe.a - 1.0).abs() < 1e-14);
        assert_eq!(v[5], 1.0 / v[4]);
        assert_eq!(v[8], 1.0 / (v[9] * v[9]));
        let c = normfit::integral::coef(n, k, q).unwrap().coef;
        assert_eq!(v[9], c);
    }
    assert_usage_error(&normfit(&["grid", "--random", "0"]), "random");
}

#[test]
fn grid_random_draws_from_the_ranges_given_and_refuses_a_reversed_one() {
    let out = normfit(&[
        "grid",
        "--random",
        "400",
        "--seed",
        "3",
        "--n",
        "1,5000",
        "--k",
        "1,10",
        "--q",
        "0.05,0.95",
    ]);
    assert!(out.status.success(), "{out:?}");
    let text = stdout(&out);
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 400);
    let (mut k_max, mut n_max, mut n_min) = (0.0f64, 0.0f64, f64::INFINITY);
    for r in &rows {
        let (n, k, q) = (r[0], r[1], r[2]);
        assert!(
            (1.0..=5000.0).contains(&n) && (1.0..=10.0).contains(&k),
            "{r:?}"
        );
        assert!((0.05..=0.95).contains(&q), "{r:?}");
        k_max = k_max.max(k);
        n_max = n_max.max(n);
        n_min = n_min.min(n);
    }
    // The whole ranges are reached, not the default domain's k <= 5, n <= 1000, n >= k + 1.
    assert!(
        k_max > 9.0 && n_max > 2000.0 && n_min < 2.0,
        "{k_max} {n_max} {n_min}"
    );
    // Without ranges the default draw is unchanged: the committed training set's seed 1 rows.
    let default = stdout(&normfit(&["grid", "--random", "3", "--seed", "1"]));
    let committed = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/train_full.csv"),
    )
    .unwrap();
    for (line, row) in default.lines().skip(1).zip(committed.lines().skip(1)) {
        assert!(
            row.starts_with(&line[..line.rfind(',').unwrap()]),
            "{line} vs {row}"
        );
    }
    assert_usage_error(&normfit(&["grid", "--random", "5", "--k", "5,1"]), "k");
    assert_usage_error(&normfit(&["grid", "--random", "5", "--q", "0.5,1.5"]), "Q");
    assert_usage_error(
        &normfit(&["grid", "--random", "5", "--n", "1,2,3"]),
        "LO,HI",
    );
}
