//! The documentation tells the truth about the CLI: every `normfit` command in the README and
//! the guide names a real subcommand and only flags that subcommand has (checked against
//! `normfit help <command>`), the README's test command is the one `.ci/run` runs, and the
//! README's read-only recipes run as shown.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

/// The `normfit ...` command lines of the shell blocks of a Markdown file (continuations joined,
/// comments dropped).
fn commands(markdown: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_sh = false;
    let mut pending = String::new();
    for line in markdown.lines() {
        let t = line.trim_start();
        if t.starts_with("```") {
            in_sh = !in_sh && (t == "```sh" || t == "```bash");
            continue;
        }
        if !in_sh {
            continue;
        }
        let code = t.split(" #").next().unwrap_or("").trim_end();
        if let Some(head) = code.strip_suffix('\\') {
            pending.push_str(head);
            pending.push(' ');
            continue;
        }
        pending.push_str(code);
        let full = std::mem::take(&mut pending);
        if let Some(rest) = full.trim().strip_prefix("normfit ") {
            out.push(rest.trim().to_string());
        }
    }
    out
}

fn help(sub: &str, cache: &mut BTreeMap<String, String>) -> String {
    cache
        .entry(sub.to_string())
        .or_insert_with(|| {
            let out = common::normfit(&["help", sub]);
            assert!(out.status.success(), "normfit help {sub}: {out:?}");
            common::stdout(&out)
        })
        .clone()
}

fn check_file(path: &str, cache: &mut BTreeMap<String, String>) -> usize {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
    let cmds = commands(&text);
    for cmd in &cmds {
        let mut words = cmd.split_whitespace();
        let sub = words.next().unwrap();
        let h = help(sub, cache);
        for w in words.filter(|w| w.starts_with("--")) {
            let flag = w.split('=').next().unwrap();
            assert!(
                h.contains(&format!("{flag} ")) || h.contains(&format!("{flag}\n")),
                "{path}: `normfit {cmd}`: `normfit help {sub}` has no {flag}"
            );
        }
    }
    cmds.len()
}

#[test]
fn every_documented_command_names_a_real_subcommand_and_its_real_flags() {
    let mut cache = BTreeMap::new();
    let readme = check_file("README.md", &mut cache);
    let guide = check_file("docs/GUIDE.md", &mut cache);
    assert!(readme >= 8, "README commands: {readme}");
    assert!(guide >= 15, "GUIDE commands: {guide}");
    // Every subcommand is documented somewhere.
    let listed = common::stdout(&common::normfit(&["help"]));
    for sub in [
        "grid",
        "coef",
        "furnace",
        "sample",
        "fit",
        "eval-program",
        "score",
        "report",
        "sweep",
        "reproduce",
        "codegen",
        "formula",
        "bench",
    ] {
        assert!(listed.contains(sub), "normfit help lacks {sub}");
        assert!(
            cache.contains_key(sub),
            "no documented command uses `normfit {sub}`"
        );
    }
}

#[test]
fn a_made_up_flag_is_caught_by_the_documentation_check() {
    let mut cache = BTreeMap::new();
    let cmds = commands("```sh\nnormfit coef --n 50 --k 5 --Q 0.5 --frobnicate\n```\n");
    assert_eq!(cmds, ["coef --n 50 --k 5 --Q 0.5 --frobnicate"]);
    let h = help("coef", &mut cache);
    assert!(h.contains("--n ") && !h.contains("--frobnicate"));
}

#[test]
fn the_readme_is_short_and_its_test_command_is_what_ci_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    assert!(
        readme.lines().count() <= 200,
        "README: {} lines",
        readme.lines().count()
    );
    let quick = readme
        .split("## Quickstart")
        .nth(1)
        .and_then(|s| s.split("```sh\n").nth(1))
        .and_then(|s| s.split("```").next())
        .unwrap();
    let lines: Vec<&str> = quick.lines().collect();
    assert_eq!(
        lines.len(),
        2,
        "the Quickstart has exactly two commands: {lines:?}"
    );
    assert_eq!(lines[0], "cargo run --release -- reproduce");
    let ci = std::fs::read_to_string(root.join(".ci/run")).unwrap();
    assert_eq!(
        ci.trim_end().lines().last().unwrap(),
        lines[1],
        ".ci/run must end with the README's test command"
    );
    for doc in ["docs/GUIDE.md", "docs/EXPERIMENTS.md", "CHANGELOG.md"] {
        assert!(readme.contains(doc), "README links {doc}");
        assert!(root.join(doc).is_file(), "{doc} exists");
    }
}

#[test]
fn the_readme_coefficient_and_sampling_recipe_runs_as_shown() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let coefs: Vec<String> = commands(&readme)
        .into_iter()
        .filter(|c| c.starts_with("coef ") || c.starts_with("sample "))
        .collect();
    assert!(coefs.len() >= 3);
    for c in coefs {
        let args: Vec<&str> = c.split_whitespace().collect();
        let out = common::normfit(&args);
        assert!(out.status.success(), "normfit {c}: {out:?}");
        assert!(!common::stdout(&out).trim().is_empty());
    }
}

#[test]
fn the_readme_own_data_recipe_runs_as_shown_in_a_fresh_folder() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let recipe: Vec<String> = commands(&readme)
        .into_iter()
        .filter(|c| c.contains("my_"))
        .collect();
    assert!(recipe.len() >= 5, "{recipe:?}");
    let dir = common::temp_dir("docs-recipe");
    for c in &recipe {
        let args: Vec<&str> = c.split_whitespace().collect();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_normfit"))
            .args(&args)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "normfit {c}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    for f in [
        "my_grid.csv",
        "my_fit.json",
        "my_report/report.md",
        "my_coef.rs",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
