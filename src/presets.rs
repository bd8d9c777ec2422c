//! The presets of `fit --preset` and Python's `preset=`: named sets of the engine's steps beyond
//! gplearn, with the settings chosen for normfit's users (how, and on which problems:
//! `docs/EXPERIMENTS.md`). They live with the application, not in the engine: the engine offers
//! the steps, the application decides what a good default mix is.

use crate::dataset::Residuals;
use crate::error::{Error, Result};
use crate::gp::params::MAX_GENERATIONS;
use crate::gp::{ConstOpt, Metric, Params, Parsimony, Polish};

/// The population of `--preset accurate` under a short time budget (below
/// [`SHORT_BUDGET_S`]); an explicit `--population-size` wins. With constant optimization of
/// every offspring, a smaller population runs more generations in the same time: at 1 to 7 s it
/// did better than gplearn's 1000 (the home task, on 1 and 2 threads, and its fresh sample; the
/// tuning Feynman problems at 5 s), at 10 s on one thread and 27 s on two it did worse (the home
/// task), so longer budgets keep the caller's population (`docs/EXPERIMENTS.md`).
pub const SHORT_BUDGET_POPULATION: usize = 400;

/// A `--max-time` below this many seconds is a short budget ([`SHORT_BUDGET_POPULATION`]).
pub const SHORT_BUDGET_S: f64 = 8.0;

/// `fit --preset accurate`: `base` with everything beyond gplearn switched on: linear scaling,
/// weighted variables, constant optimization of every offspring with 3 Levenberg-Marquardt
/// iterations, programs of at most 40 nodes, initial depths (2, 4), tournaments of 5, crossover
/// 0.7, subtree mutation 0.1, hoist 0.05, point 0.1 (replacing 0.1 of the nodes), the mean
/// squared error, a small parsimony coefficient, and the minimax polish of 4 final programs
/// ([`Polish::default`]); under a `max_time` below [`SHORT_BUDGET_S`], a population of
/// [`SHORT_BUDGET_POPULATION`]. Developed on the tuning half of the Feynman problems and the
/// home task, checked on the held-out half and a fresh sample of the home task
/// (`docs/EXPERIMENTS.md`).
pub fn accurate(base: Params) -> Params {
    let short = base.max_time.is_some_and(|t| t < SHORT_BUDGET_S);
    Params {
        population_size: if short {
            SHORT_BUDGET_POPULATION
        } else {
            base.population_size
        },
        polish: Some(Polish::default()),
        linear_scaling: true,
        weighted_variables: true,
        optimize_constants: Some(ConstOpt {
            probability: 1.0,
            iterations: 3,
        }),
        max_length: Some(40),
        tournament_size: 5,
        init_depth: (2, 4),
        p_crossover: 0.7,
        p_subtree_mutation: 0.1,
        p_hoist_mutation: 0.05,
        p_point_mutation: 0.1,
        p_point_replace: 0.1,
        metric: Metric::Mse,
        parsimony_coefficient: Parsimony::Fixed(1e-9),
        ..base
    }
}

/// `fit --preset front`: [`accurate`] searched as NSGA-II on (error, operations as
/// evaluated) instead of one objective ([`Params::nsga2`]): every size is evolved, the record's
/// `front` lists every member (program, training error, operations), each polished as
/// `accurate`'s result is, and the record's program is the member PySR's `best` rule picks
/// ([`crate::gp::nsga2::choose`]). Programs of at most [`FRONT_MAX_LENGTH`] nodes and no
/// parsimony coefficient (the size is an objective of its own); a population of
/// [`FRONT_POPULATION`], tournaments of [`FRONT_TOURNAMENT`] and [`FRONT_LM_ITERATIONS`]
/// Levenberg-Marquardt iterations on every child (chosen on the DFG's A and B,
/// `docs/EXPERIMENTS.md`); an explicit `--population-size` or `--tournament-size` wins.
pub fn front(base: Params) -> Params {
    let acc = accurate(base);
    Params {
        nsga2: true,
        max_length: Some(FRONT_MAX_LENGTH),
        parsimony_coefficient: Parsimony::Fixed(0.0),
        population_size: FRONT_POPULATION,
        tournament_size: FRONT_TOURNAMENT,
        optimize_constants: acc.optimize_constants.map(|c| ConstOpt {
            iterations: FRONT_LM_ITERATIONS,
            ..c
        }),
        ..acc
    }
}

/// The population of `--preset front`: smaller than gplearn's 1000, so that a budget runs
/// more generations of the (costlier) optimized children; crowding keeps every size in it.
pub const FRONT_POPULATION: usize = 500;

/// The tournament size of `--preset front` (over the crowded-comparison key): 3, a weaker
/// pressure than `accurate`'s 5, so that the small members keep breeding.
pub const FRONT_TOURNAMENT: usize = 3;

/// The Levenberg-Marquardt iterations on every child under `--preset front` (`accurate`: 3).
pub const FRONT_LM_ITERATIONS: usize = 5;

/// The length limit of `--preset front`, in nodes (Operon's `max_length` in the comparison of
/// `scripts/compare_front.py`).
pub const FRONT_MAX_LENGTH: usize = 60;

/// `fit --preset fast`: `base` with the steps beyond gplearn that cost almost nothing per program:
/// linear scaling, programs of at most 40 nodes, initial depths (2, 4), the search on 256 rows,
/// the mean squared error, a small parsimony coefficient; no constant optimization during the
/// search, and a short minimax polish of the best final program (10 rounds of 20 steps).
pub fn fast(base: Params) -> Params {
    Params {
        polish: Some(Polish {
            candidates: 1,
            rounds: 10,
            iterations: 20,
            relative: false,
        }),
        linear_scaling: true,
        max_length: Some(40),
        init_depth: (2, 4),
        batch_rows: Some(256),
        metric: Metric::Mse,
        parsimony_coefficient: Parsimony::Fixed(1e-9),
        ..base
    }
}

/// The residuals a fit takes when its caller chose none: a preset's fit of a target that spans
/// orders of magnitude is searched and polished in relative terms ([`Residuals::auto`]) unless
/// the caller already chose the polish's measure (`polish_relative`) or gave sample weights;
/// gplearn's mode (no preset) keeps gplearn's absolute residuals.
pub fn residuals_for(
    preset: Option<Preset>,
    target: &[f64],
    has_weights: bool,
    polish_relative: bool,
) -> Residuals {
    match preset {
        Some(_) if !polish_relative => Residuals::auto(target, has_weights),
        _ => Residuals::Absolute,
    }
}

/// Whether the caller gave the number of generations with a preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Generations {
    /// Given: the preset keeps it.
    Given,
    /// Not given: under a time limit the search runs until the time is spent.
    Open,
}

impl Generations {
    /// `Given` when `given`.
    pub fn given_if(given: bool) -> Generations {
        if given {
            Generations::Given
        } else {
            Generations::Open
        }
    }
}

/// A named set of the steps beyond gplearn (`fit --preset`, Python's `preset=`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum Preset {
    /// [`fast`]: linear scaling, a length limit and a short polish of the best program, no
    /// constant optimization during the search.
    #[cfg_attr(
        feature = "cli",
        value(
            help = "Linear scaling, a length limit and a short polish of the best program, no constant optimization during the search"
        )
    )]
    Fast,
    /// [`accurate`]: linear scaling, constant optimization of every offspring, a length limit,
    /// the polish.
    #[cfg_attr(
        feature = "cli",
        value(
            help = "Linear scaling, constant optimization of every offspring, a length limit, the polish"
        )
    )]
    Accurate,
    /// [`front`]: `accurate` as NSGA-II on error and operations, the whole front recorded.
    #[cfg_attr(
        feature = "cli",
        value(
            help = "accurate's steps as NSGA-II on error and operations: every size evolved, the whole front recorded, the output a member chosen by PySR's rule"
        )
    )]
    Front,
}

impl Preset {
    /// `fast`, `accurate` or `front`.
    pub fn from_name(name: &str) -> Result<Preset> {
        match name {
            "fast" => Ok(Preset::Fast),
            "accurate" => Ok(Preset::Accurate),
            "front" => Ok(Preset::Front),
            other => Err(Error::param(
                "preset",
                crate::io::short(other),
                "fast, accurate or front",
            )),
        }
    }

    /// `base` with the preset's settings; `generations`: whether the caller set the number of
    /// generations. A preset with a time limit (`base.max_time`) and no generation count given
    /// searches until the time is spent.
    pub fn apply(self, base: Params, generations: Generations) -> Params {
        let mut p = match self {
            Preset::Fast => fast(base),
            Preset::Accurate => accurate(base),
            Preset::Front => front(base),
        };
        if p.max_time.is_some() && generations == Generations::Open {
            p.generations = MAX_GENERATIONS;
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accurate_takes_a_smaller_population_under_a_short_budget_only() {
        let with = |t: Option<f64>| Params {
            population_size: 123,
            max_time: t,
            ..Params::default()
        };
        let pop = |p: Preset, t| p.apply(with(t), Generations::Open).population_size;
        assert_eq!(pop(Preset::Accurate, Some(2.0)), SHORT_BUDGET_POPULATION);
        assert_eq!(pop(Preset::Accurate, Some(SHORT_BUDGET_S)), 123);
        assert_eq!(pop(Preset::Accurate, None), 123);
        assert_eq!(pop(Preset::Fast, Some(2.0)), 123);
    }

    #[test]
    fn a_preset_fits_a_target_spanning_orders_of_magnitude_in_relative_terms() {
        let coef = [0.3, 2.0, 40.0, 800.0];
        let narrow = [0.3, 0.5, 1.0];
        let rel = |p, t: &[f64], w, pr| residuals_for(p, t, w, pr) == Residuals::Relative;
        assert!(rel(Some(Preset::Accurate), &coef, false, false));
        assert!(rel(Some(Preset::Fast), &coef, false, false));
        // gplearn's mode, a narrow target, the caller's own weights or polish measure: absolute.
        assert!(!rel(None, &coef, false, false));
        assert!(!rel(Some(Preset::Accurate), &narrow, false, false));
        assert!(!rel(Some(Preset::Accurate), &coef, true, false));
        assert!(!rel(Some(Preset::Accurate), &coef, false, true));
        assert!(!rel(Some(Preset::Accurate), &[-1.0, 500.0], false, false));
        assert!(!rel(Some(Preset::Accurate), &[0.0, 500.0], false, false));
    }
}
