//! `normfit report`, `sweep` and `reproduce` from the outside, against independent references.

use crate::common;
use common::*;
use std::collections::HashMap;
use std::path::Path;

fn csv_map(path: &Path, value_col: &str) -> HashMap<(String, String), f64> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let h = rdr.headers().unwrap().clone();
    let j = h.iter().position(|x| x == value_col).unwrap();
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            let q: f64 = r[0].parse().unwrap();
            let k: f64 = r[1].parse().unwrap();
            (
                (format!("{q}"), format!("{k}")),
                r[j].parse().unwrap_or(f64::NAN),
            )
        })
        .collect()
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|_| panic!("{} missing", path.display()));
    assert!(
        bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{} is not a PNG",
        path.display()
    );
    assert!(
        bytes.len() > 10_000,
        "{} is suspiciously small",
        path.display()
    );
}

#[test]
fn report_has_every_section_and_matches_independent_tables() {
    let dir = temp_dir("report");
    let o = normfit(&[
        "report",
        "--fits",
        "fits/paper_low.json",
        "fits/paper_high.json",
        "--out",
        dir.to_str().unwrap(),
        "--paper",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for section in [
        "## Summary",
        "## Table 2: `paper_low`",
        "## Table 2: `paper_high`",
        "## Table 1",
        "## Residuals",
        "Fig. 9",
        "## Error against run time",
        "## Stability",
        "### Each fit at the edges of its domain",
        "0.99977",
        "0.99999",
    ] {
        assert!(md.contains(section), "report.md lacks {section}");
    }
    for png in [
        "residuals_paper_low.png",
        "heatmap_paper_high.png",
        "fig9.png",
        "error_vs_time_paper_low.png",
        "error_vs_time.png",
    ] {
        assert_png(&dir.join(png));
    }
    // Table 1 against scripts/reference_tables.py: within 0.05 percentage points.
    let ours = csv_map(&dir.join("table1.csv"), "computed_percent");
    let reference = csv_map(Path::new("data/reference_table1.csv"), "percent");
    assert_eq!(ours.len(), 45);
    for (key, r) in &reference {
        let v = ours[key];
        assert!((v - r).abs() <= 0.05, "Table 1 {key:?}: {v} vs {r}");
    }
    // Table 2, the paper's formula, against the same script: within 5e-4; and the published
    // values beside it.
    let reference = csv_map(
        Path::new("data/reference_table2_paper.csv"),
        "paper_formula",
    );
    for fit in ["paper_low", "paper_high"] {
        let path = dir.join(format!("table2_{fit}.csv"));
        let mut rdr = csv::Reader::from_path(&path).unwrap();
        assert_eq!(
            rdr.headers().unwrap(),
            vec!["Q", "k", "published", "paper_formula", "fit"]
        );
        let pf = csv_map(&path, "paper_formula");
        let fitv = csv_map(&path, "fit");
        let published = csv_map(&path, "published");
        assert_eq!(pf.len(), if fit == "paper_low" { 20 } else { 25 });
        for (key, v) in &pf {
            assert!(
                (v - reference[key]).abs() <= 5e-4,
                "{fit} {key:?}: {v} vs {}",
                reference[key]
            );
            // The decoded formula reproduces the published table (NOTES.md: within 5e-3).
            assert!((v - published[key]).abs() <= 5e-3, "{fit} {key:?}");
            assert!(fitv[key].is_finite() && fitv[key] >= 0.0);
        }
    }
    // The summary's R^2 is what the programs earn, equal to the fits' reported r2.
    let mut rdr = csv::Reader::from_path(dir.join("summary.csv")).unwrap();
    for rec in rdr.records() {
        let rec = rec.unwrap();
        let fit: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(format!("fits/{}.json", &rec[0])).unwrap(),
        )
        .unwrap();
        let r2: f64 = rec[2].parse().unwrap();
        assert!((r2 - fit["r2"].as_f64().unwrap()).abs() <= 1e-9);
    }
}

#[test]
fn report_rejects_bad_fits_and_outputs() {
    let dir = temp_dir("report-bad");
    let broken = dir.join("broken.json");
    std::fs::write(&broken, "{ not json").unwrap();
    let o = normfit(&[
        "report",
        "--fits",
        broken.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_usage_error(&o, "broken.json");
    let partial = dir.join("partial.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string("fits/paper_low.json").unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("domain");
    std::fs::write(&partial, v.to_string()).unwrap();
    let o = normfit(&[
        "report",
        "--fits",
        partial.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_usage_error(&o, "domain");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let o = normfit(&[
        "report",
        "--fits",
        "fits/paper_low.json",
        "--out",
        file.to_str().unwrap(),
    ]);
    assert_usage_error(&o, "a-file");
    let o = normfit(&[
        "report",
        "--fits",
        "fits/paper_low.json",
        "--out",
        "/proc/normfit-no",
    ]);
    assert_usage_error(&o, "/proc/normfit-no");
    let o = normfit(&["reproduce", "--quick", "--out", file.to_str().unwrap()]);
    assert_usage_error(&o, "a-file");
}

#[test]
fn sweep_and_quick_reproduce_write_their_files() {
    let dir = temp_dir("sweep");
    let o = normfit(&[
        "sweep",
        "--data",
        "data/grid_low.csv",
        "--population-size",
        "50,100",
        "--generations",
        "5",
        "--seeds",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 4);
    assert!(dir.join("sweep_p100_g5_s1.json").exists());

    let out = temp_dir("reproduce");
    let o = normfit(&["reproduce", "--quick", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "paper_low.json",
        "paper_high.json",
        "report.md",
        "table1.csv",
        "seeds_low.csv",
        "fig9.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    assert!(out.join("data/grid_low.csv").exists());
    // The quick grids are the committed ones.
    assert_eq!(
        std::fs::read(out.join("data/grid_high.csv")).unwrap(),
        std::fs::read("data/grid_high.csv").unwrap()
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("seed 1"), "progress on stderr: {err}");
}

#[test]
#[ignore = "slow tier: the README test command runs it (cargo test --release -- --include-ignored)"]
fn a_family_report_draws_each_fits_front_beside_the_published_approximation() {
    let dir = temp_dir("report-front");
    let o = normfit(&["report", "--fits", "fits/dfg/b.json", "--out", s(&dir)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let rec = normfit::record::FitRecord::load(Path::new("fits/dfg/b.json")).unwrap();
    let fronts = v["fronts"].as_array().unwrap();
    assert_eq!(fronts.len(), 1);
    let members = fronts[0]["members"].as_array().unwrap();
    assert_eq!(members.len(), rec.front.unwrap().len());
    let ops: Vec<u64> = members.iter().map(|m| m[0].as_u64().unwrap()).collect();
    assert!(ops.windows(2).all(|w| w[0] <= w[1]), "{ops:?}");
    // Measured, not copied: every error finite, and the largest member far better than the
    // smallest (a constant).
    let err: Vec<f64> = members.iter().map(|m| m[1].as_f64().unwrap()).collect();
    assert!(err.iter().all(|e| e.is_finite() && *e > 0.0), "{err:?}");
    assert!(err[err.len() - 1] < 0.1 * err[0], "{err:?}");
    assert_png(&dir.join("front.png"));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains("![error against operations](front.png)"),
        "{md}"
    );
}
