//! Beyond gplearn (off by default, `nsga2`): NSGA-II (Deb, Pratap, Agarwal and Meyarivan 2002)
//! on two objectives, a program's error and its size, as Operon runs it (`NSGA2` with its
//! non-dominated sorter and crowding distance, survivors chosen from parents and children).
//!
//! - **Error**: the raw fitness, turned so that lower is better; a non-finite one is the worst.
//! - **Size**: the operations the program costs as evaluated ([`Individual::ops`]: function nodes
//!   and weighted variables; linear scaling's add and multiply count too, the same 2 for every
//!   program), which is what the generated code pays per call, not the node count.
//!
//! Every generation, parents and children together (parents first, children in slot order)
//! are sorted into fronts of non-domination: a member is dominated by one no larger and no
//! worse, and two members with equal objectives are not both kept in one front (the later is
//! pushed to the next), so duplicates cannot fill the first front. The fronts fill the next
//! generation in order; the front that does not fit is cut by crowding distance (largest
//! first; ties in the order above). Crowding is measured on the size and on the logarithm of
//! the error (a front spans orders of magnitude of error; on a linear scale the accurate end
//! would count as crowded). Each survivor's `fitness` is its crowded-comparison key
//! (`rank + 1 / (1 + crowding)`, with the metric's sign), so the variation's tournament, which
//! prefers the better `fitness`, is NSGA-II's crowded tournament. Sorting is by value with the
//! index as the last key: the result does not depend on the thread count.
//!
//! The front is found in `O(N log N)`: members taken by size, then error, each joins the first
//! front whose smallest error so far is larger than its own (those smallest errors increase
//! from front to front, so a binary search finds it).

use super::archive::FrontEntry;
use super::fitness::Metric;
use super::individual::Individual;
use super::survivors::{Survived, Survivors};

/// A program's objectives: (error, lower is better and non-finite as infinity; operations).
pub fn objectives(ind: &Individual, metric: Metric) -> (f64, usize) {
    let e = if metric.greater_is_better() {
        -ind.raw_fitness
    } else {
        ind.raw_fitness
    };
    let e = if e.is_finite() { e } else { f64::INFINITY };
    (e, ind.ops())
}

/// Each member's front (0 is the non-dominated one), for objectives `(error, size)`.
pub fn fronts(objs: &[(f64, usize)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..objs.len()).collect();
    order.sort_by(|&a, &b| {
        (objs[a].1.cmp(&objs[b].1))
            .then(objs[a].0.total_cmp(&objs[b].0))
            .then(a.cmp(&b))
    });
    // The smallest error of each front so far: non-decreasing from front to front.
    let mut smallest: Vec<f64> = Vec::new();
    let mut rank = vec![0; objs.len()];
    for i in order {
        let e = objs[i].0;
        let f = smallest.partition_point(|&m| m <= e);
        if f == smallest.len() {
            smallest.push(e);
        } else {
            smallest[f] = e;
        }
        rank[i] = f;
    }
    rank
}

/// The crowding distance of each member within its front (`rank` from [`fronts`]): infinite at
/// a front's two ends, else the normalized gaps to its neighbours in size and in log error.
pub fn crowding(objs: &[(f64, usize)], rank: &[usize]) -> Vec<f64> {
    let n_fronts = rank.iter().copied().max().map_or(0, |m| m + 1);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); n_fronts];
    for (i, &r) in rank.iter().enumerate() {
        members[r].push(i);
    }
    let log_err = |i: usize| objs[i].0.max(f64::MIN_POSITIVE).ln();
    let mut dist = vec![0.0; objs.len()];
    for mut front in members {
        // Within a front the sizes are distinct: by size is by error (reversed).
        front.sort_by(|&a, &b| objs[a].1.cmp(&objs[b].1).then(a.cmp(&b)));
        let (Some(&first), Some(&last)) = (front.first(), front.last()) else {
            continue;
        };
        dist[first] = f64::INFINITY;
        dist[last] = f64::INFINITY;
        let size_span = (objs[last].1 - objs[first].1) as f64;
        let err_span = log_err(first) - log_err(last);
        for k in 1..front.len().saturating_sub(1) {
            let (prev, next) = (front[k - 1], front[k + 1]);
            let mut d = 0.0;
            if size_span > 0.0 {
                d += (objs[next].1 - objs[prev].1) as f64 / size_span;
            }
            if err_span.is_finite() && err_span > 0.0 {
                d += (log_err(prev) - log_err(next)) / err_span;
            }
            dist[front[k]] = d;
        }
    }
    dist
}

/// NSGA-II's survivor selection (see the module header).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Nsga2 {
    /// Members of each generation.
    pub population_size: usize,
}

impl Survivors for Nsga2 {
    fn survive(&self, parents: Vec<Individual>, children: Vec<Individual>, m: Metric) -> Survived {
        let mut all = parents;
        all.extend(children);
        let objs: Vec<(f64, usize)> = all.iter().map(|i| objectives(i, m)).collect();
        let rank = fronts(&objs);
        let dist = crowding(&objs, &rank);
        let mut order: Vec<usize> = (0..all.len()).collect();
        order.sort_by(|&a, &b| {
            rank[a]
                .cmp(&rank[b])
                .then(dist[b].total_cmp(&dist[a]))
                .then(a.cmp(&b))
        });
        let mut keep = vec![false; all.len()];
        for &i in order.iter().take(self.population_size) {
            keep[i] = true;
        }
        // The survivors in their old order (parents first), each with its crowded key.
        let sign = m.sign();
        let population = all
            .into_iter()
            .enumerate()
            .filter(|(i, _)| keep[*i])
            .map(|(i, mut ind)| {
                ind.fitness = sign * (rank[i] as f64 + 1.0 / (1.0 + dist[i]));
                ind
            })
            .collect();
        Survived {
            population,
            parsimony: 0.0,
        }
    }
}

/// The front member a fit with `nsga2` returns, by PySR's `best` rule on the front's error
/// (the largest residual after the polish where the front was polished, else the raw fitness
/// made lower-is-better): among the members whose error is at most 1.5 times the smallest,
/// the one with the largest score `-d ln(error) / d ops` against the member before it (the
/// front's first member scores 0); ties go to the smaller. Where an error is not positive and
/// finite (no logarithm), the most accurate member. `None` for an empty front.
pub fn choose(front: &[FrontEntry], metric: Metric) -> Option<usize> {
    let err = |e: &FrontEntry| {
        e.max_residual.unwrap_or(if metric.greater_is_better() {
            -e.raw_fitness
        } else {
            e.raw_fitness
        })
    };
    let errs: Vec<f64> = front.iter().map(err).collect();
    let mut best = 0;
    for (i, &e) in errs.iter().enumerate() {
        if e < errs[best] || errs[best].is_nan() {
            best = i;
        }
    }
    let min = *errs.get(best)?;
    if !errs.iter().all(|e| e.is_finite() && *e > 0.0) {
        return Some(best);
    }
    let mut pick: Option<(usize, f64)> = None;
    for i in 0..front.len() {
        if errs[i] > 1.5 * min {
            continue;
        }
        let score = if i == 0 {
            0.0
        } else {
            let d_ops = front[i].ops.saturating_sub(front[i - 1].ops).max(1) as f64;
            -(errs[i].ln() - errs[i - 1].ln()) / d_ops
        };
        if pick.is_none_or(|(_, s)| score > s) {
            pick = Some((i, score));
        }
    }
    pick.map(|(i, _)| i).or(Some(best))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::Program;

    #[test]
    fn fronts_rank_by_domination_and_push_duplicates_down() {
        // (error, size)
        let objs = [
            (1.0, 1),           // 0: front 0
            (0.5, 3),           // 1: front 0
            (0.5, 3),           // 2: duplicate of 1: front 1
            (0.8, 3),           // 3: dominated by 1 and by its duplicate 2: front 2
            (2.0, 2),           // 4: dominated by 0: front 1
            (0.1, 9),           // 5: front 0
            (f64::INFINITY, 0), // 6: smallest size: front 0
            (0.9, 4),           // 7: dominated by 3: front 3
        ];
        assert_eq!(fronts(&objs), vec![0, 0, 1, 2, 1, 0, 0, 3]);
    }

    #[test]
    fn a_fronts_ends_are_infinitely_uncrowded_and_its_middle_is_measured() {
        let objs = [(1.0, 1), (0.1, 2), (0.01, 10), (0.001, 11)];
        let rank = fronts(&objs);
        assert_eq!(rank, vec![0, 0, 0, 0]);
        let d = crowding(&objs, &rank);
        assert!(d[0].is_infinite() && d[3].is_infinite());
        // Sizes: (10 - 1) / 10 and (11 - 2) / 10; log errors: 2/3 each.
        assert!((d[1] - (0.9 + 2.0 / 3.0)).abs() < 1e-12, "{}", d[1]);
        assert!((d[2] - (0.9 + 2.0 / 3.0)).abs() < 1e-12, "{}", d[2]);
    }

    fn entry(ops: usize, max_residual: f64) -> FrontEntry {
        FrontEntry {
            program: Program::parse("X0", None).unwrap(),
            raw_fitness: max_residual * max_residual,
            r2: 0.0,
            ops,
            max_residual: Some(max_residual),
        }
    }

    #[test]
    fn the_chosen_member_is_the_elbow_among_those_within_one_and_a_half_of_the_best() {
        // 0.01 at 10 ops is within 1.5x of 0.008 and gains most per op over the member before.
        let front = [
            entry(2, 0.5),
            entry(6, 0.1),
            entry(10, 0.01),
            entry(30, 0.009),
            entry(40, 0.008),
        ];
        assert_eq!(choose(&front, Metric::Mse), Some(2));
        // Nothing but the best within 1.5x: the best.
        let far = [entry(2, 0.5), entry(6, 0.1), entry(40, 0.01)];
        assert_eq!(choose(&far, Metric::Mse), Some(2));
        // A zero error has no logarithm: the most accurate.
        let exact = [entry(2, 0.5), entry(6, 0.0)];
        assert_eq!(choose(&exact, Metric::Mse), Some(1));
        assert_eq!(choose(&[], Metric::Mse), None);
    }
}
