//! gplearn's genetic operators on prefix programs: subtree selection, crossover, subtree
//! mutation, hoist mutation, point mutation (reproduction is a copy).
//!
//! Each returns a new program; parents are never modified. gplearn imposes no depth limit on
//! offspring (bloat is controlled by the parsimony penalty), and neither do we; the depth of a
//! child is bounded by the depths of its parents (see the property tests).

use super::init::{InitMethod, Primitives, build_program};
use super::program::{Node, Program};
use super::random::{Rng, unit};

/// gplearn's `get_subtree`: a start node drawn with weight 0.9 for functions and 0.1 for
/// terminals, and the end of its subtree.
pub fn random_subtree(program: &Program, rng: &mut Rng) -> (usize, usize) {
    let nodes = program.nodes();
    let weight = |n: &Node| if matches!(n, Node::Func(_)) { 0.9 } else { 0.1 };
    let total: f64 = nodes.iter().map(weight).sum();
    let u = unit(rng);
    // numpy: cumsum(p / p.sum()), then the first index whose cumulative weight is >= u.
    let mut cum = 0.0;
    let mut start = nodes.len() - 1;
    for (i, n) in nodes.iter().enumerate() {
        cum += weight(n) / total;
        if cum >= u {
            start = i;
            break;
        }
    }
    (start, program.subtree_end(start))
}

/// Crossover: a random subtree of `parent` replaced by a random subtree of `donor`.
pub fn crossover(parent: &Program, donor: &Program, rng: &mut Rng) -> Program {
    crossover_at(parent, donor, rng).0
}

/// [`crossover`], with the parent's subtree replaced and the donor's subtree given.
pub fn crossover_at(
    parent: &Program,
    donor: &Program,
    rng: &mut Rng,
) -> (Program, (usize, usize), (usize, usize)) {
    let (start, end) = random_subtree(parent, rng);
    let (ds, de) = random_subtree(donor, rng);
    (
        splice(parent, (start, end), &donor.nodes()[ds..de]),
        (start, end),
        (ds, de),
    )
}

/// `parent` with its subtree `start..end` replaced by the complete subtree `piece`.
fn splice(parent: &Program, (start, end): (usize, usize), piece: &[Node]) -> Program {
    let p = parent.nodes();
    let mut nodes = Vec::with_capacity(p.len() - (end - start) + piece.len());
    nodes.extend_from_slice(&p[..start]);
    nodes.extend_from_slice(piece);
    nodes.extend_from_slice(&p[end..]);
    Program::from_valid(nodes)
}

/// Subtree mutation: crossover with a freshly built random program ("chicken" in gplearn).
pub fn subtree_mutation(
    parent: &Program,
    prims: &Primitives,
    init_depth: (usize, usize),
    method: InitMethod,
    rng: &mut Rng,
) -> Program {
    subtree_mutation_at(parent, prims, init_depth, method, rng).0
}

/// [`subtree_mutation`], with the parent's subtree replaced.
pub fn subtree_mutation_at(
    parent: &Program,
    prims: &Primitives,
    init_depth: (usize, usize),
    method: InitMethod,
    rng: &mut Rng,
) -> (Program, (usize, usize)) {
    let chicken = build_program(prims, init_depth, method, rng);
    let (child, removed, _) = crossover_at(parent, &chicken, rng);
    (child, removed)
}

/// Hoist mutation: a random subtree replaced by a random subtree of itself.
pub fn hoist_mutation(parent: &Program, rng: &mut Rng) -> Program {
    hoist_mutation_at(parent, rng).0
}

/// [`hoist_mutation`], with the parent's nodes removed (gplearn's `removed`: the subtree less
/// the hoisted part).
pub fn hoist_mutation_at(parent: &Program, rng: &mut Rng) -> (Program, Vec<usize>) {
    let (start, end) = random_subtree(parent, rng);
    let sub = Program::from_valid(parent.nodes()[start..end].to_vec());
    let (ss, se) = random_subtree(&sub, rng);
    let removed = (start..end)
        .filter(|&i| !(start + ss..start + se).contains(&i))
        .collect();
    (splice(parent, (start, end), &sub.nodes()[ss..se]), removed)
}

/// Point mutation: every node independently with probability `p_replace`; a function becomes a
/// random function of the same arity (possibly itself), a terminal a random terminal. Returns
/// the child and whether any node was drawn for replacement.
pub fn point_mutation(
    parent: &Program,
    prims: &Primitives,
    p_replace: f64,
    rng: &mut Rng,
) -> (Program, bool) {
    let (child, picked) = point_mutation_at(parent, prims, p_replace, rng);
    (child, !picked.is_empty())
}

/// [`point_mutation`], with the nodes drawn for replacement.
pub fn point_mutation_at(
    parent: &Program,
    prims: &Primitives,
    p_replace: f64,
    rng: &mut Rng,
) -> (Program, Vec<usize>) {
    let mut nodes = parent.nodes().to_vec();
    // gplearn draws all the uniforms first, then replaces the selected nodes in order.
    let picked: Vec<usize> = (0..nodes.len()).filter(|_| unit(rng) < p_replace).collect();
    for &i in &picked {
        nodes[i] = match nodes[i] {
            Node::Func(f) => Node::Func(
                // The function came from the set, so one of its arity exists.
                prims.random_function_of_arity(f.arity(), rng).unwrap_or(f),
            ),
            _ => prims.random_terminal(rng),
        };
    }
    (Program::from_valid(nodes), picked)
}
