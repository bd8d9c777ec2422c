//! The import graph of a crate's modules, read from its source: the one reader both crates'
//! architecture tests use (the engine's `tests/architecture.rs` and normfit's, which includes
//! this file by path).
//!
//! A module is a file under `src/` (`a/b.rs` and `a/b/mod.rs` are both `a::b`; `lib.rs` and
//! `main.rs` are the root, ``""``). Its code is the text before its first `#[cfg(test)]`, without
//! comment lines. A reference is a path that starts with `crate::`, `super::` or `self::`
//! (`super::{a, b::c}` names each of `a` and `b`); it points at the longest module prefix of
//! the path, and a name a module re-exports with `pub use` points through to where it comes from.
#![allow(dead_code)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Modules by path (`"codegen::shader"`) and the modules each one refers to.
pub struct Graph {
    pub edges: BTreeMap<String, BTreeSet<String>>,
}

fn join(parts: &[String]) -> String {
    parts.join("::")
}

fn code_of(text: &str) -> String {
    text.split("#[cfg(test)]")
        .next()
        .unwrap_or("")
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

fn read_tree(dir: &Path, prefix: &[String], out: &mut BTreeMap<Vec<String>, String>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        let stem = p.file_stem().unwrap().to_str().unwrap().to_string();
        if p.is_dir() {
            let mut sub = prefix.to_vec();
            sub.push(stem);
            read_tree(&p, &sub, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            let mut path = prefix.to_vec();
            if !["mod", "lib", "main"].contains(&stem.as_str()) {
                path.push(stem);
            }
            out.insert(path, code_of(&std::fs::read_to_string(&p).unwrap()));
        }
    }
}

fn ident_end(s: &str) -> usize {
    s.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len())
}

/// Every path that starts at `kind::` in `code`: its leading segments and the names it ends on.
fn paths<'a>(code: &'a str, kind: &str) -> Vec<(Vec<&'a str>, Vec<&'a str>)> {
    let mut out = Vec::new();
    let pat = format!("{kind}::");
    for (i, _) in code.match_indices(&pat) {
        let before = code[..i].chars().next_back();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let mut rest = &code[i + pat.len()..];
        let mut segs = Vec::new();
        loop {
            if let Some(inner) = rest.strip_prefix('{') {
                let group = inner.split('}').next().unwrap_or("");
                let names = group
                    .split(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                    .filter(|w| !w.is_empty())
                    .collect();
                out.push((segs, names));
                break;
            }
            let n = ident_end(rest);
            let word = &rest[..n];
            if word.is_empty() {
                out.push((segs, vec![]));
                break;
            }
            rest = &rest[n..];
            match rest.strip_prefix("::") {
                Some(r) => {
                    segs.push(word);
                    rest = r;
                }
                None => {
                    out.push((segs, vec![word]));
                    break;
                }
            }
        }
    }
    out
}

impl Graph {
    /// The graph of the crate whose sources are under `src`.
    pub fn load(src: &Path) -> Graph {
        let mut files = BTreeMap::new();
        read_tree(src, &[], &mut files);
        let modules: BTreeSet<Vec<String>> = files.keys().cloned().collect();
        // `pub use a::b::{C, D}` in a module: C and D point at module `a::b` (resolved there).
        let mut reexports: BTreeMap<(Vec<String>, String), Vec<String>> = BTreeMap::new();
        let resolve_base = |m: &Vec<String>, kind: &str, segs: &[&str]| -> Vec<String> {
            let mut base: Vec<String> = match kind {
                "crate" => vec![],
                "super" => m[..m.len().saturating_sub(1)].to_vec(),
                _ => m.clone(),
            };
            for s in segs {
                if *s == "super" {
                    base.pop();
                } else {
                    base.push((*s).to_string());
                }
            }
            base
        };
        let longest = |path: &[String]| -> Vec<String> {
            (0..=path.len())
                .rev()
                .map(|i| path[..i].to_vec())
                .find(|p| modules.contains(p))
                .unwrap_or_default()
        };
        for (m, code) in &files {
            for line in code
                .lines()
                .filter(|l| l.trim_start().starts_with("pub use "))
            {
                let body = line.trim_start().trim_start_matches("pub use ");
                let (kind, body) = ["crate::", "super::", "self::"]
                    .iter()
                    .find_map(|k| body.strip_prefix(k).map(|b| (k.trim_end_matches("::"), b)))
                    .unwrap_or(("self", body));
                let spec = format!("{kind}::{body}");
                for (segs, names) in paths(&spec, kind) {
                    let base = resolve_base(m, kind, &segs);
                    for n in names {
                        let mut p = base.clone();
                        p.push(n.to_string());
                        reexports.insert((m.clone(), n.to_string()), longest(&p));
                    }
                }
            }
        }
        let mut edges = BTreeMap::new();
        for (m, code) in &files {
            let mut deps = BTreeSet::new();
            for kind in ["crate", "super", "self"] {
                for (segs, names) in paths(code, kind) {
                    let base = resolve_base(m, kind, &segs);
                    for n in names.iter().copied().chain(names.is_empty().then_some("")) {
                        let mut p = base.clone();
                        if !n.is_empty() {
                            p.push(n.to_string());
                        }
                        let mut t = longest(&p);
                        if let Some(via) = reexports.get(&(t.clone(), n.to_string())) {
                            t = via.clone();
                        }
                        if &t != m {
                            deps.insert(join(&t));
                        }
                    }
                }
            }
            edges.insert(join(m), deps);
        }
        Graph { edges }
    }

    /// The modules directly inside `parent` (`""` for the root) and, for each, the siblings
    /// its subtree refers to. A reference to an ancestor (a child using the type its parent
    /// defines) or into its own subtree is not a sibling edge.
    pub fn siblings(&self, parent: &str) -> BTreeMap<String, BTreeSet<String>> {
        let depth = if parent.is_empty() {
            0
        } else {
            parent.split("::").count()
        };
        let child_of = |m: &str| -> Option<String> {
            let parts: Vec<&str> = if m.is_empty() {
                vec![]
            } else {
                m.split("::").collect()
            };
            let inside = parent.is_empty() || m.starts_with(&format!("{parent}::"));
            (inside && parts.len() > depth).then(|| parts[depth].to_string())
        };
        let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (m, deps) in &self.edges {
            let Some(a) = child_of(m) else { continue };
            let entry = out.entry(a.clone()).or_default();
            for d in deps {
                if let Some(b) = child_of(d).filter(|b| *b != a) {
                    entry.insert(b);
                }
            }
        }
        out
    }

    /// Every module that has children.
    pub fn parents(&self) -> BTreeSet<String> {
        self.edges
            .keys()
            .filter_map(|m| m.rsplit_once("::").map(|(p, _)| p.to_string()))
            .chain(std::iter::once(String::new()))
            .collect()
    }
}

/// A cycle of `g`, as the modules along it (first = last), if it has one.
pub fn cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        u: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(u.to_string(), 1);
        stack.push(u.to_string());
        for v in g.get(u).into_iter().flatten() {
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

/// `text` with its comments and the insides of its string and char literals blanked (newlines
/// kept), so that braces and `fn` are only the code's.
pub fn code_only(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let keep_lines = |s: &[char], out: &mut String| {
        out.extend(s.iter().map(|&ch| if ch == '\n' { '\n' } else { ' ' }));
    };
    while i < c.len() {
        let rest = &c[i..];
        if rest.starts_with(&['/', '/']) {
            let end = rest.iter().position(|&ch| ch == '\n').unwrap_or(rest.len());
            keep_lines(&rest[..end], &mut out);
            i += end;
        } else if rest.starts_with(&['/', '*']) {
            let mut depth = 0;
            let mut j = 0;
            while j < rest.len() {
                if rest[j..].starts_with(&['/', '*']) {
                    depth += 1;
                    j += 2;
                } else if rest[j..].starts_with(&['*', '/']) {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            keep_lines(&rest[..j.min(rest.len())], &mut out);
            i += j;
        } else if rest[0] == 'r'
            && (i == 0 || !(c[i - 1].is_ascii_alphanumeric() || c[i - 1] == '_'))
            && rest.len() > 1
            && (rest[1] == '"' || rest[1] == '#')
        {
            let hashes = rest[1..].iter().take_while(|&&ch| ch == '#').count();
            if rest.get(1 + hashes) != Some(&'"') {
                out.push(rest[0]);
                i += 1;
                continue;
            }
            let close: Vec<char> = std::iter::once('"')
                .chain(std::iter::repeat_n('#', hashes))
                .collect();
            let body = 2 + hashes;
            let end = (body..rest.len())
                .find(|&j| rest[j..].starts_with(&close))
                .map_or(rest.len(), |j| j + close.len());
            out.push_str("\"\"");
            keep_lines(&rest[2..end.saturating_sub(1)], &mut out);
            i += end;
        } else if rest[0] == '"' {
            let mut j = 1;
            while j < rest.len() && rest[j] != '"' {
                j += if rest[j] == '\\' { 2 } else { 1 };
            }
            out.push_str("\"\"");
            keep_lines(&rest[1..j.min(rest.len())], &mut out);
            i += j + 1;
        } else if rest[0] == '\'' {
            // A char literal ('x', '\n', '\u{..}'), else a lifetime.
            let len = if rest.get(1) == Some(&'\\') {
                rest[2..].iter().position(|&ch| ch == '\'').map(|p| p + 3)
            } else if rest.get(2) == Some(&'\'') {
                Some(3)
            } else {
                None
            };
            match len {
                Some(n) => {
                    out.push_str("' '");
                    i += n;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            out.push(rest[0]);
            i += 1;
        }
    }
    out
}

/// Every `.rs` file under `dir`, at any depth.
pub fn rust_files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                files.push(p);
            }
        }
    }
    files
}

/// Every function under `dir` longer than `limit` lines (from its `fn` line to its closing
/// brace): `(lines, file, name)`.
pub fn long_functions(dir: &Path, limit: usize) -> Vec<(usize, String, String)> {
    let mut out = Vec::new();
    for p in rust_files(dir) {
        let code = code_only(&std::fs::read_to_string(&p).unwrap());
        let bytes = code.as_bytes();
        for (at, _) in code.match_indices("fn ") {
            if at > 0 && (bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_') {
                continue;
            }
            let after = &code[at + 3..];
            let name_len = ident_end(after);
            if name_len == 0 {
                continue;
            }
            let Some(open) = after.find(['{', ';']) else {
                continue;
            };
            if after.as_bytes()[open] == b';' {
                continue;
            }
            let mut depth = 0usize;
            let mut close = None;
            for (j, b) in after[open..].bytes().enumerate() {
                match b {
                    b'{' => depth += 1,
                    b'}' => {
                        depth -= 1;
                        if depth == 0 {
                            close = Some(open + j);
                            break;
                        }
                    }
                    _ => {}
                }
            }
            let Some(close) = close else { continue };
            let lines = after[..close].matches('\n').count() + 1;
            if lines > limit {
                out.push((
                    lines,
                    p.display().to_string(),
                    after[..name_len].to_string(),
                ));
            }
        }
    }
    out.sort();
    out
}
