//! The lobe's importance sampler: the exact library sampler against an independent inverse CDF
//! (`scripts/reference_sampling.py`), `normfit sample`, and chi-square tests of every sampler
//! normfit ships (the library's, the generated Rust, the f32 evaluation of the shader code).

mod common;

use normfit::furnace::Use;
use normfit::sampling::Sampler;

#[test]
fn the_inverse_cdf_agrees_with_an_independent_inversion_to_1e_9_in_theta() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/reference_sampling.csv"
    ))
    .unwrap();
    let mut rows = 0;
    let mut worst = 0.0f64;
    let mut cache: Option<((f64, f64, f64), Sampler)> = None;
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let (n, k, q, u, theta, theta_max) = (v[0], v[1], v[2], v[3], v[4], v[5]);
        let s = match &cache {
            Some((key, s)) if *key == (n, k, q) => s,
            _ => {
                cache = Some(((n, k, q), Sampler::new(n, k, q, Use::Phong).unwrap()));
                &cache.as_ref().unwrap().1
            }
        };
        assert!(
            (s.theta_max() - theta_max).abs() <= 1e-14 * theta_max,
            "{line}"
        );
        let got = s.inverse_cdf(u);
        let d = (got - theta).abs();
        assert!(d <= 1e-9, "{line}: theta {got} (difference {d:e})");
        worst = worst.max(d);
        rows += 1;
    }
    assert!(rows >= 10_000, "{rows} rows");
    eprintln!("{rows} points, largest difference in theta {worst:e}");
}

/// Rows of `data/reference_extremes.csv` (`scripts/reference_extremes.py`, mpmath alone).
fn extremes() -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/reference_extremes.csv"
    ))
    .unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap()
}

#[test]
fn the_coefficient_is_exact_to_1e_12_at_the_extremes_of_n_and_q() {
    let mut checked = 0;
    for r in extremes().iter().filter(|r| r[0] == "coef") {
        let (n, k, q, want) = (num(&r[1]), num(&r[2]), num(&r[3]), num(&r[5]));
        let c = normfit::integral::coef(n, k, q).unwrap();
        let rel = (c.coef - want).abs() / want;
        assert!(
            rel <= 1e-12,
            "n {n} k {k} Q {q}: coef {} against {want} ({rel:e})",
            c.coef
        );
        // The stated bound holds and is not inflated by a subnormal Int.
        assert!(
            c.coef_err >= (c.coef - want).abs() && c.coef_err <= 1e-11 * want,
            "{r:?}"
        );
        checked += 1;
    }
    assert!(checked >= 8);
}

#[test]
fn the_sampler_is_exact_monotone_and_positive_up_to_u_1_minus_2_pow_53() {
    let rows = extremes();
    let mut checked = 0;
    let mut worst_theta = 0.0f64;
    let mut worst_pdf = 0.0f64;
    for r in rows.iter().filter(|r| r[0] == "sample") {
        let (n, k, q, u) = (num(&r[1]), num(&r[2]), num(&r[3]), num(&r[4]));
        let (theta, theta_max, pdf) = (num(&r[5]), num(&r[6]), num(&r[7]));
        let s = Sampler::new(n, k, q, Use::Phong).unwrap();
        let got = s.sample(u, 0.25);
        let d = (got.theta - theta).abs() / theta_max;
        assert!(d <= 1e-9, "{r:?}: theta {} ({d:e} of theta_max)", got.theta);
        assert!(got.pdf > 0.0, "{r:?}: pdf 0 at u < 1");
        let rel = (got.pdf - pdf).abs() / pdf;
        assert!(
            rel <= 1e-6,
            "{r:?}: pdf {} against {pdf} ({rel:e})",
            got.pdf
        );
        worst_theta = worst_theta.max(d);
        worst_pdf = worst_pdf.max(rel);
        checked += 1;
    }
    assert!(checked >= 50, "{checked}");
    eprintln!(
        "{checked} roots: theta within {worst_theta:e} of theta_max, pdf within {worst_pdf:e}"
    );
    // Monotone in u over a grid that crowds both ends, at every material of the file.
    let mut mats: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter(|r| r[0] == "sample")
        .map(|r| (num(&r[1]), num(&r[2]), num(&r[3])))
        .collect();
    mats.dedup();
    let mut us: Vec<f64> = (1..=53).map(|i| 0.5f64.powi(i)).collect();
    us.extend((1..=53).map(|i| 1.0 - 0.5f64.powi(i)));
    us.extend((1..1000).map(|i| i as f64 / 1000.0));
    us.sort_by(f64::total_cmp);
    for (n, k, q) in mats {
        let s = Sampler::new(n, k, q, Use::Phong).unwrap();
        let mut last = 0.0;
        for &u in &us {
            let t = s.sample(u, 0.5);
            assert!(
                t.theta >= last,
                "({n}, {k}, {q}): theta({u}) = {} < {last}",
                t.theta
            );
            assert!(t.pdf > 0.0, "({n}, {k}, {q}): pdf 0 at u = {u}");
            last = t.theta;
        }
    }
}

use common::chi2;
use normfit::codegen::{MaterialSampler, Scene, SceneMaterial};
use normfit::lobe::Lobe;
use rand::{Rng as _, SeedableRng as _};
use std::path::Path;

/// The generated Rust of `data/scene_sampling.json` (`fits/sampling.rs`, a golden file checked
/// byte for byte below).
#[allow(dead_code)]
mod generated {
    include!("../fits/sampling.rs");
}

/// The pdf a sampler claims, of cos(theta).
type Claimed<'a> = Box<dyn Fn(f64) -> f64 + 'a>;
type SampleFn = Box<dyn Fn(&[f64], f64, f64) -> ([f64; 3], f64) + Sync>;
type PdfFn = Box<dyn Fn(&[f64], f64) -> f64 + Sync>;

/// The generated sampler and pdf of a material of the scene, called with its ranges' values.
fn generated_sampler(name: &str) -> (SampleFn, PdfFn) {
    macro_rules! fixed {
        ($s:ident, $p:ident) => {
            (
                Box::new(|_: &[f64], u1, u2| generated::$s(u1, u2)) as SampleFn,
                Box::new(|_: &[f64], c| generated::$p(c)) as PdfFn,
            )
        };
    }
    match name {
        "narrow_phong" => fixed!(narrow_phong_sample, narrow_phong_pdf),
        "narrow_micro" => fixed!(narrow_micro_sample, narrow_micro_pdf),
        "mid_phong" => fixed!(mid_phong_sample, mid_phong_pdf),
        "real_k_micro" => fixed!(real_k_micro_sample, real_k_micro_pdf),
        "wide_phong" => fixed!(wide_phong_sample, wide_phong_pdf),
        "cosine_micro" => fixed!(cosine_micro_sample, cosine_micro_pdf),
        "wide_real_phong" => fixed!(wide_real_phong_sample, wide_real_phong_pdf),
        "stiff_phong" => fixed!(stiff_phong_sample, stiff_phong_pdf),
        "half_k_micro" => fixed!(half_k_micro_sample, half_k_micro_pdf),
        "real_phong" => fixed!(real_phong_sample, real_phong_pdf),
        "sharp_micro" => fixed!(sharp_micro_sample, sharp_micro_pdf),
        "equal_phong" => fixed!(equal_phong_sample, equal_phong_pdf),
        "car_paint" => (
            Box::new(|p: &[f64], u1, u2| generated::car_paint_sample(p[0], p[1], u1, u2)),
            Box::new(|p: &[f64], c| generated::car_paint_pdf(p[0], p[1], c)),
        ),
        "brushed" => (
            Box::new(|p: &[f64], u1, u2| generated::brushed_sample(p[0], p[1], p[2], u1, u2)),
            Box::new(|p: &[f64], c| generated::brushed_pdf(p[0], p[1], p[2], c)),
        ),
        other => panic!("no generated sampler for {other}"),
    }
}

fn scene() -> Scene {
    Scene::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/scene_sampling.json"
    )))
    .unwrap()
}

/// A material, a point of it, and its ranges' values there (the generated function's arguments).
type Case = (SceneMaterial, (f64, f64, f64), Vec<f64>);

/// The material points tested: each fixed material, and two random points of each textured one.
fn cases(scene: &Scene) -> Vec<Case> {
    let mut out = Vec::new();
    for m in &scene.materials {
        let p = (m.n.bounds().0, m.k.bounds().0, m.q.bounds().0);
        out.push((m.clone(), p, vec![]));
    }
    for m in &scene.textured {
        for p in m.random_points(2, 7) {
            let args: Vec<f64> = [(m.n, p.n), (m.k, p.k), (m.q, p.q)]
                .iter()
                .filter(|(r, _)| r.fixed().is_none())
                .map(|&(_, v)| v)
                .collect();
            out.push((m.clone(), (p.n, p.k, p.q), args));
        }
    }
    out
}

const SAMPLES: usize = 100_000;

fn uniforms(seed: u64) -> Vec<(f64, f64)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..SAMPLES).map(|_| (rng.random(), rng.random())).collect()
}

#[test]
fn every_sampler_passes_the_chi_square_test_at_every_material() {
    let scene = scene();
    let cases = cases(&scene);
    assert!(cases.len() >= 12);
    // The family: three samplers at every material point.
    let alpha = chi2::sidak(0.01, 3 * cases.len());
    let kinds = ["library exact", "generated Rust", "f32 kernel"];
    let results: Vec<(String, chi2::Outcome)> = std::thread::scope(|s| {
        let jobs: Vec<_> = cases
            .iter()
            .enumerate()
            .map(|(ci, (m, p, args))| {
                s.spawn(move || {
                    let cos_max = Lobe::new(p.0, p.1, p.2).unwrap().upper().cos();
                    let exact = normfit::sampling::Sampler::new(p.0, p.1, p.2, m.use_).unwrap();
                    let kern = MaterialSampler::new(m).unwrap();
                    let (gen_sample, gen_pdf) = generated_sampler(&m.ident);
                    let us = uniforms(1000 + ci as u64);
                    let mut out = Vec::new();
                    for kind in kinds {
                        let (dirs, pdf): (Vec<[f64; 3]>, Claimed) = match kind {
                            "library exact" => (
                                us.iter().map(|&(a, b)| exact.sample(a, b).dir).collect(),
                                Box::new(|c| exact.pdf(c)),
                            ),
                            "generated Rust" => (
                                us.iter().map(|&(a, b)| gen_sample(args, a, b).0).collect(),
                                Box::new(|c| gen_pdf(args, c)),
                            ),
                            _ => (
                                us.iter()
                                    .map(|&(a, b)| kern.sample_in::<f32>(args, a, b).0)
                                    .collect(),
                                Box::new(|c| kern.pdf_in::<f32>(args, c)),
                            ),
                        };
                        // f32 resolves cos(theta) to 6e-8: a cap narrower than 1e-4 in cos(theta)
                        // (here only n = 1e6) is a few ulps wide, and its f32 `_pdf(cos_theta)`
                        // is not a density there; its comment says so (tested below).
                        if kind == "f32 kernel" && 1.0 - cos_max < 1e-4 {
                            continue;
                        }
                        let o = chi2::test(&dirs, &pdf, cos_max, 40, 12, 1e-5);
                        out.push((format!("{kind} / {} at {p:?}", m.ident), o));
                    }
                    out
                })
            })
            .collect();
        jobs.into_iter().flat_map(|j| j.join().unwrap()).collect()
    });
    let mut failed = Vec::new();
    for (what, o) in &results {
        if o.p_value < alpha || (o.integral - 1.0).abs() > 1e-3 {
            failed.push(format!("{what}: {o:?}"));
        }
    }
    assert!(
        failed.is_empty(),
        "alpha {alpha:.2e}:\n{}",
        failed.join("\n")
    );
    assert_eq!(results.len(), 3 * cases.len() - 1);
}

/// A sampler of the cosine-weighted hemisphere: its directions, its pdf cos(theta) / pi.
fn cosine_hemisphere(u1: f64, u2: f64) -> [f64; 3] {
    let r = u1.sqrt();
    let phi = 2.0 * std::f64::consts::PI * u2;
    [r * phi.cos(), r * phi.sin(), (1.0 - u1).max(0.0).sqrt()]
}

#[test]
fn a_sampler_with_a_wrong_pdf_fails_the_same_test() {
    let (n, k, q) = (50.0, 3.0, 0.5);
    let exact = normfit::sampling::Sampler::new(n, k, q, Use::Phong).unwrap();
    let cos_max = exact.theta_max().cos();
    let us = uniforms(5);
    let lobe: Vec<[f64; 3]> = us.iter().map(|&(a, b)| exact.sample(a, b).dir).collect();
    let hemi: Vec<[f64; 3]> = us.iter().map(|&(a, b)| cosine_hemisphere(a, b)).collect();
    let alpha = chi2::sidak(0.01, 1);
    // The right pair passes.
    let ok = chi2::test(&lobe, &|c| exact.pdf(c), cos_max, 40, 12, 1e-5);
    assert!(
        ok.p_value > alpha && (ok.integral - 1.0).abs() < 1e-3,
        "{ok:?}"
    );
    // The lobe's samples claiming the cosine-weighted hemisphere's pdf.
    let cosine_pdf = |c: f64| c.max(0.0) / std::f64::consts::PI;
    let a = chi2::test(&lobe, &cosine_pdf, 0.0, 40, 12, 1e-5);
    assert!(a.p_value < alpha, "{a:?}");
    // The cosine-weighted hemisphere's samples claiming the lobe's pdf.
    let b = chi2::test(&hemi, &|c| exact.pdf(c), cos_max, 40, 12, 1e-5);
    assert!(b.p_value < alpha, "{b:?}");
    // The lobe's samples claiming the Blinn-Phong lobe's density (n + 2) / (2 pi) cos^(n+1),
    // the lobe the paper approximates (equal at x_Q, close elsewhere).
    let bp = |c: f64| (n + 2.0) / (2.0 * std::f64::consts::PI) * c.max(0.0).powf(n + 1.0);
    let c = chi2::test(&lobe, &bp, cos_max, 40, 12, 1e-5);
    assert!(c.p_value < alpha, "{c:?}");
    // A pdf 1% too large fails the normalization check.
    let d = chi2::test(&lobe, &|c| 1.01 * exact.pdf(c), cos_max, 40, 12, 1e-5);
    assert!((d.integral - 1.0).abs() > 1e-3, "{d:?}");
}

fn codegen_sampling(lang: &str, out: &Path) -> std::process::Output {
    common::normfit(&[
        "codegen",
        "--fits",
        "fits/best_full.json",
        "--scene",
        "data/scene_sampling.json",
        "--fixed",
        "exact",
        "--sampling",
        "--lang",
        lang,
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn committed_sampling_source_is_regenerated_formatted_and_clippy_clean() {
    let dir = common::temp_dir("sampling-rust");
    let lib = dir.join("samplers.rs");
    let o = codegen_sampling("rust", &lib);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let src = std::fs::read_to_string(&lib).unwrap();
    common::golden(
        "fits/sampling.rs",
        src.as_bytes(),
        "normfit codegen --scene data/scene_sampling.json --sampling",
    );
    let fmt = std::process::Command::new("rustfmt")
        .args(["--edition", "2024", "--check", "fits/sampling.rs"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("rustfmt is part of the toolchain");
    assert!(
        fmt.status.success(),
        "{}",
        String::from_utf8_lossy(&fmt.stdout)
    );
    // Every material gets its sampler and pdf; the microfacet ones the reflected pdf.
    for m in scene().materials.iter().chain(&scene().textured) {
        assert!(
            src.contains(&format!("pub fn {}_sample(", m.ident)),
            "{}",
            m.ident
        );
        assert!(
            src.contains(&format!("pub fn {}_pdf(", m.ident)),
            "{}",
            m.ident
        );
    }
    assert!(src.contains("pub fn normfit_reflected_pdf("));
    common::assert_clippy_clean_crate(&dir, "samplers", &src);
}

#[test]
fn sampling_shaders_validate_with_naga_and_state_their_f32_limits() {
    let dir = common::temp_dir("sampling-shaders");
    for lang in ["wgsl", "glsl"] {
        let out = dir.join(format!("samplers.{lang}"));
        let o = codegen_sampling(lang, &out);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let src = std::fs::read_to_string(&out).unwrap();
        if lang == "wgsl" {
            common::shaders::validate_wgsl(&src);
        } else {
            // main calls one sampler and one pdf of each kind (fixed, textured).
            common::shaders::validate_glsl(
                &src,
                "narrow_micro_sample(0.3, 0.6).x + narrow_micro_pdf(0.99) \
                 + brushed_sample(100.0, 2.5, 0.5, 0.2, 0.9).w + car_paint_pdf(50.0, 0.6, 0.999), \
                 normfit_reflected_pdf(1.0, 0.5), 0.0, 1.0",
            );
        }
        // The stiff lobe's f32 pdf(cos theta) cannot resolve it, and its comment says so.
        let sig = |name: &str| {
            if lang == "wgsl" {
                format!("fn {name}(")
            } else {
                format!("vec4 {name}(")
            }
        };
        assert!(doc_before(&src, &sig("stiff_phong_sample")).contains("too narrow for f32"));
        assert!(!doc_before(&src, &sig("narrow_phong_sample")).contains("too narrow"));
    }
}

/// The doc comment right before the line starting with `signature`.
fn doc_before(src: &str, signature: &str) -> String {
    let lines: Vec<&str> = src.lines().collect();
    let at = lines
        .iter()
        .position(|l| l.starts_with(signature))
        .unwrap_or_else(|| panic!("no {signature}"));
    let mut doc: Vec<&str> = lines[..at]
        .iter()
        .rev()
        .take_while(|l| l.starts_with("///"))
        .copied()
        .collect();
    doc.reverse();
    doc.join("\n")
}

#[test]
fn normfit_sample_is_exact_at_the_ends_and_prints_the_contract_keys() {
    for (n, k, q, use_) in [
        ("50", "3", "0.5", "phong"),
        ("2", "4", "0.3", "microfacet"),
        ("1e6", "0.5", "0.999999999", "phong"),
    ] {
        let o = common::normfit(&[
            "sample", "--n", n, "--k", k, "--Q", q, "--use", use_, "--u1", "0,1,0.5", "--u2",
            "0.25,1,0", "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        for key in ["n", "k", "Q", "use", "coef", "samples"] {
            assert!(v.get(key).is_some(), "{key}");
        }
        let (nf, kf, qf) = (n.parse().unwrap(), k.parse().unwrap(), q.parse().unwrap());
        let s = Sampler::new(nf, kf, qf, Use::Phong).unwrap();
        let coef = normfit::integral::coef(nf, kf, qf).unwrap().coef;
        assert_eq!(v["coef"].as_f64().unwrap(), coef);
        assert_eq!(v["use"], use_);
        let rows = v["samples"].as_array().unwrap();
        assert_eq!(rows.len(), 3);
        for r in rows {
            for key in ["u1", "u2", "theta", "phi", "x", "y", "z", "pdf"] {
                assert!(r[key].is_number(), "{key}: {r}");
            }
        }
        assert_eq!(rows[0]["theta"].as_f64().unwrap(), 0.0);
        assert_eq!(rows[0]["pdf"].as_f64().unwrap(), coef);
        assert_eq!(rows[1]["theta"].as_f64().unwrap(), s.theta_max());
        let t = rows[2]["theta"].as_f64().unwrap();
        assert!((s.cdf(t) - 0.5).abs() < 1e-12);
    }
    // The same pairs drawn from a seed, any thread count: the same output.
    let a = common::normfit(&[
        "sample", "--n", "50", "--k", "2.5", "--Q", "0.5", "--use", "phong", "--count", "5",
        "--seed", "3",
    ]);
    let b = common::normfit(&[
        "sample", "--n", "50", "--k", "2.5", "--Q", "0.5", "--use", "phong", "--count", "5",
        "--seed", "3",
    ]);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
    assert_eq!(common::stdout(&a).lines().count(), 2 + 5);
}

#[test]
fn normfit_sample_refuses_bad_input_in_one_line() {
    let base = [
        "sample", "--n", "50", "--k", "3", "--Q", "0.5", "--use", "phong",
    ];
    for (extra, needle) in [
        (vec!["--u1", "0,2", "--u2", "0,0"], "u1"),
        (vec!["--u1", "0", "--u2", "nan"], "u2"),
        (vec!["--u1", "0,0.5", "--u2", "0"], "u2"),
        (vec!["--count", "0"], "count"),
        (vec!["--count", "2000000"], "count"),
        (vec!["--count", "-3"], "count"),
        (
            vec!["--count", "3", "--u1", "0", "--u2", "0"],
            "cannot be used",
        ),
        (vec![], "--count"),
    ] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(extra);
        common::assert_usage_error(&common::normfit(&args), needle);
    }
    common::assert_usage_error(
        &common::normfit(&[
            "sample", "--n", "50", "--k", "3", "--Q", "1", "--use", "phong", "--count", "1",
        ]),
        "Q",
    );
    common::assert_usage_error(
        &common::normfit(&[
            "sample",
            "--n",
            "50",
            "--k",
            "3",
            "--Q",
            "0.5",
            "--use",
            "blinn-brdf",
            "--count",
            "1",
        ]),
        "use",
    );
}

#[test]
fn codegen_emits_samplers_only_for_the_scenes_materials_and_uses() {
    let dir = common::temp_dir("sampling-scope");
    let scene = dir.join("phong.json");
    std::fs::write(
        &scene,
        r#"{"materials": [{"name": "steel", "n": 120, "k": 3, "Q": 0.6}]}"#,
    )
    .unwrap();
    let out = dir.join("out.rs");
    let run = |extra: &[&str]| {
        let mut args = vec![
            "codegen",
            "--fits",
            "fits/best_full.json",
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = common::normfit(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(&out).unwrap()
    };
    let plain = run(&[]);
    assert!(!plain.contains("_sample(") && !plain.contains("SAMPLING"));
    let sampled = run(&["--sampling"]);
    assert!(sampled.contains("pub fn steel_sample(u1: f64, u2: f64) -> ([f64; 3], f64)"));
    assert!(sampled.contains("pub fn steel_pdf(cos_theta: f64) -> f64"));
    // A phong-only scene has no half vectors to convert.
    assert!(!sampled.contains("normfit_reflected_pdf"));
    // The coefficient part is what it was without --sampling (after the header).
    let body = plain.split_once("// Fits: ").unwrap().1;
    let body = body.split_once('\n').unwrap().1;
    assert!(sampled.contains(body.trim_end()));
    common::assert_usage_error(
        &common::normfit(&[
            "codegen",
            "--fits",
            "fits/best_full.json",
            "--sampling",
            "--out",
            "-",
        ]),
        "--scene",
    );
}

/// The largest relative difference between the pdf a generated f64 sampler returns and its
/// `_pdf` at the returned direction's `z`, over `count` samples.
fn pdf_consistency(m: &SceneMaterial, count: usize) -> f64 {
    let s = MaterialSampler::new(m).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let mut worst = 0.0f64;
    for _ in 0..count {
        let (u1, u2): (f64, f64) = (rng.random(), rng.random());
        let (d, p) = s.sample_in::<f64>(&[], u1, u2);
        assert!(p > 0.0, "pdf 0 for a returned direction at u1 = {u1}");
        let q = s.pdf_in::<f64>(&[], d[2]);
        worst = worst.max((q - p).abs() / p);
    }
    worst
}

#[test]
fn a_generated_pdf_is_the_density_its_sampler_returned_up_to_the_narrowest_accepted_lobe() {
    let scene = |n: f64| {
        Scene::parse(
            &format!(r#"{{"materials": [{{"name": "m", "n": {n:e}, "k": 3, "Q": 0.5}}]}}"#),
            "test",
        )
        .unwrap()
    };
    // The narrowest lobes a sampler of cos(theta) serves: 1 - cos(theta_max) >= 1e-9.
    for n in [50.0, 1e4, 1e6, 1e9] {
        let sc = scene(n);
        let worst = pdf_consistency(&sc.materials[0], 20_000);
        assert!(
            worst <= 1e-6,
            "n = {n}: _pdf differs from the returned pdf by {worst:e}"
        );
    }
    // Beyond, the material is refused, naming why (the z of a direction no longer tells
    // where in the lobe it lies).
    for n in [1e12, 1e16, 1e20] {
        let sc = scene(n);
        let e = MaterialSampler::new(&sc.materials[0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("too narrow"), "n = {n}: {e}");
    }
}

#[test]
fn the_f32_row_pick_never_rescales_u1_to_one_so_no_returned_direction_has_pdf_0() {
    let scene = scene();
    let car = scene
        .textured
        .iter()
        .find(|m| m.name == "car_paint")
        .unwrap();
    let s = MaterialSampler::new(car).unwrap();
    // The point and u1 of the attack: u1 / lo_w rounded to 1 in f32 (theta_max, pdf 0).
    let (_, p) = s.sample_in::<f32>(&[36.5, 0.643], 0.495_257_38, 0.5);
    assert!(p > 0.0, "pdf 0 at the attack's u1");
    // Every 24-bit u1 around the row pick's boundaries, at points over the ranges: there the
    // rescaled u1 runs up to 1 and restarts at 0, so theta falls (z rises) from one coarse step
    // to the next; each such window is scanned at every 24-bit value.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    const STEP: u32 = 1 << 10;
    for _ in 0..8 {
        let (n, q) = (rng.random_range(20.0..400.0), rng.random_range(0.5..0.7));
        let z = |u: u32| s.sample_in::<f32>(&[n, q], u as f64 / 16_777_216.0, 0.3).0[2];
        let mut checked = 0;
        for c in (0..(1u32 << 24) - STEP).step_by(STEP as usize) {
            if z(c + STEP) <= z(c) {
                continue;
            }
            for u in c..=c + STEP {
                let (_, p) = s.sample_in::<f32>(&[n, q], u as f64 / 16_777_216.0, 0.3);
                assert!(p > 0.0, "pdf 0 at n {n} Q {q} u1 {u}/2^24");
                checked += 1;
            }
        }
        assert!(checked > 0);
    }
}

/// An independent measurement of a generated density against the exact one at a material point:
/// (total variation by the midpoint rule on 200,000 points of z, largest relative difference
/// over those points where the exact density is at least 1% of its peak).
fn measured_distance(
    s: &MaterialSampler,
    m: &SceneMaterial,
    (n, k, q): (f64, f64, f64),
) -> (f64, f64) {
    let args: Vec<f64> = [(m.n, n), (m.k, k), (m.q, q)]
        .iter()
        .filter(|(r, _)| r.fixed().is_none())
        .map(|&(_, v)| v)
        .collect();
    let exact = normfit::sampling::Sampler::new(n, k, q, m.use_).unwrap();
    let cap = 1.0 - Lobe::new(n, k, q).unwrap().upper().cos();
    let peak = exact.pdf(1.0);
    const Z: usize = 200_000;
    let (mut tv, mut rel) = (0.0, 0.0f64);
    for i in 0..Z {
        let ct = 1.0 - (i as f64 + 0.5) / Z as f64 * cap;
        let (got, want) = (s.pdf_in::<f64>(&args, ct), exact.pdf(ct));
        tv += (got - want).abs() * 2.0 * std::f64::consts::PI * cap / Z as f64;
        if want >= 0.01 * peak {
            rel = rel.max((got - want).abs() / want);
        }
    }
    (0.5 * tv, rel)
}

/// The (total variation, largest relative difference) a generated function's comment states.
fn stated_distance(src: &str) -> (f64, f64) {
    let text = src
        .replace("///", " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ");
    let after = |key: &str| -> f64 {
        let rest = &text[text.find(key).unwrap_or_else(|| panic!("no {key:?}")) + key.len()..];
        rest.split([',', ' ']).next().unwrap().parse().unwrap()
    };
    (
        after("total variation distance "),
        after("largest relative difference "),
    )
}

#[test]
fn stated_figures_hold_at_the_peak_the_corners_and_held_out_points() {
    // The attack's cases: a lobe of n = k = 200 whose largest relative difference is at a knot,
    // a textured material whose largest total variation is at its corner (10, 0.5, 0.1), and a
    // lobe of k < 1 whose density falls to 0 like a square root at the cap's edge.
    let scene = Scene::parse(
        r#"{"materials": [{"name": "peak", "n": 200, "k": 200, "Q": 0.5},
                          {"name": "half", "n": 10, "k": 0.5, "Q": 0.1}],
            "textured": [{"name": "wide", "n": [10, 1000], "k": [0.5, 5], "Q": [0.1, 0.9]}]}"#,
        "test",
    )
    .unwrap();
    for m in scene.materials.iter().chain(&scene.textured) {
        let s = MaterialSampler::new(m).unwrap();
        let src = s.source(normfit::codegen::Lang::Rust, m).unwrap();
        let (tv, rel) = stated_distance(&src);
        // The corners, and points none of the figures were measured on.
        let mut points: Vec<(f64, f64, f64)> =
            m.corners().iter().map(|c| (c.n, c.k, c.q)).collect();
        points.extend(m.random_points(8, 1234).iter().map(|c| (c.n, c.k, c.q)));
        for p in points {
            let (t, r) = measured_distance(&s, m, p);
            assert!(
                t <= tv,
                "{} at {p:?}: total variation {t:e} above the stated {tv:e}",
                m.name
            );
            assert!(
                r <= rel,
                "{} at {p:?}: relative difference {r:e} above the stated {rel:e}",
                m.name
            );
        }
    }
}
