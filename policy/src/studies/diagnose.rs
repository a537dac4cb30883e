//! The library diagnosis (`hexcpg diagnose`, docs/design.md section 12): every record of a GA
//! library and the two tripods on the same long rollouts, per (robot, obstacle height,
//! curvature) condition, with each gait's fall hazard, stuck rate and progress rate
//! ([`crate::ga::hazard::Exposure`]). It answers, before any new GA, whether the library holds a
//! gait that beats the tuned tripod where the GA's runs were made.
//!
//! - **Subjects** of a condition: the library's records of that condition that are not mirror
//!   images (a mirror image on a symmetric robot is the same gait on the mirrored terrain), the
//!   tuned tripod and the fixed tripod, the two with their steering law's parameters at the
//!   condition's curvature ([`TripodController::params_for`]).
//! - **Rollouts**: every subject of a condition walks the same `fields` obstacle fields of
//!   the condition's height (field `f` has the seed [`diagnosis_field_seed`]`(seed, f)`, apart
//!   from the GA's and the validation's) for `seconds`, started as the evaluation starts an
//!   episode (random CPG phase, parameter ramp) and with the GA's stall rule, so that a rollout
//!   ends at the first fall or stall.
//! - **Beats the tuned tripod**: a record's hazard is at most the tuned tripod's and its
//!   progress rate is higher; "clearly" when, in addition, its hazard's 95 % upper limit is
//!   below the tuned tripod's point hazard.
//! - A rollout depends only on its [`Job`], so the report does not depend on the thread count.

use hexcpg_env::params::PgmParams;
use hexcpg_env::ConfigError;
use serde::{Deserialize, Serialize};

use crate::control::{TripodController, TripodGait};
use crate::ga::dataset::Dataset;
use crate::ga::genome_of;
use crate::ga::hazard::{Exposure, SurvivalConfig};
use crate::ga::sweep::{Job, DEFAULT_STALL_PROGRESS};

/// The diagnosis's stall window (s): 10 s with less than 0.15 m of line integral. A 3 s
/// window (the GA's lever) ends nearly every rollout on 0.10 m boxes within seconds, though a
/// gait pressed against a box for 3 s often gets past it; an evaluation episode allows about
/// 10 s per metre.
pub const DIAGNOSIS_STALL_SECONDS: f64 = 10.0;

/// Settings of a diagnosis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiagnoseConfig {
    /// Obstacle fields per subject, in `1..=1000`. Default 20.
    pub fields: usize,
    /// Simulated seconds per rollout, in `[0.5, 600]`. Default 40.
    pub seconds: f64,
    /// Master seed of the fields. Default 0.
    pub seed: u64,
    /// The stall rule's window (s), in `[0, 60]` (0 = off). Default [`DIAGNOSIS_STALL_SECONDS`].
    pub stall_seconds: f64,
    /// The stall rule's least line-integral gain (m), in `[0, 10]`. Default
    /// [`DEFAULT_STALL_PROGRESS`].
    pub stall_progress: f64,
    /// Only conditions at these obstacle heights (m); empty = every height of the library.
    pub heights: Vec<f64>,
    /// Only conditions at these curvatures (1/m); empty = every curvature of the library.
    pub curvatures: Vec<f64>,
    /// The survival score reported beside the rates.
    pub survival: SurvivalConfig,
}

impl Default for DiagnoseConfig {
    fn default() -> Self {
        DiagnoseConfig {
            fields: 20,
            seconds: 40.0,
            seed: 0,
            stall_seconds: DIAGNOSIS_STALL_SECONDS,
            stall_progress: DEFAULT_STALL_PROGRESS,
            heights: Vec::new(),
            curvatures: Vec::new(),
            survival: SurvivalConfig::default(),
        }
    }
}

impl DiagnoseConfig {
    /// Checks every field; the error names the first bad one and its allowed range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::check_range("fields", self.fields as f64, 1.0, 1000.0)?;
        ConfigError::check_range(
            "seconds",
            self.seconds,
            crate::ga::sweep::SECONDS_RANGE.0,
            crate::ga::sweep::SECONDS_RANGE.1,
        )?;
        ConfigError::check_range("stall_seconds", self.stall_seconds, 0.0, 60.0)?;
        ConfigError::check_range("stall_progress", self.stall_progress, 0.0, 10.0)?;
        self.survival.validate()
    }
}

/// The seed of diagnosis field `f` (SplitMix64 of the seed and `0xd1a6_0000 + f`; the GA's
/// fields use `0xf1e1_d000 + f`, the validation's `0x7a11_d000 + f`).
pub fn diagnosis_field_seed(seed: u64, f: usize) -> u64 {
    crate::ga::sweep::mix(seed, 0xd1a6_0000 + f as u64)
}

/// What a subject is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SubjectKind {
    /// A record of the library.
    Record,
    /// The tuned tripod's steering law at the condition's curvature.
    TunedTripod,
    /// The fixed (shipped) tripod's steering law at the condition's curvature.
    Tripod,
}

/// One subject's rollouts and rates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SubjectRow {
    /// What it is.
    pub kind: SubjectKind,
    /// Index of the record in the library (records only).
    pub record: Option<usize>,
    /// The record's GA rank in its run (records only).
    pub rank: Option<usize>,
    /// The gait's 9 PGM parameters.
    pub pgm: PgmParams,
    /// The pooled rollouts.
    pub exposure: Exposure,
    /// Falls per 100 s walked.
    pub hazard: f64,
    /// Its exact 95 % interval.
    pub hazard_ci: [f64; 2],
    /// Stalls per 100 s walked.
    pub stuck: f64,
    /// Its exact 95 % interval.
    pub stuck_ci: [f64; 2],
    /// Line integral per second walked (m/s).
    pub progress_rate: f64,
    /// The survival score ([`Exposure::survival`]) with the config's settings (m).
    pub survival: f64,
    /// Hazard at most the tuned tripod's and progress rate above it (records only).
    pub beats_tuned: bool,
    /// [`SubjectRow::beats_tuned`] and the hazard's upper limit below the tuned tripod's
    /// hazard (records only).
    pub clearly_beats_tuned: bool,
}

/// One condition of the library.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionReport {
    /// Robot model preset.
    pub robot: String,
    /// Obstacle height (m).
    pub obstacle_height: f64,
    /// Commanded curvature (1/m).
    pub curvature: f64,
    /// The records (GA rank order), then the tuned tripod, then the tripod.
    pub subjects: Vec<SubjectRow>,
    /// Records that beat the tuned tripod.
    pub records_beating_tuned: usize,
    /// Records that clearly beat it.
    pub records_clearly_beating_tuned: usize,
    /// The index in the library of the record with the highest survival score.
    pub best_survival_record: Option<usize>,
    /// Whether that record's survival score is above the tuned tripod's.
    pub best_survival_beats_tuned: bool,
}

/// The report of `hexcpg diagnose --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DiagnoseReport {
    /// The settings.
    pub config: DiagnoseConfig,
    /// The tuned tripod's base gait.
    pub tuned_tripod: TripodGait,
    /// The library's obstacle density (1/m^2).
    pub density: f64,
    /// Every condition, in the order of the library's runs.
    pub conditions: Vec<ConditionReport>,
    /// Rollouts simulated.
    pub rollouts: usize,
    /// Wall seconds.
    pub wall_seconds: f64,
    /// Threads used.
    pub threads: usize,
}

/// A subject of a condition, before its rollouts.
struct Subject {
    kind: SubjectKind,
    record: Option<usize>,
    rank: Option<usize>,
    pgm: PgmParams,
}

/// A condition and its subjects.
struct Plan {
    robot: String,
    obstacle_height: f64,
    curvature: f64,
    run: usize,
    subjects: Vec<Subject>,
}

fn plans(dataset: &Dataset, config: &DiagnoseConfig, tuned: TripodGait) -> Vec<Plan> {
    let mut out: Vec<Plan> = Vec::new();
    let wanted =
        |list: &[f64], x: f64| list.is_empty() || list.iter().any(|v| (v - x).abs() < 1e-9);
    for (i, r) in dataset.records.iter().enumerate() {
        if r.mirrored
            || !wanted(&config.heights, r.obstacle_height)
            || !wanted(&config.curvatures, r.curvature)
        {
            continue;
        }
        let at = out.iter().position(|p| {
            p.robot == r.robot
                && p.obstacle_height == r.obstacle_height
                && p.curvature == r.curvature
        });
        let plan = match at {
            Some(k) => &mut out[k],
            None => {
                out.push(Plan {
                    robot: r.robot.clone(),
                    obstacle_height: r.obstacle_height,
                    curvature: r.curvature,
                    run: r.provenance.run,
                    subjects: Vec::new(),
                });
                out.last_mut().expect("just pushed")
            }
        };
        plan.subjects.push(Subject {
            kind: SubjectKind::Record,
            record: Some(i),
            rank: Some(r.provenance.rank),
            pgm: r.pgm,
        });
    }
    for p in &mut out {
        p.subjects.sort_by_key(|s| s.rank);
        for (kind, law) in [
            (SubjectKind::TunedTripod, TripodController::tuned(tuned)),
            (SubjectKind::Tripod, TripodController::default()),
        ] {
            p.subjects.push(Subject {
                kind,
                record: None,
                rank: None,
                pgm: law.params_for(p.curvature),
            });
        }
    }
    out
}

fn jobs_of(plan: &Plan, config: &DiagnoseConfig, density: f64) -> Vec<Job> {
    plan.subjects
        .iter()
        .enumerate()
        .flat_map(|(s, subject)| {
            (0..config.fields).map(move |f| Job {
                run: plan.run,
                individual: Some(s),
                field: f,
                genome: genome_of(&subject.pgm),
                obstacle_height: plan.obstacle_height,
                density,
                curvature: plan.curvature,
                robot: plan.robot.clone(),
                field_seed: diagnosis_field_seed(config.seed, f),
                seconds: config.seconds,
                evaluation_start: true,
                stall_seconds: config.stall_seconds,
                stall_progress: config.stall_progress,
            })
        })
        .collect()
}

/// The rollouts of a diagnosis, in order: conditions, subjects, fields.
pub fn diagnosis_jobs(dataset: &Dataset, config: &DiagnoseConfig, tuned: TripodGait) -> Vec<Job> {
    let density = dataset.density();
    plans(dataset, config, tuned)
        .iter()
        .flat_map(|p| jobs_of(p, config, density))
        .collect()
}

fn row(subject: &Subject, exposure: Exposure, survival: &SurvivalConfig) -> SubjectRow {
    SubjectRow {
        kind: subject.kind,
        record: subject.record,
        rank: subject.rank,
        pgm: subject.pgm,
        hazard: exposure.hazard_per_100s(),
        hazard_ci: exposure.hazard_interval(),
        stuck: exposure.stuck_per_100s(),
        stuck_ci: exposure.stuck_interval(),
        progress_rate: exposure.progress_rate(),
        survival: exposure.survival(survival),
        exposure,
        beats_tuned: false,
        clearly_beats_tuned: false,
    }
}

/// Runs the diagnosis on a pool of `threads` threads (0 = one per core), ticking `on_done`
/// once per rollout.
pub fn run(
    dataset: &Dataset,
    config: &DiagnoseConfig,
    tuned: TripodGait,
    threads: usize,
    on_done: &(dyn Fn() + Sync),
) -> Result<DiagnoseReport, String> {
    config.validate().map_err(|e| e.to_string())?;
    tuned.validate().map_err(|e| format!("tuned tripod: {e}"))?;
    let plans = plans(dataset, config, tuned);
    if plans.is_empty() {
        return Err(
            "no record of the library is at the given --heights and --curvatures".to_string(),
        );
    }
    let density = dataset.density();
    let jobs: Vec<Job> = plans
        .iter()
        .flat_map(|p| jobs_of(p, config, density))
        .collect();
    let pool = hexcpg_env::batch::thread_pool(threads).map_err(|e| e.to_string())?;
    let t0 = std::time::Instant::now();
    let outcomes = crate::ga::driver::evaluate_jobs(&pool, &jobs, on_done)?;
    let mut chunks = outcomes.chunks(config.fields);
    let mut conditions = Vec::with_capacity(plans.len());
    for p in &plans {
        let mut subjects: Vec<SubjectRow> = p
            .subjects
            .iter()
            .map(|s| {
                row(
                    s,
                    Exposure::of(chunks.next().expect("one chunk a subject")),
                    &config.survival,
                )
            })
            .collect();
        let tuned_row = subjects
            .iter()
            .find(|s| s.kind == SubjectKind::TunedTripod)
            .cloned()
            .expect("every condition has the tuned tripod");
        for s in subjects
            .iter_mut()
            .filter(|s| s.kind == SubjectKind::Record)
        {
            s.beats_tuned =
                s.hazard <= tuned_row.hazard && s.progress_rate > tuned_row.progress_rate;
            s.clearly_beats_tuned = s.beats_tuned && s.hazard_ci[1] < tuned_row.hazard;
        }
        let records = || subjects.iter().filter(|s| s.kind == SubjectKind::Record);
        let best = records().max_by(|a, b| a.survival.total_cmp(&b.survival));
        conditions.push(ConditionReport {
            robot: p.robot.clone(),
            obstacle_height: p.obstacle_height,
            curvature: p.curvature,
            records_beating_tuned: records().filter(|s| s.beats_tuned).count(),
            records_clearly_beating_tuned: records().filter(|s| s.clearly_beats_tuned).count(),
            best_survival_record: best.and_then(|b| b.record),
            best_survival_beats_tuned: best.is_some_and(|b| b.survival > tuned_row.survival),
            subjects,
        });
    }
    Ok(DiagnoseReport {
        config: config.clone(),
        tuned_tripod: tuned,
        density,
        conditions,
        rollouts: jobs.len(),
        wall_seconds: t0.elapsed().as_secs_f64(),
        threads: pool.current_num_threads(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::ga::validate::tests::tiny_dataset as tiny_library;

    #[test]
    fn every_unmirrored_record_and_both_tripods_walk_the_same_fields() {
        let d = tiny_library();
        let config = DiagnoseConfig {
            fields: 2,
            seconds: 2.0,
            ..DiagnoseConfig::default()
        };
        let tuned = TripodGait {
            a0: 0.09,
            b: 0.04,
            h: 0.22,
        };
        let report = run(&d, &config, tuned, 2, &|| {}).unwrap();
        assert_eq!(
            report.conditions.len(),
            1,
            "the mirrored -c records are skipped"
        );
        let c = &report.conditions[0];
        let kinds: Vec<SubjectKind> = c.subjects.iter().map(|s| s.kind).collect();
        assert_eq!(
            kinds,
            vec![
                SubjectKind::Record,
                SubjectKind::Record,
                SubjectKind::TunedTripod,
                SubjectKind::Tripod
            ]
        );
        assert_eq!(report.rollouts, 4 * 2);
        for s in &c.subjects {
            assert_eq!(s.exposure.rollouts, 2);
            assert!(s.exposure.seconds > 0.0 && s.exposure.seconds <= 4.0 + 1e-9);
        }
        let jobs = diagnosis_jobs(&d, &config, tuned);
        assert_eq!(
            jobs[0].field_seed, jobs[2].field_seed,
            "same fields for every subject"
        );
        assert_eq!(jobs[0].field_seed, diagnosis_field_seed(0, 0));
        // One thread, the same report.
        let one = run(&d, &config, tuned, 1, &|| {}).unwrap();
        assert_eq!(one.conditions, report.conditions);
    }

    #[test]
    fn bad_settings_name_the_field() {
        for (cfg, field) in [
            (
                DiagnoseConfig {
                    fields: 0,
                    ..Default::default()
                },
                "fields",
            ),
            (
                DiagnoseConfig {
                    seconds: 0.1,
                    ..Default::default()
                },
                "seconds",
            ),
            (
                DiagnoseConfig {
                    stall_seconds: -1.0,
                    ..Default::default()
                },
                "stall_seconds",
            ),
        ] {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
        let e = run(
            &tiny_library(),
            &DiagnoseConfig {
                heights: vec![0.1],
                ..Default::default()
            },
            TripodGait::shipped(),
            1,
            &|| {},
        )
        .unwrap_err();
        assert!(e.contains("--heights"), "{e}");
    }
}
