//! The record's paths: absolute in memory, relative to the record's folder on disk, and as
//! generated text shows them.

use crate::error::{Error, Result};
use std::path::{Component, Path, PathBuf};

/// `p` as generated text shows it ([`super::Fit::shown_path`]).
pub fn shown_path(p: &Path) -> String {
    if p.is_relative() {
        return p.display().to_string();
    }
    let below = std::env::current_dir()
        .ok()
        .and_then(|d| p.strip_prefix(d).ok().map(Path::to_path_buf));
    match below {
        Some(r) if !r.as_os_str().is_empty() => r.display().to_string(),
        _ => p
            .file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned()),
    }
}

/// `p` made absolute (from the current folder) and lexically normalized.
pub fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p)
        .map(|a| normalize(&a))
        .map_err(|e| Error::io(p, e))
}

/// `.` removed and `..` applied lexically (symbolic links are not resolved).
pub(super) fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push(c);
                }
            }
            other => out.push(other),
        }
    }
    out
}

/// `target` relative to the folder `base` (both absolute and normalized); `target` itself if
/// they share no root.
pub fn relative_to(target: &Path, base: &Path) -> PathBuf {
    let t: Vec<Component> = target.components().collect();
    let b: Vec<Component> = base.components().collect();
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return target.to_path_buf();
    }
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for c in &t[common..] {
        out.push(c);
    }
    out
}
