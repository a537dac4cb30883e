//! The evaluation report as text: the paper's Tables I-III beside this run's figures, the
//! falls and time-outs per row, and the comparisons with the paper and with the tripod; and
//! the `--json` summary.

use super::{EvalReport, EvalTerrain, Row};

/// Paper's Table I (average cross-track error, all runs, m): flat, then non-flat, paths 1-3.
pub const PAPER_ALL: [[f64; 3]; 2] = [[0.35, 0.45, 0.49], [0.81, 0.66, 0.58]];
/// Paper's Table II (worst run removed).
pub const PAPER_WORST_REMOVED: [[f64; 3]; 2] = [[0.34, 0.44, 0.47], [0.61, 0.59, 0.52]];
/// Paper's Table III (successful runs only): error (None = no success) and successes of 10.
pub const PAPER_SUCCESS: [[(Option<f64>, usize); 3]; 2] = [
    [(Some(0.35), 10), (Some(0.45), 10), (Some(0.49), 10)],
    [(Some(0.59), 5), (Some(0.37), 1), (None, 0)],
];

impl EvalReport {
    /// The `--json` object: settings, time limits and the rows (no per-episode data).
    pub fn summary_json(&self) -> serde_json::Value {
        serde_json::json!({
            "settings": self.settings,
            "time_limits_s": self.time_limits_s,
            "results": self.results,
        })
    }

    fn row(&self, t: EvalTerrain, p: usize, c: &str) -> Option<&Row> {
        self.results
            .iter()
            .find(|r| r.terrain == t && r.path == p && r.controller == c)
    }

    /// Tables I, II, III in the paper's layout (paper's figures in brackets on the PGM rows),
    /// a "where it stands" block and a "PGM vs tripod" block on the non-flat course.
    pub fn tables(&self) -> String {
        use std::fmt::Write;
        let mut out = String::new();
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
        let ctrls: Vec<&str> = self.settings.controllers.iter().map(|c| c.name()).collect();
        let paper_idx = |p: usize| (1..=3).contains(&p).then(|| p - 1);
        let header = |out: &mut String, title: &str| {
            let _ = writeln!(out, "\n{title}");
            let _ = write!(out, "{:<10}{:<9}", "terrain", "ctrl");
            for (_, n) in &paths {
                let _ = write!(out, "{:>24}", format!("path {n}"));
            }
            let _ = writeln!(out);
        };
        let tname = |t: EvalTerrain| {
            if t == EvalTerrain::Flat {
                "flat"
            } else {
                "non-flat"
            }
        };
        for (ti, title) in [
            "Table I: average cross-track error (m), all runs [paper]",
            "Table II: average cross-track error (m), worst run removed [paper]",
            "Table III: average cross-track error (m), successful runs only (successes) [paper]",
        ]
        .iter()
        .enumerate()
        {
            header(&mut out, title);
            for &t in &terrains {
                for c in &ctrls {
                    let _ = write!(out, "{:<10}{:<9}", tname(t), c);
                    for (p, _) in &paths {
                        let cell = match self.row(t, *p, c) {
                            None => "-".to_string(),
                            Some(r) => {
                                let own = match ti {
                                    0 => format!("{:.2}", r.mean_cross_track_m),
                                    1 => format!("{:.2}", r.mean_cross_track_worst_removed_m),
                                    _ => match r.mean_cross_track_success_m {
                                        Some(v) => format!("{v:.2} ({})", r.successes),
                                        None => format!("n/a ({})", r.successes),
                                    },
                                };
                                let paper = match (paper_idx(*p), *c == "pgm") {
                                    (Some(i), true) => {
                                        let k = t.index();
                                        match ti {
                                            0 => format!(" [{:.2}]", PAPER_ALL[k][i]),
                                            1 => format!(" [{:.2}]", PAPER_WORST_REMOVED[k][i]),
                                            _ => match PAPER_SUCCESS[k][i] {
                                                (Some(v), n) => format!(" [{v:.2} ({n})]"),
                                                (None, n) => format!(" [n/a ({n})]"),
                                            },
                                        }
                                    }
                                    _ => String::new(),
                                };
                                format!("{own}{paper}")
                            }
                        };
                        let _ = write!(out, "{cell:>24}");
                    }
                    let _ = writeln!(out);
                }
            }
        }
        let _ = writeln!(out, "\nfalls / time-outs per row:");
        for r in &self.results {
            let _ = writeln!(
                out,
                "  {:<8} path {:<3} {:<7} {:>2}/{} successes, {} falls, {} time-outs, mean time to goal {}",
                tname(r.terrain),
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
        // Where it stands.
        if ctrls.contains(&"pgm") {
            let _ = writeln!(out, "\nWhere it stands (PGM vs the paper's PGM):");
            for &t in &terrains {
                for (p, n) in &paths {
                    let (Some(i), Some(r)) = (paper_idx(*p), self.row(t, *p, "pgm")) else {
                        continue;
                    };
                    let k = t.index();
                    let err_ok = r.mean_cross_track_m <= PAPER_ALL[k][i];
                    let need = if t == EvalTerrain::Flat {
                        r.runs
                    } else {
                        ((PAPER_SUCCESS[k][i].1 as f64) * r.runs as f64 / 10.0).ceil() as usize
                    };
                    let succ_ok = r.successes >= need;
                    let _ = writeln!(
                        out,
                        "  {:<8} path {n}: error {:.2} m vs paper {:.2} m ({}), successes {}/{} vs required {} ({})",
                        tname(t),
                        r.mean_cross_track_m,
                        PAPER_ALL[k][i],
                        if err_ok { "at most the paper's" } else { "WORSE than the paper's" },
                        r.successes,
                        r.runs,
                        need,
                        if succ_ok { "met" } else { "NOT met" }
                    );
                }
            }
        }
        if ctrls.contains(&"pgm")
            && ctrls.contains(&"tripod")
            && terrains.contains(&EvalTerrain::Nonflat)
        {
            let _ = writeln!(out, "\nPGM vs tripod on the non-flat course:");
            let (mut sp, mut st, mut ep, mut et, mut n) = (0, 0, 0.0, 0.0, 0);
            for (p, name) in &paths {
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
                let verdict = if sp > st || (sp == st && ep < et) {
                    "the PGM beats the tripod"
                } else if sp == st && ep == et {
                    "a tie"
                } else {
                    "the PGM does NOT beat the tripod"
                };
                let _ = writeln!(
                    out,
                    "  all paths: successes {sp} vs {st} ({:+}), mean cross-track {:.2} vs {:.2} m ({:+.0} %): {verdict}",
                    sp as i64 - st as i64,
                    ep / n as f64,
                    et / n as f64,
                    100.0 * (ep - et) / et
                );
            }
        }
        out
    }
}
