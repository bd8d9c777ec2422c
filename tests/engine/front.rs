//! The error-against-operations front (`--preset front`, issue 45): NSGA-II's record, the front
//! as a table (`formula --front`), the most accurate member within a budget (`codegen
//! --max-ops`), and their refusals.

use crate::common;
use common::*;
use normfit::record::FitRecord;
use std::path::{Path, PathBuf};

/// A short front fit of the lobe's coefficient ([`crate::beyond_gplearn::fit`]).
fn front_fit(dir: &Path) -> (PathBuf, FitRecord) {
    let out = dir.join("front.json");
    let rec = crate::beyond_gplearn::fit(&out, "2", &["--preset", "front"]);
    (out, rec)
}

#[test]
fn a_front_fit_records_every_member_by_operations_non_dominated_and_returns_one_of_them() {
    let dir = temp_dir("front-record");
    let (_, rec) = front_fit(&dir);
    assert!(rec.settings.nsga2);
    let front = rec.front.as_ref().expect("a front");
    assert!(front.len() >= 3, "{} members", front.len());
    for w in front.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        // Smaller first, and every larger member better by the front's measure (the polish's
        // largest residual).
        assert!(a.ops.unwrap() < b.ops.unwrap(), "{a:?} {b:?}");
        assert!(
            a.max_residual.unwrap() > b.max_residual.unwrap(),
            "{a:?} {b:?}"
        );
    }
    for m in front {
        let p = normfit::gp::Program::parse(&m.program, Some(&rec.features)).unwrap();
        assert_eq!(m.ops, Some(p.ops()), "{}", m.program);
    }
    assert!(
        front.iter().any(|m| m.program == rec.program),
        "the record's program is a front member: {}",
        rec.program
    );
}

#[test]
fn formula_front_tabulates_each_member_with_its_largest_error_over_the_domain() {
    let dir = temp_dir("front-formula");
    let (path, rec) = front_fit(&dir);
    let o = normfit(&["formula", "--fit", s(&path), "--front", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let front = rec.front.unwrap();
    assert_eq!(rows.len(), front.len());
    assert_eq!(v["measure"], "energy_error");
    assert!(v["points"].as_u64().unwrap() > 0);
    for (r, m) in rows.iter().zip(&front) {
        assert_eq!(r["ops"].as_u64(), m.ops.map(|o| o as u64));
        assert_eq!(r["program"].as_str(), Some(m.program.as_str()));
        let e = r["domain_error"].as_f64().unwrap();
        assert!(e.is_finite() && e >= 0.0, "{r}");
    }
    // The text table: a header and one line per member.
    let t = normfit(&["formula", "--fit", s(&path), "--front"]);
    assert!(t.status.success());
    assert_eq!(
        stdout(&t).lines().count(),
        front.len() + 2,
        "{}",
        stdout(&t)
    );
}

#[test]
fn codegen_max_ops_serves_the_most_accurate_member_within_the_budget_and_says_so() {
    let dir = temp_dir("front-codegen");
    let (path, rec) = front_fit(&dir);
    let front = rec.front.unwrap();
    let ops: Vec<usize> = front.iter().map(|m| m.ops.unwrap()).collect();
    // A budget between two members: the smaller of them serves.
    let k = ops.len() / 2;
    let budget = ops[k + 1] - 1;
    let o = normfit(&[
        "codegen",
        "--fits",
        s(&path),
        "--max-ops",
        &budget.to_string(),
        "--out",
        "-",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let src = stdout(&o);
    assert!(
        src.contains(&format!(
            "of the fit's {} front members within {budget} operations (codegen --max-ops): this one has {} as evaluated",
            front.len(),
            ops[k]
        )),
        "{src}"
    );
    // Its program, as the record's front holds it, is the one generated.
    let p = normfit::gp::Program::parse(&front[k].program, Some(&rec.features)).unwrap();
    let line: String = p.to_gplearn(Some(&rec.features)).chars().take(40).collect();
    assert!(src.contains(&line), "{line} not in {src}");
    // Below the smallest member, and a record without a front: refused, naming what.
    let below = (ops[0] as i64 - 1).max(0).to_string();
    if ops[0] > 0 {
        let o = normfit(&[
            "codegen",
            "--fits",
            s(&path),
            "--max-ops",
            &below,
            "--out",
            "-",
        ]);
        assert_usage_error(&o, "max_ops");
    }
    let o = normfit(&[
        "codegen",
        "--fits",
        "fits/paper_low.json",
        "--max-ops",
        "10",
        "--out",
        "-",
    ]);
    assert_usage_error(&o, "front");
    let o = normfit(&["formula", "--fit", "fits/paper_low.json", "--front"]);
    assert_usage_error(&o, "front");
}

#[test]
fn fit_max_ops_keeps_the_whole_front_and_records_the_most_accurate_member_within_the_budget() {
    let dir = temp_dir("front-fit-max-ops");
    let (_, whole) = front_fit(&dir);
    let front = whole.front.unwrap();
    let ops: Vec<usize> = front.iter().map(|m| m.ops.unwrap()).collect();
    let k = ops.len() / 2;
    let budget = (ops[k + 1] - 1).to_string();
    let out = dir.join("narrowed.json");
    let rec = crate::beyond_gplearn::fit(&out, "1", &["--preset", "front", "--max-ops", &budget]);
    // The same search (same seed, any thread count), its front whole, its program member k.
    assert_eq!(rec.front.as_ref().unwrap(), &front);
    assert_eq!(rec.program, front[k].program);
    assert_eq!(rec.raw_fitness, front[k].raw_fitness);
    assert!(rec.polish.is_none());
    if ops[0] > 0 {
        let o = normfit(&[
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
            "--preset",
            "front",
            "--max-ops",
            &(ops[0] - 1).to_string(),
            "--verbose",
            "0",
            "--out",
            s(&dir.join("none.json")),
        ]);
        // Known only once the front is: the fit's notes come first, the refusal last.
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        let last = err.trim_end().lines().last().unwrap_or("");
        assert!(
            last.contains("max_ops") && last.contains("smallest member"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        assert!(!dir.join("none.json").exists());
    }
}
