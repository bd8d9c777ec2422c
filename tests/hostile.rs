//! Hostile input and safe output, class by class (issue 13): every rejection is exit 2 with one
//! line naming the parameter (and the file and field), nothing panics or aborts, nothing is
//! clobbered, nothing is injected into generated code.

mod common;
use common::*;
use std::io::Read;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A copy of fits/paper_low.json with `edit` applied to its JSON, written to `dir/name`.
fn record_with(dir: &Path, name: &str, edit: impl FnOnce(&mut serde_json::Value)) -> PathBuf {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root().join("fits/paper_low.json")).unwrap())
            .unwrap();
    v["data"] = serde_json::json!(root().join("data/grid_low.csv").display().to_string());
    edit(&mut v);
    let p = dir.join(name);
    std::fs::write(&p, serde_json::to_string(&v).unwrap()).unwrap();
    p
}

#[test]
fn class1_non_ascii_program_text_is_an_error_not_a_panic() {
    let dir = temp_dir("hostile-1");
    for prog in [
        "add(X0, \u{e0})",
        "add(X0,\u{a0}X1)",
        "add(\u{105}, X1)",
        "\u{85}",
        "add(X0, 1\u{a0})",
    ] {
        let o = normfit(&[
            "eval-program",
            "--program",
            prog,
            "--data",
            "data/grid_low.csv",
        ]);
        assert_usage_error(&o, "program");
        let p = dir.join("progs.txt");
        std::fs::write(&p, format!("{prog}\n")).unwrap();
        let o = normfit(&["score", "--programs", s(&p), "--data", "data/grid_low.csv"]);
        assert_usage_error(&o, "progs.txt");
        let f = record_with(&dir, "fit.json", |v| v["program"] = serde_json::json!(prog));
        let o = normfit(&["codegen", "--fits", s(&f), "--out", s(&dir.join("x.rs"))]);
        assert_usage_error(&o, "field 'program'");
    }
    // End to end: a CSV header that is not ASCII.
    let csv = dir.join("h.csv");
    std::fs::write(&csv, "n,\u{e0},Q,coef\n1,1,0.1,0.5\n").unwrap();
    let o = normfit(&["fit", "--data", s(&csv), "--out", s(&dir.join("f.json"))]);
    assert_usage_error(&o, "not a word");
}

#[test]
fn class2_stdout_failures_exit_2_and_a_closed_pipe_ends_quietly() {
    if Path::new("/dev/full").exists() {
        for args in [
            vec!["coef", "--n", "50", "--k", "3", "--Q", "0.5"],
            vec!["grid", "--range", "low", "--out", "-"],
            vec!["score", "--fit", "fits/paper_low.json"],
            vec!["codegen", "--fits", "fits/paper_low.json", "--out", "-"],
        ] {
            let o = Command::new(env!("CARGO_BIN_EXE_normfit"))
                .args(&args)
                .current_dir(root())
                .stdout(
                    std::fs::OpenOptions::new()
                        .write(true)
                        .open("/dev/full")
                        .unwrap(),
                )
                .stderr(Stdio::piped())
                .output()
                .unwrap();
            assert_usage_error(&o, "stdout");
        }
    }
    // A reader that goes away at once.
    let mut child = Command::new(env!("CARGO_BIN_EXE_normfit"))
        .args([
            "grid",
            "--n",
            "1,2,3,4,5,6,7,8,9,10",
            "--k",
            "1,2,3,4,5",
            "--out",
            "-",
        ])
        .current_dir(root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = String::new();
    // (A closed stderr is no reason to panic either.)
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(status.success(), "{status:?} {err}");
    assert!(!err.contains("panicked"), "{err}");
    let dir = temp_dir("hostile-2");
    let out = dir.join("f.json");
    let st = Command::new(env!("CARGO_BIN_EXE_normfit"))
        .args([
            "fit",
            "--data",
            "data/grid_low.csv",
            "--population-size",
            "30",
            "--generations",
            "2",
            "--random-state",
            "0",
            "--out",
            s(&out),
        ])
        .current_dir(root())
        .stderr(
            std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/full")
                .unwrap(),
        )
        .status()
        .unwrap();
    assert!(st.success() && out.exists(), "{st:?}");
}

#[test]
fn class3_deep_programs_get_one_bound_everywhere() {
    let dir = temp_dir("hostile-3");
    let deep = |n: usize| "add(n, ".repeat(n) + "k" + &")".repeat(n);
    let f = record_with(&dir, "deep.json", |v| {
        v["program"] = serde_json::json!(deep(30_000))
    });
    for args in [
        vec!["report", "--fits", s(&f), "--out", s(&dir)],
        vec!["codegen", "--fits", s(&f), "--out", s(&dir.join("x.rs"))],
        vec!["score", "--fit", s(&f)],
        vec!["formula", "--fit", s(&f)],
    ] {
        assert_usage_error(&normfit(&args), "nested deeper than 1000");
    }
    let p = dir.join("deep.txt");
    std::fs::write(&p, deep(100_000)).unwrap();
    let o = normfit(&[
        "eval-program",
        "--programs",
        s(&p),
        "--data",
        "data/grid_low.csv",
    ]);
    assert_usage_error(&o, "nested deeper than 1000");
    // At the bound, everything works.
    let f = record_with(&dir, "ok.json", |v| {
        v["program"] = serde_json::json!(deep(1000));
        v["log"] = serde_json::json!([]);
    });
    let o = normfit(&["codegen", "--fits", s(&f), "--out", s(&dir.join("ok.rs"))]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The simplifier and the shader emitter at the bound: 999 nested divisions whose
    // denominators reach 0 in the domain (each stays protected; the proofs share one budget).
    let divs = "div(".repeat(999) + "n" + &", sub(k, 2.0))".repeat(999);
    record_with(&dir, "divs.json", |v| {
        v["program"] = serde_json::json!(divs);
        v["log"] = serde_json::json!([]);
    });
    for fit in ["ok.json", "divs.json"] {
        let o = normfit(&[
            "formula",
            "--fit",
            s(&dir.join(fit)),
            "--allow-diff",
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert!(v["ops"].as_u64().unwrap() <= v["ops_program"].as_u64().unwrap());
    }
    for (fit, lang) in [("ok.json", "wgsl"), ("divs.json", "glsl")] {
        let o = normfit(&[
            "codegen",
            "--fits",
            s(&dir.join(fit)),
            "--lang",
            lang,
            "--out",
            s(&dir.join("ok.txt")),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

#[test]
fn class4_requests_too_large_for_memory_are_refused_up_front() {
    let dir = temp_dir("hostile-4");
    let out = dir.join("x.json");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["grid", "--random", "18446744073709551615"], "random"),
        (vec!["grid", "--random", "1099511627776"], "random"),
        (
            vec![
                "fit",
                "--data",
                "data/grid_low.csv",
                "--population-size",
                "1000000000000",
                "--out",
                s(&out),
            ],
            "population_size",
        ),
        (
            vec![
                "fit",
                "--data",
                "data/grid_low.csv",
                "--population-size",
                "18446744073709551615",
                "--out",
                s(&out),
            ],
            "population_size",
        ),
        (
            vec![
                "fit",
                "--data",
                "data/grid_low.csv",
                "--init-depth",
                "30,30",
                "--init-method",
                "full",
                "--out",
                s(&out),
            ],
            "init_depth",
        ),
        (
            vec!["fit", "--data", "/dev/zero", "--out", s(&out)],
            "/dev/zero",
        ),
    ];
    for (args, needle) in cases {
        assert_usage_error(&normfit(&args), needle);
    }
    // A fit file whose domain a report cannot walk.
    let f = record_with(&dir, "neg.json", |v| {
        v["domain"]["k"] = serde_json::json!([-1e12, 5])
    });
    assert_usage_error(
        &normfit(&["report", "--fits", s(&f), "--out", s(&dir.join("r"))]),
        "field 'domain.k'",
    );
    // k in [1000, 1000]: no Table 2 cell there, and the report says "-" rather than 0.
    let f = record_with(&dir, "k1000.json", |v| {
        v["domain"]["k"] = serde_json::json!([1000, 1000])
    });
    let o = normfit(&["report", "--fits", s(&f), "--out", s(&dir.join("r2"))]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.join("r2/report.md")).unwrap();
    assert!(md.contains("Maximum: `k1000` -."), "{md}");
    assert!(!out.exists());
}

#[test]
fn class5_outputs_onto_devices_fifos_folders_and_links() {
    let dir = temp_dir("hostile-5");
    // A folder is refused.
    assert_usage_error(
        &normfit(&["grid", "--range", "low", "--out", s(&dir)]),
        "is a directory",
    );
    // A character device of our own (root can make one) is written through, not replaced.
    let dev = dir.join("null");
    let made = Command::new("mknod")
        .args([s(&dev), "c", "1", "3"])
        .status()
        .is_ok_and(|st| st.success());
    let dev = if made {
        dev
    } else {
        PathBuf::from("/dev/null")
    };
    let o = normfit(&["grid", "--range", "low", "--out", s(&dev)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::metadata(&dev)
            .unwrap()
            .file_type()
            .is_char_device()
    );
    // A FIFO is written through (a reader gets the bytes).
    let fifo = dir.join("fifo");
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|st| st.success())
    {
        let f2 = fifo.clone();
        let reader = std::thread::spawn(move || std::fs::read_to_string(f2).unwrap());
        let o = normfit(&["grid", "--range", "low", "--out", s(&fifo)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(reader.join().unwrap().starts_with("n,k,Q,coef\n"));
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    }
    // A symbolic link: its target is replaced, the link stays a link.
    let target = dir.join("target.csv");
    std::fs::write(&target, "old").unwrap();
    let link = dir.join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let o = normfit(&["grid", "--range", "low", "--out", s(&link)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(
        std::fs::read_to_string(&target)
            .unwrap()
            .starts_with("n,k,Q,coef")
    );
    // `-` is stdout for fit too: no file named '-'.
    let o = Command::new(env!("CARGO_BIN_EXE_normfit"))
        .args([
            "fit",
            "--data",
            s(&root().join("data/grid_low.csv")),
            "--population-size",
            "50",
            "--generations",
            "2",
            "--random-state",
            "0",
            "--verbose",
            "0",
            "--out",
            "-",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!dir.join("-").exists());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["format"], 2);
}

#[test]
fn class6_temporaries_are_exclusive_and_never_left_behind() {
    let dir = temp_dir("hostile-6");
    let out = dir.join("g.csv");
    // An existing good output survives a failed write of something else into the same folder.
    std::fs::write(&out, "good").unwrap();
    let o = normfit(&["grid", "--n", "0", "--out", s(&out)]);
    assert_usage_error(&o, "n");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "good");
    // Old-style predictable names are not used: a planted symlink there is left alone.
    let victim = dir.join("victim");
    std::fs::write(&victim, "keep").unwrap();
    for pid in 0..64 {
        let _ = std::os::unix::fs::symlink(&victim, dir.join(format!(".g.csv.tmp.{pid}")));
    }
    let o = normfit(&["grid", "--range", "low", "--out", s(&out)]);
    assert!(o.status.success());
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "keep");
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".normfit-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    // Outputs get the mode a plain `File::create` gives (0666 less the umask), and a replaced
    // file keeps its own.
    use std::os::unix::fs::PermissionsExt;
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    let reference = dir.join("reference");
    std::fs::File::create(&reference).unwrap();
    let fresh = dir.join("fresh.csv");
    assert!(
        normfit(&["grid", "--range", "low", "--out", s(&fresh)])
            .status
            .success()
    );
    assert_eq!(mode(&fresh), mode(&reference));
    std::fs::set_permissions(&fresh, std::fs::Permissions::from_mode(0o640)).unwrap();
    assert!(
        normfit(&["grid", "--range", "low", "--out", s(&fresh)])
            .status
            .success()
    );
    assert_eq!(mode(&fresh), 0o640);
    // SIGTERM in the middle of a long run: exit 130, no temporary left behind.
    let rep = dir.join("rep");
    let mut child = Command::new(env!("CARGO_BIN_EXE_normfit"))
        .args(["reproduce", "--quick", "--out", s(&rep)])
        .current_dir(root())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(800));
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let status = child.wait().unwrap();
    assert!(status.code() == Some(130) || status.success(), "{status:?}");
    for d in [rep.clone(), rep.join("data")] {
        if let Ok(entries) = std::fs::read_dir(&d) {
            for e in entries {
                let name = e.unwrap().file_name().to_string_lossy().into_owned();
                assert!(
                    !name.starts_with(".normfit-"),
                    "{name} left in {}",
                    d.display()
                );
            }
        }
    }
}

#[test]
fn class7_names_from_input_never_become_code() {
    let dir = temp_dir("hostile-7");
    let scene = |name: &str| {
        serde_json::json!({"materials": [{"name": name, "n": 100, "k": 3, "Q": 0.6}]}).to_string()
    };
    for name in [
        "a\nfn evil() {}",
        "fn",
        "Self",
        "1abc",
        "_",
        "a-b",
        "\u{e0}",
    ] {
        let p = dir.join("scene.json");
        std::fs::write(&p, scene(name)).unwrap();
        let o = normfit(&[
            "codegen",
            "--fits",
            "fits/paper_high.json",
            "--scene",
            s(&p),
            "--out",
            s(&dir.join("x.rs")),
        ]);
        assert_usage_error(&o, "material name");
    }
    for module in ["fn", "x;fn y(){}", "a b", ""] {
        let o = normfit(&[
            "codegen",
            "--fits",
            "fits/paper_high.json",
            "--module",
            module,
            "--out",
            s(&dir.join("x.rs")),
        ]);
        assert_usage_error(&o, "module");
    }
    // A fit file whose strings carry code: the output stays comments and compiles.
    let f = record_with(&dir, "evil.json", |v| {
        v["engine"] = serde_json::json!("normfit\n}\nfn evil() { panic!() }\n/*");
    });
    let rs = dir.join("evil.rs");
    let o = normfit(&["codegen", "--fits", s(&f), "--out", s(&rs)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let src = std::fs::read_to_string(&rs).unwrap();
    assert!(
        !src.lines().any(|l| l.trim_start().starts_with("fn evil")),
        "{src}"
    );
    let lib = dir.join("lib.rs");
    std::fs::write(&lib, &src).unwrap();
    let o = Command::new("rustc")
        .args([
            "--edition",
            "2021",
            "--crate-type",
            "lib",
            "--emit",
            "metadata",
            "-o",
        ])
        .arg(dir.join("libevil.rmeta"))
        .arg(&lib)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A fit file named with a newline.
    let odd = dir.join("odd\nname.json");
    std::fs::copy(&f, &odd).unwrap();
    let o = normfit(&["codegen", "--fits", s(&odd), "--out", s(&dir.join("y.rs"))]);
    assert_usage_error(&o, "fit file name");
}

#[test]
fn class8_one_validation_serves_every_command() {
    let dir = temp_dir("hostile-8");
    for (w, needle) in [
        ("-1", "sample_weight"),
        ("0", "sample_weight"),
        ("NaN", "not a finite"),
        ("inf", "not a finite"),
    ] {
        let p = dir.join("w.csv");
        let w_all = if w == "0" { "0" } else { w };
        std::fs::write(
            &p,
            format!(
                "n,k,Q,w,coef\n1,1,0.1,{w_all},0.5\n2,1,0.1,{},0.9\n",
                if w == "0" { "0" } else { "1" }
            ),
        )
        .unwrap();
        for cmd in ["score", "fit"] {
            let mut args = vec![cmd, "--data", s(&p), "--sample-weight", "w"];
            if cmd == "score" {
                args.extend(["--program", "n"]);
            } else {
                args.extend(["--out", "/tmp/normfit-never.json"]);
            }
            assert_usage_error(&normfit(&args), needle);
        }
    }
    let p = dir.join("nan.csv");
    std::fs::write(&p, "n,k,Q,coef\n1,1,0.1,NaN\n").unwrap();
    assert_usage_error(
        &normfit(&["score", "--program", "n", "--data", s(&p)]),
        "not a finite",
    );
    // A weight column listed as a feature.
    let o = normfit(&[
        "score",
        "--program",
        "n",
        "--data",
        "data/train_full.csv",
        "--features",
        "n,w_rel",
        "--sample-weight",
        "w_rel",
        "--target",
        "coef",
    ]);
    assert_usage_error(&o, "the sample weights");
    // Two fits with one file name in one report.
    let sub = dir.join("sub");
    std::fs::create_dir_all(&sub).unwrap();
    let a = record_with(&dir, "same.json", |_| {});
    let b = record_with(&sub, "same.json", |_| {});
    let o = normfit(&["report", "--fits", s(&a), s(&b), "--out", s(&dir.join("r"))]);
    assert_usage_error(&o, "different names");
}

#[test]
fn class9_messages_name_the_flag_and_what_it_takes() {
    let dir = temp_dir("hostile-9");
    let out = dir.join("x.json");
    let fit = |extra: &[&str]| {
        let mut a = vec!["fit", "--data", "data/grid_low.csv", "--out", s(&out)];
        a.extend_from_slice(extra);
        normfit(&a)
    };
    assert_usage_error(&normfit(&["grid", "--random", "-1"]), "random");
    assert_usage_error(&normfit(&["grid", "--random", "5", "--seed", "-1"]), "seed");
    assert_usage_error(
        &normfit(&[
            "sweep",
            "--data",
            "data/grid_low.csv",
            "--population-size",
            "10",
            "--generations",
            "1",
            "--seeds",
            "-1",
            "--out",
            s(&dir),
        ]),
        "seeds",
    );
    assert_usage_error(&fit(&["--verbose", "-1"]), "verbose");
    assert_usage_error(&fit(&["--pareto-max-length", "-1"]), "pareto_max_length");
    assert_usage_error(&fit(&["--init-depth", "-1,2"]), "init_depth");
    for v in ["-1", "1e3", "NaN"] {
        let o = fit(&["--population-size", v]);
        assert_usage_error(&o, "population_size");
        assert_usage_error(&o, "whole number");
    }
    let o = fit(&["--max-samples", "1e-300"]);
    assert_usage_error(&o, "max_samples");
    assert!(String::from_utf8_lossy(&o.stderr).len() < 300);
    let o = normfit(&[
        "eval-program",
        "--program",
        "(",
        "--data",
        "data/grid_low.csv",
    ]);
    assert_usage_error(&o, "unexpected '('");
    for c in ["inf", "NaN", "-inf", "nan"] {
        let o = normfit(&[
            "eval-program",
            "--program",
            &format!("add(n, {c})"),
            "--data",
            "data/grid_low.csv",
        ]);
        assert_usage_error(&o, "not a finite constant");
    }
    let f = record_with(&dir, "q.json", |v| {
        v["domain"]["Q"] = serde_json::json!([-5, 5])
    });
    let o = normfit(&["report", "--fits", s(&f), "--out", s(&dir.join("r"))]);
    assert_usage_error(&o, "q.json");
    assert_usage_error(&o, "field 'domain.Q'");
    let p = dir.join("bom.txt");
    std::fs::write(&p, "\u{feff}add(n, k)\n").unwrap();
    let o = normfit(&["score", "--programs", s(&p), "--data", "data/grid_low.csv"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = normfit(&[]);
    assert_usage_error(&o, "a command is required");
}
