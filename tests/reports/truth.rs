//! What the user reads is true: reports and generated code stay inside each fit's domain, the
//! paper's own sections appear only when asked, and scenes are checked against each fit's whole
//! domain and served by the fit that is best there.

use crate::common;
use common::*;
use normfit::record::Fit;
use std::path::{Path, PathBuf};

/// A fit (`pop` x `gens`, seed 1) on the grid of `n`, `k`, `q`, as `<name>_fit.json` in `dir`.
fn grid_fit(dir: &Path, name: &str, [n, k, q]: [&str; 3], (pop, gens): (&str, &str)) -> PathBuf {
    let grid = dir.join(format!("{name}.csv"));
    let o = normfit(&["grid", "--n", n, "--k", k, "--q", q, "--out", s(&grid)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fit = dir.join(format!("{name}_fit.json"));
    let o = normfit(&[
        "fit",
        "--data",
        s(&grid),
        "--population-size",
        pop,
        "--generations",
        gens,
        "--random-state",
        "1",
        "--verbose",
        "0",
        "--out",
        s(&fit),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    fit
}

/// A fit on a custom grid: k in 1..3, Q in 0.3..0.6.
fn custom_fit(dir: &Path) -> PathBuf {
    let levels = [
        "1,2,3,5,10,20,50,100,200,500,1000",
        "1,2,3",
        "0.3,0.4,0.5,0.6",
    ];
    grid_fit(dir, "custom", levels, ("200", "10"))
}

#[test]
fn a_custom_domain_report_and_its_code_mention_nothing_outside_the_domain() {
    let dir = temp_dir("truth-custom");
    let fit = custom_fit(&dir);
    let out = dir.join("report");
    let o = normfit(&["report", "--fits", s(&fit), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for absent in [
        "k = 4",
        "k = 5",
        "Fig. 9",
        "Q = 0.1",
        "Q = 0.2",
        "Q = 0.7",
        "Q = 0.8",
        "Q = 0.9",
        "## Table 1",
        "Stiff and extreme",
        "## Engines",
        "check_gplearn",
    ] {
        assert!(!md.contains(absent), "report mentions '{absent}'");
    }
    // Fig. 9 is the paper's point k = 5: with no fit there it is left out, unless asked for,
    // and then the report says why the fit is absent.
    let paper = dir.join("paper");
    let o = normfit(&["report", "--fits", s(&fit), "--out", s(&paper), "--paper"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let with_paper = std::fs::read_to_string(paper.join("report.md")).unwrap();
    assert!(with_paper.contains("`custom_fit` is not in Fig. 9"));
    // Table 2 and the heat map hold the fit's own k and Q only.
    let t2 = std::fs::read_to_string(out.join("table2_custom_fit.csv")).unwrap();
    for line in t2.lines().skip(1) {
        let f: Vec<f64> = line
            .split(',')
            .take(2)
            .map(|v| v.parse().unwrap())
            .collect();
        assert!((0.3 - 1e-12..=0.6 + 1e-12).contains(&f[0]), "{line}");
        assert!((1.0..=3.0).contains(&f[1]), "{line}");
    }
    assert_eq!(t2.lines().count(), 1 + 4 * 3);
    // Generated code states its energy error over the fit's own cells: its whole domain, whose
    // n start at 1 (below k + 1), as its "Domain" line says.
    let rs = dir.join("custom.rs");
    let o = normfit(&["codegen", "--fits", s(&fit), "--out", s(&rs)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let src = std::fs::read_to_string(&rs).unwrap();
    assert!(
        src.contains("k = 1, 2, 3; Q = 0.3, 0.4, 0.5, 0.6; integer n in [1, 1000]"),
        "{src}"
    );
    assert!(
        src.contains("Domain (training ranges): n in [1, 1000]"),
        "{src}"
    );
    assert!(!src.contains("k = 1..5"), "{src}");
}

#[test]
fn the_model_samples_only_inside_the_domain() {
    let dir = temp_dir("truth-model");
    let fit = Fit::load(&custom_fit(&dir)).unwrap();
    let opts = normfit::report::Options {
        gplearn_check: None,
        engines: None,
        ..Default::default()
    };
    let r = normfit::report::model::build(vec![fit], &opts, &|_| {}).unwrap();
    let f = &r.fits[0];
    assert!(r.table1.is_none() && r.stability.is_none() && r.engines.is_none());
    assert_eq!(f.heat_map.k, [1.0, 2.0, 3.0]);
    assert_eq!(f.heat_map.q, [0.3, 0.4, 0.5, 0.6]);
    // Every heat-map cell has training rows: no NaN painted as an error.
    assert!(f.heat_map.values.iter().flatten().all(|v| v.is_finite()));
    assert_eq!(f.residual_panels.len(), 3);
    assert!(
        f.edges
            .iter()
            .all(|e| e.k <= 3.0 && e.q >= 0.3 && e.q <= 0.6)
    );
    assert_eq!(r.fig9.len(), 1);
    assert_eq!(r.fig9_absent.len(), 1);
    // The white furnace at the domain's centre: phong at normal incidence is 1 with the exact
    // coefficient.
    let phong = &r.furnace[0];
    let exact = phong
        .curves
        .iter()
        .find(|c| c.label.starts_with("exact"))
        .unwrap();
    assert!((exact.points[0].1 - 1.0).abs() < 1e-10);
}

#[test]
fn the_paper_sections_appear_with_paper_and_a_quick_report_says_so() {
    let dir = temp_dir("truth-paper");
    let o = normfit(&[
        "report",
        "--fits",
        "fits/paper_low.json",
        "--out",
        s(&dir),
        "--paper",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("## Table 1") && md.contains("Stiff and extreme"));
    assert!(!md.contains("A quick run"));
    let out = dir.join("quick");
    let o = normfit(&["reproduce", "--quick", "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.lines().take(8).any(|l| l.contains("A quick run")),
        "{md}"
    );
}

/// Runs codegen on `scene` with `fits`, returning the output.
fn codegen(dir: &Path, scene: &str, fits: &[&str], extra: &[&str]) -> std::process::Output {
    let path = dir.join("scene.json");
    std::fs::write(&path, scene).unwrap();
    let out = dir.join("scene.rs");
    let mut args = vec!["codegen", "--fits"];
    args.extend_from_slice(fits);
    args.extend_from_slice(&["--scene", s(&path), "--out", s(&out)]);
    args.extend_from_slice(extra);
    normfit(&args)
}

#[test]
fn scene_materials_are_checked_against_each_fits_whole_domain() {
    let dir = temp_dir("truth-scene");
    // best_full requires n >= k + 1: n = 3 at k = 3 is outside, as `coef --method fit` says.
    let o = codegen(
        &dir,
        r#"{"materials": [{"name": "tight", "n": 3, "k": 3, "Q": 0.6}]}"#,
        &["fits/best_full.json"],
        &[],
    );
    assert_usage_error(&o, "material 'tight'");
    assert_usage_error(&o, "n = 3 but n >= k + 1");
    // A textured range whose smallest n is below its largest k + 1.
    let o = codegen(
        &dir,
        r#"{"textured": [{"name": "paint", "n": [4, 100], "k": [1, 4], "Q": 0.6}]}"#,
        &["fits/best_full.json"],
        &[],
    );
    assert_usage_error(&o, "n >= k + 1 (= 5 at k = 4)");
    // n = 2000 is outside both paper fits, and Q = 0.6 is in none of their gaps.
    let o = codegen(
        &dir,
        r#"{"materials": [{"name": "far", "n": 2000, "k": 3, "Q": 0.6}]}"#,
        &["fits/paper_low.json", "fits/paper_high.json"],
        &[],
    );
    assert_usage_error(&o, "n = 2000 but n <= 1000");
    assert!(!String::from_utf8_lossy(&o.stderr).contains("gap"));
    // Q = 0.45 lies in the gap.
    let o = codegen(
        &dir,
        r#"{"materials": [{"name": "mid", "n": 50, "k": 3, "Q": 0.45}]}"#,
        &["fits/paper_low.json", "fits/paper_high.json"],
        &[],
    );
    assert_usage_error(&o, "Q = 0.45 lies in the gap 0.4 < Q < 0.5");
    // Unknown fields, in fixed and in textured materials.
    for scene in [
        r#"{"materials": [{"name": "x", "n": 50, "k": 3, "Q": 0.6, "roughness": 0.2}]}"#,
        r#"{"textured": [{"name": "x", "n": [5, 50], "k": 3, "Q": 0.6, "roughness": 0.2}]}"#,
    ] {
        let o = codegen(&dir, scene, &["fits/paper_high.json"], &[]);
        assert_usage_error(&o, "unknown field 'roughness'");
    }
    // A blinn-brdf material is not served by a fit of the paper's coefficient.
    let o = codegen(
        &dir,
        r#"{"materials": [{"name": "plain", "n": 50, "k": 3, "Q": 0.6, "use": "blinn-brdf"}]}"#,
        &["fits/paper_high.json"],
        &[],
    );
    assert_usage_error(&o, "needs the blinn-brdf");
}

#[test]
fn the_fit_with_the_lowest_error_serves_a_material_whatever_the_order() {
    let dir = temp_dir("truth-choice");
    let scene = r#"{"materials": [{"name": "steel", "n": 120, "k": 3, "Q": 0.6}]}"#;
    let mut outputs = Vec::new();
    for fits in [
        ["fits/paper_high.json", "fits/best_full.json"],
        ["fits/best_full.json", "fits/paper_high.json"],
    ] {
        let o = codegen(&dir, scene, &fits, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outputs.push(std::fs::read_to_string(dir.join("scene.rs")).unwrap());
    }
    let pick = |src: &str| -> String {
        let line = src.lines().find(|l| l.contains("Served by")).unwrap();
        line.split('`').nth(1).unwrap().to_string()
    };
    assert_eq!(pick(&outputs[0]), pick(&outputs[1]));
    // The chosen one really has the lower error at the material, computed here.
    let exact = normfit::integral::coef(120.0, 3.0, 0.6).unwrap().coef;
    let err = |name: &str| {
        let f = Fit::load(&root().join(format!("fits/{name}.json"))).unwrap();
        (f.eval(&[(120.0, 3.0, 0.6).into()]).unwrap()[0] / exact - 1.0).abs()
    };
    let best = if err("best_full") < err("paper_high") {
        "best_full"
    } else {
        "paper_high"
    };
    assert_eq!(pick(&outputs[0]), best);
    assert!(outputs[0].contains("the lowest energy error"));
}

#[test]
fn fixed_exact_puts_the_exact_coefficient_in_the_constant() {
    let dir = temp_dir("truth-exact");
    let scene = r#"{"materials": [{"name": "steel", "n": 120, "k": 3, "Q": 0.6}]}"#;
    let o = codegen(
        &dir,
        scene,
        &["fits/paper_high.json"],
        &["--fixed", "exact"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let src = std::fs::read_to_string(dir.join("scene.rs")).unwrap();
    let line = src
        .lines()
        .find(|l| l.starts_with("pub const STEEL_COEF"))
        .unwrap();
    let v: f64 = line
        .split('=')
        .nth(1)
        .unwrap()
        .trim()
        .trim_end_matches(';')
        .trim_end_matches("_f64")
        .parse()
        .unwrap();
    let exact = normfit::integral::coef(120.0, 3.0, 0.6).unwrap().coef;
    assert_eq!(v, exact);
    assert!(src.contains("holds the exact coefficient"));
    assert!(src.contains("relative error of the fit"));
    let o = normfit(&["help", "codegen"]);
    assert!(stdout(&o).contains("Fields of a material"));
}

#[test]
fn a_blinn_brdf_grid_is_refitted_and_emitted_with_its_use() {
    let dir = temp_dir("truth-blinn");
    let grid = dir.join("blinn.csv");
    let o = normfit(&[
        "grid",
        "--range",
        "high",
        "--use",
        "blinn-brdf",
        "--out",
        s(&grid),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&grid).unwrap();
    assert!(text.starts_with("n,k,Q,coef_blinn\n"));
    // Its values are the Blinn BRDF's coefficient.
    let row: Vec<f64> = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    let c = normfit::integral::coef_for(
        row[0],
        row[1],
        row[2],
        normfit::integral::Normalization::BlinnBrdf,
    )
    .unwrap();
    assert_eq!(row[3], c.coef);
    let fit = dir.join("blinn_fit.json");
    let o = normfit(&[
        "fit",
        "--data",
        s(&grid),
        "--population-size",
        "300",
        "--generations",
        "20",
        "--random-state",
        "2",
        "--verbose",
        "0",
        "--out",
        s(&fit),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = normfit::record::FitRecord::load(&fit).unwrap();
    assert_eq!(
        rec.normalization,
        normfit::integral::Normalization::BlinnBrdf
    );
    assert!(
        std::fs::read_to_string(&fit)
            .unwrap()
            .contains("\"use\": \"blinn-brdf\"")
    );
    let out = dir.join("report");
    let o = normfit(&["report", "--fits", s(&fit), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("(blinn-brdf normalization)"));
    let rs = dir.join("blinn.rs");
    let o = normfit(&["codegen", "--fits", s(&fit), "--out", s(&rs)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let src = std::fs::read_to_string(&rs).unwrap();
    assert!(src.contains("normalizes the plain BRDF f = c F(theta_h)"));
    // coef --fit refuses to serve a Phong lobe from it.
    let o = normfit(&[
        "coef",
        "--fit",
        s(&fit),
        "--n",
        "50",
        "--k",
        "3",
        "--Q",
        "0.6",
    ]);
    assert_usage_error(&o, "blinn-brdf");
    let o = normfit(&[
        "coef",
        "--fit",
        s(&fit),
        "--n",
        "50",
        "--k",
        "3",
        "--Q",
        "0.6",
        "--use",
        "blinn-brdf",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A new user's refit: n in [1, 2000], k in 1..8, Q on levels 0.05, 0.10, ..., 0.30.
fn wide_fit(dir: &Path) -> PathBuf {
    let levels = [
        "1,2,3,5,10,20,50,100,200,500,1000,1500,2000",
        "1,2,3,4,5,6,7,8",
        "0.05,0.1,0.15,0.2,0.25,0.3",
    ];
    grid_fit(dir, "wide", levels, ("100", "5"))
}

#[test]
fn a_report_covers_the_fits_whole_n_range_every_q_level_and_every_k() {
    let dir = temp_dir("truth-wide");
    let fit = wide_fit(&dir);
    let out = dir.join("report");
    let o = normfit(&["report", "--fits", s(&fit), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table: Vec<Vec<String>> = std::fs::read_to_string(out.join("table2_wide_fit.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    let mut qs: Vec<String> = table.iter().map(|r| r[0].clone()).collect();
    qs.dedup();
    let mut ks: Vec<String> = table.iter().map(|r| r[1].clone()).collect();
    ks.sort();
    ks.dedup();
    // Its own Q levels, the edge 0.05 included, and all of its degrees.
    assert_eq!(qs, ["0.05", "0.1", "0.15", "0.2", "0.25", "0.3"]);
    assert_eq!(ks.len(), 8, "{ks:?}");
    // The energy error is maximized up to n = 2000, as the text says.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("integer n in [k+1, 2000]"),
        "{}",
        &md[..md.len().min(3000)]
    );
    assert!(!md.contains("[k+1, 1000]"));
    // The heat map's rows are the data's own levels.
    let model = normfit::report::model::build(
        vec![Fit::load(&fit).unwrap()],
        &normfit::report::model::Options::default(),
        &|_| {},
    )
    .unwrap();
    assert_eq!(model.fits[0].heat_map.q, [0.05, 0.1, 0.15, 0.2, 0.25, 0.3]);
    assert_eq!(model.fits[0].residual_panels.len(), 8);
    // The generated doc comment says the same domain, not two.
    let rs = dir.join("wide.rs");
    let o = normfit(&["codegen", "--fits", s(&fit), "--out", s(&rs)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let src = std::fs::read_to_string(&rs).unwrap();
    // The code's figure is over the whole domain (n from 1, as the data's); Table 2 above keeps
    // the paper's n >= k + 1 and the report says the domain-wide figure beside it.
    assert!(src.contains("integer n in [1, 2000]"), "{src}");
    assert!(
        md.contains("Over the whole domain ("),
        "{}",
        &md[..md.len().min(3000)]
    );
    assert!(!src.contains("1000]"), "{src}");
}

#[test]
fn renamed_columns_fit_with_feature_names_is_accepted_by_every_consumer() {
    let dir = temp_dir("truth-renamed");
    let text = std::fs::read_to_string(root().join("data/grid_low.csv")).unwrap();
    let renamed = text.replacen("n,k,Q,coef", "N,K,q,coef", 1);
    assert_ne!(renamed, text);
    let data = dir.join("renamed.csv");
    std::fs::write(&data, renamed).unwrap();
    let fit = dir.join("renamed_fit.json");
    let o = normfit(&[
        "fit",
        "--data",
        s(&data),
        "--feature-names",
        "n,k,Q",
        "--population-size",
        "100",
        "--generations",
        "3",
        "--random-state",
        "2",
        "--verbose",
        "0",
        "--out",
        s(&fit),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&fit).unwrap()).unwrap();
    assert_eq!(rec["columns"], serde_json::json!(["N", "K", "q"]));
    assert_eq!(rec["n_minus_k_min"], serde_json::json!(-4.0));
    let rs = dir.join("r.rs");
    for args in [
        vec!["report", "--fits", s(&fit), "--out", s(&dir)],
        vec!["codegen", "--fits", s(&fit), "--out", s(&rs)],
        vec!["score", "--fit", s(&fit)],
        vec![
            "coef",
            "--n",
            "50",
            "--k",
            "2",
            "--Q",
            "0.3",
            "--fit",
            s(&fit),
        ],
        vec!["formula", "--fit", s(&fit), "--allow-diff"],
    ] {
        let o = normfit(&args);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // The Q domain check reads the column behind Q: a renamed Q outside (0, 1) is refused.
    let bad = std::fs::read_to_string(&data)
        .unwrap()
        .replace(",0.1,", ",1.5,");
    std::fs::write(dir.join("bad.csv"), bad).unwrap();
    let o = normfit(&[
        "fit",
        "--data",
        s(&dir.join("bad.csv")),
        "--feature-names",
        "n,k,Q",
        "--generations",
        "1",
        "--out",
        s(&dir.join("bad.json")),
    ]);
    assert_usage_error(&o, "column 'q'");
}

#[test]
fn the_dispatcher_serves_the_most_accurate_covering_fit_whatever_the_order() {
    let dir = temp_dir("truth-dispatch");
    let mut outputs = Vec::new();
    for order in [
        ["fits/paper_low.json", "fits/best_full.json"],
        ["fits/best_full.json", "fits/paper_low.json"],
    ] {
        let out = dir.join("d.rs");
        let o = normfit(&["codegen", "--fits", order[0], order[1], "--out", s(&out)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let src = std::fs::read_to_string(&out).unwrap();
        let body = src.split("pub fn coef(n: f64").nth(1).unwrap().to_string();
        let first = body.find("coef_best_full(").unwrap() < body.find("coef_paper_low(").unwrap();
        outputs.push(first);
    }
    // best_full's max energy error over its domain is far below paper_low's: it comes first.
    assert_eq!(outputs, [true, true]);
}

#[test]
fn generated_code_names_the_record_by_a_relative_path_never_an_absolute_one() {
    let dir = temp_dir("truth-paths");
    let abs = root().join("fits/paper_low.json");
    let out = dir.join("p.rs");
    let o = normfit(&["codegen", "--fits", s(&abs), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let src = std::fs::read_to_string(&out).unwrap();
    assert!(!src.contains(s(&root())), "an absolute path in: {src}");
    assert!(src.contains("`fits/paper_low.json`"));
}

#[test]
fn a_summary_says_how_many_generations_ran_where_max_time_stopped_the_run() {
    let dir = temp_dir("truth-ran");
    let fit = dir.join("short.json");
    let o = normfit(&[
        "fit",
        "--data",
        "data/grid_low.csv",
        "--population-size",
        "2000",
        "--generations",
        "100000",
        "--max-time",
        "0.5",
        "--random-state",
        "1",
        "--verbose",
        "0",
        "--out",
        s(&fit),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let f = Fit::load(&fit).unwrap();
    assert!(f.record.generations_run < 100000);
    let text = f.generations_text();
    assert!(
        text.contains(&format!(
            "{} of 100000 generations (stopped by max_time)",
            f.record.generations_run
        )),
        "{text}"
    );
    let out = dir.join("report");
    let o = normfit(&["report", "--fits", s(&fit), "--out", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains(&text), "{md}");
    assert!(!md.contains("100000 generations;"));
}

#[test]
fn the_engines_table_takes_the_scripts_medians_for_an_even_number_of_seeds() {
    // fits/measurements/compare_engines.json holds 8 seeds per group: numpy's median is the mean of the two
    // middle runs, and the report's medians must be the script's own.
    let path = std::path::PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fits/measurements/compare_engines.json"
    ));
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let opts = normfit::report::Options {
        paper: true,
        gplearn_check: None,
        renders: None,
        srbench: None,
        engines: Some(path),
        ..Default::default()
    };
    let fit = Fit::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fits/paper_low.json"
    )))
    .unwrap();
    let r = normfit::report::model::build(vec![fit], &opts, &|_| {}).unwrap();
    let groups = &r.engines.as_ref().unwrap().groups;
    let theirs = file["groups"].as_array().unwrap();
    assert!(
        groups.iter().any(|g| g.runs % 2 == 0),
        "no even group to test"
    );
    let mut matched = 0;
    for g in groups.iter().filter(|g| g.engine != "best_full") {
        let want = theirs
            .iter()
            .filter(|t| {
                t["engine"] == g.engine.as_str()
                    && t["threads"].as_u64() == Some(g.threads)
                    && t["runs"].as_u64() == Some(g.runs as u64)
            })
            .map(|t| t["val_max_energy_error"].as_f64().unwrap())
            .any(|v| ((v - g.val_err) / v).abs() < 1e-12);
        assert!(
            want,
            "{} {} {}: {}",
            g.engine, g.threads, g.budget, g.val_err
        );
        matched += 1;
    }
    assert!(matched >= 30, "{matched}");
}

#[test]
fn the_stated_energy_error_covers_the_whole_stated_domain_below_k_plus_one_and_holds_on_fresh_points()
 {
    let dir = temp_dir("truth-below-k1");
    // A domain whose n starts below k + 1 (and below k): n in [1.02, 300], k in [1, 4].
    let train = dir.join("train.csv");
    let o = normfit(&[
        "grid",
        "--random",
        "300",
        "--seed",
        "1",
        "--n",
        "1.02,300",
        "--k",
        "1,4",
        "--q",
        "0.1,0.9",
        "--derived",
        "--out",
        s(&train),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fit = dir.join("low_n.json");
    let o = normfit(&[
        "fit",
        "--data",
        s(&train),
        "--features",
        "k,a2,s",
        "--target",
        "coef",
        "--preset",
        "fast",
        "--generations",
        "3",
        "--population-size",
        "300",
        "--random-state",
        "1",
        "--out",
        s(&fit),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rs = dir.join("low_n.rs");
    let o = normfit(&["codegen", "--fits", s(&fit), "--out", s(&rs)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let src = std::fs::read_to_string(&rs).unwrap();
    // The measured n start where the domain does, not at k + 1.
    let line = src
        .lines()
        .find(|l| l.contains("its ends and the integers between"))
        .unwrap_or_else(|| panic!("{src}"));
    assert!(!line.contains("k+1"), "{line}");
    let stated: f64 = line.rsplit(": ").next().unwrap().trim().parse().unwrap();
    // Fresh points of the whole domain, n below k + 1 among them.
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&fit).unwrap()).unwrap();
    let range = |c: &str| {
        let r = &rec["domain"][c];
        format!("{},{}", r[0].as_f64().unwrap(), r[1].as_f64().unwrap())
    };
    let fresh = dir.join("fresh.csv");
    let o = normfit(&[
        "grid",
        "--random",
        "2000",
        "--seed",
        "9",
        "--n",
        &range("n"),
        "--k",
        &range("k"),
        "--q",
        &range("Q"),
        "--derived",
        "--out",
        s(&fresh),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = normfit(&["eval-program", "--fit", s(&fit), "--data", s(&fresh)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let pred: Vec<f64> = stdout(&o).lines().map(|l| l.parse().unwrap()).collect();
    let text = std::fs::read_to_string(&fresh).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (jn, jk, jc) = (
        head.iter().position(|h| *h == "n").unwrap(),
        head.iter().position(|h| *h == "k").unwrap(),
        head.iter().position(|h| *h == "coef").unwrap(),
    );
    let (mut worst, mut below) = (0.0f64, 0);
    for (l, p) in lines.zip(&pred) {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        below += usize::from(v[jn] < v[jk] + 1.0);
        worst = worst.max((p / v[jc] - 1.0).abs());
    }
    assert!(below > 100, "{below} fresh points below k + 1");
    // The statement rounds to four decimals.
    assert!(
        worst <= stated + 5e-5,
        "fresh points reach {worst}, the code states {stated}"
    );
}
