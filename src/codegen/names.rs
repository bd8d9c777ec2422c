//! Names and text in generated code: Rust's keywords, identifiers made from names in the input
//! (a name from input is checked, never pasted: it becomes an identifier or escaped text), the
//! escaping of text for comments, and float literals.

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
            format!("'{}'", crate::io::short(&doc_text(name))),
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
            format!("'{}'", crate::io::short(&doc_text(name))),
            "a file stem of ASCII letters, digits and '_' (it names the function coef_<stem>)",
        ));
    }
    Ok(s)
}

/// What may stand in a generated line comment, per language, and why the rest may not: every
/// language's comments are safe with printable ASCII alone, so [`doc_text`] keeps exactly that.
///
/// | language | ends a line comment | changes how the text reads |
/// |---|---|---|
/// | Rust | LF, CR (and rustc refuses a bare CR in a doc comment) | bidi controls U+202A-202E, U+2066-2069 (rustc's `text_direction_codepoint_in_comment` is deny by default) |
/// | WGSL | LF, VT, FF, CR, NEL U+0085, LS U+2028, PS U+2029 | bidi controls, as in any text a person reads |
/// | GLSL | LF, CR; a backslash before a line break continues the comment onto the next line | bidi controls |
///
/// Backticks become quotes (they open code spans in rustdoc), `*/` and `/*` get a space; a
/// backslash becomes its escape
/// `\u{005C}`, so none can stand before a line break (GLSL) and every `\u{...}` in a comment
/// is an escape. What is kept: printable ASCII (0x20-0x7E) but the backtick and the backslash.
///
/// `text` made safe inside a comment of every target language: control
/// characters become spaces, backticks quotes, and the backslash and every non-ASCII character
/// its escape `\u{XXXX}` (so no line or paragraph separator, NEL, bidi control or line
/// continuation reaches a comment).
pub fn doc_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '`' => out.push('\''),
            '\\' => out.push_str("\\u{005C}"),
            c if c.is_ascii_control() => out.push(' '),
            c if c.is_ascii() => out.push(c),
            c => out += &format!("\\u{{{:04X}}}", c as u32),
        }
    }
    // No block comment can open or close in the text either (the code has none, but the text
    // stays inert wherever it is pasted).
    out.replace("*/", "* /").replace("/*", "/ *")
}

/// A Rust float literal that parses back to exactly `v`.
pub fn literal(v: f64) -> String {
    if v.is_nan() {
        "f64::NAN".into()
    } else if v == f64::INFINITY {
        "f64::INFINITY".into()
    } else if v == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".into()
    } else {
        format!("{v:?}")
    }
}

/// Wraps `text` (a list of items separated by ", ") into doc-comment lines of at most `width`
/// characters after the `/// ` prefix.
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for (i, piece) in text.split(", ").enumerate() {
        let piece = if i == 0 {
            piece.to_string()
        } else {
            format!(", {piece}")
        };
        if !line.is_empty() && line.len() + piece.len() > width {
            lines.push(line.trim_end().to_string());
            line = piece.trim_start_matches(", ").to_string();
            if i > 0 {
                // Keep the separator at the end of the previous line.
                if let Some(last) = lines.last_mut() {
                    last.push(',');
                }
            }
        } else {
            line += &piece;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}
