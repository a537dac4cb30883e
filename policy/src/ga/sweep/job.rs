//! One rollout as a pure description ([`Job`]) and what it measured ([`Outcome`]): a job's
//! result depends only on the job, so any evaluator (a rayon pool, Ray actors) can run it.

use hexcpg_env::robot::RobotModel;
use hexcpg_env::terrain::TerrainConfig;
use hexcpg_env::{ConfigError, Episode, EpisodeConfig, TaskConfig};
use serde::{Deserialize, Serialize};

use crate::ga::{params_of, Genome};

use super::*;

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
pub(super) fn check_stall(stall_seconds: f64, stall_progress: f64) -> Result<(), ConfigError> {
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
