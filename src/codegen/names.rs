//! Names in generated code: Rust's keywords, and identifiers made from names in the input (a
//! name from input is checked, never pasted: it becomes an identifier or escaped text).

use super::emit::{self};
use crate::error::{Error, Result};

/// A Rust identifier from a name: lowercase letters, digits and underscores, not starting with
/// a digit.
/// Rust's keywords (strict, reserved and 2024-edition), which no generated name may be.
pub(super) const KEYWORDS: [&str; 52] = [
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen", "union",
];

/// The lowercase Rust identifier of a name from input: it must be one already (ASCII letters,
/// digits and `_`, not starting with a digit, not `_` alone, not a keyword), or a typed error
/// names it. A name from input never becomes code any other way.
pub(super) fn ident(name: &str, what: &str) -> Result<String> {
    let s = name.to_ascii_lowercase();
    let word = !s.is_empty()
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !s.starts_with(|c: char| c.is_ascii_digit())
        && s != "_";
    if !word || KEYWORDS.contains(&s.as_str()) {
        return Err(Error::param(
            what,
            format!("'{}'", crate::io::short(&emit::doc_text(name))),
            "a Rust identifier (ASCII letters, digits and '_', not starting with a digit) that is not a keyword",
        ));
    }
    Ok(s)
}

/// A fit's function suffix: its file stem, which must be ASCII letters, digits and `_` (it
/// follows `coef_`, so a leading digit or a keyword is fine).
pub(super) fn fit_ident(name: &str) -> Result<String> {
    let s = name.to_ascii_lowercase();
    if s.is_empty() || !s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(Error::param(
            "fit file name",
            format!("'{}'", crate::io::short(&emit::doc_text(name))),
            "a file stem of ASCII letters, digits and '_' (it names the function coef_<stem>)",
        ));
    }
    Ok(s)
}
