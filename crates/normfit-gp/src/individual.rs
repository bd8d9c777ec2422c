//! The population's data, shared by every step of the loop: an [`Individual`] (a program and
//! its fitness), its [`Lineage`], a generation's [`GenLog`] and why a fit stopped
//! ([`StopReason`]). It depends only on the program, so every step (variation, archive, polish,
//! console) can use it without importing the loop.

use super::program::Program;
use serde::{Deserialize, Serialize};

/// One program of a population with its fitness.
#[derive(Debug, Clone, PartialEq)]
pub struct Individual {
    /// The program.
    pub program: Program,
    /// Raw fitness on its in-bag rows.
    pub raw_fitness: f64,
    /// Raw fitness on its out-of-bag rows (`max_samples < 1` only).
    pub oob_fitness: Option<f64>,
    /// Penalized fitness, used by tournaments.
    pub fitness: f64,
    /// With linear scaling: the `(alpha, beta)` it was scored with.
    pub scale: Option<(f64, f64)>,
    /// How it was made from the previous generation (`None` in the first generation).
    pub lineage: Option<Lineage>,
}

impl Individual {
    /// Its length as the engine counts it (what `max_length` and the parsimony see: a weighted
    /// variable is one node), with linear scaling's 4 nodes.
    pub fn length(&self) -> usize {
        self.program.len() + if self.scale.is_some() { 4 } else { 0 }
    }

    /// Operations as it predicts ([`Program::ops`], with linear scaling's add and multiply):
    /// NSGA-II's size objective and the archive's key under `nsga2`.
    pub fn ops(&self) -> usize {
        self.program.ops() + if self.scale.is_some() { 2 } else { 0 }
    }

    /// The program as it predicts, in plain gplearn nodes ([`Program::plain`]): with linear
    /// scaling, `add(alpha, mul(beta, program))`.
    pub fn scaled_program(&self) -> Program {
        match self.scale {
            Some(s) => super::scaling::wrap(&self.program.plain(), s),
            None => self.program.plain(),
        }
    }
}

/// Why a fit stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// It ran every generation asked for.
    #[default]
    Generations,
    /// The best raw fitness reached `stopping_criteria`.
    StoppingCriteria,
    /// `max_time` ran out.
    MaxTime,
    /// The stop flag was set (Ctrl-C).
    Interrupted,
}

/// One generation's record, as gplearn's `run_details_`; in a fit record's `log` (non-finite
/// numbers are written as `null` and read back as NaN).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenLog {
    /// Generation index from 0.
    #[serde(rename = "gen")]
    pub generation: usize,
    /// Mean program length.
    pub avg_length: f64,
    /// Mean raw fitness (over programs with finite fitness).
    #[serde(deserialize_with = "crate::text::nullable_f64")]
    pub avg_fitness: f64,
    /// Length of the best program (best raw fitness), as the engine counts it ([`Individual::length`]).
    pub best_length: usize,
    /// Its raw fitness.
    #[serde(deserialize_with = "crate::text::nullable_f64")]
    pub best_fitness: f64,
    /// Its out-of-bag fitness (`max_samples < 1` only).
    pub best_oob_fitness: Option<f64>,
    /// It, in gplearn syntax with full-precision constants.
    pub best_program: String,
    /// The parsimony coefficient used for this generation's penalized fitness.
    #[serde(deserialize_with = "crate::text::nullable_f64")]
    pub parsimony_coefficient: f64,
    /// Seconds this generation took.
    pub generation_time: f64,
    /// Seconds since the fit started (across warm starts: since the first fit).
    pub elapsed_s: f64,
}

/// How a child was made from the previous generation (gplearn's `_Program.parents`): the method,
/// the parent's index, and the nodes concerned (gplearn's `parent_nodes` and `donor_nodes`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Lineage {
    /// Crossover: the parent's subtree `removed` replaced by the donor's subtree `donated`.
    Crossover {
        /// The parent's index.
        parent: usize,
        /// The parent's replaced subtree, `start..end`.
        removed: (usize, usize),
        /// The donor's index.
        donor: usize,
        /// The donor's subtree that went in, `start..end`.
        donated: (usize, usize),
    },
    /// Subtree mutation: the parent's subtree `removed` replaced by a random one.
    SubtreeMutation {
        /// The parent's index.
        parent: usize,
        /// The replaced subtree, `start..end`.
        removed: (usize, usize),
    },
    /// Hoist mutation: the parent's nodes `removed`.
    HoistMutation {
        /// The parent's index.
        parent: usize,
        /// The nodes removed.
        removed: Vec<usize>,
    },
    /// Point mutation: the parent's nodes `mutated`.
    PointMutation {
        /// The parent's index.
        parent: usize,
        /// The nodes drawn for replacement.
        mutated: Vec<usize>,
    },
    /// Reproduction: the parent unchanged (also a child longer than `max_length`).
    Reproduction {
        /// The parent's index.
        parent: usize,
    },
}
