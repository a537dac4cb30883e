//! The fitted table of issue 35 (docs/protocol.md, 2026-12-23; docs/design.md section 8): the
//! conditions `(H, |B|)` cut into bins ([`Bins`]), one set of the 9 PGM parameters per bin,
//! played through the tripod's steering law ([`steer`], [`TableController`]).

use super::*;

/// The registered edges of the obstacle ahead `H` (m): `[0, 0.04)`, `[0.04, 0.07)`,
/// `[0.07, inf)`.
pub const H_EDGES: [f64; 2] = [0.04, 0.07];
/// The registered edges of the commanded curvature's magnitude `|B|` (1/m): `[0, 0.15)`,
/// `[0.15, 0.35)`, `[0.35, inf)`.
pub const B_EDGES: [f64; 2] = [0.15, 0.35];
/// A bin with less than this fraction of the tuned tripod's selection time is merged
/// ([`Bins::merged_by_time`]).
pub const MIN_TIME_FRACTION: f64 = 0.05;
/// At most this many cells (the visited masks are 64-bit).
pub const MAX_CELLS: usize = 64;

/// The bins: the product of the `H` intervals and the `|B|` intervals (the cells, row-major:
/// cell `r * nb + c` is `H` row `r`, `|B|` column `c`, `nb = b_edges.len() + 1`), with cells
/// merged into others. A cell merged into another is played with that cell's parameters; a bin
/// is a cell that is not merged, with the cells merged into it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bins {
    /// Inner edges of `H` (m), increasing; the first interval starts at 0 (and below), the last
    /// has no end.
    pub h_edges: Vec<f64>,
    /// Inner edges of `|B|` (1/m), increasing, as `h_edges`.
    pub b_edges: Vec<f64>,
    /// `merge[i] = Some(j)`: cell `i` is merged into cell `j` (never itself merged); empty or
    /// one entry per cell.
    #[serde(default)]
    pub merge: Vec<Option<usize>>,
}

impl Default for Bins {
    /// The registered bins ([`H_EDGES`] x [`B_EDGES`], 9 cells), none merged.
    fn default() -> Self {
        Bins {
            h_edges: H_EDGES.to_vec(),
            b_edges: B_EDGES.to_vec(),
            merge: Vec::new(),
        }
    }
}

/// One cell's `H` and `|B|` intervals, `[min, max)`; `max` absent = no end.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableCell {
    /// Lower end of `H` (m); the lowest row also takes any smaller `H`.
    pub h_min: f64,
    /// Upper end of `H` (m), exclusive; absent: no end.
    pub h_max: Option<f64>,
    /// Lower end of `|B|` (1/m).
    pub b_min: f64,
    /// Upper end of `|B|` (1/m), exclusive; absent: no end.
    pub b_max: Option<f64>,
}

impl TableCell {
    /// Whether `(h, |b|)` lies in the cell (a lowest row or column takes smaller values too).
    pub fn contains(&self, h: f64, b_abs: f64) -> bool {
        let inside =
            |x: f64, lo: f64, hi: Option<f64>| (lo <= 0.0 || x >= lo) && hi.is_none_or(|hi| x < hi);
        inside(h, self.h_min, self.h_max) && inside(b_abs, self.b_min, self.b_max)
    }
}

/// A record of a table dataset: which bin it plays and where its parameters came from
/// ([`crate::ga::dataset::Record::table_bin`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableBin {
    /// The bin's cell index ([`Bins`]).
    pub index: usize,
    /// The cells it covers: its own, then the ones merged into it.
    pub cells: Vec<TableCell>,
    /// `start` (the tuned tripod's parameters) or `fit-table sweep S candidate N`.
    pub source: String,
}

impl Bins {
    /// Number of `H` rows.
    pub fn rows(&self) -> usize {
        self.h_edges.len() + 1
    }

    /// Number of `|B|` columns.
    pub fn cols(&self) -> usize {
        self.b_edges.len() + 1
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.rows() * self.cols()
    }

    /// Edges finite, non-negative and increasing, at most [`MAX_CELLS`] cells, the merge map
    /// empty or one entry per cell pointing at unmerged cells; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, e) in [("h_edges", &self.h_edges), ("b_edges", &self.b_edges)] {
            for (i, &x) in e.iter().enumerate() {
                if !x.is_finite() || x <= 0.0 || (i > 0 && x <= e[i - 1]) {
                    return Err(ConfigError::invalid(
                        name,
                        format!("{x} at {i}: edges must be finite, positive and increasing"),
                    ));
                }
            }
        }
        if self.cells() > MAX_CELLS {
            return Err(ConfigError::invalid(
                "b_edges",
                format!("{} cells; at most {MAX_CELLS}", self.cells()),
            ));
        }
        if !self.merge.is_empty() && self.merge.len() != self.cells() {
            return Err(ConfigError::invalid(
                "merge",
                format!("{} entries for {} cells", self.merge.len(), self.cells()),
            ));
        }
        for (i, m) in self.merge.iter().enumerate() {
            if let Some(j) = *m {
                if j >= self.cells() || j == i || self.merge[j].is_some() {
                    return Err(ConfigError::invalid(
                        "merge",
                        format!("cell {i} -> {j}: the target must be another, unmerged cell"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The cell of `(h, |b|)`, before merging.
    pub fn cell_of(&self, h: f64, b_abs: f64) -> usize {
        let idx = |x: f64, edges: &[f64]| edges.iter().filter(|&&e| x >= e).count();
        idx(h, &self.h_edges) * self.cols() + idx(b_abs, &self.b_edges)
    }

    /// The bin a cell is played by (itself unless merged).
    pub fn bin_of_cell(&self, cell: usize) -> usize {
        self.merge.get(cell).copied().flatten().unwrap_or(cell)
    }

    /// The bin that plays at obstacle ahead `h` (m) and commanded curvature `b` (1/m, either
    /// sign).
    pub fn bin_at(&self, h: f64, b: f64) -> usize {
        self.bin_of_cell(self.cell_of(h, b.abs()))
    }

    /// The bin of an observation: its obstacle ahead `H` and commanded curvature's magnitude.
    pub fn bin_of(&self, obs: &Observation) -> usize {
        self.bin_at(obs.obstacle_ahead, obs.curvature_cmd)
    }

    /// The bins (unmerged cells), in cell order.
    pub fn bins(&self) -> Vec<usize> {
        (0..self.cells())
            .filter(|&c| self.bin_of_cell(c) == c)
            .collect()
    }

    /// One cell's intervals.
    pub fn cell(&self, cell: usize) -> TableCell {
        let (r, c) = (cell / self.cols(), cell % self.cols());
        let lo = |e: &[f64], i: usize| if i == 0 { 0.0 } else { e[i - 1] };
        TableCell {
            h_min: lo(&self.h_edges, r),
            h_max: self.h_edges.get(r).copied(),
            b_min: lo(&self.b_edges, c),
            b_max: self.b_edges.get(c).copied(),
        }
    }

    /// The cells of a bin: its own, then those merged into it, in cell order.
    pub fn cells_of_bin(&self, bin: usize) -> Vec<TableCell> {
        let mut v = vec![self.cell(bin)];
        v.extend(
            (0..self.cells())
                .filter(|&c| c != bin && self.bin_of_cell(c) == bin)
                .map(|c| self.cell(c)),
        );
        v
    }

    /// The registered merge rule (docs/protocol.md, 2026-12-23), on time alone: a cell with
    /// less than `min_fraction` of the total `time` (one entry per cell) is merged into its
    /// neighbour of lower `H` (same `|B|` column), or for the lowest `H` row into its neighbour
    /// of lower `|B|`; the cell of the lowest `H` and `|B|` is never merged. A neighbour that is
    /// itself merged passes the cell on to its own target. These bins without any earlier
    /// merge, and the new map.
    pub fn merged_by_time(&self, time: &[f64], min_fraction: f64) -> Bins {
        let total: f64 = time.iter().sum();
        let cols = self.cols();
        let small = |c: usize| total <= 0.0 || time[c] / total < min_fraction;
        let mut merge: Vec<Option<usize>> = vec![None; self.cells()];
        // Row-major order visits every neighbour of lower H or lower |B| before the cell, so a
        // neighbour's target is final when the cell is looked at.
        for c in 0..self.cells() {
            if c == 0 || !small(c) {
                continue;
            }
            let n = if c >= cols { c - cols } else { c - 1 };
            merge[c] = Some(merge[n].unwrap_or(n));
        }
        Bins {
            merge: if merge.iter().any(Option::is_some) {
                merge
            } else {
                Vec::new()
            },
            ..self.clone()
        }
    }

    /// The bins a table dataset's records cover: the edges are their cells' finite ends, each
    /// cell played by the record whose cells contain it. Every cell must be covered exactly
    /// once, by the record whose `index` is its bin.
    pub fn of_table(tables: &[&TableBin]) -> Result<Bins, String> {
        let mut h_edges: Vec<f64> = Vec::new();
        let mut b_edges: Vec<f64> = Vec::new();
        let add = |e: &mut Vec<f64>, x: f64| {
            if x > 0.0 && !e.contains(&x) {
                e.push(x);
            }
        };
        for c in tables.iter().flat_map(|t| &t.cells) {
            add(&mut h_edges, c.h_min);
            add(&mut h_edges, c.h_max.unwrap_or(0.0));
            add(&mut b_edges, c.b_min);
            add(&mut b_edges, c.b_max.unwrap_or(0.0));
        }
        h_edges.sort_by(f64::total_cmp);
        b_edges.sort_by(f64::total_cmp);
        let mut bins = Bins {
            h_edges,
            b_edges,
            merge: Vec::new(),
        };
        bins.validate().map_err(|e| format!("table bins: {e}"))?;
        let mut merge = vec![None; bins.cells()];
        for cell in 0..bins.cells() {
            let want = bins.cell(cell);
            let owners: Vec<usize> = tables
                .iter()
                .filter(|t| t.cells.contains(&want))
                .map(|t| t.index)
                .collect();
            match owners[..] {
                [bin] if bin == cell => {}
                [bin] => merge[cell] = Some(bin),
                _ => {
                    return Err(format!(
                        "table bins: cell {cell} (H from {}, |B| from {}) is covered by {} records; each cell needs one",
                        want.h_min,
                        want.b_min,
                        owners.len()
                    ))
                }
            }
        }
        if merge.iter().any(Option::is_some) {
            bins.merge = merge;
        }
        bins.validate().map_err(|e| format!("table bins: {e}"))?;
        Ok(bins)
    }
}

/// The steering law of the table (and of the tripod): the bin's parameters `p` for a left turn
/// or straight ahead, their mirror image ([`PgmParams::mirror`]) when `B < 0`, then
/// `a1 = p.a1 (1 + g B)`, `a2 = p.a2 (1 - g B)`, each clamped to the range of `a`. With
/// `a1 = a2 = a0` and the tripod's phases (its own mirror) it is the tripod's law
/// ([`TripodController::params_for`]) bit for bit.
pub fn steer(p: &PgmParams, curvature: f64, gain: f64) -> PgmParams {
    let mut q = if curvature < 0.0 { p.mirror() } else { *p };
    q.a1 = (q.a1 * (1.0 + gain * curvature)).clamp(A_RANGE.0, A_RANGE.1);
    q.a2 = (q.a2 * (1.0 - gain * curvature)).clamp(A_RANGE.0, A_RANGE.1);
    q
}

/// The PGM parameters of a tripod base gait as a table entry: `a1 = a2 = a0`, the tripod's
/// phases, its `b` and `h`.
pub fn tripod_entry(gait: &TripodGait) -> PgmParams {
    let mut p = Gait::Tripod.default_params();
    p.a1 = gait.a0;
    p.a2 = gait.a0;
    p.b = gait.b;
    p.h = gait.h;
    p
}

/// The fitted table as a controller: each period the bin of `(H, |B|)` ([`Bins::bin_of`]), its
/// parameters through [`steer`]. Records which bins it visited since the reset.
#[derive(Debug, Clone)]
pub struct TableController {
    /// The bins.
    pub bins: Bins,
    /// One parameter set per cell (a merged cell's entry is unused: its bin's plays).
    pub params: Vec<PgmParams>,
    /// Steering gain `g` (m), [`TRIPOD_STEERING_GAIN`].
    pub gain: f64,
    /// Bit `i` set: bin `i` was played since the reset.
    pub visited: u64,
}

impl TableController {
    /// A table with every cell at `entry`.
    pub fn uniform(bins: Bins, entry: PgmParams) -> TableController {
        let n = bins.cells();
        TableController::new(bins, vec![entry; n])
    }

    /// A table of one parameter set per cell.
    pub fn new(bins: Bins, params: Vec<PgmParams>) -> TableController {
        assert_eq!(params.len(), bins.cells(), "one parameter set per cell");
        TableController {
            bins,
            params,
            gain: TRIPOD_STEERING_GAIN,
            visited: 0,
        }
    }

    /// The table of a dataset whose records all carry a [`TableBin`].
    pub fn of_records(records: &[Record]) -> Result<TableController, String> {
        let tables: Vec<&TableBin> = records
            .iter()
            .map(|r| {
                r.table_bin
                    .as_ref()
                    .ok_or("a table record without table_bin")
            })
            .collect::<Result<_, _>>()?;
        let bins = Bins::of_table(&tables)?;
        let mut params = vec![Gait::Tripod.default_params(); bins.cells()];
        for r in records {
            let t = r.table_bin.as_ref().expect("checked");
            params[t.index] = r.pgm;
        }
        Ok(TableController::new(bins, params))
    }

    /// The parameters for an observation (and marks its bin visited).
    pub fn decide(&mut self, obs: &Observation) -> PgmParams {
        let bin = self.bins.bin_of(obs);
        self.visited |= 1u64 << bin;
        steer(&self.params[bin], obs.curvature_cmd, self.gain)
    }
}

/// What a record of a table's play says about where it came from ([`TableController::play_records`],
/// [`crate::ga::dataset::Record::table_play`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TablePlay {
    /// The bin that plays at the record's context.
    pub bin: usize,
    /// That bin's `source` in the table ([`TableBin::source`]).
    pub source: String,
}

impl TableController {
    /// The parameters the table plays at obstacle ahead `h` (m) and commanded curvature `b`
    /// (1/m): [`decide`](Self::decide) without marking the bin visited.
    pub fn play_at(&self, h: f64, b: f64) -> PgmParams {
        steer(&self.params[self.bins.bin_at(h, b)], b, self.gain)
    }

    /// What the table plays over the grid `heights` x `curvatures`, as dataset records (issue
    /// 35 step 3, docs/protocol.md: a PGM's training data): one record per point, `H` as its
    /// obstacle height and `B` as its commanded (and realized) curvature, the parameters
    /// [`play_at`](Self::play_at) gives, `table_play` naming the bin; `roughness` is 0 (the
    /// records are for the obstacle-ahead descriptor), fitness and fall fraction 0 (not
    /// scored). `sources` gives each bin's source (by bin index; missing ones are empty).
    pub fn play_records(
        &self,
        robot: &str,
        model: [f64; 4],
        heights: &[f64],
        curvatures: &[f64],
        sources: &[(usize, String)],
    ) -> Vec<Record> {
        let mut out = Vec::with_capacity(heights.len() * curvatures.len());
        for &h in heights {
            for &b in curvatures {
                let bin = self.bins.bin_at(h, b);
                let source = sources
                    .iter()
                    .find(|(i, _)| *i == bin)
                    .map(|(_, s)| s.clone())
                    .unwrap_or_default();
                let provenance = crate::ga::dataset::Provenance {
                    run: 0,
                    seed: 0,
                    generation: 0,
                    rank: 0,
                };
                let mut r = Record::unscored(h, b, b, robot, model, self.play_at(h, b), provenance);
                r.table_play = Some(TablePlay { bin, source });
                out.push(r);
            }
        }
        out
    }
}

impl Controller for TableController {
    fn name(&self) -> &'static str {
        "table"
    }

    fn reset(&mut self) {
        self.visited = 0;
    }

    fn act_pgm(&mut self, obs: &Observation) -> PgmParams {
        self.decide(obs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{
        evaluation_episodes, run_episode, EvalTerrain, PathSpec, DEFAULT_PARAM_RAMP,
    };
    use hexcpg_env::robot::RobotModel;

    fn obs(h: f64, c: f64) -> Observation {
        let (_, mut o) =
            hexcpg_env::Episode::reset(0, &hexcpg_env::EpisodeConfig::default()).unwrap();
        o.obstacle_ahead = h;
        o.curvature_cmd = c;
        o
    }

    #[test]
    fn cells_edges_and_the_merge_rule() {
        let b = Bins::default();
        b.validate().unwrap();
        assert_eq!((b.rows(), b.cols(), b.cells()), (3, 3, 9));
        assert_eq!(b.cell_of(0.0, 0.0), 0);
        assert_eq!(b.cell_of(0.039, 0.149), 0);
        assert_eq!(b.cell_of(0.04, 0.15), 4);
        assert_eq!(b.cell_of(0.5, 2.0), 8);
        assert_eq!(b.cell_of(0.05, 0.35), 5);
        let c = b.cell(5);
        assert_eq!(
            (c.h_min, c.h_max, c.b_min, c.b_max),
            (0.04, Some(0.07), 0.35, None)
        );
        assert!(c.contains(0.05, 0.4) && !c.contains(0.07, 0.4) && !c.contains(0.05, 0.3));
        assert!(b.cell(0).contains(-0.01, 0.0));
        // Cells 2 (low H, high |B|), 7 and 8 (high H, mid and high |B|) below 5 %: 2 goes to
        // the lower |B| (1), 7 to the lower H (4), 8 to 5; cell 0 is never merged.
        let time = [0.01, 30.0, 1.0, 20.0, 20.0, 20.0, 10.0, 1.0, 1.0];
        let m = b.merged_by_time(&time, MIN_TIME_FRACTION);
        m.validate().unwrap();
        assert_eq!(
            m.merge,
            vec![
                None,
                None,
                Some(1),
                None,
                None,
                None,
                None,
                Some(4),
                Some(5)
            ]
        );
        assert_eq!(m.bins(), vec![0, 1, 3, 4, 5, 6]);
        assert_eq!(m.bin_of(&obs(0.09, 0.2)), 4);
        assert_eq!(m.cells_of_bin(4), vec![m.cell(4), m.cell(7)]);
        // A chain: 5 small too, so 8 goes to 5's target (2's row: 5 -> 2 -> 1).
        let time = [50.0, 30.0, 1.0, 20.0, 20.0, 1.0, 10.0, 10.0, 1.0];
        let m = b.merged_by_time(&time, MIN_TIME_FRACTION);
        assert_eq!(m.merge[2], Some(1));
        assert_eq!(m.merge[5], Some(1));
        assert_eq!(m.merge[8], Some(1));
        m.validate().unwrap();
        // Nothing small: no map.
        assert!(b.merged_by_time(&[1.0; 9], 0.05).merge.is_empty());
        // Bad bins name the field.
        let bad = Bins {
            h_edges: vec![0.07, 0.04],
            ..Bins::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("h_edges"));
        let bad = Bins {
            merge: vec![Some(2), None, Some(0), None, None, None, None, None, None],
            ..Bins::default()
        };
        assert!(bad.validate().unwrap_err().to_string().starts_with("merge"));
    }

    /// A gait that is not its own mirror image.
    fn asymmetric() -> PgmParams {
        PgmParams {
            a1: 0.1,
            a2: 0.06,
            b: 0.05,
            h: 0.22,
            k: [1.0, 2.0, 3.0, 4.0, 5.0],
        }
    }

    #[test]
    fn the_steering_law_mirrors_for_right_turns_and_clamps() {
        let p = asymmetric();
        let l = steer(&p, 0.5, 0.32);
        assert_eq!((l.a1, l.a2, l.k), (0.1 * 1.16, 0.06 * 0.84, p.k));
        let r = steer(&p, -0.5, 0.32);
        let m = p.mirror();
        assert_eq!((r.a1, r.a2, r.k), (0.06 * 0.84, 0.1 * 1.16, m.k));
        let big = steer(&p, 100.0, 0.32);
        assert_eq!((big.a1, big.a2), (A_RANGE.1, A_RANGE.0));
    }

    /// The table's play records: at every grid point the parameters the controller plays
    /// there, each bin's source named; a uniform tripod table's records are the tripod's law.
    #[test]
    fn play_records_are_what_the_table_plays() {
        let gait = crate::defaults::tuned_tripod().unwrap().winner;
        let mut table = TableController::uniform(Bins::default(), tripod_entry(&gait));
        let other = asymmetric();
        table.params[8] = other;
        let (hs, bs) = ([0.0, 0.05, 0.08], [-0.5, -0.2, 0.0, 0.2, 0.5]);
        let sources = vec![(8, "fitted".to_string())];
        let recs = table.play_records("standard", [1.0, 0.0, 1.0, 0.0], &hs, &bs, &sources);
        assert_eq!(recs.len(), 15);
        let tripod = TripodController::tuned(gait);
        for r in &recs {
            let (h, b) = (r.obstacle_height, r.curvature);
            assert_eq!(r.pgm, table.decide(&obs(h, b)), "{h} {b}");
            assert_eq!(r.cpg, r.pgm.expand().to_vec());
            let play = r.table_play.as_ref().unwrap();
            assert_eq!(play.bin, table.bins.cell_of(h, b.abs()));
            if play.bin == 8 {
                assert_eq!(play.source, "fitted");
                assert_eq!(r.pgm, steer(&other, b, TRIPOD_STEERING_GAIN));
            } else {
                assert_eq!(play.source, "");
                assert_eq!(r.pgm, tripod.params_for(b));
            }
        }
        assert_eq!(
            recs.iter()
                .filter(|r| r.table_play.as_ref().unwrap().bin == 8)
                .count(),
            2
        );
    }

    /// A table with every bin at the tuned tripod's gait is the tuned tripod: the same
    /// decisions for any observation, and the same episode bit for bit.
    #[test]
    fn the_start_table_is_the_tuned_tripod_bit_for_bit() {
        let gait = crate::defaults::tuned_tripod().unwrap().winner;
        let tripod = TripodController::tuned(gait);
        let mut table = TableController::uniform(Bins::default(), tripod_entry(&gait));
        for h in [0.0, 0.03, 0.05, 0.08, 0.2] {
            for c in [-3.0, -0.5, -0.2, -0.0, 0.0, 0.1, 0.2, 0.4, 2.5] {
                assert_eq!(table.decide(&obs(h, c)), tripod.params_for(c), "{h} {c}");
            }
        }
        let paths = [PathSpec::evaluation(2).unwrap()];
        let specs = evaluation_episodes(
            &[1],
            &paths,
            &[EvalTerrain::Nonflat],
            1,
            &RobotModel::standard(),
            DEFAULT_PARAM_RAMP,
            1.0,
        )
        .unwrap();
        let mut t = tripod;
        let a = run_episode(&specs[0], &mut t).unwrap();
        let b = run_episode(&specs[0], &mut table).unwrap();
        assert_eq!(unnamed(&a), unnamed(&b));
        assert!(a.trajectory.len() > 10);
        assert_ne!(table.visited, 0, "the visited mask is set");
    }

    /// The result without the controller's name (the one field that differs).
    fn unnamed(r: &crate::eval::EpisodeResult) -> crate::eval::EpisodeResult {
        crate::eval::EpisodeResult {
            controller: String::new(),
            ..r.clone()
        }
    }
}
