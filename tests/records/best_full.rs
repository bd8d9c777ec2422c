//! The one formula over the whole domain: fits/best_full.json and its generated Rust.

use crate::common;
use common::*;
use normfit::Material;
use normfit::record::Fit;
use std::path::Path;

#[allow(dead_code)]
mod generated {
    include!("../../fits/best_full.rs");
}

fn best() -> Fit {
    Fit::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fits/best_full.json"
    )))
    .unwrap()
}

fn validation() -> Vec<((f64, f64, f64), f64)> {
    let t = normfit::dataset::Table::read_csv(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/validation.csv"
    )))
    .unwrap();
    let col = |c: &str| &t.columns[t.index(c).unwrap()];
    let (n, k, q, c) = (col("n"), col("k"), col("Q"), col("coef"));
    (0..t.n_rows())
        .map(|i| ((n[i], k[i], q[i]), c[i]))
        .collect()
}

#[test]
fn energy_error_stays_below_2e_3_on_unseen_points_and_edges() {
    let fit = best();
    let val = validation();
    assert!(val.len() >= 10_000);
    // The validation points were drawn with another seed than the training points.
    let train = std::fs::read_to_string("data/train_full.csv").unwrap();
    let first = format!("{}", val[0].0.0);
    assert!(!train.contains(&first));
    let pts: Vec<Material> = val.iter().map(|v| v.0.into()).collect();
    let pred = fit.eval(&pts).unwrap();
    let worst = pred
        .iter()
        .zip(&val)
        .map(|(p, (_, c))| (p / c - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(worst <= 2e-3, "validation max energy error {worst}");
    // The edges of the domain, exactly: n = k + 1 and 1000, k = 1 and 5, Q = 0.1 and 0.9.
    let mut edges = Vec::new();
    for k in [1.0, 2.5, 5.0] {
        for q in [0.1, 0.45, 0.9] {
            for n in [k + 1.0, k + 1.5, 20.0, 1000.0] {
                edges.push(Material { n, k, q });
            }
        }
    }
    let pred = fit.eval(&edges).unwrap();
    for (&Material { n, k, q }, p) in edges.iter().zip(pred) {
        let int = normfit::integral::int(n, k, q).unwrap().value;
        let e = (p * 2.0 * std::f64::consts::PI * int - 1.0).abs();
        assert!(e <= 2e-3, "({n}, {k}, {q}): {e}");
    }
}

#[test]
fn at_most_about_30_operations_with_its_derived_inputs() {
    let fit = best();
    let ops = fit
        .program
        .nodes()
        .iter()
        .filter(|n| matches!(n, normfit::gp::Node::Func(_)))
        .count();
    let derived = normfit::derived::TABLE.ops(fit.features());
    assert!(ops + derived <= 30, "{ops} + {derived}");
    assert_eq!(fit.range(normfit::derived::Param::Q), Some((0.1, 0.9)));
    assert!(fit.needs_n_above_k());
}

#[test]
fn coef_method_fit_evaluates_it_and_rejects_the_outside() {
    let fit = best();
    for (n, k, q) in [
        (50.0, 3.0, 0.45),
        (2.0, 1.0, 0.1),
        (1000.0, 5.0, 0.9),
        (7.25, 2.2, 0.63),
    ] {
        let o = normfit(&[
            "coef",
            "--n",
            &n.to_string(),
            "--k",
            &k.to_string(),
            "--Q",
            &q.to_string(),
            "--method",
            "fit",
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
        assert_eq!(v["method"], "fit");
        let want = fit.eval(&[Material { n, k, q }]).unwrap()[0];
        assert_eq!(v["coef"].as_f64().unwrap(), want);
        // The generated function is the same bits.
        assert_eq!(generated::coef_best_full(n, k, q).to_bits(), want.to_bits());
    }
    for (args, needle) in [
        (["--n", "3", "--k", "3", "--Q", "0.5"], "k + 1 <= n <= 1000"),
        (["--n", "30", "--k", "6", "--Q", "0.5"], "1 <= k <= 5"),
        (["--n", "30", "--k", "3", "--Q", "0.95"], "0.1 <= Q <= 0.9"),
        (["--n", "3000", "--k", "3", "--Q", "0.5"], "n = 3000"),
    ] {
        let mut a = vec!["coef"];
        a.extend_from_slice(&args);
        a.extend_from_slice(&["--method", "fit"]);
        assert_usage_error(&normfit(&a), needle);
    }
}

#[test]
fn generated_source_matches_the_engine_and_is_regenerated_exactly() {
    let fit = best();
    let val = validation();
    let pts: Vec<Material> = val.iter().map(|v| v.0.into()).collect();
    let pred = fit.eval(&pts).unwrap();
    for (&Material { n, k, q }, p) in pts.iter().zip(pred) {
        assert_eq!(
            generated::coef_best_full(n, k, q).to_bits(),
            p.to_bits(),
            "({n}, {k}, {q})"
        );
        assert_eq!(
            generated::coef(n, k, q).map(f64::to_bits),
            Some(p.to_bits())
        );
    }
    assert_eq!(generated::coef(1.5, 1.0, 0.5), None, "n < k + 1 is outside");
    let dir = temp_dir("best-rs");
    let out = dir.join("b.rs");
    let o = normfit(&[
        "codegen",
        "--fits",
        "fits/best_full.json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    common::golden(
        "fits/best_full.rs",
        &std::fs::read(out).unwrap(),
        "normfit codegen --fits fits/best_full.json",
    );
}
