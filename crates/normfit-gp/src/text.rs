//! Text helpers every layer shares: stderr output that never panics, error-message quoting,
//! round-trip number formatting and the serde forms of numbers that may not be finite.

use std::io::Write;

/// Writes `text` to stderr, ignoring failure: progress and diagnostics must never turn a closed
/// or full stderr into a panic (`eprint!` would).
pub fn stderr_text(text: &str) {
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// `eprintln!` that cannot panic ([`stderr_text`]).
#[macro_export]
macro_rules! say_err {
    ($($t:tt)*) => {
        $crate::text::stderr_text(&(format!($($t)*) + "\n"))
    };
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

/// serde for an `f64` that may not be finite: a JSON number, or the strings `"NaN"`, `"inf"`,
/// `"-inf"` (what Python's `float()` reads).
pub mod finite_or_text {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Writes a number, or its text when not finite.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_str(&super::fmt_f64(*v))
        }
    }

    /// Reads a number or `"NaN"`, `"inf"`, `"-inf"`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        use super::NumberOrText;
        match NumberOrText::deserialize(d)? {
            NumberOrText::Num(v) => Ok(v),
            NumberOrText::Text(t) => match t.as_str() {
                "NaN" | "nan" => Ok(f64::NAN),
                "inf" => Ok(f64::INFINITY),
                "-inf" => Ok(f64::NEG_INFINITY),
                _ => Err(serde::de::Error::custom(format!(
                    "'{}' is not a number",
                    super::short(&t)
                ))),
            },
        }
    }

    /// The same for an optional value (`null` is `None`).
    pub mod option {
        use serde::{Deserialize, Deserializer, Serializer};

        /// Writes `null`, a number, or its text when not finite.
        pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
            match v {
                Some(v) => super::serialize(v, s),
                None => s.serialize_none(),
            }
        }

        /// Reads `null`, a number or `"NaN"`, `"inf"`, `"-inf"`.
        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
            #[derive(Deserialize)]
            struct Wrap(#[serde(with = "super")] f64);
            Ok(Option::<Wrap>::deserialize(d)?.map(|w| w.0))
        }
    }
}
