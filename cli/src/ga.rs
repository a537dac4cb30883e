//! `hexcpg ga`: the GA sweep that makes the dataset.

use std::path::PathBuf;

use hexcpg_policy::ga::driver;
use hexcpg_policy::ga::hazard::SurvivalConfig;
use hexcpg_policy::ga::sweep::{
    Objective, SweepConfig, DEFAULT_FALL_PENALTY, DEFAULT_STALL_PROGRESS,
};
use hexcpg_policy::ga::GaConfig;

use crate::bar::Bar;
use crate::flags::{parse_names, parse_numbers, parse_tripod, PoolFlags};
use crate::output::{emit, flag_error};

/// `hexcpg ga`'s flags.
#[derive(clap::Args)]
pub struct GaArgs {
    /// Obstacle heights (m), comma-separated, each in [0, 0.15]; 0 = flat ground.
    #[arg(
        long,
        default_value = "0,0.01,0.025,0.035,0.05,0.1",
        allow_hyphen_values = true
    )]
    heights: String,
    /// Commanded curvatures (1/m), comma-separated, each in [-2, 2].
    #[arg(
        long,
        default_value = "0,0.2,0.286,0.4,1.0",
        allow_hyphen_values = true
    )]
    curvatures: String,
    /// Robot models, comma-separated: standard, weak-leg.
    #[arg(long, default_value = "standard")]
    robots: String,
    /// Individuals per generation, at least 2.
    #[arg(long, default_value_t = 100)]
    population: usize,
    /// Generations, at least 1.
    #[arg(long, default_value_t = 200)]
    generations: usize,
    /// Obstacle fields per fitness evaluation, in [1, 1000].
    #[arg(long, default_value_t = 10)]
    fields: usize,
    /// Simulated seconds per rollout, in [0.5, 600].
    #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
    seconds: f64,
    /// Master seed (GA runs and obstacle fields).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Distinct individuals kept per run, in [1, population] (default: 9, or the population
    /// when smaller).
    #[arg(long)]
    keep: Option<usize>,
    /// Elite individuals copied unchanged, below the population (default: 2, or population - 1
    /// when smaller, so `--population 2` runs with one elite).
    #[arg(long)]
    elite: Option<usize>,
    /// Obstacle density (obstacles per m^2), in [0, 20].
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    density: f64,
    /// Subtracted from a rollout's line integral when the robot fell (m), in [0, 100];
    /// 0 = the paper's fitness.
    #[arg(long, default_value_t = DEFAULT_FALL_PENALTY, allow_hyphen_values = true)]
    fall_penalty: f64,
    /// Draw the obstacle fields anew every generation (the same for every individual of a
    /// generation; elites re-scored on them). Off: every generation sees generation 0's fields.
    #[arg(long)]
    fresh_fields: bool,
    /// Start every rollout as the evaluation does: random CPG phase, parameters ramped in
    /// over 0.25 s. Off: the settled tripod at phase 0, no ramp.
    #[arg(long)]
    evaluation_start: bool,
    /// Stall window (s), in [0, 60]; 0 = off. A rollout whose line integral gains less than
    /// --stall-progress over this window ends there and is charged --fall-penalty.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    stall_seconds: f64,
    /// Least line-integral gain (m) over the stall window, in [0, 10].
    #[arg(long, default_value_t = DEFAULT_STALL_PROGRESS, allow_hyphen_values = true)]
    stall_progress: f64,
    /// Score over the fields: the mean of the worst fraction of an individual's rollouts, in
    /// (0, 1]; 1 = the mean over all fields, 0.25 = the mean of the worst quarter.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    risk_fraction: f64,
    /// What individuals are scored by: line-integral (the paper's, with --fall-penalty and
    /// --risk-fraction) or survival (the progress of a --horizon-second walk that counts only
    /// without a fall or stall, the failure rate from the rollouts with a prior).
    #[arg(long, default_value = "line-integral")]
    objective: String,
    /// The survival objective's horizon (s), in [1, 1000].
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    horizon: f64,
    /// Score every individual on all its rollouts pooled over the generations, and keep the
    /// records ranked on those pooled scores over every genome evaluated (needs
    /// --risk-fraction 1).
    #[arg(long)]
    pooled: bool,
    /// Warm start: the first population holds this tripod (its steering law at each run's
    /// curvature) and its mutants: `tuned` (the embedded tuned tripod, or --tuned-tripod's),
    /// `tripod` (the shipped one) or `A0,B,H` (m).
    #[arg(long)]
    warm_start: Option<String>,
    /// The tuned tripod file of --warm-start tuned; default: the embedded one.
    #[arg(long)]
    tuned_tripod: Option<PathBuf>,
    /// The dataset file to write (JSON).
    #[arg(long)]
    out: PathBuf,
    /// Folder of the checkpoint file ga-checkpoint.json (default: the dataset's folder).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Continue from the checkpoint; it must come from the same flags.
    #[arg(long)]
    resume: bool,
    #[command(flatten)]
    pool: PoolFlags,
}

/// `hexcpg ga`.
pub fn run(a: &GaArgs) -> Result<(), String> {
    let config = SweepConfig {
        heights: parse_numbers("--heights", &a.heights)?,
        curvatures: parse_numbers("--curvatures", &a.curvatures)?,
        robots: parse_names("--robots", &a.robots)?,
        ga: GaConfig {
            population: a.population,
            generations: a.generations,
            elite: a.elite.unwrap_or(
                GaConfig::default()
                    .elite
                    .min(a.population.saturating_sub(1)),
            ),
            ..GaConfig::default()
        },
        fields: a.fields,
        seconds: a.seconds,
        density: a.density,
        seed: a.seed,
        keep: a.keep.unwrap_or(a.population.min(9)),
        fall_penalty: a.fall_penalty,
        fresh_fields: a.fresh_fields,
        evaluation_start: a.evaluation_start,
        stall_seconds: a.stall_seconds,
        stall_progress: a.stall_progress,
        risk_fraction: a.risk_fraction,
        objective: Objective::parse(&a.objective).map_err(flag_error)?,
        survival: SurvivalConfig {
            horizon: a.horizon,
            ..SurvivalConfig::default()
        },
        pooled: a.pooled,
        warm_start: match &a.warm_start {
            None => None,
            Some(w) => Some(parse_tripod("--warm-start", w, &a.tuned_tripod)?),
        },
    };
    config
        .validate()
        .map_err(|e| flag_error(e.to_string().replace("survival.", "")))?;
    a.pool.threads.check()?;
    let opts = driver::DriverOptions {
        out: a.out.clone(),
        checkpoint_dir: a.checkpoint.clone(),
        resume: a.resume,
        threads: a.pool.threads.threads,
    };
    let r = driver::run(config, &opts, &Bar::new(a.pool.progress()))?;
    emit(a.pool.json.json, &r, || {
        format!(
            "{}, {} -> {}; {} ({:.1}/s, {:.0} physics steps/s) on {} in {:.1} s\n",
            crate::output::count(r.runs as u64, "GA run"),
            crate::output::count(r.records as u64, "record"),
            r.out,
            crate::output::count(r.rollouts as u64, "rollout"),
            r.rollouts_per_s,
            r.physics_steps_per_s,
            crate::output::count(r.threads as u64, "thread"),
            r.wall_seconds
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Wrapper {
        #[command(flatten)]
        ga: GaArgs,
    }

    /// The flags' defaults are the library's sweep defaults (the paper's budget), so the two
    /// cannot drift apart.
    #[test]
    fn flag_defaults_are_the_sweeps_defaults() {
        let a = Wrapper::parse_from(["hexcpg", "--out", "d.json"]).ga;
        let d = SweepConfig::default();
        assert_eq!(parse_numbers("--heights", &a.heights).unwrap(), d.heights);
        assert_eq!(
            parse_numbers("--curvatures", &a.curvatures).unwrap(),
            d.curvatures
        );
        assert_eq!(parse_names("--robots", &a.robots).unwrap(), d.robots);
        assert_eq!(a.population, d.ga.population);
        assert_eq!(a.generations, d.ga.generations);
        assert_eq!(a.elite, None);
        assert_eq!(d.ga.elite, 2);
        assert_eq!(
            (a.fields, a.seconds, a.density),
            (d.fields, d.seconds, d.density)
        );
        assert_eq!((a.seed, a.fall_penalty), (d.seed, d.fall_penalty));
        assert_eq!(
            (a.fresh_fields, a.evaluation_start, a.stall_seconds),
            (d.fresh_fields, d.evaluation_start, d.stall_seconds)
        );
        assert_eq!(
            (a.stall_progress, a.risk_fraction),
            (d.stall_progress, d.risk_fraction)
        );
        assert_eq!(Objective::parse(&a.objective).unwrap(), d.objective);
        assert_eq!((a.horizon, a.pooled), (d.survival.horizon, d.pooled));
        assert_eq!(a.warm_start.map(|_| ()), d.warm_start.map(|_| ()));
    }
}
