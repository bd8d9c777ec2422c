//! What the user reads is true: reports and generated code stay inside each fit's domain, the
//! paper's own sections appear only when asked, and scenes are checked against each fit's whole
//! domain and served by the fit that is best there.

mod common;
use common::*;
use normfit::record::Fit;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// A fit on a custom grid: k in 1..3, Q in 0.3..0.6.
fn custom_fit(dir: &Path) -> PathBuf {
    let grid = dir.join("custom.csv");
    let o = normfit(&[
        "grid",
        "--n",
        "1,2,3,5,10,20,50,100,200,500,1000",
        "--k",
        "1,2,3",
        "--q",
        "0.3,0.4,0.5,0.6",
        "--out",
        s(&grid),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let fit = dir.join("custom_fit.json");
    let o = normfit(&[
        "fit",
        "--data",
        s(&grid),
        "--population-size",
        "200",
        "--generations",
        "10",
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
    // Generated code states its energy error over the fit's own cells.
    let rs = dir.join("custom.rs");
    let o = normfit(&["codegen", "--fits", s(&fit), "--out", s(&rs)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let src = std::fs::read_to_string(&rs).unwrap();
    assert!(
        src.contains("k = 1, 2, 3; Q = 0.3, 0.4, 0.5, 0.6; integer n in [k+1, 1000]"),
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
        (f.eval(&[(120.0, 3.0, 0.6)]).unwrap()[0] / exact - 1.0).abs()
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
