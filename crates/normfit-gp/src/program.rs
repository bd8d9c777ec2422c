//! A program: a flat prefix sequence of nodes, as in gplearn.
//!
//! `add(mul(X0, X1), 0.5)` is `[add, mul, X0, X1, 0.5]`. The text form is gplearn's, with one
//! deliberate difference: constants are printed as the shortest decimal that round-trips
//! (gplearn prints `%.3f`, which loses digits); [`Program::to_gplearn_display`] gives gplearn's
//! exact three-decimal form for comparison with its verbose output.

use super::functions::Function;
use crate::error::{Error, Result};
use crate::text::fmt_f64;

/// One node of a prefix program.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Node {
    /// A function applied to the next `arity` subtrees.
    Func(Function),
    /// Feature column `Xi`.
    Feature(u32),
    /// A constant.
    Const(f64),
    /// Beyond gplearn (`weighted_variables`): feature column `Xi` times its own weight, one
    /// node whose weight the constant optimizer tunes (Operon's weighted variables). It
    /// evaluates as `mul(w, Xi)` does, bit for bit, and prints as that; [`Program::plain`]
    /// writes it so, which is how every program leaves the engine.
    Weighted(u32, f64),
}

impl Node {
    /// The value the constant optimizer tunes: a constant's, or a weighted variable's weight.
    pub fn parameter(self) -> Option<f64> {
        match self {
            Node::Const(c) | Node::Weighted(_, c) => Some(c),
            _ => None,
        }
    }

    /// The node with its parameter set to `v` (a node without one unchanged).
    pub fn with_parameter(self, v: f64) -> Node {
        match self {
            Node::Const(_) => Node::Const(v),
            Node::Weighted(j, _) => Node::Weighted(j, v),
            other => other,
        }
    }
}

/// A prefix program. Invariant: the nodes form exactly one complete tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Program {
    nodes: Vec<Node>,
}

impl Program {
    /// A program from prefix nodes; a typed error unless they form exactly one complete tree.
    pub fn new(nodes: Vec<Node>) -> Result<Program> {
        if nodes.is_empty() || subtree_end(&nodes, 0) != Some(nodes.len()) {
            return Err(Error::data(
                "program",
                "the nodes do not form one complete tree",
            ));
        }
        Ok(Program { nodes })
    }

    /// Without the check, for the engine's own operators (which preserve the invariant).
    pub(crate) fn from_valid(nodes: Vec<Node>) -> Program {
        debug_assert_eq!(subtree_end(&nodes, 0), Some(nodes.len()));
        Program { nodes }
    }

    /// The nodes in prefix order.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// gplearn's `length_`: the number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Operations as the program is evaluated: one per function node and one per weighted
    /// variable (its `mul(w, Xi)`); constants and plain variables cost none. This is what a
    /// generated function pays per call, before any simplification (the size objective of
    /// [`nsga2`](crate::nsga2)).
    pub fn ops(&self) -> usize {
        self.nodes
            .iter()
            .filter(|n| matches!(n, Node::Func(_) | Node::Weighted(..)))
            .count()
    }

    /// Never true: a program has at least one node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// gplearn's `depth_`: the number of function levels on the longest root-to-leaf path
    /// (a lone terminal has depth 0).
    pub fn depth(&self) -> usize {
        let mut pending: Vec<usize> = Vec::new();
        let mut depth = 0;
        for node in &self.nodes {
            match node {
                Node::Func(f) => {
                    pending.push(f.arity());
                    depth = depth.max(pending.len());
                }
                _ => {
                    while let Some(top) = pending.last_mut() {
                        *top -= 1;
                        if *top > 0 {
                            break;
                        }
                        pending.pop();
                    }
                }
            }
        }
        depth
    }

    /// The end (exclusive) of the subtree that starts at `start`.
    // Valid by construction (see `Program::new`): every subtree is complete, so this cannot
    // fail on any input.
    #[allow(clippy::expect_used)]
    pub fn subtree_end(&self, start: usize) -> usize {
        subtree_end(&self.nodes, start).expect("a valid program has complete subtrees")
    }

    /// The largest feature index used, if any.
    pub fn max_feature(&self) -> Option<u32> {
        self.nodes
            .iter()
            .filter_map(|n| match n {
                Node::Feature(i) | Node::Weighted(i, _) => Some(*i),
                _ => None,
            })
            .max()
    }

    /// Whether it calls a function registered at run time ([`super::functions::register`]).
    pub fn has_custom(&self) -> bool {
        self.nodes
            .iter()
            .any(|n| matches!(n, Node::Func(f) if f.is_custom()))
    }

    /// The program with every weighted variable written as `mul(w, Xi)` (the same values, bit
    /// for bit): plain gplearn nodes, as records, predictions and every consumer see it.
    pub fn plain(&self) -> Program {
        if !self.nodes.iter().any(|n| matches!(n, Node::Weighted(..))) {
            return self.clone();
        }
        let mut nodes = Vec::with_capacity(self.nodes.len() + 8);
        for n in &self.nodes {
            match *n {
                Node::Weighted(j, w) => {
                    nodes.extend([Node::Func(Function::Mul), Node::Const(w), Node::Feature(j)])
                }
                other => nodes.push(other),
            }
        }
        Program { nodes }
    }

    /// gplearn syntax with full-precision constants: `add(mul(X0, X1), 0.5)`, or with
    /// `names` the feature names in place of `Xi`.
    pub fn to_gplearn(&self, names: Option<&[String]>) -> String {
        self.render(names, &|c| fmt_f64(c))
    }

    /// gplearn's own display (`str(program)`): constants with three decimals.
    pub fn to_gplearn_display(&self, names: Option<&[String]>) -> String {
        self.render(names, &|c| format!("{c:.3}"))
    }

    fn render(&self, names: Option<&[String]>, constant: &dyn Fn(f64) -> String) -> String {
        let mut out = String::new();
        let mut pending: Vec<usize> = Vec::new();
        for (i, node) in self.nodes.iter().enumerate() {
            match node {
                Node::Func(f) => {
                    pending.push(f.arity());
                    out += f.name();
                    out.push('(');
                }
                Node::Feature(j) => out += &feature_name(*j, names),
                Node::Const(c) => out += &constant(*c),
                Node::Weighted(j, w) => {
                    out += &format!("mul({}, {})", constant(*w), feature_name(*j, names))
                }
            }
            if !matches!(node, Node::Func(_)) {
                while let Some(top) = pending.last_mut() {
                    *top -= 1;
                    if *top > 0 {
                        break;
                    }
                    pending.pop();
                    out.push(')');
                }
                if i + 1 != self.nodes.len() {
                    out += ", ";
                }
            }
        }
        out
    }

    /// Infix with the feature names, minimal parentheses. `/` is gplearn's protected division
    /// (1 where the denominator's magnitude is at most 0.001).
    pub fn to_infix(&self, names: Option<&[String]>) -> String {
        self.infix_at(0, names).0
    }

    /// Infix text of the subtree at `start` and its precedence (3: atom, 2: product, 1: sum).
    fn infix_at(&self, start: usize, names: Option<&[String]>) -> (String, u8) {
        match self.nodes[start] {
            Node::Feature(j) => (feature_name(j, names), 3),
            Node::Const(c) => {
                let s = fmt_f64(c);
                let p = if c < 0.0 { 0 } else { 3 };
                (s, p)
            }
            Node::Weighted(j, w) => {
                let c = fmt_f64(w);
                let c = if w < 0.0 { format!("({c})") } else { c };
                (format!("{c}*{}", feature_name(j, names)), 2)
            }
            Node::Func(f) => {
                let a_start = start + 1;
                let (a, pa) = self.infix_at(a_start, names);
                if f.arity() == 1 {
                    let s = match f {
                        Function::Neg => format!("-{}", paren(a, pa, 3)),
                        Function::Inv => format!("1/{}", paren(a, pa, 3)),
                        _ => format!("{}({a})", f.name()),
                    };
                    let p = if matches!(f, Function::Neg | Function::Inv) {
                        2
                    } else {
                        3
                    };
                    return (s, p);
                }
                let b_start = self.subtree_end(a_start);
                let (b, pb) = self.infix_at(b_start, names);
                match f {
                    Function::Add => (format!("{} + {}", paren(a, pa, 1), paren(b, pb, 1)), 1),
                    Function::Sub => (format!("{} - {}", paren(a, pa, 1), paren(b, pb, 2)), 1),
                    Function::Mul => (format!("{}*{}", paren(a, pa, 2), paren(b, pb, 2)), 2),
                    Function::Div => (format!("{}/{}", paren(a, pa, 2), paren(b, pb, 3)), 2),
                    _ => (format!("{}({a}, {b})", f.name()), 3),
                }
            }
        }
    }

    /// Parses gplearn syntax: functions by name, features as `X0, X1, ...` or by `names`,
    /// constants as decimals (any precision, exponents allowed). Whitespace is free.
    pub fn parse(text: &str, names: Option<&[String]>) -> Result<Program> {
        let err = |msg: String| Error::data(format!("program '{}'", abbreviate(text)), msg);
        let mut nodes = Vec::new();
        // Arguments still expected by each open function; separators are checked against it.
        let mut open: Vec<usize> = Vec::new();
        let mut expect_arg = true;
        let bytes = text.as_bytes();
        let mut i = 0;
        // The grammar is ASCII: only ASCII bytes delimit, so every slice below starts and ends on
        // a char boundary whatever the text holds.
        while i < bytes.len() {
            let c = bytes[i] as char;
            if bytes[i].is_ascii_whitespace() {
                i += 1;
                continue;
            }
            if c == ',' || c == ')' {
                if expect_arg {
                    return Err(err(format!("unexpected '{c}' at byte {i}")));
                }
                let top = open
                    .last_mut()
                    .ok_or_else(|| err(format!("unmatched '{c}' at byte {i}")))?;
                if c == ',' {
                    if *top <= 1 {
                        return Err(err(format!("too many arguments at byte {i}")));
                    }
                    *top -= 1;
                    expect_arg = true;
                } else {
                    if *top != 1 {
                        return Err(err(format!("too few arguments at byte {i}")));
                    }
                    open.pop();
                }
                i += 1;
                continue;
            }
            if !expect_arg {
                return Err(err(format!("expected ',' or ')' at byte {i}")));
            }
            if c == '(' {
                return Err(err(format!(
                    "unexpected '(' at byte {i} (a function name goes before it)"
                )));
            }
            let start = i;
            if c.is_ascii_alphabetic() || c == '_' {
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                let word = &text[start..i];
                let mut j = i;
                while j < bytes.len() && bytes[j].is_ascii_whitespace() {
                    j += 1;
                }
                if j < bytes.len() && bytes[j] == b'(' {
                    let f = Function::from_name(word)
                        .map_err(|_| err(format!("unknown function '{word}'")))?;
                    if open.len() >= MAX_DEPTH {
                        return Err(err(format!(
                            "nested deeper than {MAX_DEPTH} functions (the limit for program text)"
                        )));
                    }
                    nodes.push(Node::Func(f));
                    open.push(f.arity());
                    i = j + 1;
                    expect_arg = true;
                    continue;
                }
                let feature = resolve_feature(word, names).ok_or_else(|| {
                    if word.parse::<f64>().is_ok() {
                        err(format!("'{word}' is not a finite constant"))
                    } else {
                        err(format!("unknown feature '{word}'"))
                    }
                })?;
                nodes.push(Node::Feature(feature));
            } else {
                while i < bytes.len()
                    && !matches!(bytes[i], b',' | b')' | b'(')
                    && !bytes[i].is_ascii_whitespace()
                {
                    i += 1;
                }
                let word = &text[start..i];
                let v: f64 = word
                    .parse()
                    .map_err(|_| err(format!("'{}' is not a number", crate::text::short(word))))?;
                if !v.is_finite() {
                    return Err(err(format!(
                        "'{}' is not a finite constant",
                        crate::text::short(word)
                    )));
                }
                nodes.push(Node::Const(v));
            }
            expect_arg = false;
            if open.is_empty() {
                // The root was a terminal, or the tree just closed: nothing may follow.
                let rest = text[i..].trim();
                if !rest.is_empty() {
                    return Err(err(format!(
                        "unexpected trailing text '{}'",
                        abbreviate(rest)
                    )));
                }
            }
        }
        if !open.is_empty() || nodes.is_empty() {
            return Err(err("incomplete program".into()));
        }
        Program::new(nodes).map_err(|e| err(e.to_string()))
    }
}

impl std::fmt::Display for Program {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.to_gplearn(None))
    }
}

/// The deepest program text accepted (functions nested in one another): every tree walk over a
/// parsed program (printing, simplifying, code generation, derivatives) stays well inside the
/// stack at this depth. Evolved programs are never near it.
pub const MAX_DEPTH: usize = 1000;

/// What a feature name may be (for messages).
pub const NAME_RULE: &str = "a word of ASCII letters, digits and '_' that does not start with a digit and is not a function name";

/// Why `name` cannot name a feature, if it cannot: a name must be what the parser reads as one
/// word (ASCII letters, digits and `_`, not starting with a digit) and not a function's name.
pub fn name_problem(name: &str) -> Option<&'static str> {
    let mut chars = name.chars();
    match chars.next() {
        None => Some("empty"),
        Some(c) if c.is_ascii_digit() => Some("starts with a digit"),
        Some(c) if !(c.is_ascii_alphabetic() || c == '_') => Some("not a word"),
        _ if !chars.all(|c| c.is_ascii_alphanumeric() || c == '_') => Some("not a word"),
        _ if Function::from_name(name).is_ok() => Some("a function name"),
        _ if name.parse::<f64>().is_ok() => Some("a number's name"),
        _ => None,
    }
}

/// The one check of feature names (a CSV header, `feature_names`, a fit record's features):
/// each a valid name ([`name_problem`]), no name twice, and `X<j>` only as the name of feature
/// `j` (programs may always say `X<j>`). `what` names the parameter in messages.
pub fn check_feature_names(names: &[String], what: &str) -> Result<()> {
    for (j, name) in names.iter().enumerate() {
        if let Some(why) = name_problem(name) {
            // A name that is not a word may be any text (the first line of a file that is not
            // a CSV at all): it is named by its position, never quoted.
            let shown = match why {
                "not a word" | "starts with a digit" => format!("name {} ({why})", j + 1),
                _ => format!("'{}' ({why})", crate::text::short(name)),
            };
            return Err(Error::param(what, shown, NAME_RULE));
        }
        if names[..j].contains(name) {
            return Err(Error::param(
                what,
                format!("'{}' (twice)", crate::text::short(name)),
                "each name once",
            ));
        }
    }
    Ok(())
}

/// `X<j>` may name only feature `j`: programs may always say `X<j>`, so another meaning would
/// make them ambiguous.
pub fn check_positional_names(names: &[String], what: &str) -> Result<()> {
    for (j, name) in names.iter().enumerate() {
        if let Some(idx) = name.strip_prefix('X').and_then(|d| d.parse::<usize>().ok())
            && idx != j
        {
            return Err(Error::param(
                what,
                format!("'{name}' for feature {j}"),
                &format!("X<j> only as the name of feature j (here X{j})"),
            ));
        }
    }
    Ok(())
}

fn feature_name(j: u32, names: Option<&[String]>) -> String {
    match names.and_then(|n| n.get(j as usize)) {
        Some(name) => name.clone(),
        None => format!("X{j}"),
    }
}

fn resolve_feature(word: &str, names: Option<&[String]>) -> Option<u32> {
    if let Some(i) = names.and_then(|n| n.iter().position(|x| x == word)) {
        return Some(i as u32);
    }
    let idx: u32 = word.strip_prefix('X')?.parse().ok()?;
    match names {
        Some(n) if idx as usize >= n.len() => None,
        _ => Some(idx),
    }
}

fn paren(s: String, prec: u8, need: u8) -> String {
    if prec >= need { s } else { format!("({s})") }
}

fn abbreviate(s: &str) -> String {
    if s.chars().count() > 60 {
        format!("{}...", s.chars().take(57).collect::<String>())
    } else {
        s.to_string()
    }
}

/// The end (exclusive) of the subtree of `nodes` starting at `start`, or `None` if incomplete.
pub fn subtree_end(nodes: &[Node], start: usize) -> Option<usize> {
    let mut need = 1usize;
    let mut end = start;
    while need > 0 {
        if let Node::Func(f) = nodes.get(end)? {
            need += f.arity();
        }
        need -= 1;
        end += 1;
    }
    Some(end)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        ["n", "k", "Q"].iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn parse_print_round_trip() {
        for text in [
            "add(mul(X0, X1), 0.5)",
            "X2",
            "-0.125",
            "div(sub(X0, 0.1), inv(X1))",
            "max(sin(X0), min(X1, tan(cos(-3.25e-7))))",
            "add(0.30000000000000004, sqrt(log(abs(neg(X0)))))",
        ] {
            let p = Program::parse(text, None).unwrap();
            assert_eq!(p.to_gplearn(None), text);
            assert_eq!(Program::parse(&p.to_gplearn(None), None).unwrap(), p);
        }
        let p = Program::parse("add(mul(n, k), Q)", Some(&names())).unwrap();
        assert_eq!(p.to_gplearn(None), "add(mul(X0, X1), X2)");
        assert_eq!(p.to_gplearn(Some(&names())), "add(mul(n, k), Q)");
        assert_eq!(
            Program::parse("add(X0,X1)", Some(&names())).unwrap().len(),
            3
        );
    }

    #[test]
    fn gplearn_display_and_infix() {
        let p = Program::parse("add(mul(X0, 0.12345), div(X1, sub(X2, 1.5)))", None).unwrap();
        assert_eq!(
            p.to_gplearn_display(None),
            "add(mul(X0, 0.123), div(X1, sub(X2, 1.500)))"
        );
        assert_eq!(p.to_infix(Some(&names())), "n*0.12345 + k/(Q - 1.5)");
        let p = Program::parse("sub(X0, sub(X1, mul(X2, -2)))", None).unwrap();
        assert_eq!(p.to_infix(Some(&names())), "n - (k - Q*(-2))");
    }

    #[test]
    fn depth_and_length_as_gplearn() {
        assert_eq!(Program::parse("X0", None).unwrap().depth(), 0);
        assert_eq!(Program::parse("add(X0, X1)", None).unwrap().depth(), 1);
        let p = Program::parse("add(mul(X0, X1), sin(cos(X2)))", None).unwrap();
        assert_eq!((p.len(), p.depth()), (7, 3));
        assert_eq!(p.subtree_end(1), 4);
        assert_eq!(p.subtree_end(4), 7);
    }

    #[test]
    fn malformed_programs_are_errors() {
        for bad in [
            "",
            "add(X0)",
            "add(X0, X1, X2)",
            "add(X0, X1))",
            "add(X0, X1), X2",
            "cube(X0, X1)",
            "add(X0, x)",
            "add(X0,, X1)",
            "add(X0 X1)",
            "X0 X1",
            "add(X0, 1.2.3)",
        ] {
            assert!(Program::parse(bad, None).is_err(), "{bad}");
        }
        assert!(Program::parse("X3", Some(&names())).is_err());
        assert!(Program::new(vec![Node::Func(Function::Add), Node::Feature(0)]).is_err());
    }
}
