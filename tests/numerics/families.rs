//! The integral families beyond the lobe: the GGX integrals against the independent scipy
//! reference (`scripts/reference_ggx.py`, `data/reference_ggx.csv`), `grid --family`, a family
//! fit's record, and every consumer computing its derived inputs from the family's parameters.

use crate::common::{assert_usage_error, normfit, s, stdout, temp_dir};
use normfit::family::{self, FamilyRef, Visibility};

#[test]
#[ignore = "slow tier: the README test command runs it (cargo test --release -- --include-ignored)"]
fn the_ggx_families_are_within_1e_6_of_the_independent_reference_wherever_it_converged() {
    let text = std::fs::read_to_string("data/reference_ggx.csv").unwrap();
    let mut checked = 0;
    let mut worst = 0.0f64;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f[7] != "1" {
            continue;
        }
        let fam = family::by_name(f[0]).unwrap();
        let vis = match f[1] {
            "schlick" => Visibility::Schlick,
            _ => Visibility::SmithCorrelated,
        };
        let r = FamilyRef::new(fam, Some(vis)).unwrap();
        let point: Vec<f64> = f[2..2 + fam.params.len()]
            .iter()
            .map(|v| v.parse().unwrap())
            .collect();
        let want: f64 = f[5].parse().unwrap();
        let got = r.values(&point).unwrap()[fam.output_index(f[4]).unwrap()];
        let d = (got.value - want).abs();
        assert!(d <= 1e-6, "{line}: normfit {got:?}");
        // The stated bound covers the difference (beyond the reference's own 1e-9).
        assert!(d <= got.err + 2e-9, "{line}: normfit {got:?}, off by {d:e}");
        worst = worst.max(d);
        checked += 1;
    }
    // Grazing NoV = 0.02 and roughness 0.05 are among them.
    assert!(text.contains("ggx-dfg,schlick,0.02,0.05,A"));
    assert!(checked >= 300, "{checked} converged reference values");
    assert!(worst < 1e-8, "largest difference {worst:e}");
}

#[test]
fn grid_family_writes_the_parameters_then_the_outputs_and_names_a_bad_level() {
    let o = normfit(&[
        "grid",
        "--family",
        "ggx-dfg",
        "--levels",
        "n_dot_v=0.5,1",
        "--levels",
        "roughness=0,0.5",
    ]);
    assert!(o.status.success(), "{o:?}");
    let text = stdout(&o);
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("n_dot_v,roughness,A,B"));
    // At roughness 0 the mirror reflects Schlick's Fresnel weight exactly: B = (1 - NoV)^5.
    assert_eq!(lines.next(), Some("0.5,0,0.96875,0.03125"));
    assert_eq!(text.lines().count(), 5);
    let o = normfit(&["grid", "--family", "ggx-dfg", "--levels", "n_dot_v=0"]);
    assert_usage_error(&o, "n_dot_v");
    assert!(String::from_utf8_lossy(&o.stderr).contains("0 < n_dot_v <= 1"));
    let o = normfit(&["grid", "--family", "ggx-dfg", "--levels", "k=1"]);
    assert_usage_error(&o, "levels");
    let o = normfit(&["grid", "--family", "beckmann"]);
    assert_usage_error(&o, "ggx-dfg");
    let o = normfit(&["grid", "--family", "ggx-dfg", "--n", "1,2"]);
    assert_usage_error(&o, "--levels");
    // The lobe's grid is the one it always was.
    let lobe = normfit(&[
        "grid", "--family", "lobe", "--n", "2,50", "--k", "1", "--q", "0.3",
    ]);
    let plain = normfit(&["grid", "--n", "2,50", "--k", "1", "--q", "0.3"]);
    assert_eq!(lobe.stdout, plain.stdout);
    let avg = stdout(&normfit(&[
        "grid",
        "--family",
        "ggx-albedo-avg",
        "--levels",
        "roughness=0",
    ]));
    assert_eq!(avg, "roughness,E_avg\n0,1\n");
}

/// A small fit of `target` over `features` on a small ggx-dfg grid, in `dir`.
fn small_fit(dir: &std::path::Path, target: &str) -> std::path::PathBuf {
    let data = dir.join("dfg.csv");
    if !data.exists() {
        let o = normfit(&[
            "grid",
            "--family",
            "ggx-dfg",
            "--derived",
            "--levels",
            "n_dot_v=0.05,0.2,0.5,0.8,1",
            "--levels",
            "roughness=0.1,0.4,0.7,1",
            "--out",
            s(&data),
        ]);
        assert!(o.status.success(), "{o:?}");
    }
    let out = dir.join(format!("{target}.json"));
    let o = normfit(&[
        "fit",
        "--data",
        s(&data),
        "--features",
        "n_dot_v,roughness,alpha",
        "--target",
        target,
        "--population-size",
        "300",
        "--generations",
        "6",
        "--function-set",
        "add,sub,mul,div,sqrt",
        "--random-state",
        "3",
        "--verbose",
        "0",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{o:?}");
    out
}

#[test]
fn a_family_fit_records_its_family_and_every_consumer_computes_its_derived_inputs() {
    let dir = temp_dir("family-fit");
    let a = small_fit(&dir, "A");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&a).unwrap()).unwrap();
    assert_eq!(v["family"]["name"], "ggx-dfg");
    assert_eq!(v["family"]["visibility"], "schlick");
    assert_eq!(v["domain"]["roughness"], serde_json::json!([0.1, 1.0]));
    // Predictions from a CSV of the parameters only equal those on the training data.
    let params = dir.join("params.csv");
    let grid = std::fs::read_to_string(dir.join("dfg.csv")).unwrap();
    let only: String = grid
        .lines()
        .map(|l| l.split(',').take(2).collect::<Vec<_>>().join(","))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(&params, only + "\n").unwrap();
    let full = stdout(&normfit(&["eval-program", "--fit", s(&a)]));
    let from_params = normfit(&["eval-program", "--fit", s(&a), "--data", s(&params)]);
    assert!(from_params.status.success(), "{from_params:?}");
    assert_eq!(stdout(&from_params), full);
    // A file with neither the input nor the parameters to compute it from is refused by name.
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "n_dot_v\n0.5\n").unwrap();
    let o = normfit(&["eval-program", "--fit", s(&a), "--data", s(&bad)]);
    assert_usage_error(&o, "roughness");
    // formula counts the derived inputs it reads beside its own operations.
    let f: serde_json::Value =
        serde_json::from_slice(&normfit(&["formula", "--fit", s(&a), "--json"]).stdout).unwrap();
    assert!(f["ops_inputs"].as_u64().unwrap() <= 1, "{f}");
    // The lobe's fit on a CSV of n, k, Q: its derived inputs a2 and s computed from them.
    let nkq = dir.join("nkq.csv");
    std::fs::write(&nkq, "n,k,Q\n50,3,0.3\n").unwrap();
    let o = normfit(&[
        "eval-program",
        "--fit",
        "fits/best_full.json",
        "--data",
        s(&nkq),
    ]);
    assert!(o.status.success(), "{o:?}");
    let c: f64 = stdout(&o).trim().parse().unwrap();
    assert!((c - 8.8487).abs() < 1e-3, "{c}");
}

#[test]
fn a_record_naming_an_unknown_family_or_an_input_outside_it_is_refused() {
    let dir = temp_dir("family-bad");
    let a = small_fit(&dir, "B");
    let text = std::fs::read_to_string(&a).unwrap();
    for (from, to, needle) in [
        ("\"name\": \"ggx-dfg\"", "\"name\": \"ggx-nope\"", "family"),
        ("\"target\": \"B\"", "\"target\": \"coef\"", "target"),
        // Every mention: the features, the columns and the program.
        ("alpha", "beta", "columns"),
    ] {
        assert!(text.contains(from), "{from}");
        let bad = dir.join("bad.json");
        std::fs::write(&bad, text.replace(from, to)).unwrap();
        let o = normfit(&["formula", "--fit", s(&bad)]);
        assert_usage_error(&o, needle);
    }
}

#[test]
#[ignore = "slow tier: the README test command runs it (cargo test --release -- --include-ignored)"]
fn family_code_validates_and_compiles_and_states_its_error_in_f64_and_f32() {
    let dir = temp_dir("family-code");
    let (a, b) = (small_fit(&dir, "A"), small_fit(&dir, "B"));
    for lang in ["wgsl", "glsl", "rust"] {
        let out = dir.join(format!("dfg.{lang}"));
        let o = normfit(&[
            "codegen",
            "--fits",
            s(&a),
            s(&b),
            "--lang",
            lang,
            "--out",
            s(&out),
        ]);
        assert!(o.status.success(), "{o:?}");
        let src = std::fs::read_to_string(&out).unwrap();
        // Named after the family and output, parameters first; F_AB in Bevy's shape.
        let signature = |f: &str| src.lines().find(|l| l.contains(f)).unwrap_or_default();
        assert!(signature("ggx_dfg_a(").contains("n_dot_v"), "{src}");
        assert!(signature("ggx_dfg_b(").contains("roughness"), "{src}");
        assert!(signature("F_AB(").contains("perceptual_roughness"), "{src}");
        match lang {
            "wgsl" => {
                assert!(src.contains("-> vec2<f32>"));
                crate::common::shaders::validate_wgsl(&src);
            }
            "glsl" => crate::common::shaders::validate_glsl(&src, "F_AB(0.5, 0.5), 0.0, 1.0"),
            _ => crate::common::assert_clippy_clean_crate(&dir, "dfg_code", &src),
        }
        // Each function states its error in f64 and as written in f32.
        let line = src
            .lines()
            .find(|l| l.contains("Largest |error|"))
            .unwrap()
            .to_string();
        let nums: Vec<f64> = line
            .split([':', ',', ' '])
            .filter_map(|w| w.parse::<f64>().ok())
            .collect();
        assert!(nums.len() >= 2, "{line}");
    }
    // A lobe fit and a family fit never share a file.
    let o = normfit(&[
        "codegen",
        "--fits",
        s(&a),
        "fits/paper_low.json",
        "--out",
        s(&dir.join("x.rs")),
    ]);
    assert_usage_error(&o, "family");
}

/// `normfit kulla-conty --e fits/albedo/e.json ARGS` (the committed E).
fn kulla_conty(args: &[&str]) -> std::process::Output {
    let mut all = vec!["kulla-conty", "--e", "fits/albedo/e.json"];
    all.extend(args);
    normfit(&all)
}

/// `normfit kulla-conty --e fits/albedo/e.json ARGS --json`, parsed.
fn furnace_json(args: &[&str]) -> serde_json::Value {
    let mut all = args.to_vec();
    all.push("--json");
    let o = kulla_conty(&all);
    assert!(o.status.success(), "{o:?}");
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn kulla_conty_furnace_of_the_committed_albedo_fits_is_measured_and_wrong_files_are_refused() {
    let v = furnace_json(&["--e-avg", "fits/albedo/e_avg.json", "--levels", "5"]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 25);
    // The worst row is the row farthest from 1, and the single scattering loses energy.
    let dev = |r: &serde_json::Value| (r["compensated"].as_f64().unwrap() - 1.0).abs();
    let worst = rows.iter().map(dev).fold(0.0, f64::max);
    assert_eq!(worst, dev(&v["worst"]));
    assert!(v["worst_loss"].as_f64().unwrap() > 0.3, "{v}");
    // Compensation brings the albedo closer to 1 than the single scattering everywhere it loses
    // more than the fits' error.
    for r in rows {
        let single = r["single"].as_f64().unwrap();
        if 1.0 - single > 0.1 {
            assert!(dev(r) < 1.0 - single, "{r}");
        }
    }
    // The committed E_avg is fitted to the committed E's own average (within 5e-4 of the
    // exact E_avg, its residuals weighted by the furnace's pass band), so the compensation built
    // from the two fits is within 0.5% of 1 at every one of the default 17 x 17 points (the
    // issue's white furnace; 4.5e-3 at worst; the pair before, E_avg fitted to the exact
    // integral: 1.37e-2).
    let v = furnace_json(&["--e-avg", "fits/albedo/e_avg.json"]);
    assert_eq!(v["rows"].as_array().unwrap().len(), 289);
    assert!(dev(&v["worst"]) < 5e-3, "{}", v["worst"]);
    // With E_avg the average of the fitted E, the furnace measures E alone: within 0.5% too.
    let v = furnace_json(&["--e-avg-of-e"]);
    assert_eq!(v["rows"].as_array().unwrap().len(), 289);
    assert!(dev(&v["worst"]) < 5e-3, "{}", v["worst"]);
    // One E_avg, not both, not neither.
    let o = kulla_conty(&["--e-avg", "fits/albedo/e_avg.json", "--e-avg-of-e"]);
    assert_usage_error(&o, "--e-avg-of-e");
    let o = kulla_conty(&[]);
    assert_usage_error(&o, "--e-avg");
    // The files swapped: each is named with the family it should be.
    let o = normfit(&[
        "kulla-conty",
        "--e",
        "fits/albedo/e_avg.json",
        "--e-avg",
        "fits/albedo/e.json",
    ]);
    assert_usage_error(&o, "ggx-albedo");
}

#[test]
fn kulla_conty_by_roughness_says_per_level_what_e_avg_would_pass_and_refuses_a_bad_tolerance() {
    let v = furnace_json(&["--e-avg", "fits/albedo/e_avg.json", "--levels", "5"]);
    assert_eq!(v["tolerance"].as_f64(), Some(5e-3));
    let levels = v["by_roughness"].as_array().unwrap();
    assert_eq!(levels.len(), 5);
    let rows = v["rows"].as_array().unwrap();
    let f = |x: &serde_json::Value, k: &str| x[k].as_f64().unwrap();
    for (i, l) in levels.iter().enumerate() {
        // Each level is the rows of its roughness, summarized.
        let mine = &rows[i * 5..(i + 1) * 5];
        assert!(
            mine.iter().all(|r| f(r, "roughness") == f(l, "roughness")),
            "{l}"
        );
        let worst = mine
            .iter()
            .map(|r| (f(r, "compensated") - 1.0).abs())
            .fold(0.0, f64::max);
        assert_eq!(worst, f(l, "worst"), "{l}");
        match l["pass"].as_array() {
            Some(b) => {
                let (lo, hi) = (b[0].as_f64().unwrap(), b[1].as_f64().unwrap());
                assert!((0.0..=hi).contains(&lo) && hi <= 1.0, "{l}");
                // The E_avg used passes the level exactly when it lies in the band.
                let inside = lo <= f(l, "e_avg") && f(l, "e_avg") <= hi;
                assert_eq!(inside, worst <= 5e-3, "{l}");
            }
            None => assert!(l["pass"].is_null() && worst > 5e-3, "{l}"),
        }
    }
    // The counts are the levels': within the tolerance, and with no band at all.
    let within = levels.iter().filter(|l| f(l, "worst") <= 5e-3).count();
    let without = levels.iter().filter(|l| l["pass"].is_null()).count();
    assert_eq!(v["levels_within"].as_u64(), Some(within as u64), "{v}");
    assert_eq!(
        v["levels_without_band"].as_u64(),
        Some(without as u64),
        "{v}"
    );
    assert_eq!(v["e_avg_fitted"].as_bool(), Some(true));
    // With E_avg the fitted E's average, every level is off by E's own error and no more.
    let v = furnace_json(&["--e-avg-of-e", "--levels", "5"]);
    assert_eq!(v["e_avg_fitted"].as_bool(), Some(false));
    for l in v["by_roughness"].as_array().unwrap() {
        assert_eq!(f(l, "e_avg"), f(l, "e_avg_of_e"), "{l}");
        assert!((f(l, "worst") - f(l, "e_error")).abs() < 1e-12, "{l}");
    }
    // The text form: one row per level, a band or "none" in its last two cells.
    let o = kulla_conty(&[
        "--e-avg",
        "fits/albedo/e_avg.json",
        "--levels",
        "5",
        "--by-roughness",
    ]);
    assert!(o.status.success(), "{o:?}");
    let text = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 7, "{text}");
    assert!(
        lines[0].contains(&format!(
            "within 5.00e-3 at {within} of 5 roughness levels, and at {without} no E_avg"
        )),
        "{text}"
    );
    assert_eq!(
        lines[1],
        "roughness,e_avg,e_avg_of_e,e_error,worst,pass_lo,pass_hi"
    );
    for (line, l) in lines[2..].iter().zip(levels) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), 7, "{line}");
        assert_eq!(cells[5] == "none", l["pass"].is_null(), "{line}");
    }
    for bad in ["0", "1", "-0.1", "nan", "inf"] {
        let o = kulla_conty(&["--e-avg-of-e", "--tolerance", bad]);
        assert_usage_error(&o, "tolerance");
    }
}

#[test]
#[ignore = "slow tier: the README test command runs it (cargo test --release -- --include-ignored)"]
fn an_e_avg_table_of_a_fitted_e_holds_its_average_as_the_furnace_integrates_it_within_the_distance_given()
 {
    let dir = temp_dir("average-of");
    let table = |extra: &[&str]| -> Vec<(f64, f64)> {
        let out = dir.join("t.csv");
        let mut args = vec![
            "grid",
            "--family",
            "ggx-albedo-avg",
            "--levels",
            "roughness=0.05,0.525,1",
            "--out",
            s(&out),
        ];
        args.extend(extra);
        let o = normfit(&args);
        assert!(o.status.success(), "{o:?}");
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.starts_with("roughness,E_avg\n"), "{text}");
        text.lines()
            .skip(1)
            .map(|l| {
                let (r, v) = l.split_once(',').unwrap();
                (r.parse().unwrap(), v.parse().unwrap())
            })
            .collect()
    };
    let exact = table(&[]);
    let of_e = table(&["--average-of", "fits/albedo/e.json"]);
    // The same averages kulla-conty --e-avg-of-e compensates with (its 3 levels: 0.05, 0.525, 1).
    let v = furnace_json(&["--e-avg-of-e", "--levels", "3"]);
    let levels = v["by_roughness"].as_array().unwrap();
    for ((r, a), l) in of_e.iter().zip(levels) {
        assert_eq!(Some(*r), l["roughness"].as_f64());
        assert!(
            (a - l["e_avg_of_e"].as_f64().unwrap()).abs() < 1e-15,
            "{r} {a} {l}"
        );
    }
    // The committed E's average strays from the exact E_avg by more than 1e-5 somewhere; held
    // within 1e-5 it is the nearest value within that distance.
    assert!(
        of_e.iter()
            .zip(&exact)
            .any(|(a, x)| (a.1 - x.1).abs() > 1e-5),
        "{of_e:?}"
    );
    let held = table(&["--average-of", "fits/albedo/e.json", "--within", "1e-5"]);
    for ((h, a), x) in held.iter().zip(&of_e).zip(&exact) {
        assert_eq!(h.1, a.1.clamp(x.1 - 1e-5, x.1 + 1e-5), "{h:?} {a:?} {x:?}");
    }
    // The committed training table of fits/albedo/e_avg.json is this command's output: its
    // first rows, recomputed.
    let committed = std::fs::read_to_string("data/grid_albedo_avg_of_e.csv").unwrap();
    let head: Vec<&str> = committed.lines().take(3).collect();
    let out = dir.join("c.csv");
    let o = normfit(&[
        "grid",
        "--family",
        "ggx-albedo-avg",
        "--levels",
        "roughness=0.05,0.060000000000000005",
        "--average-of",
        "fits/albedo/e.json",
        "--within",
        "5e-4",
        "--band-weights",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{o:?}");
    let again = std::fs::read_to_string(&out).unwrap();
    assert_eq!(again.lines().collect::<Vec<_>>(), head);
    // Refused, each with its parameter named.
    let bad = |args: &[&str], needle: &str| {
        let mut all = vec!["grid", "--levels", "roughness=0.5", "--out", "-"];
        all.extend(args);
        assert_usage_error(&normfit(&all), needle);
    };
    bad(
        &[
            "--family",
            "ggx-albedo-avg",
            "--average-of",
            "fits/albedo/e.json",
            "--detail",
        ],
        "detail",
    );
    bad(
        &[
            "--family",
            "ggx-albedo-avg",
            "--average-of",
            "fits/albedo/e.json",
            "--within",
            "0",
        ],
        "within",
    );
    bad(
        &["--family", "ggx-albedo-avg", "--within", "1e-3"],
        "--average-of",
    );
    bad(
        &[
            "--family",
            "ggx-albedo-avg",
            "--average-of",
            "fits/dfg/a.json",
        ],
        "family",
    );
    bad(
        &[
            "--family",
            "ggx-albedo-avg",
            "--average-of",
            "fits/albedo/e_avg.json",
        ],
        "family",
    );
    bad(
        &[
            "--family",
            "ggx-albedo-avg",
            "--visibility",
            "schlick",
            "--average-of",
            "fits/albedo/e.json",
        ],
        "visibility",
    );
    let o = normfit(&[
        "grid",
        "--family",
        "ggx-albedo-avg",
        "--levels",
        "roughness=0.01",
        "--average-of",
        "fits/albedo/e.json",
        "--out",
        "-",
    ]);
    assert_usage_error(&o, "outside");
    let o = normfit(&[
        "grid",
        "--family",
        "ggx-albedo",
        "--levels",
        "mu=0.5",
        "--levels",
        "roughness=0.5",
        "--average-of",
        "fits/albedo/e.json",
        "--out",
        "-",
    ]);
    assert_usage_error(&o, "average-of");
}

#[test]
#[ignore = "slow tier: the README test command runs it (cargo test --release -- --include-ignored)"]
fn the_committed_dfg_code_is_what_codegen_writes_from_the_committed_fits() {
    let dir = temp_dir("family-golden");
    for ext in ["wgsl", "glsl", "rs"] {
        let out = dir.join(format!("dfg.{ext}"));
        let lang = if ext == "rs" { "rust" } else { ext };
        let o = normfit(&[
            "codegen",
            "--fits",
            "fits/dfg/a.json",
            "fits/dfg/b.json",
            "--lang",
            lang,
            "--out",
            s(&out),
        ]);
        assert!(o.status.success(), "{o:?}");
        crate::common::golden(
            &format!("fits/dfg/dfg.{ext}"),
            &std::fs::read(&out).unwrap(),
            &format!("normfit codegen --fits fits/dfg/a.json fits/dfg/b.json --lang {lang}"),
        );
    }
}

#[test]
#[ignore = "slow tier: the README test command runs it (cargo test --release -- --include-ignored)"]
fn the_committed_albedo_fits_generate_valid_code_that_names_its_worst_point_with_one_coordinate_per_parameter()
 {
    let dir = temp_dir("albedo-code");
    for (fit, name, args) in [
        ("fits/albedo/e.json", "ggx_albedo_e", "0.5, 0.5"),
        ("fits/albedo/e_avg.json", "ggx_albedo_avg_e_avg", "0.5"),
    ] {
        let params = args.split(", ").count();
        for lang in ["wgsl", "glsl", "rust"] {
            let out = dir.join(format!("{name}.{lang}"));
            let o = normfit(&["codegen", "--fits", fit, "--lang", lang, "--out", s(&out)]);
            assert!(o.status.success(), "{o:?}");
            let src = std::fs::read_to_string(&out).unwrap();
            match lang {
                "wgsl" => crate::common::shaders::validate_wgsl(&src),
                "glsl" => crate::common::shaders::validate_glsl(
                    &src,
                    &format!("{name}({args}), 0.0, 0.0, 1.0"),
                ),
                _ => crate::common::assert_clippy_clean_crate(&dir, name, &src),
            }
            // The stated worst point has as many coordinates as the function has parameters,
            // each a number: E_avg's is "(at 0.7625)", not "(at 0.7625, NaN)".
            let line = src.lines().find(|l| l.contains("Largest |error|")).unwrap();
            let at = line.rsplit("(at ").next().unwrap().trim_end_matches(").");
            let coords: Vec<&str> = at.split(", ").collect();
            assert_eq!(coords.len(), params, "{line}");
            assert!(
                coords
                    .iter()
                    .all(|c| c.parse::<f64>().is_ok_and(f64::is_finite)),
                "{line}"
            );
            assert!(!src.contains("NaN"), "{src}");
        }
    }
}

#[test]
fn the_committed_dfg_code_stays_finite_at_the_closed_corners_of_its_parameters() {
    // NoV = roughness = 0 makes alpha / (alpha + NoV) a 0 / 0 in f32; the generated code floors
    // the divisor, so F_AB is finite there and at every other corner and underflowing input.
    let dir = temp_dir("family-corners");
    let mut src = std::fs::read_to_string("fits/dfg/dfg.rs").unwrap();
    src.push_str(
        r#"
fn main() {
    let v = [0.0f32, 1e-45, 1e-20, 0.02, 0.5, 1.0];
    for &nov in &v {
        for &r in &v {
            let ab = F_AB(r, nov);
            // F_AB inlines both formulas over inputs it computes once: the same bits.
            let same = ab[0].to_bits() == ggx_dfg_a(nov, r).to_bits()
                && ab[1].to_bits() == ggx_dfg_b(nov, r).to_bits();
            println!("{nov} {r} {} {} {same}", ab[0], ab[1]);
        }
    }
}
"#,
    );
    let main = dir.join("corners.rs");
    std::fs::write(&main, &src).unwrap();
    let exe = dir.join("corners");
    let o = std::process::Command::new("rustc")
        .args(["--edition", "2021", "-O", "-o"])
        .arg(&exe)
        .arg(&main)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = std::process::Command::new(&exe).output().unwrap();
    assert!(o.status.success());
    let out = String::from_utf8(o.stdout).unwrap();
    assert_eq!(out.lines().count(), 36);
    for line in out.lines() {
        let w: Vec<&str> = line.split(' ').collect();
        let (a, b): (f32, f32) = (w[2].parse().unwrap(), w[3].parse().unwrap());
        assert!(
            a.is_finite() && b.is_finite(),
            "not finite at NoV, roughness: {line}"
        );
        assert_eq!(
            w[4], "true",
            "F_AB differs from ggx_dfg_a, ggx_dfg_b: {line}"
        );
    }
}

#[test]
fn generated_family_functions_compute_an_input_another_reads_once_and_count_what_they_write() {
    // The committed code is what codegen writes (the golden test above); read it per function.
    let src = std::fs::read_to_string("fits/dfg/dfg.wgsl").unwrap();
    for (fit, name) in [
        ("fits/dfg/a.json", "ggx_dfg_a"),
        ("fits/dfg/b.json", "ggx_dfg_b"),
    ] {
        let start = src.find(&format!("fn {name}(")).unwrap();
        let body = &src[start..start + src[start..].find("\n}").unwrap()];
        // alpha_share reads alpha and the fifth power reads 1 - NoV: each is written once.
        assert_eq!(body.matches("roughness * roughness").count(), 1, "{body}");
        assert_eq!(body.matches("1.0 - n_dot_v").count(), 1, "{body}");
        assert!(body.contains("alpha / max("), "{body}");
        // The comment's count is the formula's and its inputs' (formula --json), and the
        // inputs' part is the statements written: one operation each, two for the floored
        // division.
        let o = normfit(&["formula", "--fit", fit, "--json"]);
        assert!(o.status.success(), "{o:?}");
        let js: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let (ops, inputs) = (
            js["ops"].as_u64().unwrap(),
            js["ops_inputs"].as_u64().unwrap(),
        );
        let lets = body
            .lines()
            .filter(|l| l.trim_start().starts_with("let "))
            .count() as u64;
        assert_eq!(inputs, lets + 1, "{body}");
        let comment = format!(
            "// {} operations ({ops} in the formula, {inputs} for its derived inputs).",
            ops + inputs
        );
        assert!(src.contains(&comment), "{comment}");
    }
    // F_AB computes the inputs both read once: its count is the two formulas' and 8.
    let ops = |fit: &str| {
        let o = normfit(&["formula", "--fit", fit, "--json"]);
        let js: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        js["ops"].as_u64().unwrap()
    };
    let both = ops("fits/dfg/a.json") + ops("fits/dfg/b.json");
    let start = src.find("fn F_AB(").unwrap();
    let body = &src[start..];
    assert_eq!(body.matches("roughness * roughness").count(), 1, "{body}");
    assert!(src.contains(&format!(
        "F_AB: {} operations\n// ({both} in the two formulas, 8 for the derived inputs they share)",
        both + 8
    )));
}

#[test]
fn f_ab_states_its_domain_both_errors_and_what_happens_outside_and_scene_flags_name_the_fits_family()
 {
    let src = std::fs::read_to_string("fits/dfg/dfg.rs").unwrap();
    let head = &src[..src.find("pub fn F_AB(").unwrap()];
    let doc: Vec<&str> = head
        .lines()
        .rev()
        .skip_while(|l| l.starts_with("#["))
        .take_while(|l| l.starts_with("//"))
        .collect();
    let doc = doc.into_iter().rev().collect::<Vec<_>>().join("\n");
    assert!(doc.contains("// Domain: n_dot_v in ["), "{doc}");
    for out in ["A", "B"] {
        assert!(
            doc.contains(&format!(
                "// {out}: largest |error| against the exact integral there"
            )),
            "{doc}"
        );
    }
    assert!(doc.contains("Outside the domain"), "{doc}");
    // codegen --help names every kind of output.
    let help = stdout(&normfit(&["codegen", "--help"]));
    for kind in [
        "coef_<stem>",
        "--scene",
        "--sampling",
        "<family>_<output>",
        "F_AB",
        "--max-ops",
    ] {
        assert!(help.contains(kind), "{kind} not in codegen --help");
    }
    // A scene with a family's fits: the message says what --scene serves and what the fit is.
    let o = normfit(&[
        "codegen",
        "--fits",
        "fits/dfg/a.json",
        "--scene",
        "data/scene_sampling.json",
        "--out",
        "-",
    ]);
    assert_usage_error(
        &o,
        "--scene: serves the lobe's fits; fits/dfg/a.json is a ggx-dfg",
    );
}
