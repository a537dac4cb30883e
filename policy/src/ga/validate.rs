//! Validation of a GA dataset on obstacle fields the GA never saw (`hexcpg validate`).
//!
//! The GA keeps the individuals that scored best on its own few fields over short rollouts, so
//! a kept gait can be fragile elsewhere (docs/experiments.md, 2026-12-16). Validation re-scores every record
//! (its own parameters, obstacle height, commanded curvature and robot, the dataset's obstacle
//! density) on `fields` new fields of `seconds` each and stores the result in the record's
//! [`Validation`]. `hexcpg train --max-fell-fraction` then filters on the validation's fall
//! fraction where a record has one.
//!
//! - Validation field `f` has the seed [`validation_field_seed`]`(seed, f)`, which differs from
//!   every GA field seed ([`crate::ga::sweep::field_seed`]) for the same master seed.
//! - A rollout depends only on its [`Job`], so the result does not depend on the thread count.

use hexcpg_env::ConfigError;
use serde::{Deserialize, Serialize};

use hexcpg_env::robot::RobotModel;

use crate::control::{TripodController, TripodGait};
use crate::ga::dataset::{mean_by_height, Dataset, Provenance, Record, Validation};
use crate::ga::genome_of;
use crate::ga::sweep::{average, Job, Outcome, RunSpec, SweepConfig};

/// Settings of a validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ValidationConfig {
    /// Unseen obstacle fields per record, in `1..=1000`.
    pub fields: usize,
    /// Simulated seconds per rollout, in `[0.5, 600]`.
    pub seconds: f64,
    /// Master seed of the validation fields.
    pub seed: u64,
    /// Subtracted from a rollout's line integral when the robot fell (m), in `[0, 100]`, as
    /// in the GA ([`crate::ga::sweep::SweepConfig::fall_penalty`]).
    pub fall_penalty: f64,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        ValidationConfig {
            fields: 4,
            seconds: 25.0,
            seed: 0,
            fall_penalty: crate::ga::sweep::DEFAULT_FALL_PENALTY,
        }
    }
}

impl ValidationConfig {
    /// Checks every field; the error names the first bad one and its allowed range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::check_range("fields", self.fields as f64, 1.0, 1000.0)?;
        ConfigError::check_range("seconds", self.seconds, 0.5, 600.0)?;
        ConfigError::check_range("fall_penalty", self.fall_penalty, 0.0, 100.0)?;
        Ok(())
    }
}

/// The seed of validation field `f` (SplitMix64 of the seed and `0x7a11_d000 + f`; the GA's
/// fields use `0xf1e1_d000 + f`).
pub fn validation_field_seed(seed: u64, f: usize) -> u64 {
    crate::ga::sweep::mix(seed, 0x7a11_d000 + f as u64)
}

/// The rollouts of a validation: for each record in order, its parameters on each field.
pub fn validation_jobs(dataset: &Dataset, config: &ValidationConfig) -> Vec<Job> {
    let density = dataset.density();
    dataset
        .records
        .iter()
        .enumerate()
        .flat_map(|(i, r)| {
            (0..config.fields).map(move |f| Job {
                run: r.provenance.run,
                individual: Some(i),
                field: f,
                genome: genome_of(&r.pgm),
                obstacle_height: r.obstacle_height,
                density,
                curvature: r.curvature,
                robot: r.robot.clone(),
                field_seed: validation_field_seed(config.seed, f),
                seconds: config.seconds,
                evaluation_start: false,
                stall_seconds: 0.0,
                stall_progress: crate::ga::sweep::DEFAULT_STALL_PROGRESS,
            })
        })
        .collect()
}

/// Adds the tripod to the library (issue 28 rung 4): for every GA run of `dataset`, a record of
/// `gait`'s Pure Pursuit law at the run's curvature ([`TripodController::params_for`]), and for
/// a symmetric robot and `c > 0` one at `-c` (the law's mirror image, flagged `mirrored`), each
/// with [`Record::tripod`] set. Each is scored as the GA scored the run's individuals: on the
/// sweep's generation-0 fields with its rollout seconds, start, stall rule and objective
/// ([`SweepConfig::fitness_jobs`], [`SweepConfig::scored`]), so its fitness, fell fraction,
/// roughness and realized curvature compare with the run's records. Its provenance is the
/// run's, generation 0, rank one past the run's last. Returns the records added. The dataset's
/// `config` must be a [`SweepConfig`] (a merged dataset's is not).
pub fn add_tripod_records(
    dataset: &mut Dataset,
    gait: TripodGait,
    threads: usize,
) -> Result<usize, String> {
    gait.validate().map_err(|e| format!("--add-tripod: {e}"))?;
    let sweep: SweepConfig = serde_json::from_value(dataset.config.clone()).map_err(|e| {
        format!("--add-tripod needs the GA's settings in the dataset's config: {e}")
    })?;
    let law = TripodController::tuned(gait);
    let mut planned: Vec<(Record, Job)> = Vec::new();
    for (index, run) in dataset.runs.iter().enumerate() {
        let model = RobotModel::preset(&run.robot).map_err(|e| e.to_string())?;
        let rank = dataset
            .records
            .iter()
            .filter(|r| r.provenance.run == index)
            .map(|r| r.provenance.rank + 1)
            .max()
            .unwrap_or(0);
        let mut curvatures = vec![(run.curvature, false)];
        if model.degraded_leg.is_none() && run.curvature > 0.0 {
            curvatures.push((-run.curvature, true));
        }
        for (c, mirrored) in curvatures {
            let pgm = law.params_for(c);
            let spec = RunSpec {
                index,
                obstacle_height: run.obstacle_height,
                curvature: c,
                robot: run.robot.clone(),
                seed: run.seed,
            };
            for job in sweep.fitness_jobs(&spec, 0, None, genome_of(&pgm)) {
                planned.push((
                    Record {
                        obstacle_height: run.obstacle_height,
                        roughness: 0.0,
                        curvature: c,
                        realized_curvature: 0.0,
                        robot: run.robot.clone(),
                        model: model.features(),
                        pgm,
                        cpg: pgm.expand().to_vec(),
                        fitness: 0.0,
                        fell_fraction: 0.0,
                        mirrored,
                        provenance: Provenance {
                            run: index,
                            seed: run.seed,
                            generation: 0,
                            rank,
                        },
                        validation: None,
                        tripod: Some(gait),
                        table_bin: None,
                        table_play: None,
                    },
                    job,
                ));
            }
        }
    }
    let jobs: Vec<Job> = planned.iter().map(|(_, j)| j.clone()).collect();
    let pool = hexcpg_env::batch::thread_pool(threads).map_err(|e| e.to_string())?;
    let outcomes = crate::ga::driver::evaluate_jobs(&pool, &jobs, &|| {})?;
    let fields = sweep.fields;
    let mut added = 0;
    for (chunk, plan) in outcomes.chunks(fields).zip(planned.chunks(fields)) {
        let s = sweep.scored(chunk);
        let mut r = plan[0].0.clone();
        r.fitness = s.fitness;
        r.fell_fraction = s.fell_fraction;
        r.roughness = s.roughness;
        r.realized_curvature = s.realized_curvature;
        dataset.records.push(r);
        added += 1;
    }
    Ok(added)
}

/// Stores the outcomes of [`validation_jobs`] (same order) in the records' `validation`.
pub fn apply(
    dataset: &mut Dataset,
    config: &ValidationConfig,
    outcomes: &[Outcome],
) -> Result<(), String> {
    let n = dataset.records.len() * config.fields;
    if outcomes.len() != n {
        return Err(format!("expected {n} outcomes, got {}", outcomes.len()));
    }
    for (r, chunk) in dataset
        .records
        .iter_mut()
        .zip(outcomes.chunks(config.fields))
    {
        let s = average(chunk, config.fall_penalty);
        r.validation = Some(Validation {
            fields: config.fields,
            seconds: config.seconds,
            seed: config.seed,
            fall_penalty: config.fall_penalty,
            fitness: s.fitness,
            fell_fraction: s.fell_fraction,
            realized_curvature: s.realized_curvature,
        });
    }
    Ok(())
}

/// Figures of a finished validation (`hexcpg validate --json`).
#[derive(Debug, Clone, Serialize)]
pub struct ValidationReport {
    /// The validated dataset file.
    pub out: String,
    /// Records validated.
    pub records: usize,
    /// Tripod records added before the validation (`--add-tripod`).
    pub tripod_records_added: usize,
    /// Rollouts run.
    pub rollouts: usize,
    /// Records whose validation fell on at most a quarter of the fields.
    pub records_fell_at_most_a_quarter: usize,
    /// Mean validation fall fraction per obstacle height: `[height, fraction]` pairs.
    pub fell_fraction_by_height: Vec<[f64; 2]>,
    /// Wall seconds.
    pub wall_seconds: f64,
    /// Threads used.
    pub threads: usize,
}

/// Validates `dataset` on a pool of `threads` threads (0 = one per core), reporting each rollout
/// to `progress`; the caller writes the result.
pub fn run(
    dataset: &mut Dataset,
    config: &ValidationConfig,
    threads: usize,
    progress: &dyn crate::progress::Progress,
) -> Result<ValidationReport, String> {
    config.validate().map_err(|e| e.to_string())?;
    let jobs = validation_jobs(dataset, config);
    let pool = hexcpg_env::batch::thread_pool(threads).map_err(|e| e.to_string())?;
    progress.start("validate", jobs.len() as u64, "rollouts");
    let t0 = std::time::Instant::now();
    let outcomes = crate::ga::driver::evaluate_jobs(&pool, &jobs, &|| progress.inc())?;
    progress.finish();
    apply(dataset, config, &outcomes)?;
    let by_height = mean_by_height(&dataset.records, Record::robust_fell_fraction);
    Ok(ValidationReport {
        out: String::new(),
        records: dataset.records.len(),
        tripod_records_added: 0,
        rollouts: jobs.len(),
        records_fell_at_most_a_quarter: dataset
            .records
            .iter()
            .filter(|r| r.robust_fell_fraction() <= 0.25)
            .count(),
        fell_fraction_by_height: by_height,
        wall_seconds: t0.elapsed().as_secs_f64(),
        threads: pool.current_num_threads(),
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::ga::sweep::{field_seed, run_job, Sweep, SweepConfig};

    /// A one-run library (height 0.05 m, c 0.4, 2 kept records and their mirrors), for the
    /// tests of this crate.
    pub(crate) fn tiny_dataset() -> Dataset {
        let cfg = SweepConfig {
            heights: vec![0.05],
            curvatures: vec![0.4],
            ga: crate::ga::GaConfig {
                population: 3,
                generations: 1,
                elite: 1,
                ..Default::default()
            },
            fields: 1,
            seconds: 1.0,
            keep: 2,
            ..SweepConfig::default()
        };
        let mut s = Sweep::new(cfg).unwrap();
        while !s.is_done() {
            let jobs = s.ask();
            let out: Vec<Outcome> = jobs.iter().map(|j| run_job(j).unwrap()).collect();
            s.tell(&jobs, &out).unwrap();
        }
        s.dataset().unwrap()
    }

    #[test]
    fn validation_fields_are_new_and_every_record_gets_a_result() {
        for f in 0..100 {
            for g in 0..100 {
                assert_ne!(validation_field_seed(0, f), field_seed(0, g));
            }
        }
        let mut d = tiny_dataset();
        let cfg = ValidationConfig {
            fields: 2,
            seconds: 1.0,
            ..Default::default()
        };
        let jobs = validation_jobs(&d, &cfg);
        assert_eq!(jobs.len(), d.records.len() * 2);
        assert!(jobs
            .iter()
            .all(|j| j.obstacle_height == 0.05 && j.density == 2.0));
        let out: Vec<Outcome> = jobs.iter().map(|j| run_job(j).unwrap()).collect();
        assert!(apply(&mut d, &cfg, &out[1..]).is_err());
        apply(&mut d, &cfg, &out).unwrap();
        for (r, c) in d.records.iter().zip(out.chunks(2)) {
            let v = r.validation.as_ref().unwrap();
            assert_eq!(v.fitness, average(c, cfg.fall_penalty).fitness);
            assert_eq!((v.fields, v.seconds), (2, 1.0));
        }
        let text = d.to_json();
        assert_eq!(Dataset::from_json(&text).unwrap(), d);
    }

    #[test]
    fn bad_settings_name_the_field() {
        for (cfg, field) in [
            (
                ValidationConfig {
                    fields: 0,
                    ..Default::default()
                },
                "fields",
            ),
            (
                ValidationConfig {
                    seconds: 0.1,
                    ..Default::default()
                },
                "seconds",
            ),
            (
                ValidationConfig {
                    fall_penalty: f64::NAN,
                    ..Default::default()
                },
                "fall_penalty",
            ),
        ] {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
    }
    #[test]
    fn the_tripod_joins_every_run_scored_as_the_ga_scored_it() {
        let mut d = tiny_dataset();
        let before = d.records.len();
        let gait = TripodGait {
            a0: 0.09,
            b: 0.04,
            h: 0.22,
        };
        let added = add_tripod_records(&mut d, gait, 1).unwrap();
        assert_eq!(
            added, 2,
            "one run at c = 0.4: the law at +c and its mirror at -c"
        );
        let new = &d.records[before..];
        assert!(new.iter().all(|r| r.tripod == Some(gait)));
        assert_eq!(new[0].pgm, TripodController::tuned(gait).params_for(0.4));
        assert_eq!(new[1].pgm, TripodController::tuned(gait).params_for(-0.4));
        assert_eq!(new[1].pgm, new[0].pgm.mirror());
        assert!(new[1].mirrored && !new[0].mirrored);
        let cfg: SweepConfig = serde_json::from_value(d.config.clone()).unwrap();
        let spec = &cfg.runs()[0];
        let jobs = cfg.fitness_jobs(spec, 0, None, genome_of(&new[0].pgm));
        let out: Vec<Outcome> = jobs.iter().map(|j| run_job(j).unwrap()).collect();
        assert_eq!(new[0].fitness, cfg.scored(&out).fitness);
        assert!(new[0].provenance.rank >= 2);
        // The file reads back, and a GA record has no tripod key.
        let text = d.to_json();
        assert_eq!(Dataset::from_json(&text).unwrap(), d);
        assert!(!serde_json::to_string(&d.records[0])
            .unwrap()
            .contains("tripod"));
        let e = add_tripod_records(&mut d, TripodGait { b: 1.0, ..gait }, 1).unwrap_err();
        assert!(e.contains("--add-tripod") && e.contains('b'), "{e}");
    }
}
