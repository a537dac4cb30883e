//! The evaluation report as text: the paper's Tables I-III beside this run's figures, the
//! falls and time-outs per row, the comparisons with the paper and with the tripod, and the
//! protocol's per-terrain totals and paired comparisons (docs/protocol.md section 4); and the
//! `--json` summary.

use serde::{Deserialize, Serialize};

use super::{EpisodeResult, EvalReport, EvalTerrain, Row};
use crate::eval::stats::{self, Estimate};

/// Runs per (terrain, path) of the paper's experiment: its success counts are out of 10, scaled
/// to an evaluation's own runs for the "cell met" rule.
pub const PAPER_RUNS: usize = 10;

/// Paper's Table I (average cross-track error, all runs, m): flat, then non-flat, paths 1-3.
pub const PAPER_ALL: [[f64; 3]; 2] = [[0.35, 0.45, 0.49], [0.81, 0.66, 0.58]];
/// Paper's Table II (worst run removed).
pub const PAPER_WORST_REMOVED: [[f64; 3]; 2] = [[0.34, 0.44, 0.47], [0.61, 0.59, 0.52]];
/// Paper's Table III (successful runs only): error (None = no success) and successes of 10.
pub const PAPER_SUCCESS: [[(Option<f64>, usize); 3]; 2] = [
    [(Some(0.35), 10), (Some(0.45), 10), (Some(0.49), 10)],
    [(Some(0.59), 5), (Some(0.37), 1), (None, 0)],
];

/// The paper's figures for one (terrain, path), beside this evaluation's PGM row, and whether
/// the paper's cell is met: the PGM's mean cross-track error at most the paper's (Table I), and
/// its successes at least the paper's scaled to this run count (every run on flat ground).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperCell {
    /// Terrain.
    pub terrain: EvalTerrain,
    /// Evaluation path, 1-3.
    pub path: usize,
    /// The paper's Table I error (m), all runs.
    pub paper_all_m: f64,
    /// The paper's Table II error (m), worst run removed.
    pub paper_worst_removed_m: f64,
    /// The paper's Table III error (m), successful runs only (`None`: no success).
    pub paper_success_m: Option<f64>,
    /// The paper's successes out of its [`PAPER_RUNS`].
    pub paper_successes: usize,
    /// The paper's runs per cell ([`PAPER_RUNS`]).
    pub paper_runs: usize,
    /// This evaluation's PGM: mean cross-track error (m), successes and runs (`None` without a
    /// PGM row for the cell).
    pub error_m: Option<f64>,
    /// Successes of the PGM.
    pub successes: Option<usize>,
    /// Runs of the PGM.
    pub runs: Option<usize>,
    /// Successes the cell requires at this run count.
    pub required_successes: Option<usize>,
    /// Error at most the paper's.
    pub error_met: Option<bool>,
    /// Successes at least the required.
    pub successes_met: Option<bool>,
}

/// One controller on one terrain, over every path and run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Total {
    /// Terrain.
    pub terrain: EvalTerrain,
    /// Controller name.
    pub controller: String,
    /// Episodes.
    pub episodes: usize,
    /// Episodes that reached the goal.
    pub successes: usize,
    /// Wilson 95 % interval of the success proportion.
    pub success_ci95: [f64; 2],
    /// Episodes that fell.
    pub falls: usize,
    /// Episodes the time limit ended.
    pub timeouts: usize,
    /// Mean of the episodes' cross-track errors (m).
    pub mean_cross_track_m: f64,
}

/// Two controllers on the same episodes of one terrain (docs/protocol.md section 4); each
/// pair `[first, second]` of values in that order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// Terrain.
    pub terrain: EvalTerrain,
    /// The first controller (the PGM when present).
    pub first: String,
    /// The second.
    pub second: String,
    /// Episodes both ran (paired by episode seed).
    pub episodes: usize,
    /// Successes of each.
    pub successes: [usize; 2],
    /// Wilson 95 % interval of each success proportion.
    pub success_ci95: [[f64; 2]; 2],
    /// Falls of each.
    pub falls: [usize; 2],
    /// Time-outs of each.
    pub timeouts: [usize; 2],
    /// `b`: episodes only the first reached the goal in.
    pub first_only: usize,
    /// `c`: episodes only the second reached the goal in.
    pub second_only: usize,
    /// McNemar's exact two-sided p on `b`, `c` (the protocol's decision).
    pub mcnemar_p: f64,
    /// Its mid-p (reported, decides nothing).
    pub mcnemar_mid_p: f64,
    /// Mean cross-track error of each (m).
    pub mean_cross_track_m: [f64; 2],
    /// Mean of the per-episode differences first - second (m), paired 95 % t interval.
    pub cross_track_difference_m: Estimate,
    /// Ratio of the means first / second, 95 % delta-method interval.
    pub cross_track_ratio: Estimate,
}

impl EvalReport {
    /// The `--json` object: settings, time limits, the rows, the per-terrain totals and the
    /// paired comparisons (no per-episode data).
    pub fn summary_json(&self) -> serde_json::Value {
        serde_json::json!({
            "settings": self.settings,
            "time_limits_s": self.time_limits_s,
            "results": self.results,
            "totals": self.totals(),
            "comparisons": self.comparisons(),
            "paper_cells": self.paper_cells(),
        })
    }

    /// The paper's cells (paths 1-3 of each terrain evaluated) beside the PGM's rows: the one
    /// computation of the "cell met" rule, which the text report and `scripts/results_md.py`
    /// (through `--json`'s `paper_cells`) both show.
    pub fn paper_cells(&self) -> Vec<PaperCell> {
        let mut out = Vec::new();
        for t in self.terrains() {
            let k = t.index();
            let mut paths: Vec<usize> = self
                .results
                .iter()
                .filter(|r| r.terrain == t)
                .map(|r| r.path)
                .collect();
            paths.dedup();
            for p in paths.into_iter().filter(|p| (1..=3).contains(p)) {
                let i = p - 1;
                let (paper_success_m, paper_successes) = PAPER_SUCCESS[k][i];
                let row = self.row(t, p, "pgm");
                let required = row.map(|r| {
                    if t == EvalTerrain::Flat {
                        r.runs
                    } else {
                        (paper_successes as f64 * r.runs as f64 / PAPER_RUNS as f64).ceil() as usize
                    }
                });
                out.push(PaperCell {
                    terrain: t,
                    path: p,
                    paper_all_m: PAPER_ALL[k][i],
                    paper_worst_removed_m: PAPER_WORST_REMOVED[k][i],
                    paper_success_m,
                    paper_successes,
                    paper_runs: PAPER_RUNS,
                    error_m: row.map(|r| r.mean_cross_track_m),
                    successes: row.map(|r| r.successes),
                    runs: row.map(|r| r.runs),
                    required_successes: required,
                    error_met: row.map(|r| r.mean_cross_track_m <= PAPER_ALL[k][i]),
                    successes_met: row.zip(required).map(|(r, n)| r.successes >= n),
                });
            }
        }
        out
    }

    fn terrains(&self) -> Vec<EvalTerrain> {
        let mut out = Vec::new();
        for e in &self.episodes {
            if !out.contains(&e.terrain) {
                out.push(e.terrain);
            }
        }
        out
    }

    fn episodes_of(&self, t: EvalTerrain, c: &str) -> Vec<&EpisodeResult> {
        self.episodes
            .iter()
            .filter(|e| e.terrain == t && e.controller == c)
            .collect()
    }

    /// Per terrain and controller (table order), over every path and run.
    pub fn totals(&self) -> Vec<Total> {
        let mut out = Vec::new();
        for t in self.terrains() {
            for c in &self.settings.controllers {
                let eps = self.outcomes_of(t, c.name());
                if !eps.is_empty() {
                    out.push(total(t, c.name(), &eps));
                }
            }
        }
        out
    }

    fn outcomes_of(&self, t: EvalTerrain, c: &str) -> Vec<Outcome> {
        self.episodes_of(t, c)
            .into_iter()
            .map(Outcome::from)
            .collect()
    }

    /// Per terrain, the first controller (the PGM when present, else the first listed)
    /// against each other one, on the episodes both ran.
    pub fn comparisons(&self) -> Vec<Comparison> {
        let names: Vec<&str> = self.settings.controllers.iter().map(|c| c.name()).collect();
        let Some(&first) = names.iter().find(|&&c| c == "pgm").or(names.first()) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for t in self.terrains() {
            let a = self.outcomes_of(t, first);
            for &second in names.iter().filter(|&&c| c != first) {
                let pairs = pair(&a, &self.outcomes_of(t, second));
                if !pairs.is_empty() {
                    out.push(compare(t, first, second, &pairs));
                }
            }
        }
        out
    }

    fn row(&self, t: EvalTerrain, p: usize, c: &str) -> Option<&Row> {
        self.results
            .iter()
            .find(|r| r.terrain == t && r.path == p && r.controller == c)
    }

    /// Tables I, II, III in the paper's layout (paper's figures in brackets on the PGM rows),
    /// the falls and time-outs per row, a "where it stands" block and a "PGM vs tripod" block
    /// on the non-flat course, then the per-terrain totals and paired comparisons.
    pub fn tables(&self) -> String {
        let layout = self.table_layout();
        let mut out = String::new();
        for table in PaperTable::ALL {
            out.push_str(&self.paper_table_text(&layout, table));
        }
        out.push_str(&self.falls_text());
        if layout.controllers.contains(&"pgm") {
            out.push_str(&self.where_it_stands_text(&layout));
        }
        if layout.controllers.contains(&"pgm")
            && layout.controllers.contains(&"tripod")
            && layout.terrains.contains(&EvalTerrain::Nonflat)
        {
            out.push_str(&self.pgm_vs_tripod_text(&layout));
        }
        out.push_str(&self.protocol_text());
        out
    }

    /// The paths (index and name), terrains and controller names of the rows, in the order
    /// the tables show them.
    fn table_layout(&self) -> TableLayout<'_> {
        let mut paths: Vec<(usize, String)> = Vec::new();
        let mut terrains: Vec<EvalTerrain> = Vec::new();
        for r in &self.results {
            if !paths.iter().any(|(p, _)| *p == r.path) {
                paths.push((r.path, r.path_name.clone()));
            }
            if !terrains.contains(&r.terrain) {
                terrains.push(r.terrain);
            }
        }
        let controllers = self.settings.controllers.iter().map(|c| c.name()).collect();
        TableLayout {
            paths,
            terrains,
            controllers,
        }
    }

    /// One of Tables I-III: its title and column header, then a line per (terrain,
    /// controller) with a cell per path.
    fn paper_table_text(&self, layout: &TableLayout, table: PaperTable) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let _ = writeln!(out, "\n{}", table.title());
        let _ = write!(out, "{:<10}{:<9}", "terrain", "ctrl");
        for (_, n) in &layout.paths {
            let _ = write!(out, "{:>24}", format!("path {n}"));
        }
        let _ = writeln!(out);
        for &t in &layout.terrains {
            for c in &layout.controllers {
                let label = format!("{:<10}{:<9}", terrain_name(t), c);
                // A name longer than the column (tuned-tripod) borrows from the first
                // cell, so the columns stay aligned.
                let mut width = 24 - (label.len() - 19);
                out.push_str(&label);
                for (p, _) in &layout.paths {
                    let cell = self.paper_table_cell(table, t, *p, c);
                    let _ = write!(out, "{cell:>width$}");
                    width = 24;
                }
                let _ = writeln!(out);
            }
        }
        out
    }

    /// One cell of `table`: the row's figure ("-" without a row), followed on a PGM row of
    /// paths 1-3 by the paper's figure in brackets.
    fn paper_table_cell(&self, table: PaperTable, t: EvalTerrain, p: usize, c: &str) -> String {
        let Some(r) = self.row(t, p, c) else {
            return "-".to_string();
        };
        let own = table.own_figure(r);
        let paper = match ((1..=3).contains(&p), c == "pgm") {
            (true, true) => table.paper_figure(t.index(), p - 1),
            _ => String::new(),
        };
        format!("{own}{paper}")
    }

    /// The "falls / time-outs per row" block: successes, falls, time-outs and the mean time
    /// to goal of every row.
    fn falls_text(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let _ = writeln!(out, "\nfalls / time-outs per row:");
        for r in &self.results {
            let _ = writeln!(
                out,
                "  {:<8} path {:<3} {:<7} {:>2}/{} successes, {} falls, {} time-outs, mean time to goal {}",
                terrain_name(r.terrain),
                r.path_name,
                r.controller,
                r.successes,
                r.runs,
                r.falls,
                r.timeouts,
                r.mean_time_to_goal_s
                    .map(|t| format!("{t:.1} s"))
                    .unwrap_or_else(|| "n/a".into())
            );
        }
        out
    }

    /// The "where it stands" block: each paper cell's PGM error and successes against the
    /// paper's (the [`EvalReport::paper_cells`] rule), for a report with a PGM row.
    fn where_it_stands_text(&self, layout: &TableLayout) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let _ = writeln!(out, "\nWhere it stands (PGM vs the paper's PGM):");
        let cells = self.paper_cells();
        for &t in &layout.terrains {
            for (p, n) in &layout.paths {
                let Some(c) = cells.iter().find(|c| c.terrain == t && c.path == *p) else {
                    continue;
                };
                let (Some(err), Some(ok), Some(need), Some(succ_ok)) = (
                    c.error_m,
                    c.error_met,
                    c.required_successes,
                    c.successes_met,
                ) else {
                    continue;
                };
                let _ = writeln!(
                    out,
                    "  {:<8} path {n}: error {:.2} m vs paper {:.2} m ({}), successes {}/{} vs required {} ({})",
                    terrain_name(t),
                    err,
                    c.paper_all_m,
                    if ok { "at most the paper's" } else { "WORSE than the paper's" },
                    c.successes.unwrap_or(0),
                    c.runs.unwrap_or(0),
                    need,
                    if succ_ok { "met" } else { "NOT met" }
                );
            }
        }
        out
    }

    /// The "PGM vs tripod on the non-flat course" block: per path the two rows' successes and
    /// cross-track errors, then over all paths with the verdict.
    fn pgm_vs_tripod_text(&self, layout: &TableLayout) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let _ = writeln!(out, "\nPGM vs tripod on the non-flat course:");
        let (mut sp, mut st, mut ep, mut et, mut n) = (0, 0, 0.0, 0.0, 0);
        for (p, name) in &layout.paths {
            let (Some(a), Some(b)) = (
                self.row(EvalTerrain::Nonflat, *p, "pgm"),
                self.row(EvalTerrain::Nonflat, *p, "tripod"),
            ) else {
                continue;
            };
            sp += a.successes;
            st += b.successes;
            ep += a.mean_cross_track_m;
            et += b.mean_cross_track_m;
            n += 1;
            let _ = writeln!(
                out,
                "  path {name}: successes {} vs {} ({:+}), cross-track {:.2} vs {:.2} m ({:+.2} m, {:+.0} %)",
                a.successes,
                b.successes,
                a.successes as i64 - b.successes as i64,
                a.mean_cross_track_m,
                b.mean_cross_track_m,
                a.mean_cross_track_m - b.mean_cross_track_m,
                100.0 * (a.mean_cross_track_m - b.mean_cross_track_m) / b.mean_cross_track_m
            );
        }
        if n > 0 {
            let _ = writeln!(
                out,
                "  all paths: successes {sp} vs {st} ({:+}), mean cross-track {:.2} vs {:.2} m ({:+.0} %): {}",
                sp as i64 - st as i64,
                ep / n as f64,
                et / n as f64,
                100.0 * (ep - et) / et,
                pgm_vs_tripod_verdict(sp, st, ep, et)
            );
        }
        out
    }

    /// The per-terrain totals and the paired comparisons as text.
    fn protocol_text(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
        let pct = |x: f64| format!("{:.1} %", 100.0 * x);
        let _ = writeln!(
            out,
            "\nPer terrain, every path and run (success rate with its Wilson 95 % interval):"
        );
        for r in self.totals() {
            let _ = writeln!(
                out,
                "  {:<8} {:<12} {:>4}/{} successes ({}, Wilson {}-{}), {} falls, {} time-outs, cross-track {:.3} m",
                terrain_name(r.terrain),
                r.controller,
                r.successes,
                r.episodes,
                pct(r.successes as f64 / r.episodes as f64),
                pct(r.success_ci95[0]),
                pct(r.success_ci95[1]),
                r.falls,
                r.timeouts,
                r.mean_cross_track_m
            );
        }
        let cmp = self.comparisons();
        if cmp.is_empty() {
            return out;
        }
        let _ = writeln!(
            out,
            "\nPaired on the same episodes (docs/protocol.md): b = only the first reached the goal, c = only the second; McNemar exact two-sided p (mid-p); cross-track first - second with its 95 % t interval, and first / second:"
        );
        for c in &cmp {
            let d = &c.cross_track_difference_m;
            let r = &c.cross_track_ratio;
            let _ = writeln!(
                out,
                "  {:<8} {} vs {}: successes {} vs {} of {} ({:+}), b {} c {}, p {:.4} (mid-p {:.4}); cross-track {:.3} vs {:.3} m, {:+.3} m {}, ratio {:.2} {}",
                terrain_name(c.terrain),
                c.first,
                c.second,
                c.successes[0],
                c.successes[1],
                c.episodes,
                c.successes[0] as i64 - c.successes[1] as i64,
                c.first_only,
                c.second_only,
                c.mcnemar_p,
                c.mcnemar_mid_p,
                c.mean_cross_track_m[0],
                c.mean_cross_track_m[1],
                d.value,
                interval_text(d.ci95, |x| format!("{x:+.3}")),
                r.value,
                interval_text(r.ci95, |x| format!("{x:.2}"))
            );
        }
        out
    }
}

/// A 95 % interval as `[lo, hi]`; one that cannot be computed (a single episode: the JSON's
/// `null`) as `[no interval: too few episodes]`, never `[NaN, NaN]`.
fn interval_text(ci: [f64; 2], f: impl Fn(f64) -> String) -> String {
    if ci[0].is_finite() && ci[1].is_finite() {
        format!("[{}, {}]", f(ci[0]), f(ci[1]))
    } else {
        "[no interval: too few episodes]".to_string()
    }
}

/// The rows' paths (index and name), terrains and controller names in table order: the
/// columns and lines of Tables I-III and the order of the blocks after them.
struct TableLayout<'a> {
    /// Path index and name, in the order of first appearance in the rows.
    paths: Vec<(usize, String)>,
    /// Terrains, in the order of first appearance in the rows.
    terrains: Vec<EvalTerrain>,
    /// Controller names, in the settings' order.
    controllers: Vec<&'a str>,
}

/// One of the paper's Tables I-III.
#[derive(Debug, Clone, Copy)]
enum PaperTable {
    /// Table I: all runs.
    All,
    /// Table II: worst run removed.
    WorstRemoved,
    /// Table III: successful runs only, with the successes.
    Success,
}

impl PaperTable {
    /// The three tables in the report's order.
    const ALL: [PaperTable; 3] = [
        PaperTable::All,
        PaperTable::WorstRemoved,
        PaperTable::Success,
    ];

    /// The table's title line.
    fn title(self) -> &'static str {
        match self {
            PaperTable::All => "Table I: average cross-track error (m), all runs [paper]",
            PaperTable::WorstRemoved => {
                "Table II: average cross-track error (m), worst run removed [paper]"
            }
            PaperTable::Success => {
                "Table III: average cross-track error (m), successful runs only (successes) [paper]"
            }
        }
    }

    /// This evaluation's figure for row `r`.
    fn own_figure(self, r: &Row) -> String {
        match self {
            PaperTable::All => format!("{:.2}", r.mean_cross_track_m),
            PaperTable::WorstRemoved => format!("{:.2}", r.mean_cross_track_worst_removed_m),
            PaperTable::Success => match r.mean_cross_track_success_m {
                Some(v) => format!("{v:.2} ({})", r.successes),
                None => format!("n/a ({})", r.successes),
            },
        }
    }

    /// The paper's figure in brackets for terrain index `k` and path index `i` (0-2).
    fn paper_figure(self, k: usize, i: usize) -> String {
        match self {
            PaperTable::All => format!(" [{:.2}]", PAPER_ALL[k][i]),
            PaperTable::WorstRemoved => format!(" [{:.2}]", PAPER_WORST_REMOVED[k][i]),
            PaperTable::Success => match PAPER_SUCCESS[k][i] {
                (Some(v), n) => format!(" [{v:.2} ({n})]"),
                (None, n) => format!(" [n/a ({n})]"),
            },
        }
    }
}

/// A terrain's name in the text report: "flat" or "non-flat".
fn terrain_name(t: EvalTerrain) -> &'static str {
    if t == EvalTerrain::Flat {
        "flat"
    } else {
        "non-flat"
    }
}

/// The verdict of "PGM vs tripod" from the summed successes (`sp` PGM, `st` tripod) and the
/// summed mean cross-track errors (`ep`, `et`): more successes win, then the lower error.
fn pgm_vs_tripod_verdict(sp: usize, st: usize, ep: f64, et: f64) -> &'static str {
    if sp > st || (sp == st && ep < et) {
        "the PGM beats the tripod"
    } else if sp == st && ep == et {
        "a tie"
    } else {
        "the PGM does NOT beat the tripod"
    }
}

/// What the totals and the paired comparisons read of one episode: an [`EpisodeResult`]'s
/// outcome, or an episode of a controller run outside `hexcpg evaluate` in the same terms
/// (`scripts/benchmark.py`'s RL policies, through `_core.compare_episodes`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Path index.
    pub path: usize,
    /// The episode's seed: with the path, what pairs two controllers' episodes.
    pub episode_seed: u64,
    /// Reached the goal.
    pub success: bool,
    /// Fell (a fall ends the episode).
    pub fell: bool,
    /// Mean cross-track error (m).
    pub mean_cross_track_m: f64,
}

/// Whether an episode that did or did not reach the goal (`success`) and fall (`fell`) was
/// ended by the time limit: neither.
pub fn timed_out(success: bool, fell: bool) -> bool {
    !success && !fell
}

impl Outcome {
    /// Neither reached the goal nor fell: the time limit ended it ([`timed_out`]).
    pub fn timed_out(&self) -> bool {
        timed_out(self.success, self.fell)
    }
}

impl From<&EpisodeResult> for Outcome {
    fn from(e: &EpisodeResult) -> Outcome {
        Outcome {
            path: e.path,
            episode_seed: e.episode_seed,
            success: e.success,
            fell: e.fell,
            mean_cross_track_m: e.mean_cross_track_m,
        }
    }
}

/// One controller's totals over `eps` on terrain `t`: successes with their Wilson 95 %
/// interval, falls, time-outs, mean cross-track error. `eps` must not be empty.
pub fn total(t: EvalTerrain, controller: &str, eps: &[Outcome]) -> Total {
    let successes = eps.iter().filter(|e| e.success).count();
    Total {
        terrain: t,
        controller: controller.to_string(),
        episodes: eps.len(),
        successes,
        success_ci95: stats::wilson(successes, eps.len(), stats::Z95),
        falls: eps.iter().filter(|e| e.fell).count(),
        timeouts: eps.iter().filter(|e| e.timed_out()).count(),
        mean_cross_track_m: eps.iter().map(|e| e.mean_cross_track_m).sum::<f64>()
            / eps.len() as f64,
    }
}

/// The episodes of `a` that `b` also ran (same path and episode seed), in `a`'s order, each
/// with `b`'s.
pub fn pair(a: &[Outcome], b: &[Outcome]) -> Vec<(Outcome, Outcome)> {
    a.iter()
        .filter_map(|x| {
            b.iter()
                .find(|y| y.path == x.path && y.episode_seed == x.episode_seed)
                .map(|y| (*x, *y))
        })
        .collect()
}

/// The comparison of two controllers' paired episodes `(first's, second's)` on terrain `t`
/// (docs/protocol.md section 4): `b` = only the first succeeded, `c` = only the second,
/// McNemar's exact test, and every difference first - second.
pub fn compare(
    t: EvalTerrain,
    first: &str,
    second: &str,
    pairs: &[(Outcome, Outcome)],
) -> Comparison {
    let n = pairs.len();
    let count = |f: &dyn Fn(&Outcome) -> bool| {
        [
            pairs.iter().filter(|(a, _)| f(a)).count(),
            pairs.iter().filter(|(_, b)| f(b)).count(),
        ]
    };
    let successes = count(&|e| e.success);
    let first_only = pairs
        .iter()
        .filter(|(a, b)| a.success && !b.success)
        .count();
    let second_only = pairs
        .iter()
        .filter(|(a, b)| !a.success && b.success)
        .count();
    let m = stats::mcnemar(first_only as u64, second_only as u64);
    let ea: Vec<f64> = pairs.iter().map(|(a, _)| a.mean_cross_track_m).collect();
    let eb: Vec<f64> = pairs.iter().map(|(_, b)| b.mean_cross_track_m).collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    Comparison {
        terrain: t,
        first: first.to_string(),
        second: second.to_string(),
        episodes: n,
        successes,
        success_ci95: successes.map(|s| stats::wilson(s, n, stats::Z95)),
        falls: count(&|e| e.fell),
        timeouts: count(&|e| e.timed_out()),
        first_only,
        second_only,
        mcnemar_p: m.p,
        mcnemar_mid_p: m.mid_p,
        mean_cross_track_m: [mean(&ea), mean(&eb)],
        cross_track_difference_m: stats::paired_mean_difference(&ea, &eb),
        cross_track_ratio: stats::paired_ratio_of_means(&ea, &eb),
    }
}

/// The paired success-rate difference first - second: the mean of the paired differences of
/// the 0/1 outcomes, `(b - c) / n`, with its paired 95 % t interval.
pub fn success_difference(pairs: &[(Outcome, Outcome)]) -> Estimate {
    let a: Vec<f64> = pairs
        .iter()
        .map(|(a, _)| f64::from(u8::from(a.success)))
        .collect();
    let b: Vec<f64> = pairs
        .iter()
        .map(|(_, b)| f64::from(u8::from(b.success)))
        .collect();
    stats::paired_mean_difference(&a, &b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{ControllerKind, EvalSettings};

    fn episode(
        c: &str,
        t: EvalTerrain,
        path: usize,
        seed: u64,
        success: bool,
        err: f64,
    ) -> EpisodeResult {
        EpisodeResult {
            terrain: t,
            path,
            controller: c.into(),
            seed: 1,
            run: 0,
            episode_seed: seed,
            success,
            fell: !success && seed.is_multiple_of(2),
            timed_out: !success && seed % 2 == 1,
            time_s: 10.0,
            mean_cross_track_m: err,
            max_cross_track_m: err,
            progress: 1.0,
            phase_switches: 0,
            mean_roughness: 0.0,
            trajectory: vec![],
        }
    }

    /// The comparisons pair episodes by seed (not by order), count the discordant ones and
    /// test them; the PGM goes first whatever the order of `--controllers`.
    #[test]
    fn comparisons_pair_by_episode_and_count_the_discordant_ones() {
        let t = EvalTerrain::Nonflat;
        // 12 episodes: the PGM alone succeeds in 10, the tripod alone in 2, both fail 0.
        let mut eps = Vec::new();
        for s in 0..12u64 {
            eps.push(episode("pgm", t, 1, s, s < 10, 0.10 + 0.01 * s as f64));
        }
        for s in (0..12u64).rev() {
            eps.push(episode("tripod", t, 1, s, s >= 10, 0.10));
        }
        let report = EvalReport {
            settings: EvalSettings {
                seed: 1,
                seeds: vec![1],
                runs: 12,
                controllers: vec![ControllerKind::Tripod, ControllerKind::Pgm],
                beam_width: 10,
                switch_margin: 3.0,
                param_ramp: 0.25,
                roughness_radius: 1.0,
                robot: "standard".into(),
                tuned_tripod: None,
                pgm_stuck: None,
                tilt_only_falls: false,
                pgm_records: false,
            },
            time_limits_s: vec![],
            results: vec![],
            episodes: eps,
        };
        let c = &report.comparisons()[..];
        assert_eq!(c.len(), 1);
        let c = &c[0];
        assert_eq!((c.first.as_str(), c.second.as_str()), ("pgm", "tripod"));
        assert_eq!((c.episodes, c.successes), (12, [10, 2]));
        assert_eq!((c.first_only, c.second_only), (10, 2));
        assert!((c.mcnemar_p - 0.03857421875).abs() < 1e-12);
        assert_eq!(c.success_ci95[0], stats::wilson(10, 12, stats::Z95));
        assert_eq!(c.falls[0] + c.timeouts[0], 2);
        // Paired by seed: on episode s the PGM's error is 0.01 s m above the tripod's.
        assert!((c.cross_track_difference_m.value - 0.055).abs() < 1e-12);
        assert!(c.cross_track_ratio.value > 1.0);
        let totals = report.totals();
        assert_eq!(totals.len(), 2);
        assert_eq!(
            (totals[0].controller.as_str(), totals[0].successes),
            ("tripod", 2)
        );
        let text = report.protocol_text();
        assert!(
            text.contains("pgm vs tripod: successes 10 vs 2 of 12 (+8), b 10 c 2, p 0.0386"),
            "{text}"
        );
    }
}
