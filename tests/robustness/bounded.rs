//! Bounded work on legal but huge records: a program of 2^19 - 1 nodes (every leaf distinct, so
//! nothing deduplicates) and a domain of n up to 1e12 with k up to 1e6. Every consumer's checks
//! have a budget proportional to what they can afford and say what they sampled; none grinds.

use crate::common::{normfit, root, s, stdout, temp_dir};
use std::path::{Path, PathBuf};

/// A balanced tree of depth `d` over `n, k, Q` and distinct constants.
fn tree(d: u32, count: &mut u64, out: &mut String) {
    if d == 0 {
        *count += 1;
        let leaf = match *count % 4 {
            0 => "X0".to_string(),
            1 => "X1".to_string(),
            2 => "X2".to_string(),
            _ => format!("{:?}", 1.0 + *count as f64 * 1e-7),
        };
        out.push_str(&leaf);
        return;
    }
    out.push_str(["add(", "mul(", "sub("][d as usize % 3]);
    tree(d - 1, count, out);
    out.push_str(", ");
    tree(d - 1, count, out);
    out.push(')');
}

/// `fits/paper_low.json` with `edit` applied, written into `dir`.
fn record(dir: &Path, name: &str, edit: impl Fn(&mut serde_json::Value)) -> PathBuf {
    let text = std::fs::read_to_string(root().join("fits/paper_low.json")).unwrap();
    let mut r: serde_json::Value = serde_json::from_str(&text).unwrap();
    r["data"] = serde_json::json!(root().join("data/grid_low.csv").display().to_string());
    edit(&mut r);
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string(&r).unwrap()).unwrap();
    p
}

fn huge(dir: &Path) -> PathBuf {
    let mut px = String::new();
    tree(18, &mut 0, &mut px);
    record(dir, "huge.json", |r| {
        let named = px.replace("X0", "n").replace("X1", "k").replace("X2", "Q");
        crate::common::set_program(r, &named);
    })
}

#[test]
fn a_program_of_half_a_million_nodes_is_checked_at_a_budgeted_number_of_points() {
    let dir = temp_dir("bounded-huge");
    let fit = huge(&dir);
    let out = normfit(&["formula", "--fit", s(&fit), "--json", "--allow-diff"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_str(&stdout(&out)).unwrap();
    let points = j["points"].as_u64().unwrap() as usize;
    let ops = j["ops"].as_u64().unwrap() as usize;
    // The check's budget: points times nodes at most normfit::formula::CHECK_BUDGET (every
    // training row and 10^4 random points were checked before, whatever the length).
    assert!(ops > 100_000, "{ops}");
    assert!(points >= normfit::formula::MIN_CHECK_POINTS, "{points}");
    assert!(points * (2 * ops + 1) <= normfit::formula::CHECK_BUDGET.max(64 * (2 * ops + 1)));
    assert!(points < 1000, "{points} points for {ops} operations");
    // The shader's f32 error is measured within the same budget, and says at how many points.
    let wgsl = dir.join("huge.wgsl");
    let out = normfit(&[
        "codegen",
        "--fits",
        s(&fit),
        "--lang",
        "wgsl",
        "--out",
        s(&wgsl),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let code = std::fs::read_to_string(&wgsl).unwrap();
    assert!(
        code.contains(" random points of its domain"),
        "{}",
        &code[..400.min(code.len())]
    );
    assert!(
        !code.contains("10000 random points"),
        "the full 10^4 points were measured"
    );
    let report = dir.join("report");
    let out = normfit(&["report", "--fits", s(&fit), "--out", s(&report)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_domain_of_n_up_to_1e12_and_k_up_to_1e6_is_sampled_within_the_budget_and_says_so() {
    let dir = temp_dir("bounded-wide");
    let fit = record(&dir, "wide.json", |r| {
        r["domain"]["n"] = serde_json::json!([1.0, 1e12]);
        r["domain"]["k"] = serde_json::json!([1.0, 1e6]);
    });
    let loaded = normfit::record::Fit::load(&fit).unwrap();
    let cells = normfit::accuracy::domain_cells(&loaded).unwrap();
    let total: usize = cells.iter().map(|c| c.n.len()).sum();
    assert!(
        total <= normfit::accuracy::DOMAIN_INTEGRALS + 2 * cells.len(),
        "{total} integrals over {} cells",
        cells.len()
    );
    let text = normfit::accuracy::cells_text(&cells);
    assert!(text.contains("then log-spaced ones"), "{text}");
    let rs = dir.join("wide.rs");
    let out = normfit(&["codegen", "--fits", s(&fit), "--out", s(&rs)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let code = std::fs::read_to_string(&rs).unwrap();
    assert!(
        code.contains("then log-spaced ones"),
        "the sampling is not stated"
    );
}

#[test]
fn sample_streams_a_million_json_samples_in_bounded_memory_and_stops_at_a_closed_pipe() {
    use std::io::Read as _;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_normfit"))
        .args([
            "sample", "--n", "50", "--k", "3", "--Q", "0.5", "--use", "phong",
        ])
        .args(["--count", "1000000", "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 100];
    stdout.read_exact(&mut first).unwrap();
    assert!(
        first.starts_with(b"{\"Q\":0.5,\"coef\":"),
        "{}",
        String::from_utf8_lossy(&first)
    );
    // The child is now blocked on the full pipe: its peak memory so far is what it holds.
    let status = std::fs::read_to_string(format!("/proc/{}/status", child.id()));
    if let Ok(status) = status {
        let hwm_kb: u64 = status
            .lines()
            .find_map(|l| l.strip_prefix("VmHWM:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or(0);
        assert!(
            hwm_kb < 100 * 1024,
            "peak memory {hwm_kb} kB before 100 bytes were read"
        );
    }
    drop(stdout);
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{:?}", out.status);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn streamed_json_is_one_document_with_every_sample() {
    let out = normfit(&[
        "sample",
        "--n",
        "50",
        "--k",
        "3",
        "--Q",
        "0.5",
        "--use",
        "microfacet",
        "--count",
        "10000",
        "--seed",
        "4",
        "--json",
    ]);
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["use"], "microfacet");
    let samples = j["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 10_000);
    assert!(samples.iter().all(|r| r["pdf"].as_f64().unwrap() > 0.0));
}
