//! `hexcpg conditions`: the condition table of issue 35 (the tuned tripod's time, falls and
//! time-outs per bin of `(H, |B|)` on the selection episodes, and the 5 % merge), the file
//! `hexcpg fit-table --conditions` reads.

use std::fmt::Write;
use std::path::PathBuf;

use hexcpg_policy::eval::protocol::check_selection_seeds;
use hexcpg_policy::ga::dataset::{probe_writable, write_atomic};
use hexcpg_policy::studies::conditions;
use serde_json::json;

use crate::bar::Bar;
use crate::flags::{
    check_flag, course_episodes, load_tuned_tripod, parse_paths, parse_seeds, seeds_text,
    PoolFlags, RobotFlag,
};
use crate::output::{emit, to_value};

/// `hexcpg conditions`' flags; the defaults are the protocol's selection set.
#[derive(clap::Args)]
pub struct ConditionsArgs {
    /// The tuned tripod's file (`hexcpg tune-tripod --out`); default: the embedded
    /// policy/data/tuned_tripod.json.
    #[arg(long)]
    tuned_tripod: Option<PathBuf>,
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
    /// The conditions file to write (JSON).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    pool: PoolFlags,
}

/// `hexcpg conditions`.
pub fn run(a: &ConditionsArgs) -> Result<(), String> {
    let tuned = load_tuned_tripod(&a.tuned_tripod)?;
    let seeds = parse_seeds("--seeds", &a.seeds)?;
    check_selection_seeds("--seeds", &seeds)?;
    check_flag("--runs", a.runs as f64, 1.0, 1000.0)?;
    let paths = parse_paths(&a.paths)?;
    a.pool.threads.check()?;
    let (specs, selection) = course_episodes(&seeds, a.runs, &paths, &a.robot.robot)?;
    probe_writable(&a.out).map_err(|e| format!("--out: {e}"))?;
    let command = format!(
        "hexcpg conditions{} --seeds {} --runs {} --paths {} --robot {} --out {}",
        a.tuned_tripod
            .as_ref()
            .map(|p| format!(" --tuned-tripod {}", p.display()))
            .unwrap_or_default(),
        seeds_text(&seeds),
        a.runs,
        paths
            .iter()
            .map(|p| p.name.clone())
            .collect::<Vec<_>>()
            .join(","),
        a.robot.robot,
        a.out.display()
    );
    let t0 = std::time::Instant::now();
    let file = conditions::conditions(
        &specs,
        tuned.winner,
        selection,
        command,
        a.pool.threads.threads,
        &Bar::new(a.pool.progress()),
    )?;
    let wall = t0.elapsed().as_secs_f64();
    write_atomic(&a.out, &file.to_json())?;
    let mut v = to_value(&file)?;
    v["out"] = json!(a.out.display().to_string());
    v["wall_seconds"] = json!(wall);
    v["episodes_per_second"] = json!(file.episodes as f64 / wall.max(1e-9));
    emit(a.pool.json.json, &v, || {
        let g = &file.gait;
        let mut t = format!(
            "hexcpg conditions: the tuned tripod (a0 {} b {} h {} m) on {} course episodes: {} successes, {} falls, {} time-outs; {:.0} s simulated ({:.1} episodes/s)\n",
            g.a0, g.b, g.h, file.episodes, file.successes, file.falls, file.timeouts, file.seconds,
            file.episodes as f64 / wall.max(1e-9)
        );
        let _ = writeln!(
            t,
            "  cell  H (m)          |B| (1/m)          seconds  fraction  falls  time-outs  bin"
        );
        let end = |x: Option<f64>| x.map_or("inf".to_string(), |x| format!("{x:.2}"));
        for c in &file.cells {
            let r = &c.range;
            let _ = writeln!(
                t,
                "  {:>4}  [{:.2}, {:>4})   [{:.2}, {:>4})   {:>9.1}  {:>8.3}  {:>5}  {:>9}  {}",
                c.cell,
                r.h_min,
                end(r.h_max),
                r.b_min,
                end(r.b_max),
                c.seconds,
                c.fraction,
                c.falls,
                c.timeouts,
                if c.bin == c.cell {
                    c.bin.to_string()
                } else {
                    format!(
                        "{} (merged: below {} of the time)",
                        c.bin, file.min_fraction
                    )
                }
            );
        }
        let _ = writeln!(
            t,
            "fit order (most time first): {:?} -> {}",
            file.fit_order,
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
        c: ConditionsArgs,
    }

    /// The defaults are the protocol's selection set; bad input names the flag before any
    /// episode runs.
    #[test]
    fn defaults_and_bad_flags() {
        use hexcpg_policy::eval::protocol::{SELECTION_RUNS, SELECTION_SEEDS};
        let a = Wrapper::parse_from(["hexcpg", "--out", "c.json"]).c;
        assert_eq!(parse_seeds("--seeds", &a.seeds).unwrap(), SELECTION_SEEDS);
        assert_eq!(a.runs, SELECTION_RUNS);
        assert_eq!(parse_paths(&a.paths).unwrap().len(), 3);
        let err = |args: &[&str]| {
            let mut v = vec!["hexcpg", "--out", "/nonexistent-dir/c.json"];
            v.extend_from_slice(args);
            run(&Wrapper::parse_from(v).c).unwrap_err()
        };
        for (args, needle) in [
            (&["--seeds", "104"][..], "--seeds: seed 104 is held out"),
            (&["--runs", "0"], "--runs = 0 is out of range"),
            (&["--paths", "4"], "--paths"),
            (&["--robot", "spider"], "--robot"),
            (&["--threads", "1000"], "--threads = 1000 is out of range"),
            (&["--tuned-tripod", "/nonexistent.json"], "--tuned-tripod"),
            (&[], "--out"),
        ] {
            let e = err(args);
            assert!(e.starts_with(needle), "{args:?}: {e}");
        }
    }
}
