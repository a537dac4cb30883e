//! The condition table of issue 35, step 1 (`hexcpg conditions`; docs/protocol.md,
//! 2026-12-23): the tuned tripod on the selection episodes, and per cell of `(H, |B|)`
//! ([`Bins`]) the time it spent there and the falls and time-outs that *start* there: in the
//! cell the controller was in [`FAILURE_LEAD_S`] before the failure (a fall's time; a
//! time-out's stuck time, [`stuck_time`]). The registered merge rule, on time alone
//! ([`Bins::merged_by_time`]), gives the bins the fit uses, and the order it fits them in (most
//! time first).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::control::{Bins, TableCell, TripodController, TripodGait, MIN_TIME_FRACTION};
use crate::eval::{run_episode_with, thread_pool, EpisodeResult, EpisodeSpec};
use crate::progress::Progress;
use crate::studies::headroom::stuck_time;
use crate::studies::tune::Selection;

/// The file's `format` tag.
pub const FORMAT: &str = "hexcpg-conditions";
/// The file's format version.
pub const VERSION: u32 = 1;
/// A failure starts in the cell the controller was in this many seconds before it.
pub const FAILURE_LEAD_S: f64 = 3.0;

/// One cell's row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellRow {
    /// Cell index ([`Bins`], row-major).
    pub cell: usize,
    /// Its `H` (m) and `|B|` (1/m) intervals.
    pub range: TableCell,
    /// Control periods spent in the cell.
    pub periods: usize,
    /// Seconds spent in it.
    pub seconds: f64,
    /// Its fraction of all the time.
    pub fraction: f64,
    /// Falls that started in it.
    pub falls: usize,
    /// Time-outs that started in it.
    pub timeouts: usize,
    /// The bin it is played by after the merge (itself unless merged).
    pub bin: usize,
}

/// `docs/data/conditions.json`: the cells, the tripod's time and failures in each, the merge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionsFile {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// The command that made the file.
    pub command: String,
    /// The gait run (the tuned tripod's).
    pub gait: TripodGait,
    /// The selection episodes.
    pub selection: Selection,
    /// The merge threshold: a cell below this fraction of the time is merged.
    pub min_fraction: f64,
    /// The bins after the merge (`merge` empty: none merged).
    pub bins: Bins,
    /// The bins in the order the fit takes them: most of the tripod's time first (ties by
    /// index); a bin's time includes its merged cells'.
    pub fit_order: Vec<usize>,
    /// Episodes, successes, falls, time-outs of the gait.
    pub episodes: usize,
    /// Reached the goal.
    pub successes: usize,
    /// Fell.
    pub falls: usize,
    /// Timed out.
    pub timeouts: usize,
    /// Seconds simulated in all.
    pub seconds: f64,
    /// One row per cell.
    pub cells: Vec<CellRow>,
}

impl ConditionsFile {
    /// Parses a conditions file: the format tag and version, and valid bins.
    pub fn from_json(text: &str) -> Result<ConditionsFile, String> {
        let f: ConditionsFile =
            serde_json::from_str(text).map_err(|e| format!("not a valid conditions file: {e}"))?;
        if f.format != FORMAT || f.version != VERSION {
            return Err(format!(
                "not a valid conditions file: format {:?} version {} (expected {FORMAT:?} version {VERSION})",
                f.format, f.version
            ));
        }
        f.bins
            .validate()
            .map_err(|e| format!("conditions file: bins.{e}"))?;
        let bins = f.bins.bins();
        let mut order = f.fit_order.clone();
        order.sort_unstable();
        if order != bins {
            return Err(format!(
                "conditions file: fit_order {:?} is not an order of the bins {bins:?}",
                f.fit_order
            ));
        }
        Ok(f)
    }

    /// Reads a conditions file.
    pub fn load(path: &Path) -> Result<ConditionsFile, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        ConditionsFile::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Pretty JSON with a final newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("serialises") + "\n"
    }
}

/// Each episode's result and its cell (before merging) at every control period.
pub fn run_cells(
    specs: &[EpisodeSpec],
    gait: TripodGait,
    bins: &Bins,
    pool: &rayon::ThreadPool,
    progress: &dyn Progress,
) -> Result<Vec<(EpisodeResult, Vec<u8>)>, String> {
    use rayon::prelude::*;
    pool.install(|| {
        specs
            .par_iter()
            .map(|s| {
                let mut c = TripodController::tuned(gait);
                let mut cells = Vec::new();
                let r = run_episode_with(s, &mut c, |o, _| {
                    cells.push(bins.cell_of(o.obstacle_ahead, o.curvature_cmd.abs()) as u8)
                });
                progress.inc();
                r.map(|r| (r, cells)).map_err(|e| e.to_string())
            })
            .collect()
    })
}

/// The control period a failed episode's failure starts in: [`FAILURE_LEAD_S`] before its fall
/// or its stuck time, at least the first; `None` for a success.
pub fn failure_period(r: &EpisodeResult, control_period: f64, periods: usize) -> Option<usize> {
    if r.success {
        return None;
    }
    let at = if r.fell {
        r.time_s
    } else {
        stuck_time(&r.trajectory)
    };
    let p = ((at - FAILURE_LEAD_S).max(0.0) / control_period).floor() as usize;
    Some(p.min(periods.saturating_sub(1)))
}

/// Runs the condition table (module doc) on `specs`, the selection `selection` describes.
pub fn conditions(
    specs: &[EpisodeSpec],
    gait: TripodGait,
    selection: Selection,
    command: String,
    threads: usize,
    progress: &dyn Progress,
) -> Result<ConditionsFile, String> {
    gait.validate().map_err(|e| e.to_string())?;
    if specs.is_empty() {
        return Err("conditions needs at least one episode".into());
    }
    let raw = Bins::default();
    progress.start("conditions", specs.len() as u64, "episodes");
    let runs = run_cells(specs, gait, &raw, &thread_pool(threads)?, progress)?;
    progress.finish();
    let n = raw.cells();
    let mut periods = vec![0usize; n];
    let mut falls = vec![0usize; n];
    let mut timeouts = vec![0usize; n];
    for (spec, (r, cells)) in specs.iter().zip(&runs) {
        for &c in cells {
            periods[c as usize] += 1;
        }
        if let Some(p) = failure_period(r, spec.config.control_period, cells.len()) {
            let c = cells[p] as usize;
            if r.fell {
                falls[c] += 1;
            } else {
                timeouts[c] += 1;
            }
        }
    }
    let dt = specs[0].config.control_period;
    let seconds: Vec<f64> = periods.iter().map(|&p| p as f64 * dt).collect();
    let total: f64 = seconds.iter().sum();
    let bins = raw.merged_by_time(&seconds, MIN_TIME_FRACTION);
    let mut bin_time = vec![0.0; n];
    for (c, s) in seconds.iter().enumerate() {
        bin_time[bins.bin_of_cell(c)] += s;
    }
    let mut fit_order = bins.bins();
    fit_order.sort_by(|&a, &b| bin_time[b].total_cmp(&bin_time[a]).then(a.cmp(&b)));
    let cells = (0..n)
        .map(|c| CellRow {
            cell: c,
            range: bins.cell(c),
            periods: periods[c],
            seconds: seconds[c],
            fraction: if total > 0.0 { seconds[c] / total } else { 0.0 },
            falls: falls[c],
            timeouts: timeouts[c],
            bin: bins.bin_of_cell(c),
        })
        .collect();
    Ok(ConditionsFile {
        format: FORMAT.into(),
        version: VERSION,
        command,
        gait,
        selection,
        min_fraction: MIN_TIME_FRACTION,
        bins,
        fit_order,
        episodes: runs.len(),
        successes: runs.iter().filter(|(r, _)| r.success).count(),
        falls: runs.iter().filter(|(r, _)| r.fell).count(),
        timeouts: runs.iter().filter(|(r, _)| r.timed_out).count(),
        seconds: total,
        cells,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{evaluation_episodes, EvalTerrain, PathSpec, DEFAULT_PARAM_RAMP};
    use crate::progress::Silent;
    use hexcpg_env::robot::RobotModel;

    /// A few course episodes: every period counted once, every failure in one cell, the file
    /// round-trips and does not depend on the thread count.
    #[test]
    fn the_table_counts_every_period_and_failure() {
        let specs = evaluation_episodes(
            &[1],
            &[PathSpec::evaluation(3).unwrap()],
            &[EvalTerrain::Nonflat],
            3,
            &RobotModel::standard(),
            DEFAULT_PARAM_RAMP,
            1.0,
        )
        .unwrap();
        let gait = crate::defaults::tuned_tripod().unwrap().winner;
        let sel = Selection {
            seeds: vec![1],
            runs: 3,
            terrains: vec![EvalTerrain::Nonflat],
            paths: vec![3],
            robot: "standard".into(),
            param_ramp: DEFAULT_PARAM_RAMP,
            roughness_radius: 1.0,
            episodes: 3,
            course_episodes: 3,
        };
        let f = conditions(&specs, gait, sel.clone(), "cmd".into(), 2, &Silent).unwrap();
        let g = conditions(&specs, gait, sel, "cmd".into(), 1, &Silent).unwrap();
        assert_eq!(f.to_json(), g.to_json());
        assert_eq!(ConditionsFile::from_json(&f.to_json()).unwrap(), f);
        let periods: usize = f.cells.iter().map(|c| c.periods).sum();
        let dt = specs[0].config.control_period;
        assert!((periods as f64 * dt - f.seconds).abs() < 1e-9);
        assert!((f.cells.iter().map(|c| c.fraction).sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(f.cells.iter().map(|c| c.falls).sum::<usize>(), f.falls);
        assert_eq!(
            f.cells.iter().map(|c| c.timeouts).sum::<usize>(),
            f.timeouts
        );
        assert_eq!(f.successes + f.falls + f.timeouts, 3);
        // The course rises to 0.10 m: the tripod sees more than the lowest H row.
        assert!(f.cells.iter().filter(|c| c.periods > 0).count() > 1);
        // The merge is the rule on these times, and the order is by time.
        let secs: Vec<f64> = f.cells.iter().map(|c| c.seconds).collect();
        assert_eq!(f.bins, Bins::default().merged_by_time(&secs, 0.05));
        assert_eq!(f.fit_order.len(), f.bins.bins().len());
        for c in &f.cells {
            assert_eq!(c.bin, f.bins.bin_of_cell(c.cell));
            if c.bin != c.cell {
                assert!(c.fraction < 0.05);
            }
        }
        let mut bad = f.clone();
        bad.fit_order.pop();
        assert!(ConditionsFile::from_json(&bad.to_json())
            .unwrap_err()
            .contains("fit_order"));
    }

    #[test]
    fn a_failure_starts_three_seconds_before_it() {
        let mut r = EpisodeResult {
            terrain: EvalTerrain::Nonflat,
            path: 1,
            controller: "x".into(),
            seed: 1,
            run: 0,
            episode_seed: 0,
            success: false,
            fell: true,
            timed_out: false,
            time_s: 10.2,
            mean_cross_track_m: 0.0,
            max_cross_track_m: 0.0,
            progress: 0.5,
            phase_switches: 0,
            mean_roughness: 0.0,
            trajectory: vec![
                [0.0, 0.0, 0.0],
                [5.0, 1.0, 0.0],
                [6.0, 1.1, 0.0],
                [9.0, 1.2, 0.0],
            ],
        };
        assert_eq!(failure_period(&r, 0.5, 21), Some(14));
        r.time_s = 1.0;
        assert_eq!(failure_period(&r, 0.5, 3), Some(0));
        // A time-out: stuck from 5 s (within 0.3 m from there on), so 2 s = period 4.
        r.fell = false;
        r.timed_out = true;
        assert_eq!(failure_period(&r, 0.5, 20), Some(4));
        r.success = true;
        assert_eq!(failure_period(&r, 0.5, 20), None);
    }
}
