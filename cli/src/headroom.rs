//! `hexcpg headroom`: the headroom study (issue 17): the tuned tripod's failed selection
//! episodes replayed with one change of gait chosen with hindsight.

use std::fmt::Write;
use std::path::PathBuf;

use hexcpg_env::robot::RobotModel;
use hexcpg_policy::control::TripodGait;
use hexcpg_policy::eval::protocol::check_selection_seeds;
use hexcpg_policy::eval::{
    evaluation_episodes, thread_pool, EvalTerrain, DEFAULT_PARAM_RAMP, DEFAULT_ROUGHNESS_RADIUS,
};
use hexcpg_policy::studies::headroom::{self, HeadroomConfig};

use crate::bar::Bar;
use crate::flags::{
    check_flag, load_tuned_tripod, parse_numbers, parse_paths, parse_seeds, PoolFlags, RobotFlag,
};
use crate::output::{emit, flag_error, to_value};

/// `hexcpg headroom`'s flags; the defaults are the protocol's selection set.
#[derive(clap::Args)]
pub struct HeadroomArgs {
    /// The base gait's file (`hexcpg tune-tripod --out`); default: the embedded
    /// policy/data/tuned_tripod.json.
    #[arg(long, conflicts_with = "base")]
    tuned_tripod: Option<PathBuf>,
    /// The base gait as `a0,b,h` (m) instead of a file (`0.08,0.06,0.20`: the shipped tripod).
    #[arg(long, allow_hyphen_values = true)]
    base: Option<String>,
    /// Candidate step heights b (m), comma-separated, each in [0.01, 0.12]; every (b, h) pair
    /// is a candidate with the base gait's a0.
    #[arg(
        long,
        default_value = "0.03,0.04,0.05,0.06,0.07,0.08,0.09",
        allow_hyphen_values = true
    )]
    b: String,
    /// Candidate body heights h (m), comma-separated, each in [0.12, 0.30].
    #[arg(long, default_value = "0.20,0.24", allow_hyphen_values = true)]
    h: String,
    /// Seconds before a fall at which the candidate takes over, in [0.5, 30].
    #[arg(long, default_value_t = 3.0, allow_hyphen_values = true)]
    rewind_fall: f64,
    /// Seconds before a time-out's stuck time at which the candidate takes over, in [0, 30].
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    rewind_stuck: f64,
    /// Seconds the candidate is held before the base gait resumes, in [0.5, 600].
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true)]
    hold: f64,
    /// The control: also replay every success with each candidate, switched where the observed
    /// E peaked, and count the successes broken (saves minus breaks is what a switch is worth).
    #[arg(long)]
    control_successes: bool,
    /// Selection seeds, comma-separated numbers or ranges A-B, each in 1-99 (docs/protocol.md).
    #[arg(long, default_value = "1-4")]
    seeds: String,
    /// Runs per (seed, path), in [1, 1000].
    #[arg(long, default_value_t = 50)]
    runs: usize,
    /// Evaluation paths, comma-separated, each in 1..=3.
    #[arg(long, default_value = "1,2,3")]
    paths: String,
    #[command(flatten)]
    robot: RobotFlag,
    #[command(flatten)]
    pool: PoolFlags,
}

/// `hexcpg headroom`.
pub fn run(a: &HeadroomArgs) -> Result<(), String> {
    let base = match &a.base {
        Some(t) => match parse_numbers("--base", t)?[..] {
            [a0, b, h] => TripodGait { a0, b, h },
            _ => return Err("--base: give three numbers a0,b,h (m)".into()),
        },
        None => load_tuned_tripod(&a.tuned_tripod)?.winner,
    };
    base.validate().map_err(|e| format!("--base: {e}"))?;
    let bs = parse_numbers("--b", &a.b)?;
    let hs = parse_numbers("--h", &a.h)?;
    let candidates: Vec<TripodGait> = bs
        .iter()
        .flat_map(|&b| hs.iter().map(move |&h| TripodGait { a0: base.a0, b, h }))
        .collect();
    let config = HeadroomConfig {
        base,
        candidates,
        rewind_fall: a.rewind_fall,
        rewind_stuck: a.rewind_stuck,
        hold: a.hold,
        control_successes: a.control_successes,
    };
    config.validate().map_err(flag_error)?;
    let seeds = parse_seeds("--seeds", &a.seeds)?;
    check_selection_seeds("--seeds", &seeds)?;
    check_flag("--runs", a.runs as f64, 1.0, 1000.0)?;
    let paths = parse_paths(&a.paths)?;
    a.pool.threads.check()?;
    let robot = RobotModel::preset(&a.robot.robot).map_err(|e| format!("--robot: {e}"))?;
    let specs = evaluation_episodes(
        &seeds,
        &paths,
        &[EvalTerrain::Nonflat],
        a.runs,
        &robot,
        DEFAULT_PARAM_RAMP,
        DEFAULT_ROUGHNESS_RADIUS,
    )
    .map_err(|e| e.to_string())?;
    let pool = thread_pool(a.pool.threads.threads)?;
    let r = headroom::run(&specs, &config, &pool, &Bar::new(a.pool.progress()))?;
    emit(a.pool.json.json, &to_value(&r)?, || {
        let mut t = format!(
            "hexcpg headroom: base gait a0 {:.3} b {:.3} h {:.3} on {} course episodes: {} successes, {} falls, {} time-outs\n",
            base.a0, base.b, base.h, r.episodes, r.base_successes, r.base_falls, r.base_timeouts
        );
        let _ = writeln!(
            t,
            "one switch of gait, {} s before a fall or {} s before a time-out's stuck time, held {} s: {} of {} failures saved by some candidate ({} falls, {} time-outs)",
            a.rewind_fall,
            a.rewind_stuck,
            a.hold,
            r.saved_by_any,
            r.failures.len(),
            r.saved_falls_by_any,
            r.saved_timeouts_by_any
        );
        if a.control_successes {
            let _ = writeln!(
                t,
                "control: the {} successes replayed with the same switch where E peaked",
                r.successes_replayed
            );
        }
        let _ = writeln!(t, "      b      h  saved  falls  time-outs  broken  net");
        for c in &r.candidates {
            let _ = writeln!(
                t,
                "  {:.3}  {:.3}  {:>5}  {:>5}  {:>9}  {:>6}  {:>4}",
                c.gait.b,
                c.gait.h,
                c.saved,
                c.saved_falls,
                c.saved_timeouts,
                c.broken,
                c.saved as i64 - c.broken as i64
            );
        }
        t
    })
}
