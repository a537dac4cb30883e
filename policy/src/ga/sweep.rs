//! The paper's GA sweep (docs/design.md section 6): one [`Ga`] per (robot model, obstacle height,
//! commanded curvature) triple, all advanced together, itself an ask/tell object over
//! rollout [`Job`]s so that any evaluator (a rayon pool, Ray actors) can run the rollouts.
//!
//! - **Fitness** of an individual = mean over `fields` obstacle fields of the line integral of
//!   the body's path through the commanded curvature's guiding field (docs/design.md section 5),
//!   each rollout `seconds` long (shorter if the robot falls: a fall ends the rollout, so it
//!   scores only the distance walked before it), minus [`SweepConfig::fall_penalty`] for each
//!   rollout that ended in a fall. `fall_penalty = 0` is the paper's fitness. The penalty is
//!   there because the paper's fitness barely charges for a fall late in a short rollout
//!   (docs/experiments.md, 2026-12-16, measures what that did to the kept gaits).
//! - **Fields**: field `f` has the seed [`field_seed`]`(seed, f)` in every run, so all runs and
//!   the tripod baseline see the same terrains.
//! - **Fitness levers** (docs/design.md section 6, all off by default):
//!   [`SweepConfig::fresh_fields`] (new fields every generation, elites re-scored),
//!   [`SweepConfig::evaluation_start`] (random phase and parameter ramp as in the evaluation),
//!   [`SweepConfig::stall_seconds`] (a stall ends the rollout and costs the fall penalty),
//!   [`SweepConfig::risk_fraction`] (the mean of the worst rollouts).
//! - A rollout's result depends only on its [`Job`] (parameters, field seed, config), so the
//!   dataset does not depend on how many threads or machines evaluate the jobs.
//! - **Mirror symmetry**: for a robot that is left/right symmetric (no degraded leg) and
//!   `c > 0`, every kept record also gets its mirror image for `-c` ([`PgmParams::mirror`]).
//!   A robot that is not symmetric (`weak-leg`) runs the GA for `-c` as well instead.

use hexcpg_env::params::{Gait, PgmParams};
use hexcpg_env::robot::RobotModel;
use hexcpg_env::terrain::TerrainConfig;
use hexcpg_env::{ConfigError, Episode, EpisodeConfig, TaskConfig};
use serde::{Deserialize, Serialize};

use crate::control::{TripodController, TripodGait};
use crate::ga::dataset::{
    Dataset, Provenance, Record, RunSummary, DATASET_FORMAT, DATASET_VERSION,
};
use crate::ga::hazard::{Exposure, SurvivalConfig};
use crate::ga::{genome_of, params_of, Ga, GaConfig, Genome};

/// Value of [`Checkpoint::format`].
pub const CHECKPOINT_FORMAT: &str = "hexcpg-ga-checkpoint";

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

fn default_stall_progress() -> f64 {
    DEFAULT_STALL_PROGRESS
}

fn default_risk_fraction() -> f64 {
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

impl SweepConfig {
    /// The rollouts of one fitness evaluation in generation `generation`: `genome` on each of
    /// the `fields` fields of `run` (field `f` with seed [`field_seed`]`(seed, f)`, or
    /// `field_seed(seed, generation * fields + f)` with [`SweepConfig::fresh_fields`]).
    pub fn fitness_jobs(
        &self,
        run: &RunSpec,
        generation: usize,
        individual: Option<usize>,
        genome: Genome,
    ) -> Vec<Job> {
        let first = if self.fresh_fields {
            generation * self.fields
        } else {
            0
        };
        (0..self.fields)
            .map(|f| Job {
                run: run.index,
                individual,
                field: f,
                genome,
                obstacle_height: run.obstacle_height,
                density: self.density,
                curvature: run.curvature,
                robot: run.robot.clone(),
                field_seed: field_seed(self.seed, first + f),
                seconds: self.seconds,
                evaluation_start: self.evaluation_start,
                stall_seconds: self.stall_seconds,
                stall_progress: self.stall_progress,
            })
            .collect()
    }
}

/// One GA run of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSpec {
    /// Index in [`SweepConfig::runs`].
    pub index: usize,
    /// Obstacle height (m).
    pub obstacle_height: f64,
    /// Commanded curvature (1/m).
    pub curvature: f64,
    /// Robot model preset.
    pub robot: String,
    /// Seed of this run's GA.
    pub seed: u64,
}

/// SplitMix64 of `(a, b)`: a well-spread seed from two integers, the finaliser
/// ([`crate::eval::splitmix64`]) of `a * 0x9E37_79B9_7F4A_7C15 + b`.
pub(crate) fn mix(a: u64, b: u64) -> u64 {
    crate::eval::splitmix64(a.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(b))
}

/// Seed of obstacle field `f` of a sweep with master seed `seed` (the same in every run).
pub fn field_seed(seed: u64, f: usize) -> u64 {
    mix(seed, 0xf1e1_d000 + f as u64)
}

/// Everything one rollout needs: a pure description, so it can be sent to another process.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Job {
    /// Run index.
    pub run: usize,
    /// Individual index in the run's population, or `None` for the tripod baseline.
    pub individual: Option<usize>,
    /// Field index.
    pub field: usize,
    /// The 9 PGM parameters (genome order).
    pub genome: Genome,
    /// Obstacle height (m).
    pub obstacle_height: f64,
    /// Obstacle density (1/m^2).
    pub density: f64,
    /// Commanded curvature (1/m).
    pub curvature: f64,
    /// Robot model preset.
    pub robot: String,
    /// Terrain seed.
    pub field_seed: u64,
    /// Simulated seconds.
    pub seconds: f64,
    /// Start as the evaluation does ([`SweepConfig::evaluation_start`]). Missing: off.
    #[serde(default)]
    pub evaluation_start: bool,
    /// Stall window (s), 0 = off ([`SweepConfig::stall_seconds`]). Missing: 0.
    #[serde(default)]
    pub stall_seconds: f64,
    /// Least gain over the stall window (m) ([`SweepConfig::stall_progress`]).
    #[serde(default = "default_stall_progress")]
    pub stall_progress: f64,
}

/// What one rollout measured.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Line integral through the curvature's guiding field (m).
    pub fitness: f64,
    /// Yaw change over arc length (1/m).
    pub realized_curvature: f64,
    /// Mean roughness estimate `E` over the control periods.
    pub roughness: f64,
    /// Whether the robot fell.
    pub fell: bool,
    /// Whether the rollout stalled ([`SweepConfig::stall_seconds`]) and ended there.
    /// Missing: false.
    #[serde(default)]
    pub stalled: bool,
    /// Physics steps simulated.
    pub physics_steps: u64,
    /// Simulated seconds walked: the control periods stepped times the control period (up to
    /// the fall or stall that ended the rollout). Missing: 0.
    #[serde(default)]
    pub seconds: f64,
}

/// Range of a rollout's simulated seconds (`seconds` of the config and of a job).
pub const SECONDS_RANGE: (f64, f64) = (0.5, 600.0);

/// The stall rule's fields: window `stall_seconds` in `[0, 60]`, `stall_progress` in `[0, 10]` m.
fn check_stall(stall_seconds: f64, stall_progress: f64) -> Result<(), ConfigError> {
    ConfigError::check_range("stall_seconds", stall_seconds, 0.0, 60.0)?;
    ConfigError::check_range("stall_progress", stall_progress, 0.0, 10.0)
}

/// The episode configuration of a job (its ranges checked).
pub fn job_config(job: &Job) -> Result<EpisodeConfig, ConfigError> {
    // The ranges of the sweep's own fields (SweepConfig::validate), so that a job written by
    // hand cannot ask for an unbounded rollout.
    ConfigError::check_range("seconds", job.seconds, SECONDS_RANGE.0, SECONDS_RANGE.1)?;
    check_stall(job.stall_seconds, job.stall_progress)?;
    let mut cfg = EpisodeConfig {
        terrain: if job.obstacle_height > 0.0 {
            TerrainConfig::obstacles(job.obstacle_height, job.density)
        } else {
            TerrainConfig::flat()
        },
        robot: RobotModel::preset(&job.robot)?,
        task: TaskConfig::Curvature { c: job.curvature },
        ..EpisodeConfig::default()
    };
    if job.evaluation_start {
        cfg.random_start_phase = true;
        cfg.param_ramp_seconds = EVALUATION_RAMP_SECONDS;
    }
    cfg.validate()?;
    Ok(cfg)
}

/// Runs one job: a rollout of the job's parameters on its field for its seconds.
pub fn run_job(job: &Job) -> Result<Outcome, ConfigError> {
    let cfg = job_config(job)?;
    let params = params_of(&job.genome);
    params.validate()?;
    let cpg = params.expand();
    let (mut ep, _) = Episode::reset(job.field_seed, &cfg)?;
    let periods = ((job.seconds / cfg.control_period).round() as usize).max(1);
    let window = (job.stall_seconds / cfg.control_period).round() as usize;
    // The line integral after each period (index 0: before the first), for the stall rule.
    let mut gained = Vec::with_capacity(if window > 0 { periods + 1 } else { 0 });
    if window > 0 {
        gained.push(0.0);
    }
    let mut e_sum = 0.0;
    let mut n = 0usize;
    let mut stalled = false;
    for _ in 0..periods {
        let r = ep.step(&cpg)?;
        e_sum += r.observation.roughness;
        n += 1;
        if r.terminated {
            break;
        }
        if window > 0 {
            let now = gained[gained.len() - 1] + r.reward;
            gained.push(now);
            if n >= window && now - gained[n - window] < job.stall_progress {
                stalled = true;
                break;
            }
        }
    }
    let s = ep.summary();
    Ok(Outcome {
        fitness: s.fitness,
        realized_curvature: s.realized_curvature,
        roughness: e_sum / n.max(1) as f64,
        fell: s.fell,
        stalled,
        physics_steps: s.physics_steps,
        seconds: n as f64 * cfg.control_period,
    })
}

/// Per-individual means over the fields.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scored {
    /// Mean fitness (line integral minus the fall penalty).
    pub fitness: f64,
    /// Mean realized curvature.
    pub realized_curvature: f64,
    /// Mean roughness `E`.
    pub roughness: f64,
    /// Fraction of fields with a fall.
    pub fell_fraction: f64,
    /// Fraction of fields where the rollout stalled. Missing: 0.
    #[serde(default)]
    pub stalled_fraction: f64,
}

/// The fitness of one rollout: its line integral, minus `fall_penalty` if the robot fell or
/// stalled.
pub fn rollout_fitness(o: &Outcome, fall_penalty: f64) -> f64 {
    if o.fell || o.stalled {
        o.fitness - fall_penalty
    } else {
        o.fitness
    }
}

/// Per-individual means of the outcomes of one fitness evaluation (the fitness over all of
/// them: [`score`] with `risk_fraction` 1).
pub fn average(outcomes: &[Outcome], fall_penalty: f64) -> Scored {
    score(outcomes, fall_penalty, 1.0)
}

/// Per-individual figures of one fitness evaluation: the fitness is the mean of the worst
/// `ceil(risk_fraction * n)` rollout fitnesses ([`SweepConfig::risk_fraction`]; 1 = the mean
/// over all, summed in field order), the rest are means over all rollouts.
pub fn score(outcomes: &[Outcome], fall_penalty: f64, risk_fraction: f64) -> Scored {
    let n = outcomes.len().max(1) as f64;
    let fitness = if risk_fraction >= 1.0 {
        outcomes
            .iter()
            .map(|o| rollout_fitness(o, fall_penalty))
            .sum::<f64>()
            / n
    } else {
        let mut f: Vec<f64> = outcomes
            .iter()
            .map(|o| rollout_fitness(o, fall_penalty))
            .collect();
        f.sort_by(f64::total_cmp);
        let k = ((risk_fraction * f.len() as f64).ceil() as usize).clamp(1, f.len().max(1));
        f.iter().take(k).sum::<f64>() / k as f64
    };
    Scored {
        fitness,
        realized_curvature: outcomes.iter().map(|o| o.realized_curvature).sum::<f64>() / n,
        roughness: outcomes.iter().map(|o| o.roughness).sum::<f64>() / n,
        fell_fraction: outcomes.iter().filter(|o| o.fell).count() as f64 / n,
        stalled_fraction: outcomes.iter().filter(|o| o.stalled).count() as f64 / n,
    }
}

/// One run's state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// What the run is.
    pub spec: RunSpec,
    /// Its GA.
    pub ga: Ga,
    /// Per-individual means of the last evaluated generation.
    pub last: Vec<Scored>,
    /// The tripod baseline on the same fields (after the first generation).
    pub tripod: Option<Scored>,
    /// Rollouts spent.
    pub rollouts: u64,
    /// Every genome the run evaluated with its pooled rollouts, in the order first seen
    /// ([`SweepConfig::pooled`] only; empty otherwise). Missing: empty.
    #[serde(default)]
    pub pool: Vec<Pooled>,
}

/// One genome's rollouts pooled over the generations it was scored in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pooled {
    /// The genome.
    pub genome: Genome,
    /// The generation it was first scored in.
    pub first_generation: usize,
    /// The last generation its rollouts were pooled from.
    pub last_generation: usize,
    /// Seconds walked, falls, stalls and progress.
    pub exposure: Exposure,
    /// Sum of its rollout fitnesses ([`rollout_fitness`]).
    pub fitness_sum: f64,
    /// Sum of its rollouts' realized curvatures.
    pub realized_curvature_sum: f64,
    /// Sum of its rollouts' mean roughness.
    pub roughness_sum: f64,
}

impl Pooled {
    fn add(&mut self, outcomes: &[Outcome], fall_penalty: f64) {
        for o in outcomes {
            self.exposure.add(o);
            self.fitness_sum += rollout_fitness(o, fall_penalty);
            self.realized_curvature_sum += o.realized_curvature;
            self.roughness_sum += o.roughness;
        }
    }

    /// The pooled figures, the fitness by the sweep's objective.
    pub fn scored(&self, config: &SweepConfig) -> Scored {
        let e = &self.exposure;
        let n = e.rollouts.max(1) as f64;
        Scored {
            fitness: match config.objective {
                Objective::LineIntegral => self.fitness_sum / n,
                Objective::Survival => e.survival(&config.survival),
            },
            realized_curvature: self.realized_curvature_sum / n,
            roughness: self.roughness_sum / n,
            fell_fraction: e.falls as f64 / n,
            stalled_fraction: e.stalls as f64 / n,
        }
    }
}

impl SweepConfig {
    /// The figures of one individual's rollouts of one generation, the fitness by the
    /// objective.
    pub fn scored(&self, outcomes: &[Outcome]) -> Scored {
        let mut s = score(outcomes, self.fall_penalty, self.risk_fraction);
        if self.objective == Objective::Survival {
            s.fitness = Exposure::of(outcomes).survival(&self.survival);
        }
        s
    }
}

/// The whole sweep: settings, every run's state and counters. Serialises to the checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    /// Settings.
    pub config: SweepConfig,
    /// Every run.
    pub runs: Vec<RunState>,
    /// Rollouts evaluated so far.
    pub rollouts: u64,
    /// Physics steps simulated so far.
    pub physics_steps: u64,
}

/// The checkpoint file's content.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checkpoint {
    /// Always [`CHECKPOINT_FORMAT`].
    pub format: String,
    /// The sweep.
    pub sweep: Sweep,
}

impl Sweep {
    /// A new sweep: validates the settings and starts one GA per run.
    pub fn new(config: SweepConfig) -> Result<Sweep, ConfigError> {
        config.validate()?;
        let runs = config
            .runs()
            .into_iter()
            .map(|spec| {
                let warm = config
                    .warm_start
                    .map(|g| genome_of(&TripodController::tuned(g).params_for(spec.curvature)));
                Ok(RunState {
                    ga: Ga::seeded(config.ga.clone(), spec.seed, warm)?,
                    spec,
                    last: Vec::new(),
                    tripod: None,
                    rollouts: 0,
                    pool: Vec::new(),
                })
            })
            .collect::<Result<Vec<_>, ConfigError>>()?;
        Ok(Sweep {
            config,
            runs,
            rollouts: 0,
            physics_steps: 0,
        })
    }

    /// Generations told so far (all runs advance together).
    pub fn generation(&self) -> usize {
        self.runs.first().map(|r| r.ga.generation).unwrap_or(0)
    }

    /// True when every generation has been told.
    pub fn is_done(&self) -> bool {
        self.runs.iter().all(|r| r.ga.is_done())
    }

    /// Rollouts of one full generation (tripod jobs of the first generation not counted).
    pub fn jobs_per_generation(&self) -> usize {
        self.runs.len() * self.config.ga.population * self.config.fields
    }

    /// The rollouts of the next generation of every run, in a fixed order (run, individual,
    /// field; the first generation also holds each run's tripod baseline).
    pub fn ask(&self) -> Vec<Job> {
        let c = &self.config;
        let mut jobs = Vec::new();
        if self.is_done() {
            return jobs;
        }
        let tripod = genome_of(&Gait::Tripod.default_params());
        for run in &self.runs {
            let generation = run.ga.generation;
            let mut push = |individual: Option<usize>, genome: Genome| {
                jobs.extend(c.fitness_jobs(&run.spec, generation, individual, genome));
            };
            if run.tripod.is_none() {
                push(None, tripod);
            }
            for (i, g) in run.ga.ask().iter().enumerate() {
                push(Some(i), *g);
            }
        }
        jobs
    }

    /// Takes the outcomes of [`Sweep::ask`]'s jobs (same order) and advances every GA.
    pub fn tell(&mut self, jobs: &[Job], outcomes: &[Outcome]) -> Result<(), ConfigError> {
        let expected = self.ask();
        if jobs != expected.as_slice() {
            return Err(ConfigError::invalid(
                "jobs",
                "the jobs told are not the ones this sweep asked for (wrong generation or order)",
            ));
        }
        if outcomes.len() != jobs.len() {
            return Err(ConfigError::invalid(
                "outcomes",
                format!("expected {} outcomes, got {}", jobs.len(), outcomes.len()),
            ));
        }
        let fields = self.config.fields;
        let config = &self.config;
        let mut k = 0;
        for run in &mut self.runs {
            if run.tripod.is_none() {
                run.tripod = Some(config.scored(&outcomes[k..k + fields]));
                run.rollouts += fields as u64;
                k += fields;
            }
            let generation = run.ga.generation;
            let population: Vec<Genome> = run.ga.ask().to_vec();
            let mut scored = Vec::with_capacity(population.len());
            for g in &population {
                let chunk = &outcomes[k..k + fields];
                k += fields;
                if !config.pooled {
                    scored.push(config.scored(chunk));
                    continue;
                }
                let at = match run.pool.iter().position(|p| p.genome == *g) {
                    Some(i) => {
                        // The same genome on the same fields gives the same rollouts: pool them
                        // only when the fields are new.
                        if config.fresh_fields && run.pool[i].last_generation != generation {
                            run.pool[i].add(chunk, config.fall_penalty);
                            run.pool[i].last_generation = generation;
                        }
                        i
                    }
                    None => {
                        let mut p = Pooled {
                            genome: *g,
                            first_generation: generation,
                            last_generation: generation,
                            exposure: Exposure::default(),
                            fitness_sum: 0.0,
                            realized_curvature_sum: 0.0,
                            roughness_sum: 0.0,
                        };
                        p.add(chunk, config.fall_penalty);
                        run.pool.push(p);
                        run.pool.len() - 1
                    }
                };
                scored.push(run.pool[at].scored(config));
            }
            run.rollouts += (population.len() * fields) as u64;
            let fit: Vec<f64> = scored.iter().map(|s| s.fitness).collect();
            run.ga.tell(&fit)?;
            run.last = scored;
        }
        self.rollouts += outcomes.len() as u64;
        self.physics_steps += outcomes.iter().map(|o| o.physics_steps).sum::<u64>();
        Ok(())
    }

    /// The best fitness of the last generation, averaged over runs, and the mean fitness.
    pub fn last_stats(&self) -> Option<(f64, f64)> {
        let n = self.runs.len() as f64;
        let mut best = 0.0;
        let mut mean = 0.0;
        for r in &self.runs {
            let s = r.ga.history.last()?;
            best += s.best;
            mean += s.mean;
        }
        Some((best / n, mean / n))
    }

    /// A run's candidates for the dataset, best first, each with its figures and the
    /// generation it comes from: the last evaluated generation by its scores, or with
    /// [`SweepConfig::pooled`] every genome the run evaluated by its pooled score (ties: the
    /// first seen first).
    pub fn ranked(&self, run: &RunState) -> Vec<(Genome, Scored, usize)> {
        if self.config.pooled {
            let mut all: Vec<(Genome, Scored, usize)> = run
                .pool
                .iter()
                .map(|p| (p.genome, p.scored(&self.config), p.first_generation))
                .collect();
            // A stable sort keeps the first-seen order among equal scores.
            all.sort_by(|a, b| b.1.fitness.total_cmp(&a.1.fitness));
            return all;
        }
        let generation = run.ga.generation.saturating_sub(1);
        run.ga
            .ranking()
            .into_iter()
            .map(|i| (run.ga.evaluated[i], run.last[i], generation))
            .collect()
    }

    /// The dataset of a finished sweep: each run's best `keep` distinct individuals, plus the
    /// mirror images for symmetric robots and `c > 0`.
    pub fn dataset(&self) -> Result<Dataset, ConfigError> {
        if !self.is_done() {
            return Err(ConfigError::invalid("sweep", "the sweep has not finished"));
        }
        let mut records = Vec::new();
        let mut runs = Vec::new();
        for run in &self.runs {
            let model = RobotModel::preset(&run.spec.robot)?;
            let symmetric = model.degraded_leg.is_none();
            let mut kept: Vec<Genome> = Vec::new();
            let ranking = self.ranked(run);
            for (rank, &(g, s, generation)) in ranking.iter().enumerate() {
                if kept.len() >= self.config.keep {
                    break;
                }
                if kept.contains(&g) {
                    continue;
                }
                kept.push(g);
                let pgm = params_of(&g);
                let rec = Record {
                    obstacle_height: run.spec.obstacle_height,
                    roughness: s.roughness,
                    curvature: run.spec.curvature,
                    realized_curvature: s.realized_curvature,
                    robot: run.spec.robot.clone(),
                    model: model.features(),
                    pgm,
                    cpg: pgm.expand().to_vec(),
                    fitness: s.fitness,
                    fell_fraction: s.fell_fraction,
                    mirrored: false,
                    provenance: Provenance {
                        run: run.spec.index,
                        seed: run.spec.seed,
                        generation,
                        rank,
                    },
                    validation: None,
                    tripod: None,
                };
                if symmetric && run.spec.curvature > 0.0 {
                    let m: PgmParams = pgm.mirror();
                    let mut twin = rec.clone();
                    twin.curvature = -rec.curvature;
                    twin.realized_curvature = -rec.realized_curvature;
                    twin.pgm = m;
                    twin.cpg = m.expand().to_vec();
                    twin.mirrored = true;
                    records.push(rec);
                    records.push(twin);
                } else {
                    records.push(rec);
                }
            }
            let best = ranking[0].1;
            runs.push(RunSummary {
                obstacle_height: run.spec.obstacle_height,
                curvature: run.spec.curvature,
                robot: run.spec.robot.clone(),
                seed: run.spec.seed,
                best_fitness: run.ga.history.iter().map(|h| h.best).collect(),
                mean_fitness: run.ga.history.iter().map(|h| h.mean).collect(),
                tripod_fitness: run.tripod.map(|t| t.fitness).unwrap_or(f64::NAN),
                best_realized_curvature: best.realized_curvature,
                best_fell_fraction: best.fell_fraction,
                rollouts: run.rollouts,
            });
        }
        Ok(Dataset {
            format: DATASET_FORMAT.into(),
            version: DATASET_VERSION,
            config: serde_json::to_value(&self.config).expect("config serialises"),
            runs,
            records,
        })
    }

    /// The checkpoint JSON of this state.
    pub fn checkpoint_json(&self) -> String {
        serde_json::to_string(&Checkpoint {
            format: CHECKPOINT_FORMAT.into(),
            sweep: self.clone(),
        })
        .expect("a sweep always serialises")
    }

    /// Restores a sweep from checkpoint JSON, refusing a corrupt file or one made by a
    /// different sweep (the message says which setting differs).
    pub fn from_checkpoint(text: &str, expected: &SweepConfig) -> Result<Sweep, String> {
        let cp: Checkpoint =
            serde_json::from_str(text).map_err(|e| format!("corrupt checkpoint file: {e}"))?;
        if cp.format != CHECKPOINT_FORMAT {
            return Err(format!(
                "corrupt checkpoint file: format {:?}, expected {CHECKPOINT_FORMAT:?}",
                cp.format
            ));
        }
        let got = serde_json::to_value(&cp.sweep.config).map_err(|e| e.to_string())?;
        let want = serde_json::to_value(expected).map_err(|e| e.to_string())?;
        if got != want {
            let mut differ = Vec::new();
            if let (Some(g), Some(w)) = (got.as_object(), want.as_object()) {
                for (k, v) in w {
                    if g.get(k) != Some(v) {
                        differ.push(k.clone());
                    }
                }
            }
            return Err(format!(
                "the checkpoint was made by a different sweep ({} differs); use the same flags, \
                 or delete the checkpoint to start again",
                differ.join(", ")
            ));
        }
        if cp.sweep.runs.len() != expected.runs().len() {
            return Err("corrupt checkpoint file: wrong number of runs".into());
        }
        Ok(cp.sweep)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tiny() -> SweepConfig {
        SweepConfig {
            heights: vec![0.0],
            curvatures: vec![0.4],
            ga: GaConfig {
                population: 4,
                generations: 2,
                ..GaConfig::default()
            },
            fields: 1,
            seconds: 1.0,
            keep: 3,
            ..SweepConfig::default()
        }
    }

    #[test]
    fn a_sweep_runs_to_a_dataset_with_mirrored_records() {
        let mut s = Sweep::new(tiny()).unwrap();
        while !s.is_done() {
            let jobs = s.ask();
            let out: Vec<Outcome> = jobs.iter().map(|j| run_job(j).unwrap()).collect();
            s.tell(&jobs, &out).unwrap();
        }
        let d = s.dataset().unwrap();
        assert_eq!(d.runs.len(), 1);
        assert_eq!(d.runs[0].best_fitness.len(), 2);
        assert_eq!(d.records.len(), 6, "3 kept + 3 mirrored");
        assert!(d.records.iter().any(|r| r.mirrored && r.curvature == -0.4));
        assert!(d.runs[0].tripod_fitness.is_finite());
        let text = d.to_json();
        assert_eq!(Dataset::from_json(&text).unwrap(), d);
    }

    #[test]
    fn an_asymmetric_robot_runs_negative_curvatures() {
        let cfg = SweepConfig {
            robots: vec!["weak-leg".into()],
            curvatures: vec![0.0, 0.4],
            ..tiny()
        };
        let cs: Vec<f64> = cfg.runs().iter().map(|r| r.curvature).collect();
        assert_eq!(cs, vec![0.0, 0.4, -0.4]);
    }

    #[test]
    fn checkpoints_refuse_corrupt_and_mismatched_files() {
        let s = Sweep::new(tiny()).unwrap();
        let text = s.checkpoint_json();
        assert_eq!(Sweep::from_checkpoint(&text, &tiny()).unwrap(), s);
        let e = Sweep::from_checkpoint(&text[..text.len() / 2], &tiny()).unwrap_err();
        assert!(e.contains("corrupt checkpoint"), "{e}");
        let other = SweepConfig { seed: 5, ..tiny() };
        let e = Sweep::from_checkpoint(&text, &other).unwrap_err();
        assert!(e.contains("different sweep") && e.contains("seed"), "{e}");
    }

    #[test]
    fn bad_settings_name_the_field() {
        for (cfg, field) in [
            (
                SweepConfig {
                    heights: vec![],
                    ..tiny()
                },
                "heights",
            ),
            (
                SweepConfig {
                    curvatures: vec![],
                    ..tiny()
                },
                "curvatures",
            ),
            (
                SweepConfig {
                    heights: vec![0.5],
                    ..tiny()
                },
                "heights",
            ),
            (
                SweepConfig {
                    fields: 0,
                    ..tiny()
                },
                "fields",
            ),
            (SweepConfig { keep: 9, ..tiny() }, "keep"),
            (
                SweepConfig {
                    robots: vec!["x".into()],
                    ..tiny()
                },
                "robots",
            ),
            (
                SweepConfig {
                    fall_penalty: -1.0,
                    ..tiny()
                },
                "fall_penalty",
            ),
        ] {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
    }

    #[test]
    fn a_fall_costs_the_penalty_and_only_a_fall() {
        let walked = Outcome {
            fitness: 3.0,
            realized_curvature: 0.1,
            roughness: 0.0,
            fell: false,
            stalled: false,
            physics_steps: 10,
            seconds: 1.0,
        };
        let fell = Outcome {
            fitness: 2.0,
            fell: true,
            ..walked
        };
        assert_eq!(rollout_fitness(&walked, 4.0), 3.0);
        assert_eq!(rollout_fitness(&fell, 4.0), -2.0);
        assert_eq!(rollout_fitness(&fell, 0.0), 2.0, "0 = the paper's fitness");
        let s = average(&[walked, fell], 4.0);
        assert_eq!(s.fitness, 0.5);
        assert_eq!(s.fell_fraction, 0.5);
    }

    #[test]
    fn fresh_fields_change_with_the_generation_and_not_with_the_individual() {
        let spec = &tiny().runs()[0];
        let g = genome_of(&Gait::Tripod.default_params());
        let seeds = |cfg: &SweepConfig, gen: usize, ind: usize| -> Vec<u64> {
            cfg.fitness_jobs(spec, gen, Some(ind), g)
                .iter()
                .map(|j| j.field_seed)
                .collect()
        };
        let cfg = SweepConfig {
            fields: 3,
            fresh_fields: true,
            ..tiny()
        };
        assert_eq!(seeds(&cfg, 1, 0), seeds(&cfg, 1, 2));
        assert_ne!(seeds(&cfg, 0, 0), seeds(&cfg, 1, 0));
        let mut all: Vec<u64> = (0..4).flat_map(|gen| seeds(&cfg, gen, 0)).collect();
        all.sort();
        all.dedup();
        assert_eq!(all.len(), 12, "no field repeats across generations");
        let same = SweepConfig {
            fresh_fields: false,
            ..cfg.clone()
        };
        assert_eq!(seeds(&same, 0, 0), seeds(&same, 3, 0));
        assert_eq!(
            seeds(&same, 0, 0),
            seeds(&cfg, 0, 0),
            "generation 0 is the paper's"
        );
        // A sweep asks generation 1 on new fields, elites included.
        let mut s = Sweep::new(SweepConfig {
            fields: 1,
            fresh_fields: true,
            ..tiny()
        })
        .unwrap();
        let jobs = s.ask();
        let out: Vec<Outcome> = jobs.iter().map(|j| run_job(j).unwrap()).collect();
        s.tell(&jobs, &out).unwrap();
        let next = s.ask();
        assert!(next.iter().all(|j| j.field_seed != jobs[0].field_seed));
    }

    #[test]
    fn a_stalled_rollout_ends_early_and_pays_the_fall_penalty() {
        let spec = &tiny().runs()[0];
        let g = genome_of(&Gait::Tripod.default_params());
        let cfg = SweepConfig {
            seconds: 4.0,
            stall_seconds: 1.0,
            ..tiny()
        };
        let walk = run_job(&cfg.fitness_jobs(spec, 0, Some(0), g)[0]).unwrap();
        assert!(
            !walk.stalled && !walk.fell,
            "the tripod walks on flat ground"
        );
        // No gait gains 10 m in 1 s: every rollout stalls after its first second.
        let strict = SweepConfig {
            stall_progress: 10.0,
            ..cfg.clone()
        };
        let stuck = run_job(&strict.fitness_jobs(spec, 0, Some(0), g)[0]).unwrap();
        assert!(stuck.stalled && !stuck.fell);
        assert!(stuck.physics_steps < walk.physics_steps);
        assert_eq!(rollout_fitness(&stuck, 4.0), stuck.fitness - 4.0);
        let s = score(&[walk, stuck], 4.0, 1.0);
        assert_eq!(s.stalled_fraction, 0.5);
        assert_eq!(s.fell_fraction, 0.0);
    }

    #[test]
    fn the_risk_aware_score_is_the_mean_of_the_worst_rollouts() {
        let o = |fitness: f64| Outcome {
            fitness,
            realized_curvature: 0.0,
            roughness: 0.0,
            fell: false,
            stalled: false,
            physics_steps: 1,
            seconds: 1.0,
        };
        let outs = [o(3.0), o(1.0), o(4.0), o(2.0)];
        assert_eq!(score(&outs, 4.0, 1.0).fitness, 2.5);
        assert_eq!(score(&outs, 4.0, 0.5).fitness, 1.5);
        assert_eq!(score(&outs, 4.0, 0.25).fitness, 1.0);
        assert_eq!(
            score(&outs, 4.0, 0.3).fitness,
            1.5,
            "rounded up to 2 rollouts"
        );
        let e = SweepConfig {
            risk_fraction: 0.0,
            ..tiny()
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("risk_fraction"), "{e}");
    }

    #[test]
    fn files_without_the_fitness_levers_read_as_the_old_fitness() {
        let mut v = serde_json::to_value(SweepConfig {
            fresh_fields: true,
            evaluation_start: true,
            stall_seconds: 3.0,
            risk_fraction: 0.25,
            ..tiny()
        })
        .unwrap();
        for k in [
            "fresh_fields",
            "evaluation_start",
            "stall_seconds",
            "stall_progress",
            "risk_fraction",
        ] {
            v.as_object_mut().unwrap().remove(k);
        }
        let old: SweepConfig = serde_json::from_value(v).unwrap();
        assert_eq!(old, tiny());
    }

    #[test]
    fn files_without_a_fall_penalty_read_as_the_papers_fitness() {
        let mut v = serde_json::to_value(tiny()).unwrap();
        v.as_object_mut().unwrap().remove("fall_penalty");
        let old: SweepConfig = serde_json::from_value(v).unwrap();
        assert_eq!(old.fall_penalty, 0.0);
        assert_eq!(SweepConfig::default().fall_penalty, DEFAULT_FALL_PENALTY);
    }
    fn run_to_end(cfg: SweepConfig) -> Sweep {
        let mut s = Sweep::new(cfg).unwrap();
        while !s.is_done() {
            let jobs = s.ask();
            let out: Vec<Outcome> = jobs.iter().map(|j| run_job(j).unwrap()).collect();
            s.tell(&jobs, &out).unwrap();
        }
        s
    }

    #[test]
    fn the_survival_objective_scores_the_rollouts_exposure() {
        let cfg = SweepConfig {
            objective: Objective::Survival,
            ..tiny()
        };
        let s = run_to_end(cfg.clone());
        let d = s.dataset().unwrap();
        // The kept records' fitness is the survival score, in m over a 90 s horizon: the
        // progress rate (at most ~0.5 m/s) times 90 s times the survival probability.
        for r in d.records.iter().filter(|r| !r.mirrored) {
            assert!(r.fitness >= 0.0 && r.fitness < 0.6 * 90.0, "{}", r.fitness);
        }
        let o =
            run_job(&cfg.fitness_jobs(&cfg.runs()[0], 0, Some(0), s.runs[0].ga.evaluated[0])[0])
                .unwrap();
        assert!((o.seconds - 1.0).abs() < 1e-9, "1 s walked, {}", o.seconds);
        assert_eq!(
            cfg.scored(&[o]).fitness,
            Exposure::of(&[o]).survival(&cfg.survival)
        );
        assert_eq!(Objective::parse("survival").unwrap(), Objective::Survival);
        assert!(Objective::parse("speed")
            .unwrap_err()
            .to_string()
            .contains("objective"));
    }

    #[test]
    fn pooled_scores_add_every_fresh_generation_and_rank_every_genome() {
        let cfg = SweepConfig {
            pooled: true,
            fresh_fields: true,
            ga: GaConfig {
                population: 4,
                generations: 3,
                elite: 2,
                ..GaConfig::default()
            },
            ..tiny()
        };
        let s = run_to_end(cfg.clone());
        let run = &s.runs[0];
        // Every genome evaluated is in the pool once, with one rollout per generation it was
        // in (the elites carry over, so some have more than one).
        let mut seen: Vec<Genome> = Vec::new();
        for p in &run.pool {
            assert!(!seen.contains(&p.genome));
            seen.push(p.genome);
            let gens = p.last_generation - p.first_generation + 1;
            assert!(p.exposure.rollouts >= 1 && p.exposure.rollouts as usize <= gens);
        }
        assert!(
            run.pool.iter().any(|p| p.exposure.rollouts > 1),
            "an elite was re-scored"
        );
        let ranked = s.ranked(run);
        assert_eq!(ranked.len(), run.pool.len());
        for w in ranked.windows(2) {
            assert!(w[0].1.fitness >= w[1].1.fitness);
        }
        let d = s.dataset().unwrap();
        assert_eq!(d.records[0].fitness, ranked[0].1.fitness);
        // Without fresh fields a genome is scored once.
        let same = run_to_end(SweepConfig {
            fresh_fields: false,
            ..cfg.clone()
        });
        assert!(same.runs[0].pool.iter().all(|p| p.exposure.rollouts == 1));
        let e = SweepConfig {
            risk_fraction: 0.5,
            ..cfg
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("pooled"), "{e}");
    }

    #[test]
    fn a_warm_start_begins_from_the_tripods_law_at_the_runs_curvature() {
        let gait = TripodGait {
            a0: 0.09,
            b: 0.04,
            h: 0.22,
        };
        let cfg = SweepConfig {
            warm_start: Some(gait),
            ..tiny()
        };
        let s = Sweep::new(cfg.clone()).unwrap();
        let want = genome_of(&TripodController::tuned(gait).params_for(0.4));
        assert_eq!(s.runs[0].ga.ask()[0], want);
        let e = SweepConfig {
            warm_start: Some(TripodGait { b: 1.0, ..gait }),
            ..cfg
        }
        .validate()
        .unwrap_err()
        .to_string();
        assert!(e.contains("warm_start.b"), "{e}");
    }

    #[test]
    fn seeds_are_the_splitmix64_of_before() {
        // The values of the former inline SplitMix64 (the shipped library's run and field seeds).
        assert_eq!(field_seed(0, 0), 0x74ff_c02e_2f7c_3983);
        assert_eq!(mix(7, 0x9a5e_0003), 0xfbf7_a3a8_fd50_8374);
    }
}
