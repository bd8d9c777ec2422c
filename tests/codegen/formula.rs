//! `normfit formula`: the paper's fits simplified to at most 30 and 26 operations,
//! within 1e-10 of their programs on the grid and on random domain points; the JSON keys; a
//! formula that differs from its program is an error unless allowed.

use crate::common;
use common::*;
use std::path::Path;

fn formula_json(fit: &str) -> serde_json::Value {
    let o = normfit(&["formula", "--fit", fit, "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn the_paper_fits_simplify_to_short_formulas_that_agree_with_their_programs() {
    for (fit, most, grid_rows) in [
        ("fits/paper_high.json", 30, 225),
        ("fits/paper_low.json", 26, 160),
    ] {
        let v = formula_json(fit);
        let ops = v["ops"].as_u64().unwrap();
        assert!(ops <= most, "{fit}: {ops} operations");
        assert!(v["ops_program"].as_u64().unwrap() > ops);
        let diff = v["max_rel_diff"].as_f64().unwrap();
        assert!(diff <= 1e-10, "{fit}: {diff}");
        // The grid's rows and 10^4 random domain points.
        assert!(v["points"].as_u64().unwrap() >= 10_000 + grid_rows);
        for key in [
            "infix",
            "latex",
            "ops",
            "ops_program",
            "max_rel_diff",
            "points",
        ] {
            assert!(!v[key].is_null(), "{key}");
        }
        assert!(v["latex"].as_str().unwrap().contains("\\frac"));
        assert!(!v["infix"].as_str().unwrap().contains("pdiv"));
    }
}

#[test]
fn the_text_output_puts_the_formula_first() {
    let o = normfit(&["formula", "--fit", "fits/best_full.json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    let first = text.lines().next().unwrap();
    assert!(first.contains("a2") && first.contains('s') && !first.contains("ops"));
    assert!(text.contains("ops: 13 (program: 15)"), "{text}");
    let o = normfit(&[
        "formula",
        "--fit",
        "fits/best_full.json",
        "--format",
        "latex",
    ]);
    assert!(String::from_utf8(o.stdout).unwrap().starts_with("\\frac"));
}

#[test]
fn a_formula_that_differs_from_its_program_is_an_error_unless_allowed() {
    // (n + 1e10) - 1e10 is n exactly in the formula but n rounded to 1e10's ulp in the program.
    let dir = temp_dir("formula-diff");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("fits/paper_low.json").unwrap()).unwrap();
    common::set_program(&mut v, "sub(add(Q, 10000000000.0), 10000000000.0)");
    v["data"] = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/grid_low.csv")
        .to_str()
        .unwrap()
        .into();
    let fit = dir.join("cancel.json");
    std::fs::write(&fit, serde_json::to_string(&v).unwrap()).unwrap();
    let o = normfit(&["formula", "--fit", fit.to_str().unwrap()]);
    assert_usage_error(&o, "--allow-diff");
    let o = normfit(&["formula", "--fit", fit.to_str().unwrap(), "--allow-diff"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8(o.stdout).unwrap().starts_with("Q\n"));
}

/// A CSV of generic data (no lobe, no family): columns `names`, target `t = x0^2 / x1 + 0.5`.
fn generic_data(dir: &Path, names: [&str; 2]) -> std::path::PathBuf {
    let mut text = format!("{},{},t\n", names[0], names[1]);
    for i in 0..60 {
        let (a, b) = (0.05 * i as f64, 1.0 + 0.03 * i as f64);
        text += &format!("{a},{b},{}\n", a * a / b + 0.5);
    }
    let p = dir.join(format!("{}.csv", names[0]));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_record_of_generic_data_has_a_formula_in_infix_and_latex_and_a_front_without_a_domain_error() {
    let dir = temp_dir("formula_generic");
    // The user's own column names, and the Python package's X0, X1.
    for names in [["speed", "mass"], ["X0", "X1"]] {
        let data = generic_data(&dir, names);
        let rec = dir.join(format!("{}.json", names[0]));
        let o = normfit(&[
            "fit",
            "--data",
            s(&data),
            "--target",
            "t",
            "--preset",
            "front",
            "--generations",
            "5",
            "--population-size",
            "100",
            "--random-state",
            "1",
            "--out",
            s(&rec),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v = formula_json(s(&rec));
        let infix = v["infix"].as_str().unwrap();
        assert!(
            infix.contains(names[0]) || infix.contains(names[1]),
            "{infix}"
        );
        assert!(!v["latex"].as_str().unwrap().is_empty());
        assert!(v["max_rel_diff"].as_f64().unwrap() <= 1e-9);
        // The training rows and random points of each feature's recorded range.
        assert!(v["points"].as_u64().unwrap() > 60, "{v}");
        let o = normfit(&["formula", "--fit", s(&rec), "--format", "latex"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let o = normfit(&["formula", "--fit", s(&rec), "--front", "--json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let f: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(f["measure"], "none");
        assert!(
            f["rows"]
                .as_array()
                .unwrap()
                .iter()
                .all(|r| r["domain_error"].is_null())
        );
    }
}
