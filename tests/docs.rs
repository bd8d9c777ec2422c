//! The documentation tells the truth about the CLI: every `normfit` command in the README and
//! the guide names a real subcommand and only flags that subcommand has (checked against
//! `normfit help <command>`), the README's test command is the one `.ci/run` runs, and the
//! README's read-only recipes run as shown.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The `normfit ...` command lines of the shell blocks of a Markdown file (continuations joined,
/// comments dropped).
fn commands(markdown: &str) -> Vec<String> {
    shell_lines(markdown)
        .into_iter()
        .filter_map(|l| l.strip_prefix("normfit ").map(|r| r.trim().to_string()))
        .collect()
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
    // The slow tier (tests marked #[ignore = "slow tier: ..."]) runs in the README's command.
    assert!(
        lines[1].starts_with("cargo test --release -- --include-ignored"),
        "the README test command runs the slow tier: {}",
        lines[1]
    );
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

/// Every command line of the shell blocks of a Markdown file, as a shell would read it
/// (continuations joined; comment lines and trailing comments dropped).
fn shell_lines(markdown: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_sh = false;
    let mut pending = String::new();
    for line in markdown.lines() {
        let t = line.trim_start();
        if t.starts_with("```") {
            in_sh = !in_sh && (t == "```sh" || t == "```bash");
            continue;
        }
        if !in_sh || t.starts_with('#') {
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
        if !full.trim().is_empty() {
            out.push(full.trim().to_string());
        }
    }
    out
}

/// Documented commands the suite runs elsewhere, not in the scratch copy: the command, the file
/// that runs it, and what that file holds to run it.
const RUN_ELSEWHERE: &[(&str, &str, &str)] = &[
    (
        "cargo test --release -- --include-ignored && python3 scripts/test_python.py && python3 scripts/check_gplearn.py --quick",
        ".ci/run",
        "cargo test --release -- --include-ignored && python3 scripts/test_python.py && python3 scripts/check_gplearn.py --quick",
    ),
    (
        "python3 -m venv .venv && .venv/bin/pip install ./python",
        "scripts/test_python.py",
        "[sys.executable, \"-m\", \"venv\", VENV]",
    ),
];

/// The tracked files of the repository (`git ls-files`).
fn tracked_files(root: &Path) -> Vec<PathBuf> {
    let out = std::process::Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(root)
        .output()
        .expect("git ls-files (the documentation test needs git)");
    assert!(out.status.success(), "git ls-files: {out:?}");
    out.stdout
        .split(|b| *b == 0)
        .filter(|p| !p.is_empty())
        .map(|p| PathBuf::from(String::from_utf8_lossy(p).into_owned()))
        .filter(|p| root.join(p).is_file())
        .collect()
}

/// A command runner over a scratch copy of the tracked tree: `normfit` on PATH is the binary
/// under test, and `cargo run --release -- ARGS` runs it too (a cargo inside `cargo test` would
/// wait on the build lock; the README says the two are the same).
struct Scratch {
    dir: PathBuf,
    bin: PathBuf,
}

impl Scratch {
    fn new(root: &Path, files: &[PathBuf]) -> Scratch {
        let dir = common::temp_dir("docs-scratch");
        for f in files {
            let to = dir.join(f);
            std::fs::create_dir_all(to.parent().unwrap()).unwrap();
            std::fs::copy(root.join(f), &to).unwrap();
        }
        let bin = dir.join(".bin");
        std::fs::create_dir_all(&bin).unwrap();
        std::os::unix::fs::symlink(env!("CARGO_BIN_EXE_normfit"), bin.join("normfit")).unwrap();
        Scratch { dir, bin }
    }

    fn run(&self, line: &str) -> std::process::Output {
        let prelude = "cargo() { if [ \"$1 $2 $3\" = 'run --release --' ]; then shift 3; normfit \"$@\"; \
                       else command cargo \"$@\"; fi; }\nset -e\n";
        let path = format!(
            "{}:{}",
            self.bin.display(),
            std::env::var("PATH").unwrap_or_default()
        );
        std::process::Command::new("timeout")
            .args(["900", "bash", "-c", &format!("{prelude}{line}")])
            .current_dir(&self.dir)
            .env("PATH", path)
            .stdin(std::process::Stdio::null())
            .output()
            .expect("run bash")
    }
}

#[test]
#[ignore = "slow tier: the README test command runs it (cargo test --release -- --include-ignored)"]
fn every_fenced_command_of_the_readme_and_guide_runs_as_shown_and_leaves_the_tracked_tree_unchanged()
 {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let files = tracked_files(root);
    let scratch = Scratch::new(root, &files);
    let mut ran = 0;
    for doc in ["README.md", "docs/GUIDE.md"] {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        for line in shell_lines(&text) {
            if let Some((_, file, needle)) = RUN_ELSEWHERE.iter().find(|(c, _, _)| *c == line) {
                let held = std::fs::read_to_string(root.join(file)).unwrap();
                assert!(
                    held.contains(needle),
                    "{doc}: `{line}`: {file} no longer runs it"
                );
                continue;
            }
            let t0 = std::time::Instant::now();
            let out = scratch.run(&line);
            eprintln!(
                "docs: {doc}: `{line}` ({:.1} s)",
                t0.elapsed().as_secs_f64()
            );
            assert!(
                out.status.success(),
                "{doc}: `{line}` failed ({:?}):\n{}",
                out.status.code(),
                String::from_utf8_lossy(&out.stderr)
            );
            ran += 1;
        }
    }
    assert!(ran >= 25, "documented commands run: {ran}");
    // The GUIDE's refits reproduce the committed records: the paper's fit exactly, the full-domain
    // fit (made by an earlier build) with the same program and constants within 1e-8 relative.
    let program = |p: &Path| -> String {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        v["program"].as_str().unwrap().to_string()
    };
    assert_eq!(
        program(&scratch.dir.join("target/paper_low.json")),
        program(&root.join("fits/paper_low.json"))
    );
    let tokens = |t: String| -> Vec<String> {
        t.split(['(', ')', ',', ' '])
            .filter(|w| !w.is_empty())
            .map(str::to_string)
            .collect()
    };
    let (now, then) = (
        tokens(program(&scratch.dir.join("target/best_full.json"))),
        tokens(program(&root.join("fits/best_full.json"))),
    );
    assert_eq!(now.len(), then.len());
    for (a, b) in now.iter().zip(&then) {
        match (a.parse::<f64>(), b.parse::<f64>()) {
            (Ok(x), Ok(y)) => assert!((x - y).abs() <= 1e-8 * y.abs(), "{x} vs {y}"),
            _ => assert_eq!(a, b),
        }
    }
    let changed: Vec<String> = files
        .iter()
        .filter(|f| std::fs::read(root.join(f)).ok() != std::fs::read(scratch.dir.join(f)).ok())
        .map(|f| f.display().to_string())
        .collect();
    assert!(
        changed.is_empty(),
        "the documented commands changed tracked files: {changed:?}"
    );
    // Nor do they leave files git would show: outputs go under target/ (ignored; `.bin` holds
    // this harness's binary).
    let ignored = |rel: &Path| {
        rel.components().any(|c| {
            let c = c.as_os_str().to_string_lossy();
            c == "target"
                || c == ".bin"
                || c == "__pycache__"
                || c == ".venv"
                || c.starts_with(".normfit-")
        })
    };
    let mut left = Vec::new();
    let mut stack = vec![scratch.dir.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let path = e.path();
            let rel = path.strip_prefix(&scratch.dir).unwrap().to_path_buf();
            if ignored(&rel) {
                continue;
            }
            if path.is_dir() {
                stack.push(path);
            } else if !files.contains(&rel) {
                left.push(rel.display().to_string());
            }
        }
    }
    assert!(
        left.is_empty(),
        "the documented commands left untracked files outside target/: {left:?}"
    );
    let _ = std::fs::remove_dir_all(&scratch.dir);
}

#[test]
fn the_command_reader_joins_continuations_and_drops_comments() {
    let md = "```sh\n# a comment\nnormfit fit --data d.csv \\\n  --out f.json   # the record\n```\n```text\nnot a command\n```\n";
    assert_eq!(shell_lines(md), ["normfit fit --data d.csv  --out f.json"]);
}
