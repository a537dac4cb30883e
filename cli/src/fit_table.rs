//! `hexcpg fit-table`: the fit of issue 35's table (docs/protocol.md, 2026-12-23): CMA-ES per
//! bin on the fitting split, a McNemar race on the confirming split, a checkpoint after every
//! batch, the table written as a dataset `hexcpg evaluate --controllers oracle --dataset` plays.

use std::fmt::Write;
use std::path::PathBuf;

use hexcpg_policy::studies::fit_table::{self, FitOptions, FitSettings, FitSetup};
use serde_json::json;

use crate::bar::Bar;
use crate::flags::{parse_paths, parse_seeds, PoolFlags, RobotFlag};
use crate::output::{emit, to_value};

/// `hexcpg fit-table`'s flags; the defaults are the registered fit.
#[derive(clap::Args)]
pub struct FitTableArgs {
    /// The conditions file (`hexcpg conditions --out`): the bins, their merge and the order
    /// they are fitted in.
    #[arg(long)]
    conditions: PathBuf,
    /// The tuned tripod's file, every bin's start (`hexcpg tune-tripod --out`); default: the
    /// embedded policy/data/tuned_tripod.json. Must be the gait the conditions file ran.
    #[arg(long)]
    tuned_tripod: Option<PathBuf>,
    /// Seeds of the fitting split, comma-separated numbers or ranges A-B, each in 1-99.
    #[arg(long, default_value = "1-2")]
    fit_seeds: String,
    /// Seeds of the confirming split (none of the fitting split's), each in 1-99.
    #[arg(long, default_value = "3-4")]
    confirm_seeds: String,
    /// Runs per (seed, path), in [1, 1000].
    #[arg(long, default_value_t = 50)]
    runs: usize,
    /// Evaluation paths, comma-separated, each in 1..=3.
    #[arg(long, default_value = "1,2,3")]
    paths: String,
    #[command(flatten)]
    robot: RobotFlag,
    /// CMA-ES population, in [2, 64].
    #[arg(long, default_value_t = 8)]
    population: usize,
    /// CMA-ES generations a bin a sweep, in [1, 20].
    #[arg(long, default_value_t = 2)]
    generations: usize,
    /// CMA-ES initial step size, a fraction of each parameter's range, in [0.001, 1].
    #[arg(long, default_value_t = 0.15, allow_hyphen_values = true)]
    sigma: f64,
    /// Sweeps at most, in [1, 10]; a sweep after the first covers the bins that changed.
    #[arg(long, default_value_t = 2)]
    sweeps: usize,
    /// The race's level: a candidate is kept when P(X >= c) < alpha, in [0, 1].
    #[arg(long, default_value_t = 0.10, allow_hyphen_values = true)]
    alpha: f64,
    /// Seed of the proposals.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The table dataset to write (JSON; the fit's log under config.fit_table).
    #[arg(long)]
    out: PathBuf,
    /// Folder of the checkpoint (default: the output's folder).
    #[arg(long)]
    checkpoint_dir: Option<PathBuf>,
    /// Continue the fit from the checkpoint.
    #[arg(long)]
    resume: bool,
    /// Stop after this many batches, leaving the checkpoint (for tests of --resume).
    #[arg(long, hide = true)]
    stop_after: Option<usize>,
    #[command(flatten)]
    pool: PoolFlags,
}

/// `hexcpg fit-table`.
pub fn run(a: &FitTableArgs) -> Result<(), String> {
    let settings = FitSettings {
        conditions: a.conditions.clone(),
        tuned_tripod: a.tuned_tripod.clone(),
        fit_seeds: parse_seeds("--fit-seeds", &a.fit_seeds)?,
        confirm_seeds: parse_seeds("--confirm-seeds", &a.confirm_seeds)?,
        runs: a.runs,
        paths: parse_paths(&a.paths)?.iter().map(|p| p.id).collect(),
        robot: a.robot.robot.clone(),
        population: a.population,
        generations: a.generations,
        sigma: a.sigma,
        sweeps: a.sweeps,
        alpha: a.alpha,
        seed: a.seed,
        out: a.out.clone(),
    };
    a.pool.threads.check()?;
    let FitSetup {
        config,
        fitting,
        confirming,
        command,
    } = settings.setup()?;
    let opts = FitOptions {
        out: a.out.clone(),
        checkpoint_dir: a.checkpoint_dir.clone(),
        resume: a.resume,
        threads: a.pool.threads.threads,
        stop_after: a.stop_after,
    };
    let r = fit_table::run(
        config,
        &fitting,
        &confirming,
        &opts,
        &command,
        &Bar::new(a.pool.progress()),
    )?;
    let mut v = to_value(&r)?;
    v["command"] = json!(command);
    v["episodes_per_second"] = json!(r.episodes_simulated as f64 / r.wall_seconds.max(1e-9));
    emit(a.pool.json.json, &v, || {
        let mut t = format!(
            "hexcpg fit-table: {} fitting + {} confirming course episodes; {} episodes simulated in {:.1} s ({:.2} episodes/s){}\n",
            fitting.len(),
            confirming.len(),
            r.episodes_simulated,
            r.wall_seconds,
            r.episodes_simulated as f64 / r.wall_seconds.max(1e-9),
            if r.resumed_from_batch > 0 {
                format!(", resumed after batch {}", r.resumed_from_batch)
            } else {
                String::new()
            }
        );
        let _ = writeln!(
            t,
            "  sweep  bin  incumbent  best (of n)   simulated  race: inc  cand   b   c  p       kept"
        );
        for l in &r.log {
            let best = l
                .candidates
                .iter()
                .find(|c| c.index == l.race.candidate)
                .expect("the raced candidate is one of them");
            let _ = writeln!(
                t,
                "  {:>5}  {:>3}  {:>9}  {:>4} (of {:>2})  {:>9}  {:>9}  {:>4}  {:>2}  {:>2}  {:.4}  {}",
                l.sweep,
                l.bin,
                l.incumbent_successes,
                best.successes,
                l.candidates.len(),
                l.candidates.iter().map(|c| c.simulated).sum::<usize>() + l.race.simulated,
                l.race.incumbent_successes,
                l.race.candidate_successes,
                l.race.b,
                l.race.c,
                l.race.p,
                if l.race.kept { "yes" } else { "no" }
            );
        }
        let _ = writeln!(
            t,
            "successes (fitting, confirming): start {:?}, table {:?}; bins changed {:?} -> {}",
            r.start_successes,
            r.final_successes,
            r.changed_bins,
            a.out.display()
        );
        t
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Wrapper {
        #[command(flatten)]
        f: FitTableArgs,
    }

    /// The defaults are the registered fit (docs/protocol.md, 2026-12-23).
    #[test]
    fn flag_defaults_are_the_registered_fit() {
        let a = Wrapper::parse_from(["hexcpg", "--conditions", "c.json", "--out", "t.json"]).f;
        assert_eq!(parse_seeds("--fit-seeds", &a.fit_seeds).unwrap(), [1, 2]);
        assert_eq!(
            parse_seeds("--confirm-seeds", &a.confirm_seeds).unwrap(),
            [3, 4]
        );
        assert_eq!((a.runs, parse_paths(&a.paths).unwrap().len()), (50, 3));
        assert_eq!((a.population, a.generations, a.sweeps), (8, 2, 2));
        assert_eq!((a.sigma, a.alpha), (0.15, 0.10));
    }

    /// Bad input: one error naming the flag, before any episode runs.
    #[test]
    fn bad_flags_name_the_flag() {
        let err = |args: &[&str]| {
            let mut v = vec![
                "hexcpg",
                "--conditions",
                "/nonexistent/c.json",
                "--out",
                "/nonexistent-dir/t.json",
            ];
            v.extend_from_slice(args);
            run(&Wrapper::parse_from(v).f).unwrap_err()
        };
        for (args, needle) in [
            (
                &["--fit-seeds", "104"][..],
                "--fit-seeds: seed 104 is held out",
            ),
            (
                &["--confirm-seeds", "0"],
                "--confirm-seeds: seed 0 is the paper's",
            ),
            (
                &["--confirm-seeds", "2-3"],
                "--confirm-seeds: seed 2 is also",
            ),
            (&["--runs", "0"], "--runs = 0 is out of range"),
            (&["--paths", "5"], "--paths"),
            (&["--threads", "1000"], "--threads = 1000 is out of range"),
            (&[], "--conditions cannot read /nonexistent/c.json"),
        ] {
            let e = err(args);
            assert!(e.starts_with(needle), "{args:?}: {e}");
        }
    }
}
