//! The sweep's settings ([`SweepConfig`]): which runs, the GA's budget, the fields and the
//! fitness levers, each with its unit, range and default.

use hexcpg_env::robot::RobotModel;
use hexcpg_env::ConfigError;
use serde::{Deserialize, Serialize};

use crate::control::TripodGait;
use crate::ga::hazard::SurvivalConfig;
use crate::ga::GaConfig;

use super::job::check_stall;
use super::*;

/// The sweep's settings. Defaults: the paper's budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SweepConfig {
    /// Obstacle heights (m), each in `[0, 0.15]`; 0 = flat ground.
    pub heights: Vec<f64>,
    /// Commanded curvatures (1/m), each in `[-2, 2]`.
    pub curvatures: Vec<f64>,
    /// Robot model presets (`standard`, `weak-leg`).
    pub robots: Vec<String>,
    /// GA settings (population, generations, operators).
    pub ga: GaConfig,
    /// Obstacle fields per fitness evaluation, in `1..=1000`.
    pub fields: usize,
    /// Simulated seconds per rollout, in `[0.5, 600]`.
    pub seconds: f64,
    /// Obstacle density (obstacles per m^2), in `[0, 20]`.
    pub density: f64,
    /// Master seed: run seeds and field seeds derive from it.
    pub seed: u64,
    /// Distinct individuals kept per run, in `1..=population`.
    pub keep: usize,
    /// Subtracted from a rollout's line integral when the robot fell (m), in `[0, 100]`;
    /// 0 = the paper's fitness. Missing from a file written before it existed: 0.
    #[serde(default)]
    pub fall_penalty: f64,
    /// Draw the obstacle fields anew every generation (the same fields for every individual
    /// of a generation, so they compare fairly; the elites are re-scored on them): generation
    /// `g`'s field `f` has the seed [`field_seed`]`(seed, g * fields + f)`. Off: every
    /// generation sees the fields of generation 0 (the paper's sweep). Missing from a file
    /// written before it existed: off.
    #[serde(default)]
    pub fresh_fields: bool,
    /// Start every rollout as `hexcpg evaluate` starts an episode: the CPG at a random phase
    /// (from the field's seed) and the parameters ramped in from the settled tripod over
    /// [`EVALUATION_RAMP_SECONDS`]. Off: the settled tripod at phase 0, no ramp. Missing:
    /// off.
    #[serde(default)]
    pub evaluation_start: bool,
    /// Window (s) of the stall rule, in `[0, 60]`; 0 = off. A rollout whose line integral
    /// gains less than [`SweepConfig::stall_progress`] over the last `stall_seconds` has
    /// stalled: it ends there and is charged [`SweepConfig::fall_penalty`] like a fall.
    /// Missing: 0.
    #[serde(default)]
    pub stall_seconds: f64,
    /// Least line-integral gain (m) over the stall window, in `[0, 10]`. Missing: the
    /// default, [`DEFAULT_STALL_PROGRESS`].
    #[serde(default = "default_stall_progress")]
    pub stall_progress: f64,
    /// The score over the fields: the mean of the worst `risk_fraction` of an individual's
    /// rollouts (rounded up to whole rollouts), in `(0, 1]`; 1 = the mean over all fields,
    /// 0.25 = the mean of the worst quarter (a risk-aware score). Missing: 1.
    #[serde(default = "default_risk_fraction")]
    pub risk_fraction: f64,
    /// What an individual's rollouts are scored by: the line integral (the paper's, with the
    /// fall penalty and `risk_fraction`) or the survival score of an evaluation-length walk
    /// ([`crate::ga::hazard::Exposure::survival`], with [`SweepConfig::survival`]'s horizon and
    /// prior; stalls count as failures when the stall rule is on). Missing: line integral.
    #[serde(default)]
    pub objective: Objective,
    /// The survival objective's horizon and prior. Missing: their defaults.
    #[serde(default)]
    pub survival: SurvivalConfig,
    /// Score every individual on all the rollouts it was ever scored on (pooled over the
    /// generations: an elite re-scored on fresh fields adds them), and keep the records ranked
    /// on those pooled scores over every genome the run evaluated, not on the last
    /// generation's. Without [`SweepConfig::fresh_fields`] a genome is scored once (the same
    /// fields give the same rollouts). Needs `risk_fraction` 1. Missing: off.
    #[serde(default)]
    pub pooled: bool,
    /// Warm start: the first population holds this tripod's parameters at the run's
    /// curvature (its Pure Pursuit steering law, [`TripodController::params_for`]) and its
    /// mutants ([`Ga::seeded`]). Missing: none (the paper's first population).
    #[serde(default)]
    pub warm_start: Option<TripodGait>,
}

/// What the GA's individuals are scored by ([`SweepConfig::objective`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// The mean line integral minus the fall penalty (the paper's, with its levers).
    #[default]
    LineIntegral,
    /// The survival score of an evaluation-length walk (docs/design.md section 12).
    Survival,
}

impl Objective {
    /// Parses `line-integral` or `survival`; the error names the field.
    pub fn parse(s: &str) -> Result<Objective, ConfigError> {
        match s {
            "line-integral" => Ok(Objective::LineIntegral),
            "survival" => Ok(Objective::Survival),
            other => Err(ConfigError::invalid(
                "objective",
                format!("{other:?} is not an objective: use line-integral or survival"),
            )),
        }
    }
}

/// [`SweepConfig::stall_progress`]'s default (m): a walking gait gains 0.6-1.2 m of line
/// integral in 3 s, one stuck against a box almost nothing.
pub const DEFAULT_STALL_PROGRESS: f64 = 0.15;

/// The parameter ramp (s) of a rollout with [`SweepConfig::evaluation_start`]: the
/// evaluation's (`hexcpg evaluate --param-ramp`'s default).
pub const EVALUATION_RAMP_SECONDS: f64 = crate::eval::DEFAULT_PARAM_RAMP;

pub(super) fn default_stall_progress() -> f64 {
    DEFAULT_STALL_PROGRESS
}

pub(super) fn default_risk_fraction() -> f64 {
    1.0
}

/// Commanded curvatures (1/m) of the paper's GA sweep (the default [`SweepConfig::curvatures`]);
/// defined beside the terrain's heights in the env crate, whose `curvature="random"` draws them.
pub const PAPER_CURVATURES: [f64; 5] = hexcpg_env::terrain::PAPER_CURVATURES;

/// Default [`SweepConfig::fall_penalty`] (m): about what a robust gait walks in a 10 s
/// rollout, so a fall costs more than any gain in speed.
pub const DEFAULT_FALL_PENALTY: f64 = 4.0;

impl Default for SweepConfig {
    fn default() -> Self {
        SweepConfig {
            heights: hexcpg_env::terrain::PAPER_HEIGHTS.to_vec(),
            curvatures: PAPER_CURVATURES.to_vec(),
            robots: vec!["standard".into()],
            ga: GaConfig::default(),
            fields: 10,
            seconds: 10.0,
            density: 2.0,
            seed: 0,
            keep: 9,
            fall_penalty: DEFAULT_FALL_PENALTY,
            fresh_fields: false,
            evaluation_start: false,
            stall_seconds: 0.0,
            stall_progress: DEFAULT_STALL_PROGRESS,
            risk_fraction: 1.0,
            objective: Objective::LineIntegral,
            survival: SurvivalConfig::default(),
            pooled: false,
            warm_start: None,
        }
    }
}

impl SweepConfig {
    /// Checks every field; the error names the first bad one and its allowed range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.heights.is_empty() {
            return Err(ConfigError::invalid(
                "heights",
                "the list is empty: give at least one height",
            ));
        }
        for h in &self.heights {
            ConfigError::check_range("heights", *h, 0.0, 0.15)?;
        }
        if self.curvatures.is_empty() {
            return Err(ConfigError::invalid(
                "curvatures",
                "the list is empty: give at least one curvature",
            ));
        }
        for c in &self.curvatures {
            ConfigError::check_range("curvatures", *c, -2.0, 2.0)?;
        }
        if self.robots.is_empty() {
            return Err(ConfigError::invalid(
                "robots",
                "the list is empty: give at least one robot model",
            ));
        }
        for r in &self.robots {
            RobotModel::preset(r).map_err(|e| ConfigError::invalid("robots", e.to_string()))?;
        }
        self.ga.validate()?;
        if self.fields < 1 || self.fields > 1000 {
            return Err(ConfigError::OutOfRange {
                field: "fields".into(),
                value: self.fields as f64,
                allowed: "[1, 1000]".into(),
            });
        }
        ConfigError::check_range("seconds", self.seconds, SECONDS_RANGE.0, SECONDS_RANGE.1)?;
        ConfigError::check_range("density", self.density, 0.0, 20.0)?;
        ConfigError::check_range("fall_penalty", self.fall_penalty, 0.0, 100.0)?;
        check_stall(self.stall_seconds, self.stall_progress)?;
        if !(self.risk_fraction > 0.0 && self.risk_fraction <= 1.0) {
            return Err(ConfigError::OutOfRange {
                field: "risk_fraction".into(),
                value: self.risk_fraction,
                allowed: "(0, 1]".into(),
            });
        }
        self.survival.validate()?;
        if self.pooled && self.risk_fraction < 1.0 {
            return Err(ConfigError::invalid(
                "pooled",
                "pooled scores are means over every rollout: use risk_fraction 1",
            ));
        }
        if let Some(g) = &self.warm_start {
            g.validate().map_err(|e| match e {
                ConfigError::OutOfRange {
                    field,
                    value,
                    allowed,
                } => ConfigError::OutOfRange {
                    field: format!("warm_start.{field}"),
                    value,
                    allowed,
                },
                other => other,
            })?;
        }
        if self.keep < 1 || self.keep > self.ga.population {
            return Err(ConfigError::OutOfRange {
                field: "keep".into(),
                value: self.keep as f64,
                allowed: format!("[1, {}] (the population)", self.ga.population),
            });
        }
        Ok(())
    }

    /// The runs of this sweep, in order: robots, then heights, then curvatures (with `-c`
    /// after each `c > 0` for a robot that is not symmetric).
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut out = Vec::new();
        for robot in &self.robots {
            let symmetric = RobotModel::preset(robot)
                .map(|m| m.degraded_leg.is_none())
                .unwrap_or(true);
            for &h in &self.heights {
                for &c in &self.curvatures {
                    let mut cs = vec![c];
                    if !symmetric && c > 0.0 {
                        cs.push(-c);
                    }
                    for c in cs {
                        let index = out.len();
                        out.push(RunSpec {
                            index,
                            obstacle_height: h,
                            curvature: c,
                            robot: robot.clone(),
                            seed: mix(self.seed, 0x9a5e_0000 + index as u64),
                        });
                    }
                }
            }
        }
        out
    }
}
