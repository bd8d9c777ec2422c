//! The engine's shape: its modules import one another without a cycle (a step of the loop never
//! imports the loop), and nothing in it names normfit or a BRDF module (it is built without
//! them: its `Cargo.toml` has no such dependency).

mod modgraph;

use modgraph::{Graph, cycle};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Each module of `src/` with the sibling modules its code (not its comments, not its tests)
/// refers to through `super::` or `crate::` ([`modgraph`], the reader normfit's own
/// architecture test shares).
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    Graph::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src")).siblings("")
}

#[test]
fn the_engines_modules_import_one_another_without_a_cycle() {
    let g = imports();
    assert!(g.len() >= 15, "{g:?}");
    // The loop composes the steps; the steps know the population's data, never the loop.
    for step in [
        "steps",
        "init",
        "selection",
        "variation",
        "archive",
        "polish",
        "console",
        "individual",
    ] {
        assert!(
            !g[step].contains("regressor"),
            "{step} imports the loop: {:?}",
            g[step]
        );
    }
    // The loop knows the composed steps (and the final polish), not how they are made.
    assert!(g["regressor"].contains("steps") && g["regressor"].contains("polish"));
    assert!(!g["regressor"].contains("variation") && !g["regressor"].contains("init"));
    assert!(g["steps"].contains("variation") && g["steps"].contains("init"));
    assert_eq!(cycle(&g), None);
}

#[test]
fn the_cycle_check_finds_a_cycle() {
    let mut g = imports();
    g.get_mut("program").unwrap().insert("regressor".into());
    assert!(cycle(&g).is_some());
}

#[test]
fn the_engine_names_no_brdf_module_and_depends_on_nothing_of_normfit() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    let deps = manifest.split("[dependencies]").nth(1).unwrap();
    for line in deps.lines().filter(|l| l.contains('=')) {
        let name = line.split('=').next().unwrap().trim();
        assert!(
            [
                "rand",
                "rand_chacha",
                "rayon",
                "serde",
                "serde_json",
                "thiserror"
            ]
            .contains(&name),
            "unexpected dependency {name}"
        );
    }
    for e in std::fs::read_dir(root.join("src")).unwrap() {
        let p = e.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        for word in ["normfit::", "lobe::", "integral::", "BRDF", "brdf", "coef("] {
            let code: Vec<&str> = text
                .lines()
                .filter(|l| !l.trim_start().starts_with("//"))
                .filter(|l| l.contains(word))
                .collect();
            assert!(code.is_empty(), "{}: {word}: {code:?}", p.display());
        }
    }
}
