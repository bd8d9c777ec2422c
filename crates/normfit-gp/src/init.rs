//! Creating random programs: gplearn's `build_program` (grow, full, half and half), and the
//! [`Creator`] step the loop calls for the first generation ([`GplearnCreator`] by default).

use super::functions::Function;
use super::program::{Node, Program};
use super::random::{Rng, randint, uniform};

/// How initial programs are grown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InitMethod {
    /// Each program is `full` or `grow` with probability 1/2 (gplearn's default).
    HalfAndHalf,
    /// Nodes are functions or terminals at random until the depth limit.
    Grow,
    /// Every branch reaches the depth limit.
    Full,
}

impl InitMethod {
    /// gplearn's name.
    pub fn name(self) -> &'static str {
        match self {
            InitMethod::HalfAndHalf => "half and half",
            InitMethod::Grow => "grow",
            InitMethod::Full => "full",
        }
    }

    /// The method called `name` (gplearn's names; `half-and-half` is accepted too).
    pub fn from_name(name: &str) -> crate::Result<InitMethod> {
        match name {
            "half and half" | "half-and-half" => Ok(InitMethod::HalfAndHalf),
            "grow" => Ok(InitMethod::Grow),
            "full" => Ok(InitMethod::Full),
            other => Err(crate::Error::UnknownName {
                what: crate::error::Named::InitMethod,
                name: crate::text::short(other),
                allowed: "'half and half', grow or full".into(),
            }),
        }
    }
}

/// What programs are made of: the function set, the number of features and the constants.
#[derive(Debug, Clone, PartialEq)]
pub struct Primitives {
    /// The function set, in the user's order (draws index into it).
    pub functions: Vec<Function>,
    /// Number of feature columns.
    pub n_features: usize,
    /// Constants are drawn uniformly from this range; `None`: no constants.
    pub const_range: Option<(f64, f64)>,
    /// Beyond gplearn: features are drawn as weighted variables (weight 1).
    pub weighted: bool,
}

impl Primitives {
    /// A random terminal, as gplearn draws it: a feature, or with `const_range` a constant with
    /// probability `1 / (n_features + 1)`.
    pub fn random_terminal(&self, rng: &mut Rng) -> Node {
        let feature = |j: usize| {
            if self.weighted {
                Node::Weighted(j as u32, 1.0)
            } else {
                Node::Feature(j as u32)
            }
        };
        match self.const_range {
            Some((lo, hi)) => {
                let t = randint(rng, self.n_features + 1);
                if t == self.n_features {
                    Node::Const(uniform(rng, lo, hi))
                } else {
                    feature(t)
                }
            }
            None => feature(randint(rng, self.n_features)),
        }
    }

    /// A random function of the given arity from the set (for point mutation), if any.
    pub fn random_function_of_arity(&self, arity: usize, rng: &mut Rng) -> Option<Function> {
        let count = self.functions.iter().filter(|f| f.arity() == arity).count();
        if count == 0 {
            return None;
        }
        let pick = randint(rng, count);
        self.functions
            .iter()
            .copied()
            .filter(|f| f.arity() == arity)
            .nth(pick)
    }
}

/// gplearn's `build_program`: the method (for half and half, `full` with probability 1/2), a
/// maximum depth uniform in `init_depth` (inclusive), a function at the root, then depth-first:
/// below the maximum depth, a function if the method is `full` or if a draw from
/// `0..n_features + n_functions` is `<= n_functions` (gplearn's comparison, kept exactly),
/// otherwise a terminal.
pub fn build_program(
    prims: &Primitives,
    init_depth: (usize, usize),
    method: InitMethod,
    rng: &mut Rng,
) -> Program {
    let full = match method {
        InitMethod::HalfAndHalf => randint(rng, 2) == 1,
        InitMethod::Full => true,
        InitMethod::Grow => false,
    };
    let max_depth = init_depth.0 + randint(rng, init_depth.1 - init_depth.0 + 1);
    let nf = prims.functions.len();
    let root = prims.functions[randint(rng, nf)];
    let mut nodes = vec![Node::Func(root)];
    // Arguments still to be filled for each open function.
    let mut pending = vec![root.arity()];
    while !pending.is_empty() {
        let depth = pending.len();
        let choice = randint(rng, prims.n_features + nf);
        if depth < max_depth && (full || choice <= nf) {
            let f = prims.functions[randint(rng, nf)];
            nodes.push(Node::Func(f));
            pending.push(f.arity());
        } else {
            nodes.push(prims.random_terminal(rng));
            while let Some(top) = pending.last_mut() {
                *top -= 1;
                if *top > 0 {
                    break;
                }
                pending.pop();
            }
        }
    }
    Program::from_valid(nodes)
}

/// The step that makes the first generation's programs (Operon's creator), one per slot, from
/// the slot's own random stream.
pub trait Creator: Send + Sync {
    /// A new random program.
    fn create(&self, rng: &mut Rng) -> Program;
}

/// gplearn's creator: [`build_program`] over `prims` with the initial depths and method.
#[derive(Debug, Clone, PartialEq)]
pub struct GplearnCreator {
    /// What programs are made of.
    pub prims: Primitives,
    /// The range of maximum depths, inclusive (gplearn's `init_depth`).
    pub init_depth: (usize, usize),
    /// gplearn's `init_method`.
    pub method: InitMethod,
}

impl Creator for GplearnCreator {
    fn create(&self, rng: &mut Rng) -> Program {
        build_program(&self.prims, self.init_depth, self.method, rng)
    }
}
