//! Records whose program was edited after the fit: every consumer cross-checks what it prints
//! against the program (its other texts, its length and depth, its R^2), never quoting a
//! figure the program does not have.

use crate::common::{assert_usage_error, normfit, root, s, temp_dir};
use normfit::gp::Program;
use std::path::PathBuf;

/// `fits/paper_low.json` with its program's first `add` made a `sub`; `consistent` also
/// rewrites `program_x`, `infix`, `length` and `depth` to match (leaving the stale `r2`).
fn edited(tag: &str, consistent: bool) -> PathBuf {
    let dir = temp_dir(tag);
    let text = std::fs::read_to_string(root().join("fits/paper_low.json")).unwrap();
    let mut r: serde_json::Value = serde_json::from_str(&text).unwrap();
    r["data"] = serde_json::json!(root().join("data/grid_low.csv").display().to_string());
    let program = r["program"].as_str().unwrap().replacen("add(", "sub(", 1);
    r["program"] = serde_json::json!(program);
    if consistent {
        let features: Vec<String> = serde_json::from_value(r["features"].clone()).unwrap();
        let p = Program::parse(&program, Some(&features)).unwrap();
        r["program_x"] = serde_json::json!(p.to_gplearn(None));
        r["infix"] = serde_json::json!(p.to_infix(Some(&features)));
        r["length"] = serde_json::json!(p.len());
        r["depth"] = serde_json::json!(p.depth());
    }
    let path = dir.join("edited.json");
    std::fs::write(&path, serde_json::to_string(&r).unwrap()).unwrap();
    path
}

#[test]
fn a_record_whose_program_disagrees_with_its_program_x_is_refused_by_every_consumer() {
    let fit = edited("edited-texts", false);
    let out_rs = fit.with_extension("rs");
    for args in [
        vec!["codegen", "--fits", s(&fit), "--out", s(&out_rs)],
        vec!["formula", "--fit", s(&fit)],
        vec!["score", "--fit", s(&fit)],
        vec![
            "coef",
            "--n",
            "50",
            "--k",
            "3",
            "--Q",
            "0.2",
            "--fit",
            s(&fit),
        ],
    ] {
        let out = normfit(&args);
        assert_usage_error(&out, "field 'program_x'");
    }
    assert!(!out_rs.exists());
}

#[test]
fn codegen_refuses_a_record_whose_r2_its_program_does_not_give() {
    let fit = edited("edited-r2", true);
    let out_rs = fit.with_extension("rs");
    let out = normfit(&["codegen", "--fits", s(&fit), "--out", s(&out_rs)]);
    assert_usage_error(&out, "field 'r2': the record says 0.99986");
    assert!(!out_rs.exists());
    // The unedited record generates, quoting the R^2 it recomputed (the record's own).
    let good = root().join("fits/paper_low.json");
    let out = normfit(&["codegen", "--fits", s(&good), "--out", s(&out_rs)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let code = std::fs::read_to_string(&out_rs).unwrap();
    assert!(
        code.contains("R^2 on its training data: 0.99986"),
        "{}",
        &code[..600]
    );
}
