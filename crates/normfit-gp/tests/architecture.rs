//! The engine's shape: its modules import one another without a cycle (a step of the loop never
//! imports the loop), and nothing in it names normfit or a BRDF module (it is built without
//! them: its `Cargo.toml` has no such dependency).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Each module of `src/` with the sibling modules its code (not its comments, not its tests)
/// refers to through `super::` or `crate::`.
fn imports() -> BTreeMap<String, BTreeSet<String>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut names = BTreeSet::new();
    let mut texts = BTreeMap::new();
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let stem = p.file_stem().unwrap().to_str().unwrap().to_string();
        if stem == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let code: String = text
            .split("#[cfg(test)]")
            .next()
            .unwrap()
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        names.insert(stem.clone());
        texts.insert(stem, code);
    }
    let mut out = BTreeMap::new();
    for (m, code) in &texts {
        let mut deps = BTreeSet::new();
        for prefix in ["super::", "crate::"] {
            for (i, _) in code.match_indices(prefix) {
                let rest = &code[i + prefix.len()..];
                // `super::{a, b::c}` or `super::name`.
                let words: Vec<&str> = if let Some(inner) = rest.strip_prefix('{') {
                    inner
                        .split('}')
                        .next()
                        .unwrap()
                        .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                        .collect()
                } else {
                    vec![
                        rest.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                            .next()
                            .unwrap(),
                    ]
                };
                for w in words {
                    if names.contains(w) && w != m {
                        deps.insert(w.to_string());
                    }
                }
            }
        }
        out.insert(m.clone(), deps);
    }
    out
}

fn cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        u: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(u.to_string(), 1);
        stack.push(u.to_string());
        for v in &g[u] {
            match state.get(v.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|x| x == v).unwrap();
                    let mut c = stack[at..].to_vec();
                    c.push(v.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(v, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(u.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in g.keys() {
        if state.get(m.as_str()).copied().unwrap_or(0) != 0 {
            continue;
        }
        if let Some(c) = visit(m, g, &mut state, &mut Vec::new()) {
            return Some(c);
        }
    }
    None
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
