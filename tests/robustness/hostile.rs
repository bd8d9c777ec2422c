//! Hostile input and safe output, class by class: every rejection is exit 2 with one
//! line naming the parameter (and the file and field), nothing panics or aborts, nothing is
//! clobbered, nothing is injected into generated code.

use crate::common;
use common::*;
use std::io::Read;
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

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
fn non_ascii_program_text_is_an_error_not_a_panic() {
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
        let f = record_with(&dir, "fit.json", |v| set_program(v, prog));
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
fn stdout_failures_exit_2_and_a_closed_pipe_ends_quietly() {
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
fn deep_programs_get_one_bound_everywhere() {
    let dir = temp_dir("hostile-3");
    let deep = |n: usize| "add(n, ".repeat(n) + "k" + &")".repeat(n);
    let f = record_with(&dir, "deep.json", |v| set_program(v, &deep(30_000)));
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
        set_program(v, &deep(1000));
        v["log"] = serde_json::json!([]);
    });
    let o = normfit(&["codegen", "--fits", s(&f), "--out", s(&dir.join("ok.rs"))]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The simplifier and the shader emitter at the bound: 999 nested divisions whose
    // denominators reach 0 in the domain (each stays protected; the proofs share one budget).
    let divs = "div(".repeat(999) + "n" + &", sub(k, 2.0))".repeat(999);
    record_with(&dir, "divs.json", |v| {
        set_program(v, &divs);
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
fn requests_too_large_for_memory_are_refused_up_front() {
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
fn outputs_onto_devices_fifos_folders_and_links() {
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
fn temporaries_are_exclusive_and_never_left_behind() {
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
fn names_from_input_never_become_code() {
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
fn one_validation_serves_every_command() {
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
fn messages_name_the_flag_and_what_it_takes() {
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

#[test]
fn a_fit_over_fewer_feature_columns_than_its_program_reads_is_refused_not_a_panic() {
    // The DFG fit reads derived inputs after n_dot_v and roughness (X2 and beyond);
    // `--features` naming only the parameters leaves them without a column.
    for cmd in ["eval-program", "score"] {
        let o = normfit(&[
            cmd,
            "--fit",
            "fits/dfg/a.json",
            "--data",
            "data/grid_dfg.csv",
            "--features",
            "n_dot_v,roughness",
            "--target",
            "A",
        ]);
        assert_usage_error(&o, "but the data has 2 feature columns");
        assert_usage_error(&o, "program: uses X");
        assert_usage_error(&o, "fits/dfg/a.json");
    }
    // Without --features the fit's derived inputs are computed from the parameters.
    let o = normfit(&[
        "eval-program",
        "--fit",
        "fits/dfg/a.json",
        "--data",
        "data/grid_dfg.csv",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

// Bounded work and messages that stay one line.

/// `n, k, Q` in turn, for programs over many terms.
const VARS: [&str; 3] = ["n", "k", "Q"];

/// A product of `m` distinct sums `(v_i + c_i)`, minus the same product with every constant
/// shifted by 1/8: the shape whose normal form has 2^m terms.
fn product_of_sums(m: usize) -> String {
    let product = |shift: f64| {
        let mut t = format!("add({}, {:?})", VARS[0], 1.0 + shift);
        for i in 1..m {
            let c = 1.0 + i as f64 / 7.0 + shift;
            t = format!("mul({t}, add({}, {c:?}))", VARS[i % 3]);
        }
        t
    };
    format!("sub({}, {})", product(0.0), product(0.125))
}

/// Runs `args` and the time it took; the exit must come, the command's own bound, not a
/// timeout, decides.
fn timed(args: &[&str]) -> (std::process::Output, f64) {
    let t = std::time::Instant::now();
    let o = normfit(args);
    (o, t.elapsed().as_secs_f64())
}

#[test]
fn the_algebra_is_bounded_by_the_programs_size_in_every_command() {
    let dir = temp_dir("hostile-10");
    for m in [10, 14, 50] {
        let prog = product_of_sums(m);
        let f = record_with(&dir, &format!("prod{m}.json"), |v| set_program(v, &prog));
        // Before the budget: 2.7 s at m = 10, 155 s at m = 14, an allocation abort at m = 50.
        let (o, secs) = timed(&["formula", "--fit", s(&f), "--json"]);
        assert!(
            o.status.success(),
            "m={m}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(secs < 20.0, "m={m}: formula took {secs} s");
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let ops = j["ops"].as_u64().unwrap();
        let ops_program = j["ops_program"].as_u64().unwrap();
        assert!(ops <= ops_program, "m={m}: {ops} > {ops_program}");
        assert!(j["max_rel_diff"].as_f64().unwrap() <= 1e-9, "{j}");
        if m == 50 {
            assert!(j["note"].as_str().unwrap().contains("work budget"), "{j}");
        }
        let (o, secs) = timed(&[
            "codegen",
            "--fits",
            s(&f),
            "--simplify",
            "--out",
            s(&dir.join(format!("p{m}.rs"))),
        ]);
        assert!(
            o.status.success(),
            "m={m}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(secs < 20.0, "m={m}: codegen took {secs} s");
        let (o, secs) = timed(&[
            "report",
            "--fits",
            s(&f),
            "--out",
            s(&dir.join(format!("r{m}"))),
        ]);
        assert!(
            o.status.success(),
            "m={m}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(secs < 60.0, "m={m}: report took {secs} s");
    }
}

/// A record field with every character that ends a comment or reverses text somewhere: line
/// and paragraph separators (WGSL), NEL, bidi controls (rustc), newlines and `*/`.
const INJECTION: &str = "x\u{2028}fn injected() -> f32 { return 1.0; }\u{2028}// \u{2029}\u{85}\u{202e}\u{2066}\u{200f} */ fn injected_too() {}";

#[test]
fn comment_text_cannot_end_a_comment_in_any_language() {
    let dir = temp_dir("hostile-11");
    // The field, and a folder named with it (the fit's path is in the comments too).
    let sub = dir.join("a\u{2028}fn injected() -> f32 { return 1.0; }\u{2028}b");
    std::fs::create_dir_all(&sub).unwrap();
    for folder in [dir.clone(), sub] {
        let f = record_with(&folder, "evil.json", |v| {
            v["engine"] = serde_json::json!(INJECTION);
        });
        for lang in ["rust", "wgsl", "glsl"] {
            let out = dir.join(format!("evil.{lang}"));
            let o = normfit(&["codegen", "--fits", s(&f), "--lang", lang, "--out", s(&out)]);
            assert!(
                o.status.success(),
                "{lang}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            let src = std::fs::read_to_string(&out).unwrap();
            // Comments are ASCII: nothing a language reads as a line end or a direction.
            assert!(src.is_ascii(), "{lang}: {src}");
            assert!(!src.contains("*/"), "{lang}: {src}");
            match lang {
                "wgsl" => {
                    common::shaders::validate_wgsl(&src);
                    let m = naga::front::wgsl::parse_str(&src).unwrap();
                    assert!(
                        !m.functions.iter().any(|(_, f)| f
                            .name
                            .as_deref()
                            .is_some_and(|n| n.starts_with("injected"))),
                        "{src}"
                    );
                }
                "glsl" => common::shaders::validate_glsl(&src, "coef_evil(100.0, 3.0, 0.6)"),
                _ => {
                    // The text stays inside comments: no code line holds it.
                    assert!(
                        !src.lines()
                            .filter(|l| !l.trim_start().starts_with("//"))
                            .any(|l| l.contains("fn injected")),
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
                        ])
                        .args(["-D", "warnings", "-o"])
                        .arg(dir.join("libevil.rmeta"))
                        .arg(&lib)
                        .output()
                        .unwrap();
                    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                }
            }
        }
    }
}

#[test]
fn names_a_shader_language_reserves_are_refused_and_the_rest_validate() {
    let dir = temp_dir("hostile-12");
    let scene = |name: &str| {
        let p = dir.join(format!("scene-{}.json", name.len()));
        let text = serde_json::json!({"materials": [{"name": name, "n": 100, "k": 3, "Q": 0.6}],
            "textured": [{"name": format!("{name}_t"), "n": [50, 200], "k": 3, "Q": 0.6}]});
        std::fs::write(&p, text.to_string()).unwrap();
        p
    };
    let codegen = |lang: &str, scene: &Path, sampling: bool| {
        let out = dir.join(format!("out.{lang}"));
        let mut a = vec![
            "codegen",
            "--fits",
            "fits/paper_high.json",
            "--lang",
            lang,
            "--scene",
            s(scene),
            "--out",
            s(&out),
        ];
        if sampling {
            a.push("--sampling");
        }
        (normfit(&a), out)
    };
    for (lang, name) in [
        ("wgsl", "__x"),
        ("glsl", "__x"),
        ("glsl", "a__b"),
        ("glsl", "gl_x"),
        ("glsl", "GL_x"),
        ("wgsl", "normfit_x"),
        ("rust", "normfit_x"),
        // Its constant would be X__COEF.
        ("glsl", "x_"),
    ] {
        for sampling in [false, true] {
            let (o, out) = codegen(lang, &scene(name), sampling);
            assert_usage_error(&o, "material");
            assert!(!out.exists(), "{lang} {name}: an output was written");
        }
    }
    // The same names are fine where the language allows them, and what is accepted validates.
    for (lang, name) in [
        ("rust", "a__b"),
        ("wgsl", "a__b"),
        ("wgsl", "gl_x"),
        ("glsl", "x1"),
    ] {
        for sampling in [false, true] {
            let (o, out) = codegen(lang, &scene(name), sampling);
            assert!(
                o.status.success(),
                "{lang} {name}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            let src = std::fs::read_to_string(&out).unwrap();
            match lang {
                "wgsl" => common::shaders::validate_wgsl(&src),
                "glsl" => {
                    common::shaders::validate_glsl(&src, &format!("{}_COEF", name.to_uppercase()))
                }
                _ => {}
            }
        }
    }
}

#[test]
fn f32_constants_are_emitted_only_where_representable() {
    let dir = temp_dir("hostile-13");
    // 3.40282356e38 is above f32::MAX but rounds to it; 1e39 does not. (A constant the
    // program folds, as in div(1e39, 1e30), never reaches the shader.)
    for (c, ok) in [
        ("3.4028235e38", true),
        ("-3.4028235e38", true),
        ("3.40282356e38", true),
        ("1e39", false),
    ] {
        let f = record_with(&dir, "big.json", |v| {
            set_program(v, &format!("add(mul(n, 1e-40), mul(k, {c}))"));
        });
        for lang in ["wgsl", "glsl"] {
            let out = dir.join(format!("big.{lang}"));
            let o = normfit(&["codegen", "--fits", s(&f), "--lang", lang, "--out", s(&out)]);
            if !ok {
                assert_usage_error(&o, "not a finite f32");
                continue;
            }
            assert!(
                o.status.success(),
                "{c} {lang}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            let src = std::fs::read_to_string(&out).unwrap();
            // Every literal in the code (comments aside) is at most f32::MAX as a real number.
            for line in src.lines().filter(|l| !l.trim_start().starts_with("//")) {
                for tok in
                    line.split(|ch: char| !(ch.is_ascii_alphanumeric() || ".+-".contains(ch)))
                {
                    let numeric = tok.contains('e')
                        && tok
                            .chars()
                            .next()
                            .is_some_and(|ch| ch.is_ascii_digit() || ch == '-');
                    if let (true, Ok(d)) = (numeric, tok.parse::<f64>()) {
                        assert!(d.abs() <= f64::from(f32::MAX), "{tok} in {line}");
                    }
                }
            }
            if lang == "wgsl" {
                common::shaders::validate_wgsl(&src);
            }
        }
    }
}

#[test]
fn what_fit_would_write_and_a_consumer_refuse_is_refused_before_evolving() {
    let dir = temp_dir("hostile-14");
    let out = dir.join("f.json");
    let csv = |name: &str, rows: &str| {
        let p = dir.join(name);
        std::fs::write(&p, format!("n,k,Q,coef\n{rows}")).unwrap();
        p
    };
    let quick = ["--population-size", "20", "--generations", "1"];
    for (file, rows, column) in [
        ("q.csv", "10,1,2,0.5\n20,2,4,0.9\n", "column 'Q'"),
        ("n.csv", "0,1,0.5,0.5\n-3,2,0.6,0.9\n", "column 'n'"),
        ("k.csv", "10,0,0.5,0.5\n20,0,0.6,0.9\n", "column 'k'"),
        (
            "big.csv",
            "10,1,0.5,1e300\n20,2,0.6,-1e300\n",
            "column 'coef'",
        ),
    ] {
        let p = csv(file, rows);
        let mut a = vec!["fit", "--data", s(&p), "--out", s(&out)];
        a.extend(quick);
        let t = std::time::Instant::now();
        assert_usage_error(&normfit(&a), column);
        assert!(t.elapsed().as_secs_f64() < 10.0);
        assert!(!out.exists());
    }
    let mut a = vec![
        "fit",
        "--data",
        "data/grid_low.csv",
        "--out",
        s(&out),
        "--const-range",
        "-1e308,1e308",
    ];
    a.extend(quick);
    assert_usage_error(&normfit(&a), "const_range");
    // And what fit writes, on the edges it accepts, every consumer takes.
    let p = csv(
        "edge.csv",
        "1e-9,1e-9,1e-9,0.5\n1e12,1e6,0.999999,0.7\n5,2,0.5,0.6\n",
    );
    let mut a = vec!["fit", "--data", s(&p), "--out", s(&out)];
    a.extend(quick);
    let o = normfit(&a);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for args in [
        vec!["score", "--fit", s(&out)],
        vec!["formula", "--fit", s(&out), "--allow-diff"],
        vec!["codegen", "--fits", s(&out), "--out", s(&dir.join("e.rs"))],
        vec![
            "codegen",
            "--fits",
            s(&out),
            "--lang",
            "wgsl",
            "--out",
            s(&dir.join("e.wgsl")),
        ],
        vec!["report", "--fits", s(&out), "--out", s(&dir.join("r"))],
    ] {
        let o = normfit(&args);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

/// Sends `signal` to `child` after `after` seconds; returns the seconds from the signal to
/// its exit (at most `limit`, after which the child is killed and the test fails).
fn signal_after(child: &mut std::process::Child, signal: &str, after: f64, limit: f64) -> f64 {
    std::thread::sleep(std::time::Duration::from_secs_f64(after));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the command ended before the signal"
    );
    let sent = std::time::Instant::now();
    let k = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    loop {
        if child.try_wait().unwrap().is_some() {
            return sent.elapsed().as_secs_f64();
        }
        if sent.elapsed().as_secs_f64() > limit {
            let _ = child.kill();
            panic!("still running {limit} s after {signal}");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn ctrl_c_and_sigterm_stop_the_search_and_the_polish_keeping_the_best() {
    let dir = temp_dir("hostile-15");
    // The polish: a short search of deep programs, then a polish of many candidates and rounds
    // (about a minute on the development box).
    let polish: &[&str] = &[
        "--population-size",
        "300",
        "--generations",
        "2",
        "--init-depth",
        "6,8",
        "--polish",
        "--polish-candidates",
        "64",
        "--polish-rounds",
        "10000",
        "--polish-iterations",
        "100",
    ];
    // The search: generations without end.
    let search: &[&str] = &["--population-size", "2000", "--generations", "100000"];
    for (phase, flags, signal) in [
        ("polish", polish, "-INT"),
        ("polish", polish, "-TERM"),
        ("search", search, "-INT"),
        ("search", search, "-TERM"),
    ] {
        let out = dir.join(format!("{phase}{signal}.json"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_normfit"))
            .current_dir(root())
            .args([
                "fit",
                "--data",
                "data/train_full.csv",
                "--features",
                "n,k,Q",
            ])
            .args(["--target", "coef", "--random-state", "1", "--out"])
            .arg(&out)
            .args(flags)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let secs = signal_after(&mut child, signal, 3.0, 10.0);
        let o = child.wait_with_output().unwrap();
        assert!(
            o.status.success(),
            "{phase} {signal}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(secs < 3.0, "{phase} {signal}: {secs} s after the signal");
        let rec: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(rec["stopped_by"], "interrupted", "{phase} {signal}");
        assert_eq!(rec["interrupted"], true);
        if phase == "polish" {
            // The search had finished: the polish was what the signal stopped.
            assert_eq!(rec["generations_run"], 2);
            assert!(rec["polish"].is_object(), "{rec}");
        }
        // The record is whole: every consumer takes it.
        let o = normfit(&["score", "--fit", s(&out)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
}

#[test]
fn messages_quote_no_file_contents_and_fifos_never_block() {
    let dir = temp_dir("hostile-16");
    let secret = dir.join("secret.txt");
    std::fs::write(&secret, "SECRET-LINE root:x:0:0,hunter2\nmore\n").unwrap();
    let f = record_with(&dir, "points.json", |v| {
        v["data"] = serde_json::json!(s(&secret));
    });
    for args in [
        vec!["score", "--fit", s(&f)],
        vec!["report", "--fits", s(&f), "--out", s(&dir.join("r"))],
    ] {
        let o = normfit(&args);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("SECRET") && !err.contains("hunter2"), "{err}");
    }
    let o = normfit(&["score", "--program", "n", "--data", s(&secret)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(!err.contains("SECRET") && !err.contains("hunter2"), "{err}");
    // A FIFO where a file is read: refused at once, never waited on.
    let fifo = dir.join("fifo");
    let mk = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(mk.success());
    let via_record = record_with(&dir, "fifo.json", |v| {
        v["data"] = serde_json::json!(s(&fifo))
    });
    for args in [
        vec!["score", "--fit", s(&fifo)],
        vec!["score", "--fit", s(&via_record)],
        vec!["score", "--program", "n", "--data", s(&fifo)],
        vec![
            "report",
            "--fits",
            s(&via_record),
            "--out",
            s(&dir.join("r2")),
        ],
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_normfit"))
            .current_dir(root())
            .args(&args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let t = std::time::Instant::now();
        while child.try_wait().unwrap().is_none() {
            if t.elapsed().as_secs() > 10 {
                let _ = child.kill();
                panic!("{args:?} blocked on a FIFO");
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        assert_eq!(child.wait().unwrap().code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("fifo"), "{err}");
    }
}

#[test]
fn a_number_that_underflows_to_zero_is_refused_not_read_as_zero() {
    for args in [
        vec![
            "sample", "--n", "50", "--k", "3", "--Q", "0.5", "--use", "phong", "--u1", "1e-400",
            "--u2", "0.5",
        ],
        vec!["coef", "--n", "1e-400", "--k", "3", "--Q", "0.5"],
    ] {
        let out = normfit(&args);
        assert_usage_error(&out, "would read as 0");
    }
    // A zero written as zero stays zero.
    let out = normfit(&[
        "sample", "--n", "50", "--k", "3", "--Q", "0.5", "--use", "phong", "--u1", "0e-400",
        "--u2", "0.5",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_second_report_into_a_folder_another_is_writing_is_refused_and_stale_temporaries_go() {
    let dir = temp_dir("report-lock");
    let out = dir.join("rep");
    std::fs::create_dir_all(&out).unwrap();
    // A temporary a killed writer left two hours ago, and one a live writer made just now.
    let stale = out.join(".normfit-AbC123.png");
    let fresh = out.join(".normfit-XyZ789.png");
    std::fs::write(&stale, b"partial").unwrap();
    std::fs::write(&fresh, b"partial").unwrap();
    let two_hours_ago = std::time::SystemTime::now() - std::time::Duration::from_secs(7200);
    std::fs::File::options()
        .write(true)
        .open(&stale)
        .unwrap()
        .set_modified(two_hours_ago)
        .unwrap();
    // Another writer holds the folder.
    let held = normfit::io::FolderWriter::hold(&out).unwrap();
    let fit = root().join("fits/paper_low.json");
    let r = normfit(&["report", "--fits", s(&fit), "--out", s(&out)]);
    assert_usage_error(&r, "another normfit is writing a report into this folder");
    assert!(!out.join("report.md").exists());
    drop(held);
    let r = normfit(&["report", "--fits", s(&fit), "--out", s(&out)]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(out.join("report.md").exists());
    assert!(!stale.exists(), "the stale temporary was left");
    assert!(fresh.exists(), "a live writer's temporary was removed");
}

#[test]
fn a_constant_no_f32_holds_is_refused_naming_the_scene_material() {
    let dir = temp_dir("f32-material");
    let scene = dir.join("scene.json");
    std::fs::write(
        &scene,
        r#"{"materials": [{"name": "mirror_like", "n": 1e300, "k": 3, "Q": 0.5}]}"#,
    )
    .unwrap();
    let out_path = dir.join("out.wgsl");
    let fit = root().join("fits/best_full.json");
    let out = normfit(&[
        "codegen",
        "--fits",
        s(&fit),
        "--scene",
        s(&scene),
        "--fixed",
        "exact",
        "--lang",
        "wgsl",
        "--out",
        s(&out_path),
    ]);
    assert_usage_error(&out, "scene material 'mirror_like': the constant 1.8");
    assert!(!out_path.exists());
}

#[test]
fn a_bad_cell_is_named_by_its_line_and_column_and_its_text_is_never_quoted() {
    let dir = temp_dir("hostile-cells");
    // A NaN in the target: named like a feature's, before any check reads its values.
    let nan = dir.join("nan_target.csv");
    std::fs::write(
        &nan,
        "n,k,Q,coef\n10,1,0.1,0.5\n20,1,0.2,NaN\n30,2,0.3,0.7\n",
    )
    .unwrap();
    let out = dir.join("never.json");
    let o = normfit(&[
        "fit",
        "--data",
        s(&nan),
        "--target",
        "coef",
        "--out",
        s(&out),
    ]);
    assert_usage_error(&o, "line 3, column 'coef': not a finite number");
    assert!(!out.exists());
    // Text that is not a number: the line, the column and what is allowed, not the text.
    let odd = dir.join("odd_cell.csv");
    std::fs::write(
        &odd,
        "n,k,Q,coef\n10,1,np.float64(0.2427),0.5\n20,1,0.2,0.6\n",
    )
    .unwrap();
    for args in [
        vec![
            "fit",
            "--data",
            s(&odd),
            "--target",
            "coef",
            "--out",
            s(&out),
        ],
        vec!["score", "--program", "n", "--data", s(&odd)],
    ] {
        let o = normfit(&args);
        assert_usage_error(&o, "line 2, column 'Q': not a number (allowed:");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !err.contains("np.float64") && !err.contains("0.2427"),
            "{err}"
        );
    }
}
