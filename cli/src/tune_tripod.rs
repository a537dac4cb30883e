//! `hexcpg tune-tripod`: the grid search that chooses the `tuned-tripod` baseline's base gait
//! on the protocol's selection episodes, and writes the file `hexcpg evaluate --tuned-tripod`
//! (and the embedded default) reads.

use std::fmt::Write;
use std::path::PathBuf;

use hexcpg_env::robot::RobotModel;
use hexcpg_policy::eval::protocol::check_selection_seeds;
use hexcpg_policy::eval::{
    evaluation_episodes, EvalTerrain, DEFAULT_PARAM_RAMP, DEFAULT_ROUGHNESS_RADIUS,
};
use hexcpg_policy::ga::dataset::{probe_writable, write_atomic};
use hexcpg_policy::studies::tune::{self, Grid, Selection, TuneFile, DEFAULT_KEEP};
use serde_json::json;

use crate::bar::Bar;
use crate::flags::{
    check_flag, parse_numbers, parse_paths, parse_seeds, parse_terrains, seeds_text, PoolFlags,
    RobotFlag,
};
use crate::output::{emit, flag_error, to_value};

/// `hexcpg tune-tripod`'s flags; the defaults are the protocol's selection set and the default
/// grid.
#[derive(clap::Args)]
pub struct TuneTripodArgs {
    /// Straight-walking step lengths a0 (m), comma-separated, each in [0.01, 0.15].
    #[arg(
        long,
        default_value = "0.06,0.07,0.08,0.09",
        allow_hyphen_values = true
    )]
    a0: String,
    /// Step heights b (m), comma-separated, each in [0.01, 0.12].
    #[arg(
        long,
        default_value = "0.03,0.04,0.05,0.06,0.07",
        allow_hyphen_values = true
    )]
    b: String,
    /// Body heights h (m), comma-separated, each in [0.12, 0.30].
    #[arg(
        long,
        default_value = "0.18,0.20,0.22,0.24",
        allow_hyphen_values = true
    )]
    h: String,
    /// Selection seeds, comma-separated numbers or ranges A-B, each in 1-99 (docs/protocol.md).
    #[arg(long, default_value = "1-4")]
    seeds: String,
    /// Runs per (seed, terrain, path), in [1, 1000].
    #[arg(long, default_value_t = 50)]
    runs: usize,
    /// Terrains, comma-separated: flat, nonflat.
    #[arg(long, default_value = "nonflat")]
    terrains: String,
    /// Evaluation paths, comma-separated, each in 1..=3.
    #[arg(long, default_value = "1,2,3")]
    paths: String,
    /// Points that go on from the screening (a quarter of the episodes) to all of them, in
    /// [1, 10000]; at least the grid's size = no screening.
    #[arg(long, default_value_t = DEFAULT_KEEP)]
    keep: usize,
    #[command(flatten)]
    robot: RobotFlag,
    /// The tuned-tripod file to write (JSON).
    #[arg(long)]
    out: PathBuf,
    /// An earlier tune-tripod file of the same selection and --keep: its points are taken from it
    /// instead of run again (the grid may add points; the result is the same file but for the
    /// count of episodes run).
    #[arg(long)]
    prior: Option<PathBuf>,
    #[command(flatten)]
    pool: PoolFlags,
}

/// `hexcpg tune-tripod`.
pub fn run(a: &TuneTripodArgs) -> Result<(), String> {
    let grid = Grid {
        a0: parse_numbers("--a0", &a.a0)?,
        b: parse_numbers("--b", &a.b)?,
        h: parse_numbers("--h", &a.h)?,
    };
    grid.validate().map_err(flag_error)?;
    let seeds = parse_seeds("--seeds", &a.seeds)?;
    check_selection_seeds("--seeds", &seeds)?;
    check_flag("--runs", a.runs as f64, 1.0, 1000.0)?;
    check_flag("--keep", a.keep as f64, 1.0, 10_000.0)?;
    let terrains = parse_terrains(&a.terrains)?;
    let paths = parse_paths(&a.paths)?;
    a.pool.threads.check()?;
    let robot = RobotModel::preset(&a.robot.robot).map_err(|e| format!("--robot: {e}"))?;
    probe_writable(&a.out).map_err(|e| format!("--out: {e}"))?;
    let prior = a
        .prior
        .as_ref()
        .map(|p| TuneFile::load(p).map_err(|e| format!("--prior: {e}")))
        .transpose()?;
    let specs = evaluation_episodes(
        &seeds,
        &paths,
        &terrains,
        a.runs,
        &robot,
        DEFAULT_PARAM_RAMP,
        DEFAULT_ROUGHNESS_RADIUS,
    )
    .map_err(|e| e.to_string())?;
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut command = format!(
        "hexcpg tune-tripod --a0 {} --b {} --h {} --seeds {} --runs {} --terrains {} --paths {} --keep {} --robot {} --out {}",
        list(&grid.a0),
        list(&grid.b),
        list(&grid.h),
        seeds_text(&seeds),
        a.runs,
        terrains.iter().map(|t| t.name()).collect::<Vec<_>>().join(","),
        paths.iter().map(|p| p.name.clone()).collect::<Vec<_>>().join(","),
        a.keep,
        a.robot.robot,
        a.out.display()
    );
    if let Some(p) = &a.prior {
        command.push_str(&format!(" --prior {}", p.display()));
    }
    let selection = Selection {
        seeds,
        runs: a.runs,
        terrains,
        paths: paths.iter().map(|p| p.id).collect(),
        robot: a.robot.robot.clone(),
        param_ramp: DEFAULT_PARAM_RAMP,
        roughness_radius: DEFAULT_ROUGHNESS_RADIUS,
        episodes: specs.len(),
        course_episodes: specs
            .iter()
            .filter(|s| s.terrain == EvalTerrain::Nonflat)
            .count(),
    };
    let t0 = std::time::Instant::now();
    let file = tune::tune_with_prior(
        &grid,
        &specs,
        selection,
        a.keep,
        command,
        a.pool.threads.threads,
        &Bar::new(a.pool.progress()),
        prior.as_ref(),
    )?;
    let wall = t0.elapsed().as_secs_f64();
    write_atomic(&a.out, &file.to_json())?;
    let runs = file.schedule.episodes_run;
    let mut v = to_value(&file)?;
    v["out"] = json!(a.out.display().to_string());
    v["wall_seconds"] = json!(wall);
    v["seconds_per_episode"] = json!(wall / runs as f64);
    emit(a.pool.json.json, &v, || {
        let mut t = format!(
            "hexcpg tune-tripod: {} grid points x {} selection episodes ({} on the course){}; {} episodes in {:.1} s ({:.3} s each)\n",
            file.points.len(),
            file.selection.episodes,
            file.selection.course_episodes,
            if file.schedule.halving {
                format!(
                    ", screened on {} episodes, the best {} on all",
                    file.schedule.screen_episodes, file.schedule.keep
                )
            } else {
                String::new()
            },
            runs,
            wall,
            wall / runs as f64
        );
        let _ = writeln!(
            t,
            "  rank     a0      b      h   episodes  successes  falls  time-outs  cross-track (m)"
        );
        for p in &file.points {
            let o = p.full.unwrap_or(p.screen);
            let _ = writeln!(
                t,
                "  {:>4}  {:.3}  {:.3}  {:.3}  {:>9}  {:>9}  {:>5}  {:>9}  {:.3}{}",
                p.rank,
                p.gait.a0,
                p.gait.b,
                p.gait.h,
                o.episodes,
                o.successes,
                o.falls,
                o.timeouts,
                o.mean_cross_track_m,
                if p.gait == hexcpg_policy::control::TripodGait::shipped() {
                    "  (the shipped tripod)"
                } else {
                    ""
                }
            );
        }
        let _ = writeln!(t, "winner: {} -> {}", file.describe(), a.out.display());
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
        t: TuneTripodArgs,
    }

    /// The flags' defaults are the library's grid and the protocol's selection set.
    #[test]
    fn flag_defaults_are_the_grid_and_the_selection_set() {
        use hexcpg_policy::eval::protocol::{SELECTION_RUNS, SELECTION_SEEDS};
        let a = Wrapper::parse_from(["hexcpg", "--out", "t.json"]).t;
        let g = Grid::default();
        assert_eq!(parse_numbers("--a0", &a.a0).unwrap(), g.a0);
        assert_eq!(parse_numbers("--b", &a.b).unwrap(), g.b);
        assert_eq!(parse_numbers("--h", &a.h).unwrap(), g.h);
        assert_eq!(parse_seeds("--seeds", &a.seeds).unwrap(), SELECTION_SEEDS);
        assert_eq!(a.runs, SELECTION_RUNS);
        assert_eq!(parse_terrains(&a.terrains).unwrap(), [EvalTerrain::Nonflat]);
        assert_eq!(parse_paths(&a.paths).unwrap().len(), 3);
    }

    /// Bad input: one error naming the flag, before any episode runs.
    #[test]
    fn bad_flags_name_the_flag() {
        let err = |args: &[&str]| {
            let mut v = vec!["hexcpg", "--out", "/nonexistent-dir/t.json"];
            v.extend_from_slice(args);
            run(&Wrapper::parse_from(v).t).unwrap_err()
        };
        for (args, needle) in [
            (&["--b", "0.04,0.5"][..], "--b = 0.5 is out of range"),
            (&["--a0", "0.001"], "--a0 = 0.001 is out of range"),
            (&["--h", "x"], "--h: \"x\" is not a number"),
            (&["--h", "0.2,0.2"], "--h: 0.2 is listed twice"),
            (&["--seeds", "1,104"], "--seeds: seed 104 is held out"),
            (&["--seeds", "0"], "--seeds: seed 0 is the paper's"),
            (&["--seeds", "4-1"], "--seeds: \"4-1\""),
            (
                &["--runs", "0"],
                "--runs = 0 is out of range: allowed [1, 1000]",
            ),
            (&["--keep", "0"], "--keep = 0 is out of range"),
            (&["--terrains", "moon"], "--terrains"),
            (&["--paths", "4"], "--paths"),
            (&["--robot", "spider"], "--robot"),
            (&[], "--out"),
        ] {
            let e = err(args);
            assert!(e.starts_with(needle), "{args:?}: {e}");
        }
    }

    #[test]
    fn seed_lists_and_ranges() {
        assert_eq!(parse_seeds("--seeds", "1-4,7").unwrap(), [1, 2, 3, 4, 7]);
        assert_eq!(seeds_text(&[1, 2, 3, 4, 7, 9, 10]), "1-4,7,9,10");
        assert_eq!(
            seeds_text(&[100, 101, 102, 103, 104, 105, 106, 107]),
            "100-107"
        );
        assert!(parse_seeds("--seeds", "1,1").unwrap_err().contains("twice"));
        assert!(parse_seeds("--seeds", "").unwrap_err().contains("empty"));
        assert!(parse_seeds("--seeds", "0-20000")
            .unwrap_err()
            .contains("10000"));
    }
}
