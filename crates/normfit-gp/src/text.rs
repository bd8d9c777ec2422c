//! Text helpers every layer shares: stderr output that never panics, error-message quoting,
//! round-trip number formatting and the serde forms of numbers written as `null` or as text.

use std::io::Write;

/// Writes `text` to stderr, ignoring failure: progress and diagnostics must never turn a closed
/// or full stderr into a panic (`eprint!` would).
pub fn stderr_text(text: &str) {
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// `text` for an error message: at most 40 characters (longer text is cut, with `...`), so a
/// message stays one readable line whatever the input.
pub fn short(text: &str) -> String {
    let t: String = text
        .chars()
        .take(40)
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    if text.chars().count() > 40 {
        format!("{t}...")
    } else {
        t
    }
}

/// The shortest decimal that parses back to exactly `v` (Rust's float formatting is
/// shortest-round-trip); exponent notation for very large or small magnitudes.
pub fn fmt_f64(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || v.is_nan() || v.is_infinite() || (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// serde: an `f64` written as `null` when not finite (serde_json's behaviour) is read back as
/// NaN.
pub fn nullable_f64<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A JSON value that is a number or a string (for fields that take either, such as
/// `parsimony_coefficient` or a non-finite number written as text).
#[derive(serde::Deserialize)]
#[serde(untagged)]
pub enum NumberOrText {
    /// A number.
    Num(f64),
    /// A string.
    Text(String),
}
