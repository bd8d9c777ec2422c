//! How each target language spells what codegen prints: one [`Syntax`] per language
//! ([`Lang::syntax`]: Rust, WGSL, GLSL). The lowered forms (the kernels of `kernel`, the shader
//! statements of `shader`, the quantities of `quantities`) are built once and printed through
//! whichever syntax the target names, so the printers never branch on the language: the
//! spelling of a type, a literal, a cast, a select, a local, a function, a table or a constant
//! lives here, in one `impl` per language, beside what the language means for the output
//! (f64 and bit-exact, or f32; modules; the names it reserves).

use crate::error::{Error, Result};

/// How a local is bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Binding {
    /// Immutable, its type inferred where the language may (a shader's temporaries).
    Inferred,
    /// Immutable, with its type written where the language takes one.
    Typed,
    /// Mutable, with its type written where the language takes one.
    Mutable,
}

/// A target language.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Lang {
    /// Rust, f64, bit-for-bit the engine's arithmetic (without `--simplify`).
    #[default]
    Rust,
    /// WGSL (wgpu, Bevy), f32.
    Wgsl,
    /// GLSL, f32: a function library to include.
    Glsl,
}

impl Lang {
    /// Its command-line name.
    pub fn name(self) -> &'static str {
        self.syntax().name()
    }

    /// How it spells the lowered forms.
    pub(crate) fn syntax(self) -> &'static dyn Syntax {
        match self {
            Lang::Rust => &RustSyntax,
            Lang::Wgsl => &WgslSyntax,
            Lang::Glsl => &GlslSyntax,
        }
    }
}

/// A value's type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ty {
    /// f64 in Rust, f32 in the shading languages.
    Float,
    /// A table index: `usize` in Rust, `i32` in WGSL, `int` in GLSL.
    Int,
}

/// A function of one float (the shading languages have no `expm1`: a helper computes
/// `exp(x) - 1` without the cancellation near 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Un {
    /// `|x|`.
    Abs,
    /// `sqrt(x)`.
    Sqrt,
    /// `sin(x)`.
    Sin,
    /// `cos(x)`.
    Cos,
    /// `asin(x)`.
    Asin,
    /// The natural logarithm.
    Ln,
    /// `exp(x) - 1` without cancellation.
    Expm1,
}

/// A library function of several values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Math {
    /// `min(a, b)`.
    Min,
    /// `max(a, b)`.
    Max,
    /// `clamp(x, lo, hi)`.
    Clamp,
}

/// How a language converts a value to another type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cast {
    /// A suffix after the operand, which is parenthesized where needed (`x as usize`).
    Suffix(&'static str),
    /// A constructor call (`i32(x)`).
    Call(&'static str),
}

/// How a language selects between two values (both computed).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Select {
    /// `select(cond, then, other)` (the Rust helper emitted with the kernels).
    CondFirst,
    /// `select(other, then, cond)` (WGSL's built-in).
    CondLast,
    /// `cond ? then : other` (GLSL).
    Ternary,
}

/// A language's spelling of the lowered forms, and what it means for the output. The provided
/// methods are what WGSL and GLSL share (f32, no modules, no optional values, their library's
/// names, `return`); Rust overrides them.
pub trait Syntax: Sync {
    /// Its command-line name.
    fn name(&self) -> &'static str;
    /// The type's name.
    fn ty(&self, t: Ty) -> &'static str;
    /// The type of a sample (direction and pdf).
    fn sample_ty(&self) -> &'static str;
    /// How two values are selected between.
    fn select(&self) -> Select;
    /// A function's parameter.
    fn param(&self, name: &str, t: Ty) -> String;
    /// A function's first line, up to and including `{`, with `allow`ed lints where the
    /// language has them.
    fn function_open(&self, name: &str, params: &[String], ret: &str, allow: &[&str]) -> String;
    /// A local definition, bound as `binding` says.
    fn local(&self, name: &str, t: Ty, binding: Binding, value: &str) -> String;
    /// A sample (direction `r[0..3]`, pdf `r[3]`) as a value.
    fn sample(&self, r: &[String]) -> String;
    /// A function body that returns `then` where `cond` holds, else `other` (only the value
    /// chosen is computed), indented by four spaces.
    fn guarded_return(&self, cond: &str, then: &str, other: &str) -> String;
    /// A float constant (`value` a literal of this language).
    fn constant(&self, name: &str, value: &str) -> String;
    /// A constant array of floats (`values` literals of this language), `doc` before it.
    fn array(&self, doc: &str, name: &str, values: &[String]) -> String;

    /// Whether it computes in f32 (else in f64, bit-for-bit the engine's arithmetic).
    fn is_f32(&self) -> bool {
        true
    }
    /// Whether the output can be wrapped in a module (`--module`).
    fn has_modules(&self) -> bool {
        false
    }
    /// Whether the language has optional values (the no-scene output's dispatcher returns
    /// one: the coefficient from the fit whose domain holds the point, or none).
    fn has_options(&self) -> bool {
        false
    }
    /// Why `name` is reserved in the language, if it is.
    fn reserved(&self, _name: &str) -> Option<&'static str> {
        None
    }
    /// A line for the file's header comment, where the language needs one.
    fn header_note(&self) -> &'static str {
        ""
    }
    /// A float literal of `v`: a typed error where the language cannot hold it.
    fn literal(&self, v: f64) -> Result<String> {
        literal32(v)
    }
    /// The name that calls `f` on a float.
    fn unary(&self, f: Un) -> String {
        match f {
            Un::Abs => "abs",
            Un::Sqrt => "sqrt",
            Un::Sin => "sin",
            Un::Cos => "cos",
            Un::Asin => "asin",
            Un::Ln => "log",
            Un::Expm1 => "normfit_expm1",
        }
        .to_string()
    }
    /// The name that calls `f` on values of type `t`.
    fn math(&self, f: Math, _t: Ty) -> String {
        math_name(f).to_string()
    }
    /// How a value becomes a `to`.
    fn cast(&self, to: Ty) -> Cast {
        Cast::Call(self.ty(to))
    }
    /// Whether a kernel reads its tables through local references (`let t = &TABLE;`).
    fn table_aliases(&self) -> bool {
        false
    }
    /// The statement that returns `value` at a function's end.
    fn ret(&self, value: &str) -> String {
        format!("return {value};")
    }
    /// How a sample's parts are read, for its doc comment ("" where it is a tuple).
    fn sample_doc(&self) -> &'static str {
        " (xyz: the direction, w: the density)"
    }
    /// The source of a helper the printed `select` calls, where the language has none.
    fn select_helper(&self) -> Option<&'static str> {
        None
    }
    /// The finished source, made safe for the language's comments.
    fn finish(&self, source: String) -> String {
        source
    }
}

/// Rust: f64, bit-for-bit the engine's arithmetic.
pub struct RustSyntax;
/// WGSL: f32.
pub struct WgslSyntax;
/// GLSL: f32, a function library.
pub struct GlslSyntax;

impl Syntax for RustSyntax {
    fn name(&self) -> &'static str {
        "rust"
    }
    fn ty(&self, t: Ty) -> &'static str {
        match t {
            Ty::Float => "f64",
            Ty::Int => "usize",
        }
    }
    fn sample_ty(&self) -> &'static str {
        "([f64; 3], f64)"
    }
    fn select(&self) -> Select {
        Select::CondFirst
    }
    fn param(&self, name: &str, t: Ty) -> String {
        format!("{name}: {}", self.ty(t))
    }
    fn function_open(&self, name: &str, params: &[String], ret: &str, allow: &[&str]) -> String {
        let attr = if allow.is_empty() {
            String::new()
        } else {
            format!("#[allow({})]\n", allow.join(", "))
        };
        format!("{attr}pub fn {name}({}) -> {ret} {{\n", params.join(", "))
    }
    fn local(&self, name: &str, t: Ty, binding: Binding, value: &str) -> String {
        // Floats are f64 by inference; indices are annotated.
        let ty = if binding != Binding::Inferred && t == Ty::Int {
            format!(": {}", self.ty(t))
        } else {
            String::new()
        };
        let m = if binding == Binding::Mutable {
            "mut "
        } else {
            ""
        };
        format!("let {m}{name}{ty} = {value};")
    }
    fn sample(&self, r: &[String]) -> String {
        match r {
            [x, y, z, pdf] => format!("([{x}, {y}, {z}], {pdf})"),
            _ => String::new(),
        }
    }
    fn guarded_return(&self, cond: &str, then: &str, other: &str) -> String {
        format!("    if {cond} {{ {then} }} else {{ {other} }}\n")
    }
    fn constant(&self, name: &str, value: &str) -> String {
        format!("pub const {name}: f64 = {value};\n")
    }
    fn array(&self, doc: &str, name: &str, values: &[String]) -> String {
        // One value a line, as rustfmt lays out a long array; a static: clippy refuses large
        // const arrays (each use would copy it).
        let body: String = values.iter().map(|v| format!("    {v},\n")).collect();
        format!(
            "{doc}#[allow(clippy::approx_constant)]\nstatic {name}: [f64; {}] = [\n{body}];\n",
            values.len()
        )
    }

    fn is_f32(&self) -> bool {
        false
    }
    fn has_modules(&self) -> bool {
        true
    }
    fn has_options(&self) -> bool {
        true
    }
    fn literal(&self, v: f64) -> Result<String> {
        Ok(super::names::literal(v))
    }
    fn unary(&self, f: Un) -> String {
        let name = match f {
            Un::Abs => "abs",
            Un::Sqrt => "sqrt",
            Un::Sin => "sin",
            Un::Cos => "cos",
            Un::Asin => "asin",
            Un::Ln => "ln",
            Un::Expm1 => "exp_m1",
        };
        format!("f64::{name}")
    }
    fn math(&self, f: Math, t: Ty) -> String {
        format!("{}::{}", self.ty(t), math_name(f))
    }
    fn cast(&self, to: Ty) -> Cast {
        match to {
            Ty::Float => Cast::Suffix(" as f64"),
            Ty::Int => Cast::Suffix(" as usize"),
        }
    }
    fn table_aliases(&self) -> bool {
        true
    }
    fn ret(&self, value: &str) -> String {
        value.to_string()
    }
    fn sample_doc(&self) -> &'static str {
        ""
    }
    fn select_helper(&self) -> Option<&'static str> {
        Some(RUST_SELECT)
    }
}

/// Rust's `select(c, t, f)`, the shading languages' `select` (both values computed; emitted
/// once where a Rust kernel selects).
pub const RUST_SELECT: &str = "/// `t` where `c` holds, else `f` (both computed, as WGSL's `select` and GLSL's `?:` are used).
#[inline]
fn select<T>(c: bool, t: T, f: T) -> T {
    if c { t } else { f }
}
";

/// The name of `f` (Rust's after its type, `f64::min`; the shading languages' alone).
fn math_name(f: Math) -> &'static str {
    match f {
        Math::Min => "min",
        Math::Max => "max",
        Math::Clamp => "clamp",
    }
}

/// Six values a line.
fn shader_rows(values: &[String]) -> String {
    values
        .chunks(6)
        .map(|c| format!("    {},\n", c.join(", ")))
        .collect()
}

impl Syntax for WgslSyntax {
    fn name(&self) -> &'static str {
        "wgsl"
    }
    fn ty(&self, t: Ty) -> &'static str {
        match t {
            Ty::Float => "f32",
            Ty::Int => "i32",
        }
    }
    fn sample_ty(&self) -> &'static str {
        "vec4<f32>"
    }
    fn select(&self) -> Select {
        Select::CondLast
    }
    fn param(&self, name: &str, t: Ty) -> String {
        format!("{name}: {}", self.ty(t))
    }
    fn function_open(&self, name: &str, params: &[String], ret: &str, _allow: &[&str]) -> String {
        format!("fn {name}({}) -> {ret} {{\n", params.join(", "))
    }
    fn local(&self, name: &str, t: Ty, binding: Binding, value: &str) -> String {
        let ty = if binding != Binding::Inferred {
            format!(": {}", self.ty(t))
        } else {
            String::new()
        };
        let kw = if binding == Binding::Mutable {
            "var"
        } else {
            "let"
        };
        format!("{kw} {name}{ty} = {value};")
    }
    fn sample(&self, r: &[String]) -> String {
        format!("vec4<f32>({})", r.join(", "))
    }
    fn guarded_return(&self, cond: &str, then: &str, other: &str) -> String {
        format!("    if ({cond}) {{\n        return {then};\n    }}\n    return {other};\n")
    }
    fn constant(&self, name: &str, value: &str) -> String {
        format!("const {name}: f32 = {value};\n")
    }
    fn array(&self, doc: &str, name: &str, values: &[String]) -> String {
        let n = values.len();
        format!(
            "{doc}const {name}: array<f32, {n}> = array<f32, {n}>(\n{});\n",
            shader_rows(values)
        )
    }

    fn reserved(&self, name: &str) -> Option<&'static str> {
        name.starts_with("__")
            .then_some("a name not starting with '__' (WGSL reserves them)")
    }
}

impl Syntax for GlslSyntax {
    fn name(&self) -> &'static str {
        "glsl"
    }
    fn ty(&self, t: Ty) -> &'static str {
        match t {
            Ty::Float => "float",
            Ty::Int => "int",
        }
    }
    fn sample_ty(&self) -> &'static str {
        "vec4"
    }
    fn select(&self) -> Select {
        Select::Ternary
    }
    fn param(&self, name: &str, t: Ty) -> String {
        format!("{} {name}", self.ty(t))
    }
    fn function_open(&self, name: &str, params: &[String], ret: &str, _allow: &[&str]) -> String {
        format!("{ret} {name}({}) {{\n", params.join(", "))
    }
    fn local(&self, name: &str, t: Ty, _binding: Binding, value: &str) -> String {
        format!("{} {name} = {value};", self.ty(t))
    }
    fn sample(&self, r: &[String]) -> String {
        format!("vec4({})", r.join(", "))
    }
    fn guarded_return(&self, cond: &str, then: &str, other: &str) -> String {
        format!("    return {cond} ? {then} : {other};\n")
    }
    fn constant(&self, name: &str, value: &str) -> String {
        format!("const float {name} = {value};\n")
    }
    fn array(&self, doc: &str, name: &str, values: &[String]) -> String {
        let n = values.len();
        // GLSL takes no trailing comma.
        let rows = shader_rows(values);
        let body = rows.trim_end().trim_end_matches(',');
        format!("{doc}const float {name}[{n}] = float[{n}](\n{body}\n);\n")
    }

    fn reserved(&self, name: &str) -> Option<&'static str> {
        if name.contains("__") {
            Some("a name without '__' (GLSL reserves identifiers that hold it)")
        } else if name.to_ascii_lowercase().starts_with("gl_") {
            Some("a name not starting with 'gl_' (GLSL reserves them)")
        } else {
            None
        }
    }
    fn header_note(&self) -> &'static str {
        "\n// A function library: no #version, no main; include it in a shader."
    }
    fn finish(&self, source: String) -> String {
        // A comment line ending in a backslash would continue onto the next line in GLSL.
        source
            .lines()
            .map(|l| {
                if l.ends_with('\\') {
                    format!("{l} ")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    }
}

/// An f32 literal that WGSL and GLSL both read as `v` rounded to f32; a typed error where `v`
/// is not a finite f32.
pub fn literal32(v: f64) -> Result<String> {
    let x = v as f32;
    if !x.is_finite() {
        return Err(Error::data(
            "codegen",
            format!(
                "the constant {} is not a finite f32: it cannot be written in a shader",
                crate::io::fmt_f64(v)
            ),
        ));
    }
    let mut s = format!("{x:?}");
    // The shortest decimal of f32::MAX (3.4028235e38) is above it as a real number, and WGSL
    // compilers (tint) refuse it: near the edge, the nine-digit decimal truncated toward zero.
    if s.parse::<f64>()
        .map_or(true, |d| d.abs() > f64::from(f32::MAX))
    {
        s = format!("{:.8e}", f64::from(x));
        let d = s.parse::<f64>().unwrap_or(0.0);
        if d.abs() > f64::from(f32::MAX) {
            s = format!("{}3.40282346e38", if x < 0.0 { "-" } else { "" });
        }
    }
    Ok(if x < 0.0 || (x == 0.0 && x.is_sign_negative()) {
        format!("({s})")
    } else {
        s
    })
}
