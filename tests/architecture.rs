//! normfit's shape: dependencies point one way. Within every module of `src/` its children
//! import one another without a cycle; the integrals (the math) import nothing that uses them
//! (records, reports, code generation, the CLI); code generation is a tree whose leaves (names
//! and text, the lowered IR) import no other part of it. The graph is read by the engine's
//! reader (`crates/normfit-gp/tests/modgraph`), shared by path.
//!
//! A child may use what its parent module defines (a record's views use `FitRecord`); only
//! edges between siblings count, with re-exports followed to where a name comes from.

#[path = "../crates/normfit-gp/tests/modgraph/mod.rs"]
mod modgraph;

use modgraph::{Graph, cycle};
use std::path::Path;

fn graph() -> Graph {
    Graph::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"))
}

#[test]
fn no_module_of_src_has_children_that_import_one_another_in_a_cycle() {
    let g = graph();
    let parents = g.parents();
    for p in [
        "", "codegen", "report", "record", "family", "cli", "simplify",
    ] {
        assert!(parents.contains(p), "{p} is not a parent: {parents:?}");
    }
    for p in &parents {
        let s = g.siblings(p);
        assert_eq!(
            cycle(&s),
            None,
            "a cycle among the children of '{p}': {s:?}"
        );
    }
}

#[test]
fn the_integrals_import_nothing_that_uses_them() {
    let top = graph().siblings("");
    let uses = [
        "record",
        "report",
        "codegen",
        "reproduce",
        "bench",
        "kulla_conty",
        "formula",
        "accuracy",
        "cli",
    ];
    for math in [
        "integral",
        "quadrature",
        "lobe",
        "family",
        "material",
        "derived",
        "grid",
        "furnace",
        "sampling",
    ] {
        let deps = &top[math];
        for u in uses {
            assert!(!deps.contains(u), "{math} imports {u}: {deps:?}");
        }
    }
    // Nothing in the library imports the CLI (it lives in the binary).
    for (m, deps) in &top {
        assert!(!deps.contains("cli") || m == "cli", "{m} imports the CLI");
    }
}

#[test]
fn codegen_leaves_names_and_the_ir_import_no_other_part_of_codegen() {
    let cg = graph().siblings("codegen");
    assert!(cg.len() >= 12, "{cg:?}");
    for leaf in ["names", "ir", "dag"] {
        assert!(cg[leaf].is_empty(), "{leaf} imports {:?}", cg[leaf]);
    }
    // Quantities, shaders and kernels print the one IR; none of them assembles a module.
    for printer in ["quantities", "shader", "kernel"] {
        assert!(cg[printer].contains("ir"), "{printer}: {:?}", cg[printer]);
        assert!(
            !cg[printer].contains("assemble"),
            "{printer} imports the assembly"
        );
    }
    assert!(!cg["quantities"].contains("shader") || !cg["shader"].contains("quantities"));
}

#[test]
fn the_cycle_check_finds_a_cycle_between_siblings_and_follows_re_exports() {
    let g = graph();
    let mut s = g.siblings("codegen");
    s.get_mut("ir").unwrap().insert("shader".into());
    assert!(cycle(&s).is_some());
    // `crate::Material` is re-exported by lib.rs from `material`: the edge lands there.
    assert!(
        g.edges["derived"].contains("material"),
        "{:?}",
        g.edges["derived"]
    );
    // `super::FitInfo` in codegen::scene is re-exported from codegen::fitinfo.
    assert!(g.edges["codegen::scene"].contains("codegen::fitinfo"));
}

/// The longest a function may be, in lines.
const MAX_FUNCTION_LINES: usize = 120;

#[test]
fn no_function_of_normfit_its_engine_or_its_python_crate_is_longer_than_120_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for dir in ["src", "crates/normfit-gp/src", "python/rust"] {
        let long = modgraph::long_functions(&root.join(dir), MAX_FUNCTION_LINES);
        assert!(
            long.is_empty(),
            "functions over {MAX_FUNCTION_LINES} lines: {long:?}"
        );
    }
    // The reader sees a long function (and not the braces of a string or a comment).
    let text = format!(
        "fn short() {{ let s = \"{{\"; }}\n// fn commented() {{\nfn long() {{\n{}}}\n",
        "    let c = '{';\n".repeat(130)
    );
    let dir = std::env::temp_dir().join(format!("normfit-arch-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("x.rs"), text).unwrap();
    let found = modgraph::long_functions(&dir, MAX_FUNCTION_LINES);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(found.len(), 1, "{found:?}");
    assert_eq!((found[0].0, found[0].2.as_str()), (132, "long"));
}

#[test]
fn no_function_takes_so_many_arguments_that_clippy_must_be_silenced() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for dir in ["src", "crates/normfit-gp/src", "python/rust", "tests"] {
        for p in modgraph::rust_files(&root.join(dir)) {
            let code = modgraph::code_only(&std::fs::read_to_string(&p).unwrap());
            assert!(
                !code.contains("too_many_arguments"),
                "{} silences clippy's too_many_arguments",
                p.display()
            );
        }
    }
}

/// The `.rs` files under `dir`, recursively.
fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The string literals of `src` that are exactly one of `names` (a name inside a longer text,
/// such as a help line, does not count).
fn name_literals<'a>(src: &str, names: &[&'a str]) -> Vec<&'a str> {
    names
        .iter()
        .filter(|n| src.contains(&format!("\"{n}\"")))
        .copied()
        .collect()
}

#[test]
fn no_family_is_matched_by_its_name_string_outside_its_definition() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let names: Vec<&str> = normfit::family::all().iter().map(|f| f.name).collect();
    assert!(names.len() >= 4, "{names:?}");
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    rust_files(&root.join("python/rust"), &mut files);
    let family_dir = root.join("src/family");
    let offenders: Vec<String> = files
        .iter()
        .filter(|p| !p.starts_with(&family_dir))
        .filter_map(|p| {
            let found = name_literals(&std::fs::read_to_string(p).unwrap(), &names);
            (!found.is_empty()).then(|| format!("{}: {found:?}", p.display()))
        })
        .collect();
    assert!(
        offenders.is_empty(),
        "family names matched as strings: {offenders:?}"
    );
    // The check sees a literal, and not a name inside a longer text.
    assert_eq!(
        name_literals("if f.name == \"ggx-dfg\" {", &names),
        ["ggx-dfg"]
    );
    assert!(name_literals("help = \"ggx-dfg (the split sum)\"", &names).is_empty());
}
