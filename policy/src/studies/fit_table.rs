//! The fit of the table of issue 35, step 2 (`hexcpg fit-table`), exactly as docs/protocol.md
//! registers it (2026-12-23):
//!
//! - Two splits of the selection episodes: *fitting* (seeds 1-2 x 50 runs x paths 1-3) and
//!   *confirming* (seeds 3-4, the same). Every bin starts at the tuned tripod's parameters
//!   ([`tripod_entry`]: the start table *is* the tuned tripod, bit for bit).
//! - Bins are fitted one at a time, in the conditions file's order (most of the tripod's time
//!   first), the others at their incumbents. Proposals: CMA-ES ([`CmaEs`]) over the bin's 9
//!   parameters scaled to `[0, 1]` by their ranges, mean at the incumbent, `sigma` 0.15,
//!   population 8, 2 generations (16 candidates a bin a sweep), candidates clamped into range.
//!   Each candidate is scored by the *whole* table on the fitting split: successes, ties by
//!   mean progress (then the earlier candidate).
//! - The best candidate races the incumbent on the confirming split and replaces it only if it
//!   has more successes there and the exact one-sided McNemar `p = P(X >= c)`,
//!   `X ~ Binomial(b + c, 1/2)`, is below `alpha` (0.10) ([`race`]); an equal count is never
//!   kept. A further sweep runs only over the bins that changed in the one before.
//! - **Copy instead of simulate** (exact): a candidate for bin `j` differs from the incumbent
//!   table only in bin `j`, so in an episode where the incumbent never entered bin `j` every
//!   decision, hence the whole simulation, is the incumbent's: its result is copied. The
//!   incumbent's per-episode visited masks are kept on both splits; a kept candidate's scores
//!   (all of them measured or copied by then) become the incumbent's.
//!
//! The fit is a deterministic state machine ([`TableFit`]): [`TableFit::ask`] hands out the
//! jobs of the next batch (the baseline, a generation, a race), each a (table, split, episode)
//! that any worker can run ([`run_job`]), and [`TableFit::tell`] takes their scores in job
//! order. The checkpoint holds every batch's scores; a resumed fit replays the state machine
//! from its seed on them (checking that the replayed candidates are the stored ones), so an
//! interrupted fit ends exactly as an uninterrupted one, for any thread count.

use std::path::PathBuf;

use hexcpg_env::params::{pgm_bounds, PgmParams, NUM_PGM_PARAMS};
use hexcpg_env::robot::RobotModel;
use hexcpg_env::ConfigError;
use serde::{Deserialize, Serialize};

use crate::control::{tripod_entry, Bins, TableBin, TableController, TripodGait};
use crate::eval::stats::mcnemar_one_sided;
use crate::eval::{run_episode, thread_pool, EpisodeResult, EpisodeSpec};
use crate::ga::dataset::{
    probe_writable, write_atomic, Dataset, Provenance, Record, DATASET_FORMAT, DATASET_VERSION,
};
use crate::ga::driver::checkpoint_in;
use crate::progress::Progress;
use crate::studies::cmaes::CmaEs;
use crate::studies::tune::Selection;

/// The checkpoint's `format` tag.
pub const CHECKPOINT_FORMAT: &str = "hexcpg-fit-table-checkpoint";
/// File name of the checkpoint inside the checkpoint folder.
pub const CHECKPOINT_FILE: &str = "fit-table-checkpoint.json";

/// The fit's settings (docs/protocol.md's registered values are the defaults of
/// `hexcpg fit-table`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitConfig {
    /// The bins (with the conditions file's merge).
    pub bins: Bins,
    /// The bins in the order they are fitted (a permutation of `bins.bins()`).
    pub order: Vec<usize>,
    /// The start: every bin at this tripod's parameters (the tuned tripod).
    pub start: TripodGait,
    /// CMA-ES population, in `[2, 64]` (8).
    pub population: usize,
    /// CMA-ES generations a bin a sweep, in `[1, 20]` (2).
    pub generations: usize,
    /// CMA-ES initial step size, as a fraction of each parameter's range, in `[0.001, 1]`
    /// (0.15).
    pub sigma: f64,
    /// Sweeps at most, in `[1, 10]` (2); a sweep after the first covers the bins that changed
    /// in the one before.
    pub sweeps: usize,
    /// The race's level: a candidate is kept when its one-sided McNemar `p < alpha`, in
    /// `[0, 1]` (0.10).
    pub alpha: f64,
    /// Seed of the proposals.
    pub seed: u64,
    /// The fitting split.
    pub fitting: Selection,
    /// The confirming split.
    pub confirming: Selection,
}

impl FitConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.bins.validate()?;
        let mut order = self.order.clone();
        order.sort_unstable();
        if order != self.bins.bins() {
            return Err(ConfigError::invalid(
                "order",
                format!(
                    "{:?} is not an order of the bins {:?}",
                    self.order,
                    self.bins.bins()
                ),
            ));
        }
        self.start.validate()?;
        ConfigError::check_range("population", self.population as f64, 2.0, 64.0)?;
        ConfigError::check_range("generations", self.generations as f64, 1.0, 20.0)?;
        ConfigError::check_range("sigma", self.sigma, 0.001, 1.0)?;
        ConfigError::check_range("sweeps", self.sweeps as f64, 1.0, 10.0)?;
        ConfigError::check_range("alpha", self.alpha, 0.0, 1.0)
    }
}

/// Which split an episode belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Split {
    /// The fitting split (candidates are scored on it).
    Fitting,
    /// The confirming split (the race).
    Confirming,
}

/// What the fit keeps of an episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EpisodeScore {
    /// Reached the goal.
    pub success: bool,
    /// Fraction of the path covered.
    pub progress: f64,
    /// Bit `i`: the table played bin `i`.
    pub visited: u64,
}

/// One episode to simulate: the whole table on one episode of one split.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitJob {
    /// The split.
    pub split: Split,
    /// The episode's index in its split.
    pub episode: usize,
    /// The table, one parameter set per cell.
    pub table: Vec<PgmParams>,
}

/// One candidate of a bin and its score on the fitting split.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Candidate {
    /// Its index among the bin's candidates of the sweep (generation x population + k).
    pub index: usize,
    /// Its point in the unit box (CMA-ES's space).
    pub x: Vec<f64>,
    /// Its parameters.
    pub params: PgmParams,
    /// Successes of the whole table with it on the fitting split.
    pub successes: usize,
    /// Mean progress there.
    pub mean_progress: f64,
    /// Episodes simulated for it (the others copied from the incumbent).
    pub simulated: usize,
}

/// The race of a bin's best candidate against the incumbent on the confirming split.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Race {
    /// The candidate's index.
    pub candidate: usize,
    /// The incumbent's successes on the confirming split.
    pub incumbent_successes: usize,
    /// The candidate's.
    pub candidate_successes: usize,
    /// Episodes only the incumbent reached the goal in.
    pub b: usize,
    /// Episodes only the candidate did.
    pub c: usize,
    /// `P(X >= c)`, `X ~ Binomial(b + c, 1/2)`.
    pub p: f64,
    /// Episodes simulated for the race (the others copied).
    pub simulated: usize,
    /// The candidate replaced the incumbent.
    pub kept: bool,
}

/// The race rule: kept when `c > b` (more successes) and `P(X >= c) < alpha`.
pub fn race(
    incumbent: &[EpisodeScore],
    candidate: &[EpisodeScore],
    alpha: f64,
) -> (usize, usize, f64, bool) {
    let b = incumbent
        .iter()
        .zip(candidate)
        .filter(|(i, c)| i.success && !c.success)
        .count();
    let c = incumbent
        .iter()
        .zip(candidate)
        .filter(|(i, c)| !i.success && c.success)
        .count();
    let p = mcnemar_one_sided(b as u64, c as u64);
    (b, c, p, c > b && p < alpha)
}

/// What the fit did with one bin in one sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BinLog {
    /// Sweep (1-based).
    pub sweep: usize,
    /// The bin.
    pub bin: usize,
    /// The incumbent's successes and mean progress on the fitting split before the bin.
    pub incumbent_successes: usize,
    /// Its mean progress.
    pub incumbent_mean_progress: f64,
    /// Every candidate, in order.
    pub candidates: Vec<Candidate>,
    /// The race of the best.
    pub race: Race,
}

/// Where the fit stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Baseline,
    Generation {
        sweep: usize,
        pos: usize,
        gen: usize,
    },
    Race {
        sweep: usize,
        pos: usize,
    },
    Done,
}

/// The fit as a state machine (module doc).
#[derive(Debug, Clone)]
pub struct TableFit {
    config: FitConfig,
    n_fit: usize,
    n_conf: usize,
    /// The incumbent table, one entry per cell.
    table: Vec<PgmParams>,
    /// Per cell: the (sweep, candidate) that set it, none for the start.
    origin: Vec<Option<(usize, usize)>>,
    fit_scores: Vec<EpisodeScore>,
    conf_scores: Vec<EpisodeScore>,
    phase: Phase,
    sweep_bins: Vec<usize>,
    changed: Vec<usize>,
    es: Option<CmaEs>,
    pending: Vec<Vec<f64>>,
    current: Vec<(Candidate, Vec<EpisodeScore>)>,
    incumbent_before: (usize, f64),
    log: Vec<BinLog>,
    batches: Vec<Vec<EpisodeScore>>,
}

fn scale(p: &PgmParams) -> Vec<f64> {
    p.to_array()
        .iter()
        .zip(pgm_bounds())
        .map(|(v, (lo, hi))| ((v - lo) / (hi - lo)).clamp(0.0, 1.0))
        .collect()
}

fn unscale(x: &[f64]) -> PgmParams {
    let v: Vec<f64> = x
        .iter()
        .zip(pgm_bounds())
        .map(|(x, (lo, hi))| (lo + x * (hi - lo)).clamp(lo, hi))
        .collect();
    debug_assert_eq!(v.len(), NUM_PGM_PARAMS);
    PgmParams::from_slice(&v).expect("clamped into range")
}

/// The seed of one bin's CMA-ES in one sweep: a pure function of the fit's seed.
fn es_seed(seed: u64, sweep: usize, bin: usize) -> u64 {
    // splitmix64 of the three.
    let mut z = seed ^ ((sweep as u64) << 32) ^ (bin as u64) ^ 0x7ab1_e5ee_d000_0000;
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn summary(scores: &[EpisodeScore]) -> (usize, f64) {
    let s = scores.iter().filter(|e| e.success).count();
    let p = scores.iter().map(|e| e.progress).sum::<f64>() / scores.len().max(1) as f64;
    (s, p)
}

impl TableFit {
    /// A fit of `config` over `n_fit` fitting and `n_conf` confirming episodes.
    pub fn new(config: FitConfig, n_fit: usize, n_conf: usize) -> Result<TableFit, ConfigError> {
        config.validate()?;
        if n_fit == 0 || n_conf == 0 {
            return Err(ConfigError::invalid(
                "fitting",
                "each split needs at least one episode",
            ));
        }
        let cells = config.bins.cells();
        Ok(TableFit {
            table: vec![tripod_entry(&config.start); cells],
            origin: vec![None; cells],
            sweep_bins: config.order.clone(),
            config,
            n_fit,
            n_conf,
            fit_scores: Vec::new(),
            conf_scores: Vec::new(),
            phase: Phase::Baseline,
            changed: Vec::new(),
            es: None,
            pending: Vec::new(),
            current: Vec::new(),
            incumbent_before: (0, 0.0),
            log: Vec::new(),
            batches: Vec::new(),
        })
    }

    /// The settings.
    pub fn config(&self) -> &FitConfig {
        &self.config
    }

    /// Whether the fit is over.
    pub fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// The incumbent table (one entry per cell).
    pub fn table(&self) -> &[PgmParams] {
        &self.table
    }

    /// The log so far.
    pub fn log(&self) -> &[BinLog] {
        &self.log
    }

    /// Batches told so far.
    pub fn batches(&self) -> usize {
        self.batches.len()
    }

    /// The incumbent's scores on the fitting and the confirming split (empty before the
    /// baseline).
    pub fn scores(&self) -> (&[EpisodeScore], &[EpisodeScore]) {
        (&self.fit_scores, &self.conf_scores)
    }

    /// What the next batch is, for a progress label.
    pub fn describe(&self) -> String {
        match self.phase {
            Phase::Baseline => "start table".into(),
            Phase::Generation { sweep, pos, gen } => format!(
                "sweep {} bin {} ({}/{}) gen {}/{}",
                sweep + 1,
                self.sweep_bins[pos],
                pos + 1,
                self.sweep_bins.len(),
                gen + 1,
                self.config.generations
            ),
            Phase::Race { sweep, pos } => format!(
                "sweep {} bin {} ({}/{}) race",
                sweep + 1,
                self.sweep_bins[pos],
                pos + 1,
                self.sweep_bins.len()
            ),
            Phase::Done => "done".into(),
        }
    }

    fn with_bin(&self, bin: usize, p: PgmParams) -> Vec<PgmParams> {
        let mut t = self.table.clone();
        t[bin] = p;
        t
    }

    fn best(&self) -> usize {
        let mut best = 0;
        for (i, (c, _)) in self.current.iter().enumerate() {
            let b = &self.current[best].0;
            if c.successes > b.successes
                || (c.successes == b.successes && c.mean_progress > b.mean_progress)
            {
                best = i;
            }
        }
        best
    }

    /// The jobs of the next batch (the same until [`tell`](Self::tell)); empty when done or
    /// when no episode needs simulating (tell an empty list then).
    pub fn ask(&mut self) -> Vec<FitJob> {
        match self.phase {
            Phase::Done => Vec::new(),
            Phase::Baseline => {
                let t = self.table.clone();
                (0..self.n_fit)
                    .map(|e| (Split::Fitting, e))
                    .chain((0..self.n_conf).map(|e| (Split::Confirming, e)))
                    .map(|(split, episode)| FitJob {
                        split,
                        episode,
                        table: t.clone(),
                    })
                    .collect()
            }
            Phase::Generation { sweep, pos, gen } => {
                let bin = self.sweep_bins[pos];
                if gen == 0 && self.es.is_none() {
                    self.es = Some(CmaEs::new(
                        scale(&self.table[bin]),
                        self.config.sigma,
                        self.config.population,
                        es_seed(self.config.seed, sweep, bin),
                    ));
                    self.current.clear();
                    self.incumbent_before = summary(&self.fit_scores);
                }
                if self.pending.is_empty() {
                    self.pending = self.es.as_mut().expect("started").ask();
                }
                let visits: Vec<usize> = (0..self.n_fit)
                    .filter(|&e| self.fit_scores[e].visited & (1u64 << bin) != 0)
                    .collect();
                self.pending
                    .iter()
                    .flat_map(|x| {
                        let t = self.with_bin(bin, unscale(x));
                        visits.iter().map(move |&episode| FitJob {
                            split: Split::Fitting,
                            episode,
                            table: t.clone(),
                        })
                    })
                    .collect()
            }
            Phase::Race { pos, .. } => {
                let bin = self.sweep_bins[pos];
                let t = self.with_bin(bin, self.current[self.best()].0.params);
                (0..self.n_conf)
                    .filter(|&e| self.conf_scores[e].visited & (1u64 << bin) != 0)
                    .map(|episode| FitJob {
                        split: Split::Confirming,
                        episode,
                        table: t.clone(),
                    })
                    .collect()
            }
        }
    }

    /// Takes the scores of the last [`ask`](Self::ask)'s jobs, in job order, and moves on.
    pub fn tell(&mut self, scores: &[EpisodeScore]) -> Result<(), String> {
        let jobs = self.ask();
        if jobs.len() != scores.len() {
            return Err(format!(
                "{} scores for {} jobs ({})",
                scores.len(),
                jobs.len(),
                self.describe()
            ));
        }
        match self.phase {
            Phase::Done => return Err("the fit is over".into()),
            Phase::Baseline => {
                self.fit_scores = scores[..self.n_fit].to_vec();
                self.conf_scores = scores[self.n_fit..].to_vec();
                self.phase = Phase::Generation {
                    sweep: 0,
                    pos: 0,
                    gen: 0,
                };
            }
            Phase::Generation { sweep, pos, gen } => {
                let pending = std::mem::take(&mut self.pending);
                let per = scores.len() / pending.len();
                let mut ranked = Vec::new();
                for (k, x) in pending.into_iter().enumerate() {
                    let mut mine = self.fit_scores.clone();
                    let chunk = &jobs[k * per..(k + 1) * per];
                    for (j, s) in chunk.iter().zip(&scores[k * per..(k + 1) * per]) {
                        mine[j.episode] = *s;
                    }
                    let (successes, mean_progress) = summary(&mine);
                    let index = gen * self.config.population + k;
                    ranked.push((successes, mean_progress, k));
                    self.current.push((
                        Candidate {
                            index,
                            params: unscale(&x),
                            x,
                            successes,
                            mean_progress,
                            simulated: per,
                        },
                        mine,
                    ));
                }
                ranked.sort_by(|a, b| b.0.cmp(&a.0).then(b.1.total_cmp(&a.1)).then(a.2.cmp(&b.2)));
                let order: Vec<usize> = ranked.iter().map(|r| r.2).collect();
                self.es.as_mut().expect("started").tell(&order);
                self.phase = if gen + 1 < self.config.generations {
                    Phase::Generation {
                        sweep,
                        pos,
                        gen: gen + 1,
                    }
                } else {
                    Phase::Race { sweep, pos }
                };
            }
            Phase::Race { sweep, pos } => {
                let bin = self.sweep_bins[pos];
                let best = self.best();
                let mut theirs = self.conf_scores.clone();
                for (j, s) in jobs.iter().zip(scores) {
                    theirs[j.episode] = *s;
                }
                let (b, c, p, kept) = race(&self.conf_scores, &theirs, self.config.alpha);
                let cand = self.current[best].0.clone();
                let race = Race {
                    candidate: cand.index,
                    incumbent_successes: summary(&self.conf_scores).0,
                    candidate_successes: summary(&theirs).0,
                    b,
                    c,
                    p,
                    simulated: jobs.len(),
                    kept,
                };
                if kept {
                    self.table[bin] = cand.params;
                    self.origin[bin] = Some((sweep + 1, cand.index));
                    self.fit_scores = self.current[best].1.clone();
                    self.conf_scores = theirs;
                    self.changed.push(bin);
                }
                self.log.push(BinLog {
                    sweep: sweep + 1,
                    bin,
                    incumbent_successes: self.incumbent_before.0,
                    incumbent_mean_progress: self.incumbent_before.1,
                    candidates: self.current.iter().map(|(c, _)| c.clone()).collect(),
                    race,
                });
                self.es = None;
                self.current.clear();
                self.phase = if pos + 1 < self.sweep_bins.len() {
                    Phase::Generation {
                        sweep,
                        pos: pos + 1,
                        gen: 0,
                    }
                } else if sweep + 1 < self.config.sweeps && !self.changed.is_empty() {
                    self.sweep_bins = std::mem::take(&mut self.changed);
                    Phase::Generation {
                        sweep: sweep + 1,
                        pos: 0,
                        gen: 0,
                    }
                } else {
                    Phase::Done
                };
            }
        }
        self.batches.push(scores.to_vec());
        Ok(())
    }

    /// The checkpoint: the settings, every batch's scores (what a resume replays), and for
    /// reading the table and the log so far.
    pub fn checkpoint_json(&self) -> String {
        serde_json::to_string(&Checkpoint {
            format: CHECKPOINT_FORMAT.into(),
            config: self.config.clone(),
            fitting_episodes: self.n_fit,
            confirming_episodes: self.n_conf,
            table: self.table.clone(),
            log: self.log.clone(),
            batches: self.batches.clone(),
        })
        .expect("serialises")
    }

    /// Replays a checkpoint written by a fit of `config` over the same episodes: every stored
    /// batch told again in order, the replayed log checked against the stored one.
    pub fn from_checkpoint(
        text: &str,
        config: &FitConfig,
        n_fit: usize,
        n_conf: usize,
    ) -> Result<TableFit, String> {
        let cp: Checkpoint =
            serde_json::from_str(text).map_err(|e| format!("not a fit-table checkpoint: {e}"))?;
        if cp.format != CHECKPOINT_FORMAT {
            return Err(format!(
                "not a fit-table checkpoint: format {:?}",
                cp.format
            ));
        }
        if cp.config != *config || cp.fitting_episodes != n_fit || cp.confirming_episodes != n_conf
        {
            return Err(
                "the checkpoint is of another fit (other settings or episodes): rerun with the same flags, or delete it to start again"
                    .into(),
            );
        }
        let mut fit = TableFit::new(config.clone(), n_fit, n_conf).map_err(|e| e.to_string())?;
        for (i, batch) in cp.batches.iter().enumerate() {
            if fit.is_done() {
                return Err(format!("checkpoint: batch {i} after the end of the fit"));
            }
            fit.tell(batch)
                .map_err(|e| format!("checkpoint: batch {i}: {e}"))?;
        }
        if fit.log != cp.log || fit.table != cp.table {
            return Err(
                "checkpoint: the replayed candidates differ from the stored ones (another program version?)"
                    .into(),
            );
        }
        Ok(fit)
    }

    /// The start table's (the tuned tripod's) successes on the fitting and confirming splits,
    /// the incumbent's now, and the bins a race changed (sorted).
    pub fn outcome(&self) -> ([usize; 2], [usize; 2], Vec<usize>) {
        // The first bin's incumbent is the start table (before any change).
        let start = match self.log.first() {
            Some(l) => [l.incumbent_successes, l.race.incumbent_successes],
            None => [summary(&self.fit_scores).0, summary(&self.conf_scores).0],
        };
        let now = [summary(&self.fit_scores).0, summary(&self.conf_scores).0];
        let mut changed: Vec<usize> = self
            .log
            .iter()
            .filter(|l| l.race.kept)
            .map(|l| l.bin)
            .collect();
        changed.sort_unstable();
        changed.dedup();
        (start, now, changed)
    }

    /// The finished fit's table dataset as `hexcpg fit-table` writes it, its `config.fit_table`
    /// the command, the settings, the outcome and the log.
    pub fn finished_dataset_json(&self, command: &str) -> Result<String, String> {
        if !self.is_done() {
            return Err(format!("the fit is not over ({})", self.describe()));
        }
        let (start, now, changed) = self.outcome();
        let meta = serde_json::json!({
            "fit_table": {
                "command": command,
                "config": self.config,
                "start_successes": start,
                "final_successes": now,
                "changed_bins": changed,
                "log": self.log,
            }
        });
        Ok(self.dataset(meta)?.to_json())
    }

    /// The table as a dataset: one record per bin (its parameters, its cells, where they came
    /// from); `config` is stored as the dataset's `config`.
    pub fn dataset(&self, config: serde_json::Value) -> Result<Dataset, String> {
        let bins = &self.config.bins;
        let robot = &self.config.fitting.robot;
        let model = RobotModel::preset(robot)
            .map_err(|e| e.to_string())?
            .features();
        let records = bins
            .bins()
            .into_iter()
            .map(|bin| {
                let cells = bins.cells_of_bin(bin);
                let (sweep, candidate) = self.origin[bin].unwrap_or((0, 0));
                let mut r = Record::unscored(
                    cells[0].h_min,
                    cells[0].b_min,
                    0.0,
                    robot,
                    model,
                    self.table[bin],
                    Provenance {
                        run: 0,
                        seed: self.config.seed,
                        generation: sweep,
                        rank: candidate,
                    },
                );
                r.table_bin = Some(TableBin {
                    index: bin,
                    cells,
                    source: match self.origin[bin] {
                        None => "start (the tuned tripod)".into(),
                        Some((s, c)) => format!("fit-table sweep {s} candidate {c}"),
                    },
                });
                r
            })
            .collect();
        Ok(Dataset {
            format: DATASET_FORMAT.into(),
            version: DATASET_VERSION,
            config,
            runs: Vec::new(),
            records,
        })
    }
}

/// A grid `0, step, 2 step, ..., max` (`symmetric`: `-max, ..., max`), each value rounded to
/// 1e-12 so that `0.01 * 3` is `0.03`; `step` in `(0, max]` (or `max = 0`: the one point 0).
pub fn grid(max: f64, step: f64, symmetric: bool) -> Vec<f64> {
    if max <= 0.0 || step <= 0.0 {
        return vec![0.0];
    }
    let n = (max / step + 1e-9).floor() as i64;
    let lo = if symmetric { -n } else { 0 };
    (lo..=n)
        .map(|i| ((i as f64 * step) * 1e12).round() / 1e12)
        .collect()
}

/// The table's records for a PGM (issue 35 step 3, docs/protocol.md; `hexcpg table-records`):
/// what the table dataset `table` plays at every point of `heights` x `curvatures`
/// ([`TableController::play_records`]), after the records of `with` (a GA library) when given.
/// The dataset's `config` is `with`'s (its density kept) plus `table_records`: the command, the
/// grid and the table's fit settings.
pub fn table_records(
    table: &Dataset,
    with: Option<&Dataset>,
    heights: &[f64],
    curvatures: &[f64],
    command: &str,
) -> Result<Dataset, String> {
    let first = table
        .records
        .first()
        .ok_or("the table dataset has no records")?;
    if table.records.iter().any(|r| r.table_bin.is_none()) {
        return Err(
            "not a table dataset (hexcpg fit-table --out): a record has no table_bin".into(),
        );
    }
    let controller = TableController::of_records(&table.records)?;
    let sources: Vec<(usize, String)> = table
        .records
        .iter()
        .filter_map(|r| r.table_bin.as_ref().map(|t| (t.index, t.source.clone())))
        .collect();
    let play = controller.play_records(&first.robot, first.model, heights, curvatures, &sources);
    let mut config = match with {
        Some(w) if w.config.is_object() => w.config.clone(),
        _ => serde_json::json!({}),
    };
    config["table_records"] = serde_json::json!({
        "command": command,
        "heights": heights,
        "curvatures": curvatures,
        "table_fit": table.config.get("fit_table").map(|f| f["command"].clone()),
        "with_records": with.map(|w| w.records.len()).unwrap_or(0),
    });
    let mut records = with.map(|w| w.records.clone()).unwrap_or_default();
    records.extend(play);
    Ok(Dataset {
        format: DATASET_FORMAT.into(),
        version: DATASET_VERSION,
        config,
        runs: with.map(|w| w.runs.clone()).unwrap_or_default(),
        records,
    })
}

/// The checkpoint file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Checkpoint {
    format: String,
    config: FitConfig,
    fitting_episodes: usize,
    confirming_episodes: usize,
    table: Vec<PgmParams>,
    log: Vec<BinLog>,
    batches: Vec<Vec<EpisodeScore>>,
}

/// The fit's settings as `hexcpg fit-table`'s flags give them (parsed): the one place where
/// they are checked and turned into a fit, for the CLI and for scripts/fit_table_ray.py alike.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitSettings {
    /// `--conditions`: the conditions file.
    pub conditions: PathBuf,
    /// `--tuned-tripod`: the tuned tripod's file; none: the embedded one.
    #[serde(default)]
    pub tuned_tripod: Option<PathBuf>,
    /// `--fit-seeds`.
    pub fit_seeds: Vec<u64>,
    /// `--confirm-seeds`.
    pub confirm_seeds: Vec<u64>,
    /// `--runs`, in `[1, 1000]`.
    pub runs: usize,
    /// `--paths`: evaluation path numbers.
    pub paths: Vec<usize>,
    /// `--robot`: a robot preset.
    pub robot: String,
    /// `--population`.
    pub population: usize,
    /// `--generations`.
    pub generations: usize,
    /// `--sigma`.
    pub sigma: f64,
    /// `--sweeps`.
    pub sweeps: usize,
    /// `--alpha`.
    pub alpha: f64,
    /// `--seed`.
    pub seed: u64,
    /// `--out`: the table dataset (as given: it goes into the command).
    pub out: PathBuf,
}

/// A fit ready to run: its config, its two splits' episodes and the command it records.
#[derive(Debug, Clone)]
pub struct FitSetup {
    /// The fit.
    pub config: FitConfig,
    /// The fitting split's episodes.
    pub fitting: Vec<EpisodeSpec>,
    /// The confirming split's.
    pub confirming: Vec<EpisodeSpec>,
    /// The equivalent `hexcpg fit-table` command (stored in the table dataset).
    pub command: String,
}

impl FitSettings {
    /// Checks every setting (the error names its flag), loads the conditions and the tuned
    /// tripod, and builds the fit.
    pub fn setup(&self) -> Result<FitSetup, String> {
        use crate::eval::protocol::{check_selection_seeds, seeds_text};
        check_selection_seeds("--fit-seeds", &self.fit_seeds)?;
        check_selection_seeds("--confirm-seeds", &self.confirm_seeds)?;
        if self.fit_seeds.is_empty() || self.confirm_seeds.is_empty() {
            return Err("--fit-seeds: each split needs at least one seed".into());
        }
        if let Some(s) = self
            .confirm_seeds
            .iter()
            .find(|s| self.fit_seeds.contains(s))
        {
            return Err(format!(
                "--confirm-seeds: seed {s} is also a fitting seed; the splits must not share one"
            ));
        }
        ConfigError::check_range("--runs", self.runs as f64, 1.0, 1000.0)
            .map_err(|e| e.to_string())?;
        for &p in &self.paths {
            crate::eval::PathSpec::evaluation(p).map_err(|e| format!("--paths: {e}"))?;
        }
        if self.paths.is_empty() {
            return Err("--paths: the list is empty".into());
        }
        let conditions = crate::studies::conditions::ConditionsFile::load(&self.conditions)
            .map_err(|e| format!("--conditions {e}"))?;
        let tuned = crate::defaults::tuned_tripod_or(self.tuned_tripod.as_deref())?;
        if tuned.winner != conditions.gait {
            return Err(format!(
                "--tuned-tripod: its gait {:?} is not the one the conditions file ran ({:?})",
                tuned.winner, conditions.gait
            ));
        }
        let (fitting, fit_sel) =
            Selection::course(&self.fit_seeds, self.runs, &self.paths, &self.robot)?;
        let (confirming, conf_sel) =
            Selection::course(&self.confirm_seeds, self.runs, &self.paths, &self.robot)?;
        let config = FitConfig {
            bins: conditions.bins.clone(),
            order: conditions.fit_order.clone(),
            start: tuned.winner,
            population: self.population,
            generations: self.generations,
            sigma: self.sigma,
            sweeps: self.sweeps,
            alpha: self.alpha,
            seed: self.seed,
            fitting: fit_sel,
            confirming: conf_sel,
        };
        config
            .validate()
            .map_err(|e| format!("--{}", e.to_string().replacen('_', "-", 1)))?;
        let command = format!(
            "hexcpg fit-table --conditions {}{} --fit-seeds {} --confirm-seeds {} --runs {} --paths {} --robot {} --population {} --generations {} --sigma {} --sweeps {} --alpha {} --seed {} --out {}",
            self.conditions.display(),
            self.tuned_tripod
                .as_ref()
                .map(|p| format!(" --tuned-tripod {}", p.display()))
                .unwrap_or_default(),
            seeds_text(&self.fit_seeds),
            seeds_text(&self.confirm_seeds),
            self.runs,
            self.paths.iter().map(|p| p.to_string()).collect::<Vec<_>>().join(","),
            self.robot,
            self.population,
            self.generations,
            self.sigma,
            self.sweeps,
            self.alpha,
            self.seed,
            self.out.display()
        );
        Ok(FitSetup {
            config,
            fitting,
            confirming,
            command,
        })
    }
}

/// The episodes of a fit's two splits, rebuilt from its config (a worker's copy).
pub fn split_specs(config: &FitConfig) -> Result<(Vec<EpisodeSpec>, Vec<EpisodeSpec>), String> {
    Ok((config.fitting.specs()?, config.confirming.specs()?))
}

/// Runs one job on its episode: the result and the bins the table visited.
pub fn simulate(
    spec: &EpisodeSpec,
    bins: &Bins,
    table: &[PgmParams],
) -> Result<(EpisodeResult, u64), String> {
    let mut c = TableController::new(bins.clone(), table.to_vec());
    let r = run_episode(spec, &mut c).map_err(|e| e.to_string())?;
    Ok((r, c.visited))
}

/// Runs a job: what the fit keeps of it.
pub fn run_job(
    job: &FitJob,
    bins: &Bins,
    fitting: &[EpisodeSpec],
    confirming: &[EpisodeSpec],
) -> Result<EpisodeScore, String> {
    let specs = match job.split {
        Split::Fitting => fitting,
        Split::Confirming => confirming,
    };
    let spec = specs
        .get(job.episode)
        .ok_or_else(|| format!("job episode {} out of range", job.episode))?;
    let (r, visited) = simulate(spec, bins, &job.table)?;
    Ok(EpisodeScore {
        success: r.success,
        progress: r.progress,
        visited,
    })
}

/// Runs a batch of jobs on `pool`, their scores in job order; `tick` after each episode.
pub fn run_jobs(
    pool: &rayon::ThreadPool,
    jobs: &[FitJob],
    bins: &Bins,
    fitting: &[EpisodeSpec],
    confirming: &[EpisodeSpec],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<EpisodeScore>, String> {
    use rayon::prelude::*;
    pool.install(|| {
        jobs.par_iter()
            .map(|j| {
                let r = run_job(j, bins, fitting, confirming);
                tick();
                r
            })
            .collect()
    })
}

/// How a fit is run.
#[derive(Debug, Clone)]
pub struct FitOptions {
    /// The table dataset to write.
    pub out: PathBuf,
    /// Folder of the checkpoint (default: the output's folder).
    pub checkpoint_dir: Option<PathBuf>,
    /// Continue from the checkpoint.
    pub resume: bool,
    /// Threads (0 = one per core).
    pub threads: usize,
    /// Stop (leaving the checkpoint) after this many batches of this process; none: run to the
    /// end. For tests of the resume.
    pub stop_after: Option<usize>,
}

/// The checkpoint path of these options.
pub fn checkpoint_path(opts: &FitOptions) -> PathBuf {
    checkpoint_in(opts.checkpoint_dir.as_deref(), &opts.out, CHECKPOINT_FILE)
}

/// What a run of the fit did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// The table dataset (written only when finished).
    pub out: String,
    /// The fit is over (else it stopped at `stop_after` and left its checkpoint).
    pub finished: bool,
    /// Batches told before this process started (a resumed fit's).
    pub resumed_from_batch: usize,
    /// Episodes this process simulated.
    pub episodes_simulated: usize,
    /// Wall seconds of this process's simulation.
    pub wall_seconds: f64,
    /// The start table's (the tuned tripod's) successes on the fitting and confirming splits.
    pub start_successes: [usize; 2],
    /// The final table's.
    pub final_successes: [usize; 2],
    /// Bins whose parameters changed.
    pub changed_bins: Vec<usize>,
    /// The log per bin and sweep.
    pub log: Vec<BinLog>,
}

/// Runs (or resumes) the fit over `fitting` and `confirming` and writes the table dataset;
/// `command` goes into the dataset's `config`.
pub fn run(
    config: FitConfig,
    fitting: &[EpisodeSpec],
    confirming: &[EpisodeSpec],
    opts: &FitOptions,
    command: &str,
    progress: &dyn Progress,
) -> Result<FitReport, String> {
    config.validate().map_err(|e| e.to_string())?;
    probe_writable(&opts.out).map_err(|e| format!("--out: {e}"))?;
    let cp = checkpoint_path(opts);
    if let Some(dir) = cp.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("--checkpoint-dir {}: {e}", dir.display()))?;
    }
    probe_writable(&cp).map_err(|e| format!("--checkpoint-dir: {e}"))?;
    let (nf, nc) = (fitting.len(), confirming.len());
    let mut fit = if opts.resume {
        let text = std::fs::read_to_string(&cp)
            .map_err(|e| format!("--resume: cannot read the checkpoint {}: {e}", cp.display()))?;
        TableFit::from_checkpoint(&text, &config, nf, nc)
            .map_err(|e| format!("{}: {e}", cp.display()))?
    } else {
        if cp.exists() {
            return Err(format!(
                "a checkpoint already exists at {}: pass --resume to continue it, or delete it to start again",
                cp.display()
            ));
        }
        TableFit::new(config.clone(), nf, nc).map_err(|e| e.to_string())?
    };
    let resumed_from = fit.batches();
    let pool = thread_pool(opts.threads)?;
    let bins = config.bins.clone();
    let t0 = std::time::Instant::now();
    let mut simulated = 0;
    let mut done_here = 0;
    while !fit.is_done() {
        if opts.stop_after.is_some_and(|n| done_here >= n) {
            break;
        }
        let jobs = fit.ask();
        progress.start(&fit.describe(), jobs.len() as u64, "episodes");
        let scores = run_jobs(&pool, &jobs, &bins, fitting, confirming, &|| progress.inc());
        progress.finish();
        let scores = scores?;
        simulated += jobs.len();
        fit.tell(&scores)?;
        write_atomic(&cp, &fit.checkpoint_json())?;
        done_here += 1;
    }
    let wall = t0.elapsed().as_secs_f64();
    let (start_successes, final_successes, changed_bins) = fit.outcome();
    let log = fit.log().to_vec();
    let finished = fit.is_done();
    if finished {
        write_atomic(&opts.out, &fit.finished_dataset_json(command)?)?;
        let _ = std::fs::remove_file(&cp);
    }
    Ok(FitReport {
        out: opts.out.display().to_string(),
        finished,
        resumed_from_batch: resumed_from,
        episodes_simulated: simulated,
        wall_seconds: wall,
        start_successes,
        final_successes,
        changed_bins,
        log,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{Controller, OracleController, TableController, TripodController};
    use crate::eval::{evaluation_episodes, EvalTerrain, PathSpec, DEFAULT_PARAM_RAMP};
    use crate::progress::Silent;
    use hexcpg_env::Observation;
    use std::path::Path;

    fn score(success: bool) -> EpisodeScore {
        EpisodeScore {
            success,
            progress: 0.5,
            visited: 1,
        }
    }

    /// The race rule on synthetic outcomes with known answers.
    #[test]
    fn the_race_keeps_only_a_significantly_better_candidate() {
        let scores = |v: &[bool]| v.iter().map(|&s| score(s)).collect::<Vec<_>>();
        // c = 4, b = 0: P(X >= 4 | n = 4) = 1/16 = 0.0625 < 0.10: kept.
        let inc = scores(&[false, false, false, false, true, true]);
        let better = scores(&[true, true, true, true, true, true]);
        let (b, c, p, kept) = race(&inc, &better, 0.10);
        assert_eq!((b, c, p, kept), (0, 4, 0.0625, true));
        // An equal count is never kept, whatever alpha.
        let equal = scores(&[true, true, false, false, false, false]);
        let (b, c, _, kept) = race(&inc, &equal, 1.0);
        assert_eq!((b, c, kept), (2, 2, false));
        // c = 3, b = 0: p = 1/8 = 0.125, just above 0.10: not kept; it is at alpha 0.13.
        let three = scores(&[true, true, true, false, true, true]);
        let (b, c, p, kept) = race(&inc, &three, 0.10);
        assert_eq!((b, c, kept), (0, 3, false));
        assert!((p - 0.125).abs() < 1e-12, "{p}");
        assert!(race(&inc, &three, 0.13).3);
        // A worse candidate is not kept.
        assert!(!race(&better, &inc, 1.0).3);
        // p is never below alpha when it equals it: 0.0625 at alpha 0.0625.
        assert!(!race(&inc, &better, 0.0625).3);
    }

    fn tiny_specs(seed: u64, runs: usize) -> Vec<EpisodeSpec> {
        let path =
            PathSpec::from_json(r#"{"waypoints": [[0,0],[1.5,0],[2.5,0.8]]}"#, "short").unwrap();
        let mut specs = evaluation_episodes(
            &[seed],
            &[path],
            &[EvalTerrain::Nonflat],
            runs,
            &RobotModel::standard(),
            DEFAULT_PARAM_RAMP,
            1.0,
        )
        .unwrap();
        for s in &mut specs {
            // Short episodes: 12 s.
            s.max_steps = s.max_steps.min(24);
        }
        specs
    }

    fn selection(n: usize) -> Selection {
        Selection {
            seeds: vec![1],
            runs: n,
            terrains: vec![EvalTerrain::Nonflat],
            paths: vec![0],
            robot: "standard".into(),
            param_ramp: DEFAULT_PARAM_RAMP,
            roughness_radius: 1.0,
            episodes: n,
            course_episodes: n,
        }
    }

    /// Two bins (H below or above 0.04 m, one |B| column), population 3, 1 generation, 2
    /// sweeps, alpha 1 so that any better candidate is kept.
    fn tiny_config() -> FitConfig {
        let bins = Bins {
            h_edges: vec![0.04],
            b_edges: vec![],
            merge: Vec::new(),
        };
        FitConfig {
            order: vec![1, 0],
            bins,
            start: crate::defaults::tuned_tripod().unwrap().winner,
            population: 3,
            generations: 1,
            sigma: 0.3,
            sweeps: 2,
            alpha: 1.0,
            seed: 5,
            fitting: selection(3),
            confirming: selection(3),
        }
    }

    /// Copy instead of simulate: a candidate for a bin the incumbent never entered in an
    /// episode gives exactly the incumbent's result there (every bin of the registered 9 is
    /// tried on every episode); where it did enter, the candidate changes the episode.
    #[test]
    fn copying_the_incumbent_where_the_bin_is_not_visited_is_exact() {
        let specs = tiny_specs(2, 3);
        let bins = Bins::default();
        let start = vec![tripod_entry(&tiny_config().start); bins.cells()];
        let other = PgmParams {
            a1: 0.05,
            a2: 0.07,
            b: 0.09,
            h: 0.16,
            k: [1.0, 2.5, 3.0, 4.5, 0.5],
        };
        let (mut copied, mut changed) = (0, 0);
        for spec in &specs {
            let (base, visited) = simulate(spec, &bins, &start).unwrap();
            assert_ne!(visited, 0);
            for bin in 0..bins.cells() {
                let mut t = start.clone();
                t[bin] = other;
                let (r, v) = simulate(spec, &bins, &t).unwrap();
                if visited & (1u64 << bin) == 0 {
                    assert_eq!(r, base, "bin {bin} never entered: the same episode");
                    assert_eq!(v, visited);
                    copied += 1;
                } else if r != base {
                    changed += 1;
                }
            }
        }
        assert!(
            copied > 0 && changed > 0,
            "{copied} copied, {changed} changed"
        );
    }

    fn run_tiny(dir: &Path, threads: usize, stop_after: Option<usize>, resume: bool) -> FitReport {
        let fitting = tiny_specs(2, 3);
        let confirming = tiny_specs(3, 3);
        let opts = FitOptions {
            out: dir.join("table.json"),
            checkpoint_dir: None,
            resume,
            threads,
            stop_after,
        };
        run(tiny_config(), &fitting, &confirming, &opts, "cmd", &Silent).unwrap()
    }

    /// A fit interrupted after two batches and resumed writes the same table as one run
    /// straight through, with 1 and with 2 threads; the table plays through the oracle as
    /// the table controller does.
    #[test]
    fn a_resumed_fit_equals_an_uninterrupted_one() {
        let root = std::env::temp_dir().join(format!("hexcpg-fit-{}", std::process::id()));
        let dirs: Vec<PathBuf> = (0..3).map(|i| root.join(i.to_string())).collect();
        for d in &dirs {
            std::fs::create_dir_all(d).unwrap();
        }
        let whole = run_tiny(&dirs[0], 2, None, false);
        assert!(whole.finished);
        let two = run_tiny(&dirs[1], 1, Some(2), false);
        assert!(!two.finished);
        assert!(dirs[1].join(CHECKPOINT_FILE).exists());
        assert!(!dirs[1].join("table.json").exists());
        // A second fresh start refuses to overwrite the checkpoint.
        let fitting = tiny_specs(2, 3);
        let opts = FitOptions {
            out: dirs[1].join("table.json"),
            checkpoint_dir: None,
            resume: false,
            threads: 1,
            stop_after: None,
        };
        let e = run(tiny_config(), &fitting, &fitting, &opts, "cmd", &Silent).unwrap_err();
        assert!(e.contains("--resume"), "{e}");
        let rest = run_tiny(&dirs[1], 1, None, true);
        assert!(rest.finished);
        assert_eq!(rest.resumed_from_batch, 2);
        let one = run_tiny(&dirs[2], 1, None, false);
        let text = |d: &Path| std::fs::read_to_string(d.join("table.json")).unwrap();
        assert_eq!(text(&dirs[0]), text(&dirs[1]), "resumed = uninterrupted");
        assert_eq!(text(&dirs[0]), text(&dirs[2]), "1 thread = 2 threads");
        assert_eq!(whole.log, rest.log);
        assert_eq!(whole.log, one.log);
        assert!(!dirs[0].join(CHECKPOINT_FILE).exists());
        // The schedule: 2 bins in the first sweep, each with 3 candidates and a race.
        let first: Vec<&BinLog> = whole.log.iter().filter(|l| l.sweep == 1).collect();
        assert_eq!(first.iter().map(|l| l.bin).collect::<Vec<_>>(), vec![1, 0]);
        for l in &whole.log {
            assert_eq!(l.candidates.len(), 3);
            let best = l
                .candidates
                .iter()
                .find(|c| c.index == l.race.candidate)
                .unwrap();
            assert!(l.candidates.iter().all(|c| c.successes <= best.successes));
            assert_eq!(l.race.kept, l.race.c > l.race.b, "alpha 1: kept iff better");
            for c in &l.candidates {
                c.params.validate().unwrap();
                assert!(c.simulated <= 3);
            }
        }
        // A second sweep only over the bins the first changed.
        let changed: Vec<usize> = first
            .iter()
            .filter(|l| l.race.kept)
            .map(|l| l.bin)
            .collect();
        let second: Vec<usize> = whole
            .log
            .iter()
            .filter(|l| l.sweep == 2)
            .map(|l| l.bin)
            .collect();
        assert_eq!(second, changed);
        // The dataset: one record per bin, played by the oracle as by the table.
        let ds = Dataset::load(&dirs[0].join("table.json")).unwrap();
        assert_eq!(ds.records.len(), 2);
        assert_eq!(ds.config["fit_table"]["command"], "cmd");
        let mut table = TableController::of_records(&ds.records).unwrap();
        assert_eq!(table.bins, tiny_config().bins);
        let mut oracle = OracleController::new(&ds).unwrap();
        let (_, mut o): (_, Observation) =
            hexcpg_env::Episode::reset(0, &hexcpg_env::EpisodeConfig::default()).unwrap();
        for h in [0.0, 0.03, 0.04, 0.09] {
            for c in [-0.6, -0.1, 0.0, 0.2, 0.5] {
                o.obstacle_ahead = h;
                o.curvature_cmd = c;
                assert_eq!(oracle.act_pgm(&o), table.act_pgm(&o), "{h} {c}");
            }
        }
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// The table's records: the grid, what the table plays at each point, after a library's
    /// records; a dataset that is not a table is refused.
    #[test]
    fn table_records_are_the_grid_after_the_library() {
        assert_eq!(grid(0.1, 0.01, false).len(), 11);
        assert_eq!(grid(0.1, 0.01, false)[3], 0.03);
        let b = grid(1.0, 0.05, true);
        assert_eq!((b.len(), b[0], b[20], b[40]), (41, -1.0, 0.0, 1.0));
        assert_eq!(grid(0.0, 0.01, false), vec![0.0]);
        let config = tiny_config();
        let fit = TableFit::new(config.clone(), 1, 1).unwrap();
        let table = fit
            .dataset(serde_json::json!({"fit_table": {"command": "c"}}))
            .unwrap();
        let lib = crate::defaults::dataset().unwrap();
        let (hs, bs) = (grid(0.1, 0.05, false), grid(0.4, 0.2, true));
        let ds = table_records(&table, Some(&lib), &hs, &bs, "cmd").unwrap();
        assert_eq!(ds.records.len(), lib.records.len() + 15);
        assert_eq!(ds.records[..lib.records.len()], lib.records[..]);
        assert_eq!(ds.runs, lib.runs);
        assert_eq!(ds.density(), lib.density());
        assert_eq!(ds.config["table_records"]["table_fit"], "c");
        let ctl = TableController::of_records(&table.records).unwrap();
        for r in &ds.records[lib.records.len()..] {
            assert_eq!(r.pgm, ctl.play_at(r.obstacle_height, r.curvature));
            assert!(r.table_play.is_some() && r.table_bin.is_none());
        }
        // The records round-trip through the file format.
        assert_eq!(Dataset::from_json(&ds.to_json()).unwrap(), ds);
        let e = table_records(&lib, None, &hs, &bs, "cmd").unwrap_err();
        assert!(e.contains("not a table dataset"), "{e}");
    }

    /// The start table's baseline is the tuned tripod's outcome on the same episodes.
    #[test]
    fn the_baseline_is_the_tuned_tripod() {
        let specs = tiny_specs(4, 2);
        let config = tiny_config();
        let mut fit = TableFit::new(config.clone(), 2, 2).unwrap();
        let jobs = fit.ask();
        assert_eq!(jobs.len(), 4);
        let scores: Vec<EpisodeScore> = jobs
            .iter()
            .map(|j| run_job(j, &config.bins, &specs, &specs).unwrap())
            .collect();
        for (j, s) in jobs.iter().zip(&scores) {
            let mut t = TripodController::tuned(config.start);
            let r = run_episode(&specs[j.episode], &mut t).unwrap();
            assert_eq!((r.success, r.progress), (s.success, s.progress));
        }
        fit.tell(&scores).unwrap();
        // The first generation of the first bin in the order (1): every candidate on the
        // fitting episodes that entered it, no others.
        let entered = scores[..2].iter().filter(|s| s.visited & 0b10 != 0).count();
        let next = fit.ask();
        assert_eq!(next.len(), 3 * entered);
        assert!(next.iter().all(|j| j.split == Split::Fitting
            && scores[j.episode].visited & 0b10 != 0
            && j.table[0] == tripod_entry(&config.start)));
        let e = fit.tell(&scores[..1]).unwrap_err();
        assert!(e.contains("1 scores for"), "{e}");
    }
}
