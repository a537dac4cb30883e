//! The walking checks: a fixed battery of open-loop gait runs that every physics setting must
//! pass before it may replace the default (`docs/design.md` section 1a, issue 36's rate lever).
//!
//! Each check is a group of runs of [`rollout`] with the named gaits of [`Gait`] and the
//! thresholds the walking tests hold at the default physics (`env/tests/episode.rs` asserts
//! these same checks): the tripod walks straight on flat ground, every gait walks forward,
//! unequal step lengths (`a1 != a2`) turn the robot, and the high-stepping tripod (`b = 0.10`)
//! climbs obstacle fields. Two more groups, the tripod on the obstacle fields and on the
//! course of seeds 0-3, carry no threshold of their own but count for the joint-error bound:
//! the worst joint-anchor error over every run of the battery must stay below
//! [`JOINT_ERROR_BOUND_MM`].
//!
//! One walk of the battery is a set of single chaotic runs (a climb falls on about one field in
//! ten at the default), so a setting is judged on [`walking_rates`]: the battery walked as
//! several replicates, each check's passes counted over them (`docs/design.md` section 1a).
//! Replicate 0 is the fixed battery of [`walking_checks`]; replicate `r >= 1` starts every run
//! at the CPG phase drawn from its seed ([`EpisodeConfig::random_start_phase`]) and walks it on
//! seed `4 r` plus the run's own (the obstacle and course runs on seeds `4 r` to `4 r + 3`).
//!
//! The battery's runs are independent and run on rayon's pool; the report is the same for any
//! thread count (each run is seeded).

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{EpisodeConfig, PhysicsConfig};
use crate::episode::rollout;
use crate::error::ConfigError;
use crate::params::{Gait, PgmParams};
use crate::terrain::TerrainConfig;

/// The joint-error bound (mm): the worst joint-anchor error of any run of the battery (the flat
/// tripod test's bound, applied to every run).
pub const JOINT_ERROR_BOUND_MM: f64 = 10.0;

/// One run of the battery: what was run and what the episode summary says of it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WalkingRun {
    /// The check this run belongs to.
    pub check: String,
    /// What the run is (gait, parameters, terrain).
    pub run: String,
    /// Terrain seed.
    pub seed: u64,
    /// Simulated seconds asked for.
    pub seconds: f64,
    /// Straight-line distance from the start (m).
    pub distance_m: f64,
    /// Final position along the start heading (m).
    pub x_m: f64,
    /// Final lateral position (m).
    pub y_m: f64,
    /// Mean yaw rate (rad/s), positive to the left.
    pub yaw_rate_radps: f64,
    /// Realized curvature of the walk (1/m).
    pub realized_curvature: f64,
    /// Whether the robot fell.
    pub fell: bool,
    /// Worst joint-anchor error of the run (mm).
    pub max_joint_error_mm: f64,
    /// IK clamps during the run.
    pub ik_clamps: u64,
    /// Physics steps taken.
    pub physics_steps: u64,
}

/// One check: passed or not, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WalkingCheck {
    /// The check's name (the walking test's).
    pub name: String,
    /// Whether every condition of the check holds.
    pub passed: bool,
    /// The conditions, each with its measured value.
    pub detail: Vec<String>,
    /// The conditions of `detail` that do not hold.
    pub failed: Vec<String>,
}

/// The whole battery at one physics setting.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WalkingReport {
    /// The physics setting run.
    pub physics: PhysicsConfig,
    /// Every check, in battery order.
    pub checks: Vec<WalkingCheck>,
    /// Every run, in battery order.
    pub runs: Vec<WalkingRun>,
    /// The worst joint-anchor error over every run (mm).
    pub worst_joint_error_mm: f64,
    /// [`JOINT_ERROR_BOUND_MM`].
    pub joint_error_bound_mm: f64,
    /// Every check passed and the worst joint error is below the bound.
    pub passed: bool,
}

/// A run of the battery before it is walked.
struct Spec {
    check: &'static str,
    run: String,
    seed: u64,
    seconds: f64,
    terrain: TerrainConfig,
    params: PgmParams,
}

fn tripod() -> PgmParams {
    Gait::Tripod.default_params()
}

/// The unequal step lengths of the turning check (`a1`, `a2`, m): left turns first.
const TURNS: [(f64, f64); 4] = [(0.12, 0.04), (0.10, 0.06), (0.04, 0.12), (0.06, 0.10)];

fn specs() -> Vec<Spec> {
    let flat = TerrainConfig::flat;
    let mut v = vec![Spec {
        check: "tripod_walks_straight_on_flat_ground",
        run: "tripod, flat".into(),
        seed: 0,
        seconds: 20.0,
        terrain: flat(),
        params: tripod(),
    }];
    for g in [Gait::Tripod, Gait::Ripple, Gait::Wave] {
        v.push(Spec {
            check: "every_gait_walks_forward",
            run: format!("{g:?}, flat").to_lowercase(),
            seed: 0,
            seconds: 10.0,
            terrain: flat(),
            params: g.default_params(),
        });
    }
    for (a1, a2) in TURNS {
        v.push(Spec {
            check: "unequal_step_lengths_turn_the_robot",
            run: format!("tripod a1 {a1} a2 {a2}, flat"),
            seed: 0,
            seconds: 10.0,
            terrain: flat(),
            params: PgmParams { a1, a2, ..tripod() },
        });
    }
    for h in [0.05, 0.025] {
        v.push(Spec {
            check: "high_stepping_tripod_climbs_obstacle_fields",
            run: format!("tripod b 0.10, {h} m obstacles"),
            seed: 0,
            seconds: 20.0,
            terrain: TerrainConfig::obstacles(h, 2.0),
            params: PgmParams {
                b: 0.10,
                ..tripod()
            },
        });
    }
    for seed in 0..4 {
        v.push(Spec {
            check: "tripod_on_obstacle_fields",
            run: "tripod, 0.05 m obstacles".into(),
            seed,
            seconds: 20.0,
            terrain: TerrainConfig::obstacles(0.05, 2.0),
            params: tripod(),
        });
    }
    for seed in 0..4 {
        v.push(Spec {
            check: "tripod_on_the_course",
            run: "tripod, course".into(),
            seed,
            seconds: 20.0,
            terrain: TerrainConfig::course(TerrainConfig::default().density),
            params: tripod(),
        });
    }
    v
}

/// Walks `spec` as replicate `replicate` (module docs: the seed offset and the start phase).
fn walk(spec: &Spec, physics: &PhysicsConfig, replicate: u64) -> Result<WalkingRun, ConfigError> {
    let cfg = EpisodeConfig {
        physics: *physics,
        terrain: spec.terrain.clone(),
        random_start_phase: replicate > 0,
        ..Default::default()
    };
    let seed = spec.seed + 4 * replicate;
    let s = rollout(seed, &cfg, &spec.params.expand(), spec.seconds)?.summary();
    Ok(WalkingRun {
        check: spec.check.into(),
        run: spec.run.clone(),
        seed,
        seconds: spec.seconds,
        distance_m: s.distance_m,
        x_m: s.final_pose.x,
        y_m: s.final_pose.y,
        yaw_rate_radps: s.yaw_rate_radps,
        realized_curvature: s.realized_curvature,
        fell: s.fell,
        max_joint_error_mm: s.max_joint_error_mm,
        ik_clamps: s.ik_clamps,
        physics_steps: s.physics_steps,
    })
}

/// Collects a check's conditions: each `(holds, text)`.
fn check(name: &str, conditions: Vec<(bool, String)>) -> WalkingCheck {
    WalkingCheck {
        name: name.into(),
        passed: conditions.iter().all(|c| c.0),
        failed: conditions
            .iter()
            .filter(|c| !c.0)
            .map(|c| c.1.clone())
            .collect(),
        detail: conditions.into_iter().map(|c| c.1).collect(),
    }
}

fn no_fall(r: &WalkingRun) -> (bool, String) {
    (!r.fell, format!("{}: fell {}", r.run, r.fell))
}

/// The checks of the battery's runs (in battery order); `worst` is their worst joint error (mm).
fn judge(runs: &[WalkingRun], worst: f64) -> Vec<WalkingCheck> {
    let of = |name: &str| runs.iter().filter(|r| r.check == name).collect::<Vec<_>>();
    let mut out = Vec::new();
    let name = "tripod_walks_straight_on_flat_ground";
    let r = of(name)[0];
    out.push(check(
        name,
        vec![
            no_fall(r),
            (
                r.distance_m >= 4.0,
                format!("distance {:.3} m >= 4", r.distance_m),
            ),
            (
                r.y_m.abs() <= 0.75,
                format!("lateral drift {:.3} m within 0.75", r.y_m),
            ),
            (
                r.max_joint_error_mm < JOINT_ERROR_BOUND_MM,
                format!(
                    "joint error {:.2} mm < {JOINT_ERROR_BOUND_MM}",
                    r.max_joint_error_mm
                ),
            ),
            (r.ik_clamps == 0, format!("IK clamps {} = 0", r.ik_clamps)),
        ],
    ));
    let name = "every_gait_walks_forward";
    let mut c = Vec::new();
    for r in of(name) {
        c.push(no_fall(r));
        c.push((r.x_m > 1.5, format!("{}: x {:.3} m > 1.5", r.run, r.x_m)));
    }
    out.push(check(name, c));
    let name = "unequal_step_lengths_turn_the_robot";
    let mut c = Vec::new();
    let mut max_curv: f64 = 0.0;
    for (r, (a1, a2)) in of(name).into_iter().zip(TURNS) {
        c.push(no_fall(r));
        let turns = if a1 > a2 {
            r.yaw_rate_radps > 0.05
        } else {
            r.yaw_rate_radps < -0.05
        };
        let side = if a1 > a2 {
            "left (> 0.05)"
        } else {
            "right (< -0.05)"
        };
        c.push((
            turns,
            format!(
                "{}: yaw rate {:.3} rad/s turns {side}",
                r.run, r.yaw_rate_radps
            ),
        ));
        max_curv = max_curv.max(r.realized_curvature.abs());
    }
    c.push((
        max_curv >= 0.4,
        format!("max |curvature| {max_curv:.3} 1/m >= 0.4"),
    ));
    out.push(check(name, c));
    let name = "high_stepping_tripod_climbs_obstacle_fields";
    let mut c = Vec::new();
    for r in of(name) {
        c.push(no_fall(r));
        c.push((
            r.distance_m >= 3.0,
            format!("{}: distance {:.3} m >= 3", r.run, r.distance_m),
        ));
    }
    out.push(check(name, c));
    out.push(check(
        "joint_error_bound",
        vec![(
            worst < JOINT_ERROR_BOUND_MM,
            format!(
                "worst joint error over the {} runs {worst:.2} mm < {JOINT_ERROR_BOUND_MM}",
                runs.len()
            ),
        )],
    ));
    out
}

/// Judges one replicate's runs (in battery order) into its report.
fn report(physics: &PhysicsConfig, runs: Vec<WalkingRun>) -> WalkingReport {
    let worst_joint_error_mm = runs
        .iter()
        .map(|r| r.max_joint_error_mm)
        .fold(0.0, f64::max);
    let checks = judge(&runs, worst_joint_error_mm);
    WalkingReport {
        physics: *physics,
        passed: checks.iter().all(|c| c.passed),
        checks,
        runs,
        worst_joint_error_mm,
        joint_error_bound_mm: JOINT_ERROR_BOUND_MM,
    }
}

/// Validates `physics` as an episode's and walks the battery's replicates `0..replicates`, every
/// run of every replicate on rayon's pool; one report per replicate.
fn walk_replicates(
    physics: &PhysicsConfig,
    replicates: u64,
) -> Result<Vec<WalkingReport>, ConfigError> {
    EpisodeConfig {
        physics: *physics,
        ..Default::default()
    }
    .validate()?;
    let specs = specs();
    let jobs: Vec<(u64, &Spec)> = (0..replicates)
        .flat_map(|r| specs.iter().map(move |s| (r, s)))
        .collect();
    let mut runs = jobs
        .par_iter()
        .map(|(r, s)| walk(s, physics, *r))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter();
    Ok((0..replicates)
        .map(|_| report(physics, runs.by_ref().take(specs.len()).collect()))
        .collect())
}

/// Runs the battery at `physics` (validated as an episode's) and judges it.
pub fn walking_checks(physics: &PhysicsConfig) -> Result<WalkingReport, ConfigError> {
    Ok(walk_replicates(physics, 1)?.remove(0))
}

/// The most replicates [`walking_rates`] takes.
pub const MAX_REPLICATES: u64 = 1000;

/// One check over the replicates: on which it passed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckRate {
    /// The check's name ([`WalkingCheck::name`]; `joint_error_bound` is the bound).
    pub name: String,
    /// Replicates on which the check passed.
    pub passes: u64,
    /// Per replicate, in order: whether the check passed.
    pub passed_on: Vec<bool>,
}

/// The battery walked as replicates at one physics setting (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WalkingRates {
    /// The physics setting run.
    pub physics: PhysicsConfig,
    /// Replicates walked (replicate 0 is [`walking_checks`]'s battery).
    pub replicates: u64,
    /// Every check in battery order, with its passes over the replicates.
    pub checks: Vec<CheckRate>,
    /// Per replicate: its worst joint-anchor error (mm).
    pub worst_joint_error_mm: Vec<f64>,
    /// Per replicate: the runs that fell.
    pub falls: Vec<u64>,
    /// Every replicate's full report, in order (replicate 0's is the fixed battery's).
    pub reports: Vec<WalkingReport>,
}

/// Walks the battery as `replicates` replicates (1 to [`MAX_REPLICATES`]) at `physics` and
/// counts each check's passes. Replicate 0's report equals [`walking_checks`]'s.
pub fn walking_rates(
    physics: &PhysicsConfig,
    replicates: u64,
) -> Result<WalkingRates, ConfigError> {
    ConfigError::check_range("replicates", replicates as f64, 1.0, MAX_REPLICATES as f64)?;
    let reports = walk_replicates(physics, replicates)?;
    let checks = reports[0]
        .checks
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let passed_on: Vec<bool> = reports.iter().map(|r| r.checks[i].passed).collect();
            CheckRate {
                name: c.name.clone(),
                passes: passed_on.iter().filter(|p| **p).count() as u64,
                passed_on,
            }
        })
        .collect();
    Ok(WalkingRates {
        physics: *physics,
        replicates,
        checks,
        worst_joint_error_mm: reports.iter().map(|r| r.worst_joint_error_mm).collect(),
        falls: reports
            .iter()
            .map(|r| r.runs.iter().filter(|x| x.fell).count() as u64)
            .collect(),
        reports,
    })
}

impl WalkingReport {
    /// The named check (panics on an unknown name: the names are this module's).
    pub fn check(&self, name: &str) -> &WalkingCheck {
        self.checks
            .iter()
            .find(|c| c.name == name)
            .unwrap_or_else(|| panic!("no walking check {name:?}"))
    }
}
