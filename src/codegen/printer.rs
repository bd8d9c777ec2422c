//! One printer per target: the language's syntax and the one set of helpers ([`Helper`]) that the
//! module's functions call, filled as they are printed and printed once with them: after the
//! functions in Rust, before them in the shading languages (GLSL calls only what is declared
//! above). Every function of a module is printed through the same printer, so a helper is
//! printed once however many functions call it, and never when none does.

use super::emit::rust_helper;
use super::ir::Helper;
use super::shader;
use super::syntax::{Lang, Syntax};
use std::collections::BTreeSet;

/// A module's printer: its target language and the helpers its functions call so far.
#[derive(Debug)]
pub struct Printer {
    lang: Lang,
    helpers: BTreeSet<Helper>,
}

impl Printer {
    /// A printer for `lang`, with no helper used yet.
    pub fn new(lang: Lang) -> Printer {
        Printer {
            lang,
            helpers: BTreeSet::new(),
        }
    }

    /// The target language.
    pub fn lang(&self) -> Lang {
        self.lang
    }

    /// The target's syntax.
    pub fn syntax(&self) -> &'static dyn Syntax {
        self.lang.syntax()
    }

    /// Notes helpers a printed function calls.
    pub fn uses(&mut self, helpers: impl IntoIterator<Item = Helper>) {
        self.helpers.extend(helpers);
    }

    /// The module's items with the helpers' sources in place: after `items` in Rust, before
    /// them in the shading languages.
    pub fn finish(self, mut items: Vec<String>) -> Vec<String> {
        let f32 = self.syntax().is_f32();
        let sources: Vec<String> = self
            .helpers
            .iter()
            .filter_map(|&h| {
                if f32 {
                    shader::helper(self.lang, h)
                } else {
                    rust_helper(h).map(str::to_string)
                }
            })
            .collect();
        if f32 {
            items.splice(0..0, sources);
        } else {
            items.extend(sources);
        }
        items
    }
}
