//! `codegen --lang wgsl|glsl`: every generated module passes naga's validation (wgpu's
//! shader translator), for the paper's fits, the whole-domain fit with its derived inputs, and a
//! scene; the f32 error each function states is measured and small; names a language reserves
//! are refused.

use crate::common;
use common::shaders::*;
use common::*;
use normfit::codegen::{self, Lang, Target};
use std::path::Path;

fn generate(lang: &str, extra: &[&str]) -> String {
    let dir = temp_dir(&format!("shaders-{lang}-{}", extra.len()));
    let out = dir.join("out.txt");
    let mut args = vec!["codegen", "--lang", lang, "--out", s(&out)];
    args.extend_from_slice(extra);
    let o = normfit(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(&out).unwrap()
}

/// The f32 errors the functions' comments state.
fn stated_f32_errors(src: &str) -> Vec<f64> {
    src.split("f64 program ")
        .skip(1)
        .map(|rest| rest.split_whitespace().next().unwrap().parse().unwrap())
        .collect()
}

const FITS: [&str; 3] = [
    "fits/paper_low.json",
    "fits/paper_high.json",
    "fits/best_full.json",
];

#[test]
fn wgsl_for_the_fits_passes_naga_validation() {
    for simplify in [false, true] {
        let mut args = vec!["--fits"];
        args.extend(FITS);
        if simplify {
            args.push("--simplify");
        }
        let src = generate("wgsl", &args);
        for f in ["coef_paper_low", "coef_paper_high", "coef_best_full"] {
            assert!(src.contains(&format!("fn {f}(n: f32, k: f32, q: f32) -> f32")));
        }
        // The whole-domain fit reads a2 and s: the cancellation-free expm1 comes with it.
        assert!(src.contains("fn normfit_expm1("));
        assert!(!src.contains("fn coef(")); // no dispatcher in a shader
        validate_wgsl(&src);
        let errs = stated_f32_errors(&src);
        assert_eq!(errs.len(), 3, "{src}");
        assert!(errs.iter().all(|e| *e < 1e-4), "{errs:?}");
    }
}

#[test]
fn glsl_for_the_fits_is_a_library_naga_validates() {
    let mut args = vec!["--fits"];
    args.extend(FITS);
    let src = generate("glsl", &args);
    assert!(src.contains("float coef_paper_low(float n, float k, float q) {"));
    validate_glsl(
        &src,
        "coef_paper_low(50.0, 3.0, 0.3) + coef_paper_high(50.0, 3.0, 0.6) + coef_best_full(50.0, 3.0, 0.45)",
    );
}

fn scene_file(dir: &Path) -> String {
    let scene = dir.join("scene.json");
    std::fs::write(
        &scene,
        r#"{"materials": [{"name": "brushed_steel", "n": 120, "k": 3, "Q": 0.6}],
            "textured": [{"name": "car_paint", "n": [20, 400], "k": 2, "Q": [0.5, 0.7]},
                         {"name": "rubber", "n": [5, 50], "k": [1, 4], "Q": 0.3, "use": "microfacet"}]}"#,
    )
    .unwrap();
    scene.to_str().unwrap().to_string()
}

#[test]
fn a_scene_gives_constants_and_specialized_functions_in_both_languages() {
    let dir = temp_dir("shaders-scene");
    let scene = scene_file(&dir);
    let args = [
        "--fits",
        "fits/paper_low.json",
        "fits/paper_high.json",
        "--scene",
        &scene,
    ];
    let wgsl = generate("wgsl", &args);
    assert!(wgsl.contains("const BRUSHED_STEEL_COEF: f32 = "));
    // car_paint fixes k = 2: its function takes n and q only.
    assert!(wgsl.contains("fn coef_car_paint(n: f32, q: f32) -> f32"));
    assert!(wgsl.contains("fn coef_rubber(n: f32, k: f32) -> f32"));
    assert!(!wgsl.contains("fn coef_paper_low")); // nothing the scene does not use
    validate_wgsl(&wgsl);
    let glsl = generate("glsl", &args);
    assert!(glsl.contains("const float BRUSHED_STEEL_COEF = "));
    validate_glsl(
        &glsl,
        "BRUSHED_STEEL_COEF + coef_car_paint(100.0, 0.6) + coef_rubber(10.0, 2.0)",
    );
    assert!(stated_f32_errors(&glsl).iter().all(|e| *e < 1e-4));
}

#[test]
fn derived_inputs_with_fixed_parameters_fold_into_valid_shaders() {
    // best_full reads a2 and s; a fixed Q makes ln Q a literal call.
    let dir = temp_dir("shaders-derived");
    let scene = dir.join("scene.json");
    std::fs::write(
        &scene,
        r#"{"materials": [{"name": "steel", "n": 80, "k": 2.5, "Q": 0.45}],
            "textured": [{"name": "paint", "n": [20, 400], "k": [1, 4], "Q": 0.45},
                         {"name": "lacquer", "n": 150, "k": [2, 3], "Q": [0.2, 0.8]}]}"#,
    )
    .unwrap();
    for simplify in [false, true] {
        let mut args = vec!["--fits", "fits/best_full.json", "--scene", s(&scene)];
        if simplify {
            args.push("--simplify");
        }
        let wgsl = generate("wgsl", &args);
        assert!(wgsl.contains("fn coef_paint(n: f32, k: f32) -> f32"));
        assert!(wgsl.contains("log(0.45)"));
        validate_wgsl(&wgsl);
        let glsl = generate("glsl", &args);
        validate_glsl(
            &glsl,
            "STEEL_COEF + coef_paint(100.0, 2.0) + coef_lacquer(2.5, 0.5)",
        );
        let errs = stated_f32_errors(&wgsl);
        assert_eq!(errs.len(), 2);
        assert!(errs.iter().all(|e| *e < 1e-4), "{errs:?}");
    }
}

#[test]
fn names_a_language_reserves_and_rust_only_options_are_refused() {
    let dir = temp_dir("shaders-bad");
    let scene = dir.join("scene.json");
    std::fs::write(
        &scene,
        r#"{"materials": [{"name": "car__paint", "n": 120, "k": 3, "Q": 0.6}]}"#,
    )
    .unwrap();
    let out = dir.join("o.glsl");
    let o = normfit(&[
        "codegen",
        "--fits",
        "fits/paper_high.json",
        "--scene",
        s(&scene),
        "--lang",
        "glsl",
        "--out",
        s(&out),
    ]);
    assert_usage_error(&o, "'__'");
    assert!(!out.exists());
    let o = normfit(&[
        "codegen",
        "--fits",
        "fits/paper_high.json",
        "--lang",
        "wgsl",
        "--module",
        "m",
        "--out",
        s(&out),
    ]);
    assert_usage_error(&o, "module");
    // The same scene in WGSL is fine (only GLSL reserves '__').
    let fits = codegen::load_fits(&[Path::new("fits/paper_high.json").to_path_buf()]).unwrap();
    let sc = codegen::Scene::load(&scene).unwrap();
    let t = Target {
        lang: Lang::Wgsl,
        ..Target::default()
    };
    validate_wgsl(&codegen::generate_for(&fits, Some(&sc), None, t).unwrap());
}
