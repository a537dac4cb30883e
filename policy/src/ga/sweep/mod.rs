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
//!
//! The files: the settings ([`config`]), one rollout ([`job`]), what rollouts score
//! ([`score`]); this file holds the runs' state, the sweep's ask/tell loop and the checkpoint.

mod config;
mod job;
mod score;
#[cfg(test)]
mod tests;

pub use config::*;
pub use job::*;
pub use score::*;

use hexcpg_env::params::{Gait, PgmParams};
use hexcpg_env::robot::RobotModel;
use hexcpg_env::ConfigError;
use serde::{Deserialize, Serialize};

use crate::control::TripodController;
use crate::ga::dataset::{
    Dataset, Provenance, Record, RunSummary, DATASET_FORMAT, DATASET_VERSION,
};
use crate::ga::hazard::Exposure;
use crate::ga::{genome_of, params_of, Ga, Genome};

/// Value of [`Checkpoint::format`].
pub const CHECKPOINT_FORMAT: &str = "hexcpg-ga-checkpoint";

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
                    table_bin: None,
                    table_play: None,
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
