//! Helpers for the integration tests that drive the `normfit` binary.
#![allow(dead_code)]

pub mod chi2;
pub mod shaders;

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the binary with `args` in the repository root.
pub fn normfit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_normfit"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run normfit")
}

/// Asserts a failed run: exit status 2, exactly one line on stderr that contains `needle`, no
/// panic or backtrace.
pub fn assert_usage_error(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(err.contains(needle), "'{needle}' not in: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
}

/// A fresh temporary directory for one call: unique per call (a counter beside the process id),
/// so two tests running in parallel with the same tag never share one.
pub fn temp_dir(tag: &str) -> PathBuf {
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("normfit-test-{tag}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A path as the `&str` a command line takes (test paths are UTF-8).
pub fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

/// The command that regenerates every golden file (committed outputs the tests byte-compare).
pub const BLESS: &str = "NORMFIT_BLESS=1 cargo test --release -- --include-ignored";

/// Compares `produced` (what `how` writes now) with the committed golden file `path` (relative
/// to the repository root). With `NORMFIT_BLESS=1` in the environment it writes `produced` there
/// instead (a test that includes the file at compile time sees the new one on its next run).
pub fn golden(path: &str, produced: &[u8], how: &str) {
    let file = root().join(path);
    if std::env::var_os("NORMFIT_BLESS").is_some_and(|v| v == "1") {
        std::fs::write(&file, produced).unwrap();
        eprintln!("blessed {path}");
        return;
    }
    let committed = std::fs::read(&file).unwrap_or_default();
    if committed == produced {
        return;
    }
    let (a, b) = (
        String::from_utf8_lossy(&committed),
        String::from_utf8_lossy(produced),
    );
    let line = a
        .lines()
        .zip(b.lines())
        .position(|(x, y)| x != y)
        .unwrap_or_else(|| a.lines().count().min(b.lines().count()));
    panic!(
        "golden file {path} differs from what {how} writes now (first at line {}: committed {:?}, now {:?}); \
         if the change is meant, regenerate every golden file with `{BLESS}`",
        line + 1,
        a.lines().nth(line).unwrap_or("(end)"),
        b.lines().nth(line).unwrap_or("(end)")
    );
}

/// Stdout as a string.
pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Builds `src` as the `src/lib.rs` of its own crate under `dir` and asserts that
/// `cargo clippy -- -D warnings` is clean (generated code must stand alone).
pub fn assert_clippy_clean_crate(dir: &std::path::Path, name: &str, src: &str) {
    let crate_dir = dir.join(name);
    std::fs::create_dir_all(crate_dir.join("src")).unwrap();
    std::fs::write(crate_dir.join("src/lib.rs"), src).unwrap();
    std::fs::write(
        crate_dir.join("Cargo.toml"),
        format!(
            "[package]\nname = \"{name}\"\nversion = \"0.0.0\"\nedition = \"2024\"\n[lib]\npath = \"src/lib.rs\"\n[workspace]\n"
        ),
    )
    .unwrap();
    let clippy = Command::new(env!("CARGO"))
        .args(["clippy", "--offline", "--quiet", "--", "-D", "warnings"])
        .current_dir(&crate_dir)
        .env("CARGO_TARGET_DIR", dir.join("target"))
        .output()
        .expect("cargo clippy");
    assert!(
        clippy.status.success(),
        "clippy: {}",
        String::from_utf8_lossy(&clippy.stderr)
    );
}

/// Sets a fit record's `program` (JSON) and, where it parses in the record's features, the
/// fields every consumer checks against it (`program_x`, `infix`, `length`, `depth`), as a
/// record `fit` wrote would have them; a program that does not parse is set alone (for tests
/// of its refusal).
pub fn set_program(v: &mut serde_json::Value, program: &str) {
    v["program"] = serde_json::json!(program);
    let features: Vec<String> = serde_json::from_value(v["features"].clone()).unwrap_or_default();
    if let Ok(p) = normfit::gp::Program::parse(program, Some(&features)) {
        v["program_x"] = serde_json::json!(p.to_gplearn(None));
        v["infix"] = serde_json::json!(p.to_infix(Some(&features)));
        v["length"] = serde_json::json!(p.len());
        v["depth"] = serde_json::json!(p.depth());
        // And its R^2 on its training data, where the record names that data absolutely.
        let here = std::path::Path::new("/nonexistent/record.json");
        if let Ok(fit) = normfit::record::Fit::parse(&v.to_string(), here)
            && let Ok((pts, y)) = fit.training_data()
            && let Ok(pred) = fit.eval(&pts)
        {
            let mut rec = fit.record.clone();
            rec.r2 = normfit::gp::fitness::r2_score(&y, &pred, None);
            if let Ok(r2) = serde_json::to_value(&rec).map(|r| r["r2"].clone()) {
                v["r2"] = r2;
            }
        }
    }
}
