//! The grid search behind the `tuned-tripod` baseline (`hexcpg tune-tripod`): every base gait
//! `(a0, b, h)` of a grid, steered by Pure Pursuit as the tripod is, on the protocol's selection
//! episodes (docs/protocol.md), ranked by successes, ties by the mean cross-track error, then
//! by grid order.
//!
//! **Successive halving** fits the budget: when the grid has more points than `keep`, every
//! point first runs a quarter of the episodes (every fourth of the list, so each seed and path
//! is in it), and only the best `keep` run the other three quarters; the winner is the best of
//! those on all the episodes. A point screened out on a quarter may have been as good on all
//! (a count over a quarter of the episodes is noisy; docs/experiments.md measures how much), so
//! the default [`DEFAULT_KEEP`] = 16 (a fifth of the default grid) keeps a margin. The default
//! run: 80 x 150 + 16 x 450 = 19,200 episodes instead of 48,000.
//!
//! The result is [`TuneFile`], the file `policy/data/tuned_tripod.json` holds: the grid, the
//! selection, every point's outcome, the winner and the command. Same flags, same file, for
//! any thread count.

use std::cmp::Ordering;
use std::path::Path;

use hexcpg_env::ConfigError;
use serde::{Deserialize, Serialize};

use crate::control::{TripodController, TripodGait, TRIPOD_STEERING_GAIN};
use crate::eval::protocol::MIN_SELECTION_COURSE_EPISODES;
use crate::eval::{run_jobs, thread_pool, EpisodeResult, EpisodeSpec, EvalTerrain};
use crate::progress::Progress;

/// The file's `format` tag.
pub const FORMAT: &str = "hexcpg-tuned-tripod";
/// The file's format version.
pub const VERSION: u32 = 1;
/// Screening runs every `SCREEN_EVERY`-th selection episode (a quarter).
pub const SCREEN_EVERY: usize = 4;
/// Default number of points that go on from the screening to all the episodes (module doc).
pub const DEFAULT_KEEP: usize = 16;

/// The values tried for each base-gait parameter (m); the grid is their product.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Straight-walking step lengths.
    pub a0: Vec<f64>,
    /// Step heights.
    pub b: Vec<f64>,
    /// Body heights.
    pub h: Vec<f64>,
}

impl Default for Grid {
    /// 4 x 5 x 4 = 80 points around the shipped tripod (0.08, 0.06, 0.20), which is one.
    fn default() -> Self {
        Grid {
            a0: vec![0.06, 0.07, 0.08, 0.09],
            b: vec![0.03, 0.04, 0.05, 0.06, 0.07],
            h: vec![0.18, 0.20, 0.22, 0.24],
        }
    }
}

impl Grid {
    /// The points, `a0` outermost, `h` innermost.
    pub fn points(&self) -> Vec<TripodGait> {
        let mut out = Vec::new();
        for &a0 in &self.a0 {
            for &b in &self.b {
                for &h in &self.h {
                    out.push(TripodGait { a0, b, h });
                }
            }
        }
        out
    }

    /// Each axis non-empty, without repeats, and every point a valid gait; the error names the
    /// axis (`a0`, `b` or `h`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, v) in [("a0", &self.a0), ("b", &self.b), ("h", &self.h)] {
            if v.is_empty() {
                return Err(ConfigError::invalid(name, "give at least one value"));
            }
            for (i, x) in v.iter().enumerate() {
                if v[..i].contains(x) {
                    return Err(ConfigError::invalid(name, format!("{x} is listed twice")));
                }
            }
        }
        let shipped = TripodGait::shipped();
        for g in self.points() {
            // Each axis on its own, so the error names the axis of the bad value.
            TripodGait {
                a0: g.a0,
                ..shipped
            }
            .validate()?;
            TripodGait { b: g.b, ..shipped }.validate()?;
            TripodGait { h: g.h, ..shipped }.validate()?;
        }
        Ok(())
    }
}

/// The selection episodes, as `hexcpg evaluate` would build them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Selection {
    /// Evaluation seeds.
    pub seeds: Vec<u64>,
    /// Runs per (seed, terrain, path).
    pub runs: usize,
    /// Terrains.
    pub terrains: Vec<EvalTerrain>,
    /// Evaluation paths.
    pub paths: Vec<usize>,
    /// Robot preset.
    pub robot: String,
    /// Parameter ramp (s).
    pub param_ramp: f64,
    /// Roughness radius (m).
    pub roughness_radius: f64,
    /// Episodes per point (all of them).
    pub episodes: usize,
    /// Of which on the course.
    pub course_episodes: usize,
}

impl Selection {
    /// The course episodes of `seeds` x `runs` x `paths` (evaluation path numbers) for the
    /// robot preset, as `hexcpg evaluate --terrains nonflat` builds them, and their selection.
    pub fn course(
        seeds: &[u64],
        runs: usize,
        paths: &[usize],
        robot: &str,
    ) -> Result<(Vec<EpisodeSpec>, Selection), String> {
        let mut selection = Selection {
            seeds: seeds.to_vec(),
            runs,
            terrains: vec![EvalTerrain::Nonflat],
            paths: paths.to_vec(),
            robot: robot.to_string(),
            param_ramp: crate::eval::DEFAULT_PARAM_RAMP,
            roughness_radius: crate::eval::DEFAULT_ROUGHNESS_RADIUS,
            episodes: 0,
            course_episodes: 0,
        };
        let specs = selection.specs()?;
        selection.episodes = specs.len();
        selection.course_episodes = specs
            .iter()
            .filter(|s| s.terrain == EvalTerrain::Nonflat)
            .count();
        Ok((specs, selection))
    }

    /// Its episodes, rebuilt from its fields (the same specs, bit for bit, on any machine).
    pub fn specs(&self) -> Result<Vec<EpisodeSpec>, String> {
        let model = hexcpg_env::robot::RobotModel::preset(&self.robot)
            .map_err(|e| format!("--robot: {e}"))?;
        let paths = self
            .paths
            .iter()
            .map(|&n| crate::eval::PathSpec::evaluation(n).map_err(|e| format!("--paths: {e}")))
            .collect::<Result<Vec<_>, _>>()?;
        crate::eval::evaluation_episodes(
            &self.seeds,
            &paths,
            &self.terrains,
            self.runs,
            &model,
            self.param_ramp,
            self.roughness_radius,
        )
        .map_err(|e| e.to_string())
    }
}

/// What one point did on a set of episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outcome {
    /// Episodes.
    pub episodes: usize,
    /// Reached the goal.
    pub successes: usize,
    /// Fell.
    pub falls: usize,
    /// Ended by the time limit.
    pub timeouts: usize,
    /// Mean of the episodes' cross-track errors (m).
    pub mean_cross_track_m: f64,
}

impl Outcome {
    fn of(results: &[&EpisodeResult]) -> Outcome {
        let n = results.len();
        Outcome {
            episodes: n,
            successes: results.iter().filter(|r| r.success).count(),
            falls: results.iter().filter(|r| r.fell).count(),
            timeouts: results.iter().filter(|r| r.timed_out).count(),
            mean_cross_track_m: results.iter().map(|r| r.mean_cross_track_m).sum::<f64>()
                / n.max(1) as f64,
        }
    }

    /// The ranking: more successes first, then the lower mean cross-track error.
    pub fn rank_cmp(&self, other: &Outcome) -> Ordering {
        other
            .successes
            .cmp(&self.successes)
            .then(self.mean_cross_track_m.total_cmp(&other.mean_cross_track_m))
    }
}

/// One grid point's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointResult {
    /// The base gait.
    pub gait: TripodGait,
    /// 1 = the winner; finalists first (by their outcome on all episodes), then the rest (by
    /// their screening outcome).
    pub rank: usize,
    /// On the screening episodes (all of them without halving).
    pub screen: Outcome,
    /// On all the selection episodes; `null` for a point screened out.
    pub full: Option<Outcome>,
}

/// How the episodes were spent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    /// Points that went on to all the episodes (all points without halving).
    pub keep: usize,
    /// Screening episodes per point (every [`SCREEN_EVERY`]-th, or all without halving).
    pub screen_episodes: usize,
    /// Whether the grid was screened (more points than `keep`).
    pub halving: bool,
    /// Episodes run in all.
    pub episodes_run: usize,
}

/// `policy/data/tuned_tripod.json`: the tuned tripod and how it was chosen.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneFile {
    /// [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// The chosen base gait: the `tuned-tripod` controller's.
    pub winner: TripodGait,
    /// The winner on all the selection episodes.
    pub winner_outcome: Outcome,
    /// True when the selection has fewer course episodes than the protocol's minimum.
    pub provisional: bool,
    /// Why, when provisional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub provisional_reason: Option<String>,
    /// The command that made the file (every flag that matters).
    pub command: String,
    /// The Pure Pursuit steering gain (m) of every point.
    pub gain: f64,
    /// The grid.
    pub grid: Grid,
    /// The selection episodes.
    pub selection: Selection,
    /// The halving schedule.
    pub schedule: Schedule,
    /// Every point, by rank.
    pub points: Vec<PointResult>,
}

impl TuneFile {
    /// Parses a tune file: the format tag and version, and a valid winner.
    pub fn from_json(text: &str) -> Result<TuneFile, String> {
        let f: TuneFile = serde_json::from_str(text)
            .map_err(|e| format!("not a valid tuned-tripod file: {e}"))?;
        if f.format != FORMAT || f.version != VERSION {
            return Err(format!(
                "not a valid tuned-tripod file: format {:?} version {} (expected {FORMAT:?} version {VERSION})",
                f.format, f.version
            ));
        }
        f.winner
            .validate()
            .map_err(|e| format!("tuned-tripod file: winner.{e}"))?;
        Ok(f)
    }

    /// Reads a tune file.
    pub fn load(path: &Path) -> Result<TuneFile, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        TuneFile::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// JSON with one field a line and one grid point a line (a diff shows what changed), a final
    /// newline.
    pub fn to_json(&self) -> String {
        fn j<T: Serialize + ?Sized>(v: &T) -> String {
            serde_json::to_string(v).expect("serialises")
        }
        let mut fields = vec![
            ("format", j(&self.format)),
            ("version", j(&self.version)),
            ("winner", j(&self.winner)),
            ("winner_outcome", j(&self.winner_outcome)),
            ("provisional", j(&self.provisional)),
        ];
        if let Some(r) = &self.provisional_reason {
            fields.push(("provisional_reason", j(r)));
        }
        let points: Vec<String> = self
            .points
            .iter()
            .map(|p| format!("    {}", j(p)))
            .collect();
        fields.extend([
            ("command", j(&self.command)),
            ("gain", j(&self.gain)),
            ("grid", j(&self.grid)),
            ("selection", j(&self.selection)),
            ("schedule", j(&self.schedule)),
            ("points", format!("[\n{}\n  ]", points.join(",\n"))),
        ]);
        let body: Vec<String> = fields
            .iter()
            .map(|(k, v)| format!("  \"{k}\": {v}"))
            .collect();
        format!("{{\n{}\n}}\n", body.join(",\n"))
    }

    /// One line: the winner and where it came from.
    pub fn describe(&self) -> String {
        let w = &self.winner;
        let mut s = format!(
            "a0 {} m, b {} m, h {} m ({} of {} selection episodes)",
            w.a0, w.b, w.h, self.winner_outcome.successes, self.winner_outcome.episodes
        );
        if let Some(r) = &self.provisional_reason {
            s.push_str(&format!("; PROVISIONAL: {r}"));
        }
        s
    }
}

/// Runs the grid search on `specs` (the selection episodes `selection` describes): see the
/// module doc. `command` is recorded in the file.
pub fn tune(
    grid: &Grid,
    specs: &[EpisodeSpec],
    selection: Selection,
    keep: usize,
    command: String,
    threads: usize,
    progress: &dyn Progress,
) -> Result<TuneFile, String> {
    tune_with_prior(
        grid, specs, selection, keep, command, threads, progress, None,
    )
}

/// [`tune`], taking every point that `prior` (an earlier file of the same selection, keep and
/// steering gain) ran from it instead of running it again: its screening outcome, and its
/// outcome on all the episodes where it was a finalist there. Every episode is deterministic,
/// so the file is the one [`tune`] would write for `grid`, except `schedule.episodes_run`
/// (the episodes this call ran). A point that becomes a finalist here but was screened out in
/// `prior` (possible only where the grids order tied points differently) is run on all the
/// episodes, and its screening outcome must equal the prior's.
#[allow(clippy::too_many_arguments)]
pub fn tune_with_prior(
    grid: &Grid,
    specs: &[EpisodeSpec],
    selection: Selection,
    keep: usize,
    command: String,
    threads: usize,
    progress: &dyn Progress,
    prior: Option<&TuneFile>,
) -> Result<TuneFile, String> {
    grid.validate().map_err(|e| e.to_string())?;
    if specs.is_empty() || keep == 0 {
        return Err("tune-tripod needs at least one episode and keep >= 1".into());
    }
    let points = grid.points();
    let halving = points.len() > keep;
    let (screen, rest): (Vec<usize>, Vec<usize>) =
        (0..specs.len()).partition(|i| !halving || i % SCREEN_EVERY == 0);
    let keep = keep.min(points.len());
    // The prior's outcomes by gait, once it is known to be of the same episodes and schedule.
    let known: Vec<Option<(Outcome, Option<Outcome>)>> = match prior {
        None => vec![None; points.len()],
        Some(f) => {
            if f.selection != selection {
                return Err("--prior: the file's selection episodes differ from these".into());
            }
            if f.gain != TRIPOD_STEERING_GAIN {
                return Err(format!(
                    "--prior: the file's steering gain {} is not {TRIPOD_STEERING_GAIN}",
                    f.gain
                ));
            }
            if f.schedule.halving != halving
                || f.schedule.keep != keep
                || f.schedule.screen_episodes != screen.len()
            {
                return Err(format!(
                    "--prior: the file's schedule (keep {}, halving {}) differs from this run's (keep {keep}, halving {halving})",
                    f.schedule.keep, f.schedule.halving
                ));
            }
            points
                .iter()
                .map(|g| {
                    f.points
                        .iter()
                        .find(|p| p.gait == *g)
                        .map(|p| (p.screen, p.full))
                })
                .collect()
        }
    };
    let new: Vec<usize> = (0..points.len()).filter(|&p| known[p].is_none()).collect();
    progress.start("tune-tripod", (new.len() * screen.len()) as u64, "episodes");
    let pool = thread_pool(threads)?;
    let run = |episodes: &[usize], pts: &[usize]| -> Result<Vec<Vec<EpisodeResult>>, String> {
        let jobs: Vec<(usize, usize)> = pts
            .iter()
            .flat_map(|&p| episodes.iter().map(move |&e| (e, p)))
            .collect();
        let flat = run_jobs(
            specs,
            &jobs,
            |&p| Box::new(TripodController::tuned(points[p])),
            &pool,
            progress,
        )?;
        Ok(flat
            .chunks(episodes.len().max(1))
            .map(|c| c.to_vec())
            .collect())
    };
    let mut episodes_run = new.len() * screen.len();
    let mut screened: Vec<Option<Vec<EpisodeResult>>> = vec![None; points.len()];
    for (k, r) in run(&screen, &new)?.into_iter().enumerate() {
        screened[new[k]] = Some(r);
    }
    let screen_outcomes: Vec<Outcome> = (0..points.len())
        .map(|p| match (&screened[p], &known[p]) {
            (Some(r), _) => Outcome::of(&r.iter().collect::<Vec<_>>()),
            (None, Some((o, _))) => *o,
            (None, None) => unreachable!("every point is run or known"),
        })
        .collect();
    let all: Vec<usize> = (0..points.len()).collect();
    let mut order = all.clone();
    order.sort_by(|&a, &b| screen_outcomes[a].rank_cmp(&screen_outcomes[b]));
    let finalists: Vec<usize> = order[..keep].to_vec();
    let mut full: Vec<Option<Outcome>> = vec![None; points.len()];
    // Finalists with a full outcome in the prior keep it; the others run the rest of the
    // episodes (and, for a prior point screened out there, the screening again).
    let reuse = |p: usize| known[p].and_then(|(_, f)| f);
    let (done, todo): (Vec<usize>, Vec<usize>) =
        finalists.iter().partition(|&&p| reuse(p).is_some());
    for &p in &done {
        full[p] = reuse(p);
    }
    let (fresh, rerun): (Vec<usize>, Vec<usize>) =
        todo.iter().partition(|&&p| screened[p].is_some());
    let more_eps = if rest.is_empty() {
        0
    } else {
        fresh.len() * rest.len()
    };
    let again_eps = rerun.len() * specs.len();
    progress.finish();
    progress.start(
        "tune-tripod (finalists)",
        (more_eps + again_eps) as u64,
        "episodes",
    );
    let more = if rest.is_empty() || fresh.is_empty() {
        vec![Vec::new(); fresh.len()]
    } else {
        run(&rest, &fresh)?
    };
    for (k, &p) in fresh.iter().enumerate() {
        let both: Vec<&EpisodeResult> = screened[p]
            .as_ref()
            .expect("run")
            .iter()
            .chain(&more[k])
            .collect();
        full[p] = Some(Outcome::of(&both));
    }
    if !rerun.is_empty() {
        let every: Vec<usize> = (0..specs.len()).collect();
        for (k, r) in run(&every, &rerun)?.into_iter().enumerate() {
            let p = rerun[k];
            let s: Vec<&EpisodeResult> = screen.iter().map(|&i| &r[i]).collect();
            if Outcome::of(&s) != screen_outcomes[p] {
                return Err(format!(
                    "--prior: point {:?} screens differently here than in the file: not the same episodes",
                    points[p]
                ));
            }
            full[p] = Some(Outcome::of(&r.iter().collect::<Vec<_>>()));
        }
    }
    episodes_run += more_eps + again_eps;
    progress.finish();
    let mut ranked = finalists.clone();
    ranked.sort_by(|&a, &b| full[a].unwrap().rank_cmp(&full[b].unwrap()));
    ranked.extend(order[keep..].iter().copied());
    let winner = ranked[0];
    let course = selection.course_episodes;
    let provisional_reason = (course < MIN_SELECTION_COURSE_EPISODES).then(|| {
        format!(
            "chosen on {course} course episodes, fewer than the protocol's {MIN_SELECTION_COURSE_EPISODES} (docs/protocol.md); rerun `hexcpg tune-tripod --out policy/data/tuned_tripod.json` (its defaults)"
        )
    });
    Ok(TuneFile {
        format: FORMAT.into(),
        version: VERSION,
        winner: points[winner],
        winner_outcome: full[winner].unwrap(),
        provisional: provisional_reason.is_some(),
        provisional_reason,
        command,
        gain: TRIPOD_STEERING_GAIN,
        grid: grid.clone(),
        selection,
        schedule: Schedule {
            keep,
            screen_episodes: screen.len(),
            halving,
            episodes_run,
        },
        points: ranked
            .iter()
            .enumerate()
            .map(|(i, &p)| PointResult {
                gait: points[p],
                rank: i + 1,
                screen: screen_outcomes[p],
                full: full[p],
            })
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{evaluation_episodes, PathSpec, DEFAULT_PARAM_RAMP};
    use crate::progress::Silent;
    use hexcpg_env::robot::RobotModel;

    fn selection(specs: &[EpisodeSpec]) -> Selection {
        Selection {
            seeds: vec![1],
            runs: 2,
            terrains: vec![EvalTerrain::Nonflat],
            paths: vec![0],
            robot: "standard".into(),
            param_ramp: DEFAULT_PARAM_RAMP,
            roughness_radius: 1.0,
            episodes: specs.len(),
            course_episodes: specs.len(),
        }
    }

    #[test]
    fn grid_points_and_validation() {
        let g = Grid::default();
        let pts = g.points();
        assert_eq!(pts.len(), 80);
        assert!(pts.contains(&TripodGait::shipped()));
        assert_eq!(
            pts[1],
            TripodGait {
                a0: 0.06,
                b: 0.03,
                h: 0.20
            }
        );
        g.validate().unwrap();
        let bad = Grid {
            b: vec![0.04, 0.5],
            ..g.clone()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("b = 0.5"));
        let twice = Grid {
            h: vec![0.2, 0.2],
            ..g.clone()
        };
        assert!(twice
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("h: 0.2 is listed twice"));
        let empty = Grid { a0: vec![], ..g };
        assert!(empty.validate().unwrap_err().to_string().starts_with("a0:"));
    }

    /// 8 course episodes on a short path (seed 1).
    fn short_episodes() -> Vec<EpisodeSpec> {
        let path =
            PathSpec::from_json(r#"{"waypoints": [[0,0],[1.2,0],[2.0,0.4]]}"#, "short").unwrap();
        evaluation_episodes(
            &[1],
            &[path],
            &[EvalTerrain::Nonflat],
            8,
            &RobotModel::standard(),
            DEFAULT_PARAM_RAMP,
            1.0,
        )
        .unwrap()
    }

    /// A grid extended from an earlier file (`--prior`) gives the file the whole grid's run
    /// gives, but for the count of episodes run; a prior of other episodes is refused.
    #[test]
    fn a_prior_file_gives_the_whole_grids_result() {
        let specs = short_episodes();
        let whole = Grid {
            a0: vec![0.08, 0.10],
            b: vec![0.02, 0.06],
            h: vec![0.18, 0.20],
        };
        let part = Grid {
            h: vec![0.20],
            ..whole.clone()
        };
        let go = |g: &Grid, prior: Option<&TuneFile>| {
            tune_with_prior(
                g,
                &specs,
                selection(&specs),
                2,
                "cmd".into(),
                2,
                &Silent,
                prior,
            )
            .unwrap()
        };
        let full = go(&whole, None);
        let earlier = go(&part, None);
        let extended = go(&whole, Some(&earlier));
        assert_eq!(extended.points, full.points);
        assert_eq!(extended.winner, full.winner);
        assert_eq!(extended.winner_outcome, full.winner_outcome);
        assert!(extended.schedule.episodes_run < full.schedule.episodes_run);
        let mut other = earlier.clone();
        other.selection.runs = 9;
        let e = tune_with_prior(
            &whole,
            &specs,
            selection(&specs),
            2,
            "cmd".into(),
            1,
            &Silent,
            Some(&other),
        )
        .unwrap_err();
        assert!(e.contains("--prior") && e.contains("selection"), "{e}");
    }

    /// A tiny search on a short path: halving screens on every fourth episode, the finalists run
    /// all of them, the ranking holds, the file round-trips and does not depend on threads.
    #[test]
    fn a_tiny_search_ranks_screens_and_round_trips() {
        let specs = short_episodes();
        let grid = Grid {
            a0: vec![0.08],
            b: vec![0.02, 0.06],
            h: vec![0.20, 0.24],
        };
        let f = tune(
            &grid,
            &specs,
            selection(&specs),
            2,
            "cmd".into(),
            2,
            &Silent,
        )
        .unwrap();
        assert!(f.schedule.halving);
        assert_eq!(f.schedule.screen_episodes, 2);
        assert_eq!(f.schedule.episodes_run, 4 * 2 + 2 * 6);
        assert_eq!(f.points.len(), 4);
        assert_eq!(
            f.points.iter().map(|p| p.rank).collect::<Vec<_>>(),
            vec![1, 2, 3, 4]
        );
        let finalists: Vec<_> = f.points.iter().filter(|p| p.full.is_some()).collect();
        assert_eq!(finalists.len(), 2);
        assert!(f.points[..2].iter().all(|p| p.full.unwrap().episodes == 8));
        assert!(f.points[2..]
            .iter()
            .all(|p| p.full.is_none() && p.screen.episodes == 2));
        assert!(
            f.points[0]
                .full
                .unwrap()
                .rank_cmp(&f.points[1].full.unwrap())
                != Ordering::Greater
        );
        assert_eq!(f.winner, f.points[0].gait);
        assert_eq!(f.winner_outcome, f.points[0].full.unwrap());
        for p in &f.points {
            let o = p.full.unwrap_or(p.screen);
            assert_eq!(o.successes + o.falls + o.timeouts, o.episodes);
        }
        assert!(f.provisional && f.provisional_reason.as_ref().unwrap().contains("600"));
        assert_eq!(TuneFile::from_json(&f.to_json()).unwrap(), f);
        let one = tune(
            &grid,
            &specs,
            selection(&specs),
            2,
            "cmd".into(),
            1,
            &Silent,
        )
        .unwrap();
        assert_eq!(one.to_json(), f.to_json());
        // keep >= points: no screening, every point on every episode.
        let all = tune(
            &grid,
            &specs,
            selection(&specs),
            4,
            "cmd".into(),
            2,
            &Silent,
        )
        .unwrap();
        assert!(!all.schedule.halving && all.points.iter().all(|p| p.full.unwrap().episodes == 8));
        assert_eq!(all.schedule.episodes_run, 32);
    }

    #[test]
    fn bad_files_are_refused() {
        assert!(TuneFile::from_json("{}")
            .unwrap_err()
            .contains("not a valid tuned-tripod file"));
        let text = crate::defaults::TUNED_TRIPOD_JSON;
        let v: serde_json::Value = serde_json::from_str(text).unwrap();
        let mut bad = v.clone();
        bad["winner"]["b"] = serde_json::json!(0.5);
        let e = TuneFile::from_json(&bad.to_string()).unwrap_err();
        assert!(e.contains("winner.b = 0.5"), "{e}");
        let mut bad = v;
        bad["format"] = serde_json::json!("other");
        assert!(TuneFile::from_json(&bad.to_string()).is_err());
    }
}
