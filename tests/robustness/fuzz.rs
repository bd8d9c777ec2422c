//! A bounded, seeded fuzz test (a few thousand cases, seconds): program texts, CSV bytes,
//! fit-record JSON and scene JSON. Nothing may panic or overflow the stack; every codegen output
//! that is accepted must compile.

use crate::common;
use crate::common::root;

use normfit::codegen::{FitInfo, Scene, generate};
use normfit::dataset::Table;
use normfit::gp::Program;
use normfit::record::{Fit, FitRecord};
use std::path::Path;

/// xorshift64*: a small deterministic generator for the cases.
struct Gen(u64);

impl Gen {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn pick<'a, T>(&mut self, xs: &'a [T]) -> &'a T {
        &xs[self.below(xs.len())]
    }
}

const TOKENS: &[&str] = &[
    "add(", "sub(", "mul(", "div(", "sqrt(", "log(", "neg(", "max(", "sin(", "pow(", "(", ")", ",",
    ", ", " ", "X0", "X1", "X2", "X9", "n", "k", "Q", "x", "0.5", "-1.25", "1e308", "1e-320",
    "inf", "-inf", "NaN", "1.2.3", "\u{e0}", "\u{a0}", "\u{85}", "\u{feff}", "\n", "\t", "'", "\"",
    "add", "", "-", ".", "e", "_",
];

fn program_text(g: &mut Gen) -> String {
    let len = g.below(24);
    (0..len).map(|_| *g.pick(TOKENS)).collect()
}

#[test]
fn program_texts_never_panic() {
    let mut g = Gen(0x9E37_79B9_7F4A_7C15);
    let names: Vec<String> = ["n", "k", "Q"].iter().map(|s| s.to_string()).collect();
    let mut accepted = 0;
    for _ in 0..4000 {
        let t = program_text(&mut g);
        for names in [None, Some(names.as_slice())] {
            if let Ok(p) = Program::parse(&t, names) {
                accepted += 1;
                // Every printed form parses back to the same program.
                assert_eq!(Program::parse(&p.to_gplearn(None), None).unwrap(), p);
                let _ = p.to_infix(names);
            }
        }
    }
    assert!(accepted > 50, "{accepted}");
}

#[test]
fn csv_bytes_never_panic() {
    let mut g = Gen(7);
    let dir = std::env::temp_dir().join(format!("normfit-fuzz-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let pieces: &[&[u8]] = &[
        b"n",
        b"k",
        b"Q",
        b"coef",
        b",",
        b"\n",
        b"\r\n",
        b"1",
        b"0.5",
        b"-",
        b"e9",
        b"nan",
        b"\"",
        b"\xc3\xa0",
        b"\xff",
        b"\x00",
        b" ",
        b"add",
        b"1,1,0.1,0.5\n",
        b"n,k,Q,coef\n",
    ];
    let path = dir.join("f.csv");
    for _ in 0..1500 {
        let len = g.below(40);
        let bytes: Vec<u8> = (0..len).flat_map(|_| g.pick(pieces).to_vec()).collect();
        std::fs::write(&path, &bytes).unwrap();
        if let Ok(t) = Table::read_csv(&path) {
            let _ = t.select(None, None, None);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A value to put into a record field.
fn json_value(g: &mut Gen) -> serde_json::Value {
    use serde_json::json;
    match g.below(12) {
        0 => json!(null),
        1 => json!(-1),
        2 => json!(1e308),
        3 => json!("\u{e0}\n}fn x(){}"),
        4 => json!([]),
        5 => json!([1, 2]),
        6 => json!([-5, 5]),
        7 => json!({}),
        8 => json!(program_text(g)),
        9 => json!(0.5),
        10 => json!("NaN"),
        _ => json!(["n", "n"]),
    }
}

/// Compiles generated sources together as one library (type-checked only).
fn assert_compiles(sources: &[String], tag: &str) {
    if sources.is_empty() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("normfit-fuzz-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut lib = String::new();
    for (i, src) in sources.iter().enumerate() {
        lib += &format!("pub mod m{i} {{\n{src}\n}}\n");
    }
    let path = dir.join("lib.rs");
    std::fs::write(&path, lib).unwrap();
    let o = std::process::Command::new("rustc")
        .args([
            "--edition",
            "2021",
            "--crate-type",
            "lib",
            "--emit",
            "metadata",
            "-o",
        ])
        .arg(dir.join("libfuzz.rmeta"))
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{tag}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fit_records_never_panic_and_accepted_ones_generate_compiling_code() {
    let mut g = Gen(11);
    let base: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("fits/paper_high.json")).unwrap(),
    )
    .unwrap();
    let keys: Vec<String> = base.as_object().unwrap().keys().cloned().collect();
    let mut outputs = Vec::new();
    let path = root().join("fits/fuzz_record.json");
    for i in 0..600 {
        let mut v = base.clone();
        v["log"] = serde_json::json!([]);
        for _ in 0..1 + g.below(2) {
            let key = g.pick(&keys).clone();
            if key == "log" {
                continue;
            }
            v[&key] = json_value(&mut g);
        }
        if i % 7 == 0 {
            common::set_program(&mut v, &program_text(&mut g));
        }
        let text = serde_json::to_string(&v).unwrap();
        let src = FitRecord::parse(&text, &path)
            .and_then(|rec| Fit::from_record(rec, Path::new("fuzz_record.json")))
            .and_then(FitInfo::new)
            .and_then(|info| generate(&[info], None, None));
        if let Ok(src) = src
            && outputs.len() < 24
        {
            outputs.push(src);
        }
    }
    assert!(!outputs.is_empty());
    assert_compiles(&outputs, "records");
}

#[test]
fn scenes_never_panic_and_accepted_ones_compile() {
    let mut g = Gen(23);
    let fits = normfit::codegen::load_fits(&[
        root().join("fits/paper_low.json"),
        root().join("fits/paper_high.json"),
        root().join("fits/best_full.json"),
    ])
    .unwrap();
    let names = [
        "steel",
        "Car_Paint",
        "fn",
        "a\nb",
        "\u{e0}",
        "x y",
        "_",
        "r#x",
        "mod",
        "matte",
        "Self",
        "glass9",
    ];
    let nums = [
        serde_json::json!(50),
        serde_json::json!(0.45),
        serde_json::json!(0.6),
        serde_json::json!(3),
        serde_json::json!(-1),
        serde_json::json!(1e300),
        serde_json::json!([5, 500]),
        serde_json::json!([0.5, 0.9]),
        serde_json::json!([2, 1]),
        serde_json::json!("x"),
        serde_json::json!(null),
    ];
    let uses = ["phong", "microfacet", "blinn-brdf", "other"];
    let mut outputs = Vec::new();
    for _ in 0..500 {
        let mut mats = Vec::new();
        for i in 0..1 + g.below(3) {
            // Half the materials start valid, so accepted scenes are common too.
            let mut m = if g.below(2) == 0 {
                serde_json::json!({
                    "name": format!("mat{i}"),
                    "n": g.pick(&[serde_json::json!(50), serde_json::json!(300)]).clone(),
                    "k": 3,
                    "Q": g.pick(&[serde_json::json!(0.6), serde_json::json!(0.2)]).clone(),
                })
            } else {
                serde_json::json!({
                    "name": g.pick(&names),
                    "n": g.pick(&nums).clone(),
                    "k": g.pick(&nums).clone(),
                    "Q": g.pick(&nums).clone(),
                })
            };
            if g.below(4) == 0 {
                m["use"] = serde_json::json!(g.pick(&uses));
            }
            if g.below(10) == 0 {
                m["roughness"] = serde_json::json!(0.1);
            }
            mats.push(m);
        }
        let key = if g.below(2) == 0 {
            "materials"
        } else {
            "textured"
        };
        let text = serde_json::json!({ key: mats }).to_string();
        let src = Scene::parse(&text, "fuzz").and_then(|scene| generate(&fits, Some(&scene), None));
        if let Ok(src) = src
            && outputs.len() < 24
        {
            outputs.push(src);
        }
    }
    assert!(!outputs.is_empty());
    assert_compiles(&outputs, "scenes");
}

/// A random program of one of the shapes whose algebra grows fastest: products of sums (the
/// normal form has 2^m terms), their differences, and deep nests of one operation.
fn shaped_program(g: &mut Gen) -> String {
    let var = |g: &mut Gen| *g.pick(&["n", "k", "Q"]);
    let sum = |g: &mut Gen| {
        let c = (1 + g.below(97)) as f64 / 8.0;
        match g.below(3) {
            0 => format!("add({}, {c:?})", var(g)),
            1 => format!("sub({}, {})", var(g), var(g)),
            _ => format!("add({}, add({}, {c:?}))", var(g), var(g)),
        }
    };
    match g.below(4) {
        0 | 1 => {
            let m = 2 + g.below(60);
            let mut t = sum(g);
            for _ in 1..m {
                let op = *g.pick(&["mul", "mul", "mul", "div"]);
                t = format!("{op}({t}, {})", sum(g));
            }
            if g.below(2) == 0 {
                let u = sum(g);
                t = format!("sub({t}, mul({u}, {t}))");
            }
            t
        }
        2 => {
            let depth = 1 + g.below(900);
            let op = *g.pick(&["add", "mul", "div", "sub"]);
            let mut t = var(g).to_string();
            for _ in 0..depth {
                t = format!("{op}({t}, {})", sum(g));
            }
            t
        }
        _ => {
            // A product of sums raised by repeated squaring.
            let mut t = sum(g);
            for _ in 0..1 + g.below(12) {
                t = format!("mul({t}, {t})");
                if t.len() > 60_000 {
                    break;
                }
            }
            t
        }
    }
}

#[test]
fn program_shapes_simplify_within_their_budget_and_keep_their_value() {
    let mut g = Gen(31);
    let names: Vec<String> = ["n", "k", "Q"].iter().map(|s| s.to_string()).collect();
    let domain = [(1.0, 1000.0), (1.0, 5.0), (0.1, 0.9)];
    let (mut simplified, mut gave_up) = (0, 0);
    for _ in 0..60 {
        let text = shaped_program(&mut g);
        let Ok(p) = Program::parse(&text, Some(&names)) else {
            continue;
        };
        let s = normfit::simplify::simplify(&p, &domain);
        simplified += 1;
        gave_up += usize::from(s.gave_up);
        // Whatever the budget did, the formula has the program's value (both finite).
        let cols: Vec<Vec<f64>> = vec![vec![37.0, 512.0], vec![2.5, 1.5], vec![0.3, 0.7]];
        let x = normfit::gp::Columns::new(&cols, 2).unwrap();
        let want = normfit::gp::Evaluator::new().eval(&p, x);
        for i in 0..2 {
            let got = s.expr.eval(&[cols[0][i], cols[1][i], cols[2][i]]);
            let w = want[i];
            if w.is_finite() && w.abs() < 1e200 && w.abs() > 1e-200 {
                assert!(
                    (got - w).abs() <= 1e-6 * w.abs(),
                    "{text}: formula {got} against program {w}"
                );
            }
        }
    }
    assert!(simplified > 40, "{simplified}");
    // The generator reaches the budget, and most shapes stay within it.
    assert!(
        gave_up > 0 && gave_up < simplified,
        "{gave_up} of {simplified}"
    );
}

/// Text that ends or reverses a comment in one language or another.
const HAZARDS: &[&str] = &[
    "\u{2028}fn injected() -> f32 { return 1.0; }\u{2028}//",
    "\u{2029}x",
    "\u{85}y",
    "\u{202e}abc\u{202c}",
    "\u{2066}\u{2069}\u{200e}\u{200f}\u{61c}",
    "*/ fn z() {} /*",
    "\n}\nfn w() {}\n//",
    "\r\u{b}\u{c}\u{0}",
    "\u{feff}\u{e0}",
    "x\\",
    "\\\nvoid injected() {}",
];

#[test]
fn every_comment_bearing_field_stays_a_comment_in_every_language() {
    use normfit::codegen::{Lang, Target};
    let mut g = Gen(41);
    let base: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(root().join("fits/paper_high.json")).unwrap(),
    )
    .unwrap();
    let fields: Vec<String> = base
        .as_object()
        .unwrap()
        .iter()
        .filter(|(_, v)| v.is_string())
        .map(|(k, _)| k.clone())
        .collect();
    assert!(fields.len() >= 4, "{fields:?}");
    let path = root().join("fits/fuzz_comment.json");
    let mut rust = Vec::new();
    let mut accepted = 0;
    for field in &fields {
        for _ in 0..4 {
            let mut v = base.clone();
            let hazard = *g.pick(HAZARDS);
            let old = v[field].as_str().unwrap().to_string();
            v[field] = serde_json::json!(format!("{old}{hazard}"));
            let text = serde_json::to_string(&v).unwrap();
            for lang in [Lang::Rust, Lang::Wgsl, Lang::Glsl] {
                let target = Target {
                    lang,
                    ..Target::default()
                };
                let src = FitRecord::parse(&text, &path)
                    .and_then(|rec| Fit::from_record(rec, Path::new("fuzz_comment.json")))
                    .and_then(FitInfo::new)
                    .and_then(|info| normfit::codegen::generate_for(&[info], None, None, target));
                let Ok(src) = src else { continue };
                accepted += 1;
                assert!(src.is_ascii(), "{field} {lang:?}: {src}");
                // No line continuation (GLSL splices the next line into a comment).
                assert!(
                    !src.lines().any(|l| l.ends_with('\\')),
                    "{field} {lang:?}: {src}"
                );
                match lang {
                    Lang::Wgsl => {
                        common::shaders::validate_wgsl(&src);
                        // No function but the generated ones (nothing came out of a comment).
                        let m = naga::front::wgsl::parse_str(&src).unwrap();
                        assert!(
                            m.functions
                                .iter()
                                .all(|(_, f)| f.name.as_deref().is_some_and(|n| n
                                    .starts_with("coef_")
                                    || n.starts_with("normfit_"))),
                            "{src}"
                        );
                    }
                    Lang::Glsl => {
                        common::shaders::validate_glsl(&src, "coef_fuzz_comment(100.0, 3.0, 0.6)")
                    }
                    Lang::Rust => {
                        if rust.len() < 24 {
                            rust.push(src);
                        }
                    }
                }
            }
        }
    }
    assert!(accepted > fields.len(), "{accepted}");
    assert_compiles(&rust, "comments");
}
