//! The probabilistic graphical model (DESIGN.md section 7): a factor graph of neural factors
//! over the paper's 9 CPG parameters, trained on the GA dataset, and beam-search inference.
//!
//! Factors, with the paper's conditioning sets (context `C = (E, B, M)`: roughness, desired
//! curvature, robot model):
//!
//! ```text
//! p(a1 | C)   p(b | C)   p(a2 | C, a1, b)   p(h | C, a1, b)
//! p(k_i | C, a1, a2, b, h, k_1..k_(i-1))      i = 1..5
//! ```
//!
//! Each factor is a multilayer perceptron (3 hidden layers x 30 ReLU units) whose output is a
//! categorical distribution over the bins of its variable's range. Its input is the normalised
//! context (6 values: `E`, `B`, the 4 features of `M`) followed by **only its parents**, each as
//! the centre of its bin: a linear variable (`a1`, `a2`, `b`, `h`) mapped affinely from its range
//! to `[-1, 1]`, a phase `k_j` as `(cos k_j, sin k_j)` (phases are circular). Training uses
//! candle-nn (AdamW, full batch, cross-entropy, seeded initialisation, a held-out split for early
//! stopping and the report). Inference is a plain forward pass over the saved weights
//! ([`Factor::log_probs`]; checked against candle's own forward pass in a test).
//!
//! Bins ([`default_binnings`]): 14 for `a1`/`a2`, 11 for `b`, 9 for `h` (equal-width cells,
//! value = cell centre), 12 for each phase centred on the multiples of 30 deg, so that the tripod
//! (`k = pi`), ripple (`2 pi/3, pi, 4 pi/3`) and wave (`5 pi/3`) patterns are all bin centres.
//!
//! Beam search ([`PgmModel::beam_search`]) assigns the variables in the order
//! `(a1, b) -> (a2, h) -> k1 -> ... -> k5`; the score of a partial assignment is the sum of the
//! log-probabilities of its factors; the `K` best full assignments are returned with their
//! probabilities normalised over the `K`. [`PgmModel::beam_search_with_evidence`] clamps some
//! variables to given bins (the controller's hysteresis clamps the phase pattern).

use std::f64::consts::PI;
use std::path::Path;

use candle_core::{Device, Tensor, Var, D};
use candle_nn::{Linear, Module, Optimizer};
use hexcpg_env::params::{PgmParams, A_RANGE, B_RANGE, H_RANGE, NUM_PGM_PARAMS, PGM_PARAM_NAMES};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, Record};

/// Value of [`PgmModel::format`].
pub const MODEL_FORMAT: &str = "hexcpg-pgm-model";
/// Current [`PgmModel::version`].
pub const MODEL_VERSION: u32 = 1;
/// Number of context inputs: `E`, `B` and the 4 features of `M`.
pub const CONTEXT_DIM: usize = 6;
/// Hidden layers per factor network.
pub const HIDDEN_LAYERS: usize = 3;
/// Units per hidden layer.
pub const HIDDEN_UNITS: usize = 30;

/// Index of each variable in the PGM vector order `a1, a2, b, h, k1..k5`.
pub mod var {
    /// `a1`: step length of the right legs.
    pub const A1: usize = 0;
    /// `a2`: step length of the left legs.
    pub const A2: usize = 1;
    /// `b`: step height.
    pub const B: usize = 2;
    /// `h`: body height.
    pub const H: usize = 3;
    /// `k1`; `k_i` is `K1 + i - 1`.
    pub const K1: usize = 4;
}

/// The parents of each variable's factor (indices in the PGM vector order), the paper's
/// conditioning sets.
pub fn parents(variable: usize) -> Vec<usize> {
    match variable {
        var::A1 | var::B => vec![],
        var::A2 | var::H => vec![var::A1, var::B],
        k if (var::K1..NUM_PGM_PARAMS).contains(&k) => {
            let mut p = vec![var::A1, var::A2, var::B, var::H];
            p.extend(var::K1..k);
            p
        }
        _ => panic!("variable index {variable} out of range"),
    }
}

/// Discretisation of one parameter's range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Binning {
    /// Lower end of the range.
    pub lo: f64,
    /// Upper end of the range.
    pub hi: f64,
    /// Number of bins.
    pub bins: usize,
    /// Circular (a phase on `[0, 2 pi)`): bin `j` is centred on `2 pi j / bins`. Otherwise the
    /// range is cut into `bins` equal cells and bin `j` is the centre of cell `j`.
    pub circular: bool,
}

impl Binning {
    /// Equal cells over `range`.
    pub fn linear(range: (f64, f64), bins: usize) -> Binning {
        Binning {
            lo: range.0,
            hi: range.1,
            bins,
            circular: false,
        }
    }

    /// `bins` bins centred on the multiples of `2 pi / bins`.
    pub fn circular(bins: usize) -> Binning {
        Binning {
            lo: 0.0,
            hi: 2.0 * PI,
            bins,
            circular: true,
        }
    }

    /// The bin holding `x` (values outside the range go to the end bins).
    pub fn index(&self, x: f64) -> usize {
        if self.circular {
            let w = 2.0 * PI / self.bins as f64;
            ((x / w).round().rem_euclid(self.bins as f64) as usize) % self.bins
        } else {
            let w = (self.hi - self.lo) / self.bins as f64;
            (((x - self.lo) / w).floor().max(0.0) as usize).min(self.bins - 1)
        }
    }

    /// The value of bin `j` (its centre).
    pub fn centre(&self, j: usize) -> f64 {
        if self.circular {
            2.0 * PI * j as f64 / self.bins as f64
        } else {
            let w = (self.hi - self.lo) / self.bins as f64;
            self.lo + (j as f64 + 0.5) * w
        }
    }

    /// Width of the network input that encodes this variable as a parent (1 or 2).
    pub fn input_width(&self) -> usize {
        if self.circular {
            2
        } else {
            1
        }
    }

    /// Appends the parent encoding of bin `j`: `[-1, 1]` affinely, or `(cos, sin)`.
    fn encode(&self, j: usize, out: &mut Vec<f32>) {
        let c = self.centre(j);
        if self.circular {
            out.push(c.cos() as f32);
            out.push(c.sin() as f32);
        } else {
            out.push((2.0 * (c - self.lo) / (self.hi - self.lo) - 1.0) as f32);
        }
    }
}

/// The default binning of each variable (PGM vector order): 14 bins for `a1`, `a2`, 11 for
/// `b`, 9 for `h`, 12 for each phase.
pub fn default_binnings() -> [Binning; NUM_PGM_PARAMS] {
    let k = Binning::circular(12);
    [
        Binning::linear(A_RANGE, 14),
        Binning::linear(A_RANGE, 14),
        Binning::linear(B_RANGE, 11),
        Binning::linear(H_RANGE, 9),
        k,
        k,
        k,
        k,
        k,
    ]
}

/// The PGM's evidence about the situation: `C = (E, B, M)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Context {
    /// Terrain roughness `E` (m).
    pub roughness: f64,
    /// Desired curvature `B` (1/m, positive = left).
    pub curvature: f64,
    /// Robot model features `M`.
    pub model: [f64; 4],
}

impl Context {
    /// As the raw 6-vector `(E, B, M)`.
    pub fn to_array(&self) -> [f64; CONTEXT_DIM] {
        [
            self.roughness,
            self.curvature,
            self.model[0],
            self.model[1],
            self.model[2],
            self.model[3],
        ]
    }
}

/// Normalisation of the context inputs: values are clamped to the training data's range
/// (`min..max`, so the networks never extrapolate) and then standardised by the training mean
/// and standard deviation (a constant feature gets standard deviation 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalisation {
    /// Per-input mean.
    pub mean: [f64; CONTEXT_DIM],
    /// Per-input standard deviation.
    pub std: [f64; CONTEXT_DIM],
    /// Per-input minimum seen in training.
    pub min: [f64; CONTEXT_DIM],
    /// Per-input maximum seen in training.
    pub max: [f64; CONTEXT_DIM],
}

impl Normalisation {
    fn fit(rows: &[[f64; CONTEXT_DIM]]) -> Normalisation {
        let n = rows.len().max(1) as f64;
        let mut mean = [0.0; CONTEXT_DIM];
        let mut std = [0.0; CONTEXT_DIM];
        let mut min = [f64::INFINITY; CONTEXT_DIM];
        let mut max = [f64::NEG_INFINITY; CONTEXT_DIM];
        for r in rows {
            for i in 0..CONTEXT_DIM {
                mean[i] += r[i] / n;
                min[i] = min[i].min(r[i]);
                max[i] = max[i].max(r[i]);
            }
        }
        for r in rows {
            for i in 0..CONTEXT_DIM {
                std[i] += (r[i] - mean[i]).powi(2) / n;
            }
        }
        for s in &mut std {
            *s = if *s > 1e-18 { s.sqrt() } else { 1.0 };
        }
        Normalisation {
            mean,
            std,
            min,
            max,
        }
    }

    /// The normalised network input of a context.
    pub fn apply(&self, c: &Context) -> [f32; CONTEXT_DIM] {
        let raw = c.to_array();
        std::array::from_fn(|i| {
            let v = raw[i].clamp(self.min[i], self.max[i]);
            ((v - self.mean[i]) / self.std[i]) as f32
        })
    }
}

/// One dense layer: `y = W x + b`, `W` row-major `(out, in)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dense {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Weights, row-major `(outputs, inputs)`.
    pub weight: Vec<f32>,
    /// Biases.
    pub bias: Vec<f32>,
}

/// Held-out and training figures of one factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FactorReport {
    /// Variable name (`a1`, ..., `k5`).
    pub variable: String,
    /// Parent names.
    pub parents: Vec<String>,
    /// Bins of the output.
    pub bins: usize,
    /// Cross-entropy (nats) on the training split at the kept weights.
    pub train_loss: f64,
    /// Cross-entropy on the held-out split with the initial (untrained) weights.
    pub heldout_loss_initial: f64,
    /// Cross-entropy on the held-out split at the kept weights (`-` mean log-likelihood).
    pub heldout_loss: f64,
    /// Mean log-likelihood per held-out record (nats) = `-heldout_loss`.
    pub heldout_log_likelihood: f64,
    /// Fraction of held-out records whose bin is the factor's most probable one.
    pub heldout_accuracy: f64,
    /// Same for the training split.
    pub train_accuracy: f64,
    /// Epoch of the kept weights (best held-out loss; the last epoch without a held-out split).
    pub best_epoch: usize,
}

/// The training report stored with the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingReport {
    /// Training settings.
    pub config: TrainConfig,
    /// Records used (the dataset's, less those over `max_fell_fraction`).
    pub records: usize,
    /// Records in the training split.
    pub train_records: usize,
    /// Records in the held-out split.
    pub heldout_records: usize,
    /// One entry per factor, PGM vector order.
    pub factors: Vec<FactorReport>,
    /// Sum of the factors' held-out cross-entropies: the joint held-out negative
    /// log-likelihood per record (nats).
    pub heldout_joint_nll: f64,
}

/// Training settings (`hexcpg train` flags). A missing field reads as its default, so model
/// files written before a setting existed still load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Full-batch AdamW steps per factor. Default 3000.
    pub epochs: usize,
    /// Fraction of records held out, in `[0, 0.9]`. Default 0.2.
    pub holdout: f64,
    /// Seed of the split and the initial weights. Default 0.
    pub seed: u64,
    /// AdamW learning rate. Default 0.003.
    pub learning_rate: f64,
    /// AdamW decoupled weight decay. Default 0.0001.
    pub weight_decay: f64,
    /// Held-out loss evaluated every this many epochs (early stopping). Default 10.
    pub eval_every: usize,
    /// Which curvature of a record is its behaviour `B`. Default [`Behaviour::Realized`]: on
    /// the shipped dataset it lowered the course's mean cross-track error from 0.24 to 0.15 m
    /// (seed 0), 0.18 to 0.12 m (seed 1) and 0.28 to 0.17 m (seed 7, 30 runs a path) at about
    /// the same successes and kept flat terrain at 0.04-0.06 m, each with one training seed
    /// (the spread between training seeds is larger: README, "The PGM controller");
    /// [`Behaviour::Commanded`] is the paper's label. A file without the field was written before it existed, with
    /// commanded labels, and reads so.
    #[serde(default = "Behaviour::commanded")]
    pub behaviour: Behaviour,
    /// Which roughness of a record is its terrain `E`. Default
    /// [`RoughnessLabel::HeightMean`]. A file without the field was written before it
    /// existed, with measured labels, and reads so.
    #[serde(default = "RoughnessLabel::measured")]
    pub roughness_label: RoughnessLabel,
    /// Records whose fraction of fields with a fall exceeds this are left out, in `[0, 1]`
    /// (1 = keep every record): the fraction of the record's validation on unseen fields
    /// (`hexcpg validate`) when it has one, else the GA's own. Default 0: only gaits that
    /// never fell, as for the shipped model (chosen with commanded labels on the course,
    /// selection seed 1: 24 successes of 30, against 20 with 0.25).
    pub max_fell_fraction: f64,
}

/// The curvature that labels a record's behaviour `B` in training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Behaviour {
    /// The curvature the GA commanded (the paper's label).
    Commanded,
    /// The curvature the parameters realized (mean over the GA's fields): hindsight labels,
    /// so the PGM learns which parameters produce a curvature rather than which were asked for.
    Realized,
}

impl Behaviour {
    /// [`Behaviour::Commanded`] (the value a file without the field reads as).
    pub fn commanded() -> Behaviour {
        Behaviour::Commanded
    }

    /// Parses `commanded` or `realized`.
    pub fn parse(s: &str) -> Result<Behaviour, String> {
        match s {
            "commanded" => Ok(Behaviour::Commanded),
            "realized" => Ok(Behaviour::Realized),
            other => Err(format!(
                "unknown behaviour {other:?}; allowed: commanded, realized"
            )),
        }
    }
}

/// The roughness that labels a record's terrain `E` in training.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RoughnessLabel {
    /// The record's own measured `E`: the mean over its GA fields and control periods (the
    /// paper's label).
    Measured,
    /// The mean measured `E` of every record of the dataset with the record's obstacle height:
    /// one label per terrain instead of one per record, so the noise of a record's few fields
    /// and of its gait's path over them (records of the 0.10 m fields range 0.0060-0.0100)
    /// does not become a false link between `E` and the parameters (in the shipped dataset
    /// only the 0.10 m runs with `c = +-1` measured `E` above 0.0086, so a high `E` meant
    /// "walk a circle").
    HeightMean,
}

impl RoughnessLabel {
    /// [`RoughnessLabel::Measured`] (the value a file without the field reads as).
    pub fn measured() -> RoughnessLabel {
        RoughnessLabel::Measured
    }

    /// Parses `measured` or `height-mean`.
    pub fn parse(s: &str) -> Result<RoughnessLabel, String> {
        match s {
            "measured" => Ok(RoughnessLabel::Measured),
            "height-mean" => Ok(RoughnessLabel::HeightMean),
            other => Err(format!(
                "unknown roughness label {other:?}; allowed: measured, height-mean"
            )),
        }
    }
}

/// Replaces each record's roughness by the mean roughness of the records of `all` with the
/// same obstacle height (summed in `all`'s order); a height absent from `all` keeps the
/// record's own value.
pub fn relabel_roughness_by_height(records: &mut [Record], all: &[Record]) {
    let means = crate::dataset::mean_by_height(all, |r| r.roughness);
    for r in records {
        if let Some([_, m]) = means.iter().find(|[h, _]| *h == r.obstacle_height) {
            r.roughness = *m;
        }
    }
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            epochs: 3000,
            holdout: 0.2,
            seed: 0,
            learning_rate: 0.003,
            weight_decay: 1e-4,
            eval_every: 10,
            behaviour: Behaviour::Realized,
            roughness_label: RoughnessLabel::HeightMean,
            max_fell_fraction: 0.0,
        }
    }
}

impl TrainConfig {
    /// Checks the settings; the error names the field and its range.
    pub fn validate(&self) -> Result<(), String> {
        let chk = |name: &str, v: f64, lo: f64, hi: f64| {
            if !(v.is_finite() && v >= lo && v <= hi) {
                Err(format!("{name} = {v} is out of range [{lo}, {hi}]"))
            } else {
                Ok(())
            }
        };
        chk("epochs", self.epochs as f64, 1.0, 1e6)?;
        chk("holdout", self.holdout, 0.0, 0.9)?;
        chk("learning_rate", self.learning_rate, 1e-6, 1.0)?;
        chk("weight_decay", self.weight_decay, 0.0, 1.0)?;
        chk("eval_every", self.eval_every as f64, 1.0, 1e6)?;
        chk("max_fell_fraction", self.max_fell_fraction, 0.0, 1.0)
    }
}

/// One factor: `p(variable | context, parents)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factor {
    /// Variable index (PGM vector order).
    pub variable: usize,
    /// Parent variable indices, in input order.
    pub parents: Vec<usize>,
    /// The network: 3 hidden ReLU layers and a linear output layer of logits.
    pub layers: Vec<Dense>,
}

impl Factor {
    /// Network input for a normalised context and an assignment of bins (only the parents'
    /// entries of `bins` are read).
    pub fn input(
        &self,
        ctx: &[f32; CONTEXT_DIM],
        bins: &[usize; NUM_PGM_PARAMS],
        binnings: &[Binning; NUM_PGM_PARAMS],
    ) -> Vec<f32> {
        let mut x = Vec::with_capacity(CONTEXT_DIM + 2 * self.parents.len());
        x.extend_from_slice(ctx);
        for &p in &self.parents {
            binnings[p].encode(bins[p], &mut x);
        }
        x
    }

    /// Log-probabilities (natural log) of each bin of the variable: a plain forward pass.
    pub fn log_probs(
        &self,
        ctx: &[f32; CONTEXT_DIM],
        bins: &[usize; NUM_PGM_PARAMS],
        binnings: &[Binning; NUM_PGM_PARAMS],
    ) -> Vec<f64> {
        let x = self.input(ctx, bins, binnings);
        let logits = forward(&self.layers, &x);
        log_softmax(&logits)
    }
}

/// Plain forward pass: ReLU after every layer but the last.
fn forward(layers: &[Dense], x: &[f32]) -> Vec<f32> {
    let mut cur = x.to_vec();
    for (l, layer) in layers.iter().enumerate() {
        let mut next = layer.bias.clone();
        for (o, n) in next.iter_mut().enumerate() {
            let row = &layer.weight[o * layer.inputs..(o + 1) * layer.inputs];
            let mut s = 0.0f32;
            for (w, v) in row.iter().zip(&cur) {
                s += w * v;
            }
            *n += s;
        }
        if l + 1 < layers.len() {
            for v in &mut next {
                *v = v.max(0.0);
            }
        }
        cur = next;
    }
    cur
}

fn log_softmax(logits: &[f32]) -> Vec<f64> {
    let m = logits
        .iter()
        .fold(f64::NEG_INFINITY, |m, &v| m.max(v as f64));
    let lse = m + logits
        .iter()
        .map(|&v| (v as f64 - m).exp())
        .sum::<f64>()
        .ln();
    logits.iter().map(|&v| v as f64 - lse).collect()
}

/// One full assignment found by beam search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The 9 parameters (bin centres).
    pub params: PgmParams,
    /// Bin index of each variable (PGM vector order).
    pub bins: [usize; NUM_PGM_PARAMS],
    /// Sum of the factors' log-probabilities (nats).
    pub log_prob: f64,
    /// Probability normalised over the returned candidates.
    pub probability: f64,
}

/// Clamped variables for [`PgmModel::beam_search_with_evidence`]: `Some(bin)` fixes a variable.
pub type Evidence = [Option<usize>; NUM_PGM_PARAMS];

/// The trained PGM: binning, input normalisation, one network per factor, training report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PgmModel {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// [`MODEL_VERSION`].
    pub version: u32,
    /// Binning of each variable (PGM vector order).
    pub binnings: [Binning; NUM_PGM_PARAMS],
    /// Context normalisation.
    pub normalisation: Normalisation,
    /// Factors, PGM vector order (`a1, a2, b, h, k1..k5`).
    pub factors: Vec<Factor>,
    /// How it was trained and how well it does on held-out data.
    pub report: TrainingReport,
}

/// Stage order of the beam search: `(a1, b) -> (a2, h) -> k1 -> ... -> k5`.
pub const BEAM_STAGES: [&[usize]; 7] = [
    &[var::A1, var::B],
    &[var::A2, var::H],
    &[var::K1],
    &[var::K1 + 1],
    &[var::K1 + 2],
    &[var::K1 + 3],
    &[var::K1 + 4],
];

impl PgmModel {
    /// Parses a model from JSON; any problem is "not a valid PGM model file: ...".
    pub fn from_json(text: &str) -> Result<PgmModel, String> {
        let m: PgmModel =
            serde_json::from_str(text).map_err(|e| format!("not a valid PGM model file: {e}"))?;
        m.check()
            .map_err(|e| format!("not a valid PGM model file: {e}"))?;
        Ok(m)
    }

    /// Reads a model file.
    pub fn load(path: &Path) -> Result<PgmModel, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read model {}: {e}", path.display()))?;
        PgmModel::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The model as compact JSON (f32 weights round-trip exactly).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a model always serialises")
    }

    fn check(&self) -> Result<(), String> {
        if self.format != MODEL_FORMAT {
            return Err(format!(
                "format is {:?}, expected {MODEL_FORMAT:?}",
                self.format
            ));
        }
        if self.version != MODEL_VERSION {
            return Err(format!(
                "version {} (expected {MODEL_VERSION})",
                self.version
            ));
        }
        if self.factors.len() != NUM_PGM_PARAMS {
            return Err(format!(
                "{} factors, expected {NUM_PGM_PARAMS}",
                self.factors.len()
            ));
        }
        for (i, b) in self.binnings.iter().enumerate() {
            if b.bins < 2 || b.bins > 1000 || !(b.hi > b.lo) {
                return Err(format!("binnings[{i}] is degenerate"));
            }
        }
        for (i, f) in self.factors.iter().enumerate() {
            if f.variable != i || f.parents != parents(i) {
                return Err(format!("factors[{i}] has the wrong variable or parents"));
            }
            let mut width = CONTEXT_DIM
                + f.parents
                    .iter()
                    .map(|&p| self.binnings[p].input_width())
                    .sum::<usize>();
            if f.layers.len() != HIDDEN_LAYERS + 1 {
                return Err(format!("factors[{i}] has {} layers", f.layers.len()));
            }
            for (l, d) in f.layers.iter().enumerate() {
                if d.inputs != width
                    || d.weight.len() != d.inputs * d.outputs
                    || d.bias.len() != d.outputs
                    || d.weight.iter().chain(&d.bias).any(|v| !v.is_finite())
                {
                    return Err(format!("factors[{i}].layers[{l}] has bad shape or values"));
                }
                width = d.outputs;
            }
            if width != self.binnings[i].bins {
                return Err(format!(
                    "factors[{i}] outputs {width} bins, expected {}",
                    self.binnings[i].bins
                ));
            }
        }
        for v in self.normalisation.std {
            if !(v.is_finite() && v > 0.0) {
                return Err("normalisation.std must be positive".into());
            }
        }
        Ok(())
    }

    /// The parameters of a full assignment of bins.
    pub fn params_of(&self, bins: &[usize; NUM_PGM_PARAMS]) -> PgmParams {
        let v: Vec<f64> = (0..NUM_PGM_PARAMS)
            .map(|i| self.binnings[i].centre(bins[i]))
            .collect();
        PgmParams {
            a1: v[0],
            a2: v[1],
            b: v[2],
            h: v[3],
            k: [v[4], v[5], v[6], v[7], v[8]],
        }
    }

    /// The bins of a parameter set.
    pub fn bins_of(&self, p: &PgmParams) -> [usize; NUM_PGM_PARAMS] {
        let v = p.to_vec();
        std::array::from_fn(|i| self.binnings[i].index(v[i]))
    }

    /// Log-probabilities of the variable `variable`'s bins given the context and the parents'
    /// bins in `bins`.
    pub fn factor_log_probs(
        &self,
        variable: usize,
        ctx: &Context,
        bins: &[usize; NUM_PGM_PARAMS],
    ) -> Vec<f64> {
        let c = self.normalisation.apply(ctx);
        self.factors[variable].log_probs(&c, bins, &self.binnings)
    }

    /// Joint log-probability of a full assignment (sum over the 9 factors).
    pub fn log_prob(&self, ctx: &Context, bins: &[usize; NUM_PGM_PARAMS]) -> f64 {
        let c = self.normalisation.apply(ctx);
        (0..NUM_PGM_PARAMS)
            .map(|v| self.factors[v].log_probs(&c, bins, &self.binnings)[bins[v]])
            .sum()
    }

    /// Beam search with beam width `k` (at least 1): the `k` most probable parameter sets
    /// found, sorted by decreasing probability, probabilities normalised over them.
    pub fn beam_search(&self, ctx: &Context, k: usize) -> Vec<Candidate> {
        self.beam_search_with_evidence(ctx, k, &[None; NUM_PGM_PARAMS])
    }

    /// Beam search with some variables clamped to the given bins (their factors still score
    /// them). Out-of-range evidence bins are clamped to the last bin.
    pub fn beam_search_with_evidence(
        &self,
        ctx: &Context,
        k: usize,
        evidence: &Evidence,
    ) -> Vec<Candidate> {
        let k = k.max(1);
        let c = self.normalisation.apply(ctx);
        // (score, bins)
        let mut beams: Vec<(f64, [usize; NUM_PGM_PARAMS])> = vec![(0.0, [0; NUM_PGM_PARAMS])];
        for stage in BEAM_STAGES {
            let mut next: Vec<(f64, [usize; NUM_PGM_PARAMS])> = Vec::new();
            for (score, bins) in &beams {
                // Every variable of a stage depends only on earlier stages' variables.
                let lps: Vec<Vec<f64>> = stage
                    .iter()
                    .map(|&v| self.factors[v].log_probs(&c, bins, &self.binnings))
                    .collect();
                let choices: Vec<Vec<usize>> = stage
                    .iter()
                    .map(|&v| match evidence[v] {
                        Some(b) => vec![b.min(self.binnings[v].bins - 1)],
                        None => (0..self.binnings[v].bins).collect(),
                    })
                    .collect();
                // Cartesian product over the stage's (one or two) variables.
                let mut idx = vec![0usize; stage.len()];
                loop {
                    let mut nb = *bins;
                    let mut s = *score;
                    for (j, &v) in stage.iter().enumerate() {
                        let b = choices[j][idx[j]];
                        nb[v] = b;
                        s += lps[j][b];
                    }
                    next.push((s, nb));
                    let mut j = 0;
                    while j < stage.len() {
                        idx[j] += 1;
                        if idx[j] < choices[j].len() {
                            break;
                        }
                        idx[j] = 0;
                        j += 1;
                    }
                    if j == stage.len() {
                        break;
                    }
                }
            }
            next.sort_by(|x, y| y.0.total_cmp(&x.0).then_with(|| x.1.cmp(&y.1)));
            next.truncate(k);
            beams = next;
        }
        let max = beams[0].0;
        let z: f64 = beams.iter().map(|(s, _)| (s - max).exp()).sum();
        beams
            .into_iter()
            .map(|(s, bins)| Candidate {
                params: self.params_of(&bins),
                bins,
                log_prob: s,
                probability: (s - max).exp() / z,
            })
            .collect()
    }
}

/// The context of a dataset record (`B` per `behaviour`).
pub fn record_context(r: &Record, behaviour: Behaviour) -> Context {
    Context {
        roughness: r.roughness,
        curvature: match behaviour {
            Behaviour::Commanded => r.curvature,
            Behaviour::Realized => r.realized_curvature,
        },
        model: r.model,
    }
}

fn candle_err(e: candle_core::Error) -> String {
    format!("training failed: {e}")
}

/// Builds a factor's design matrix (row-major) and labels.
fn design(
    factor: &Factor,
    rows: &[usize],
    ctxs: &[[f32; CONTEXT_DIM]],
    bins: &[[usize; NUM_PGM_PARAMS]],
    binnings: &[Binning; NUM_PGM_PARAMS],
) -> (Vec<f32>, Vec<u32>, usize) {
    let mut x = Vec::new();
    let mut y = Vec::with_capacity(rows.len());
    let mut width = 0;
    for &r in rows {
        let inp = factor.input(&ctxs[r], &bins[r], binnings);
        width = inp.len();
        x.extend_from_slice(&inp);
        y.push(bins[r][factor.variable] as u32);
    }
    (x, y, width)
}

/// Candle modules of a factor's network.
fn candle_layers(layers: &[Dense], dev: &Device) -> Result<(Vec<Linear>, Vec<Var>), String> {
    let mut lin = Vec::new();
    let mut vars = Vec::new();
    for d in layers {
        let w = Var::from_vec(d.weight.clone(), (d.outputs, d.inputs), dev).map_err(candle_err)?;
        let b = Var::from_vec(d.bias.clone(), d.outputs, dev).map_err(candle_err)?;
        lin.push(Linear::new(
            w.as_tensor().clone(),
            Some(b.as_tensor().clone()),
        ));
        vars.push(w);
        vars.push(b);
    }
    Ok((lin, vars))
}

/// Candle forward pass (logits) of a network: the training graph, also used to check the plain
/// forward pass.
pub fn candle_forward(layers: &[Linear], x: &Tensor) -> candle_core::Result<Tensor> {
    let mut h = x.clone();
    for (i, l) in layers.iter().enumerate() {
        h = l.forward(&h)?;
        if i + 1 < layers.len() {
            h = h.relu()?;
        }
    }
    Ok(h)
}

/// Candle log-softmax of a network's output for a batch of inputs (row-major `(n, width)`):
/// the reference for the plain forward pass.
pub fn candle_log_probs(
    layers: &[Dense],
    x: &[f32],
    width: usize,
) -> Result<Vec<Vec<f32>>, String> {
    let dev = Device::Cpu;
    let (lin, _) = candle_layers(layers, &dev)?;
    let xt = Tensor::from_vec(x.to_vec(), (x.len() / width, width), &dev).map_err(candle_err)?;
    let out = candle_forward(&lin, &xt).map_err(candle_err)?;
    candle_nn::ops::log_softmax(&out, D::Minus1)
        .and_then(|t| t.to_vec2::<f32>())
        .map_err(candle_err)
}

fn snapshot(vars: &[Var], template: &[Dense]) -> Result<Vec<Dense>, String> {
    let mut out = Vec::new();
    for (i, d) in template.iter().enumerate() {
        let w: Vec<f32> = vars[2 * i]
            .as_tensor()
            .flatten_all()
            .and_then(|t| t.to_vec1())
            .map_err(candle_err)?;
        let b: Vec<f32> = vars[2 * i + 1].as_tensor().to_vec1().map_err(candle_err)?;
        out.push(Dense {
            inputs: d.inputs,
            outputs: d.outputs,
            weight: w,
            bias: b,
        });
    }
    Ok(out)
}

/// Mean cross-entropy and accuracy of a network on a design matrix (candle forward).
fn evaluate_split(lin: &[Linear], x: &Tensor, y: &Tensor, n: usize) -> Result<(f64, f64), String> {
    if n == 0 {
        return Ok((f64::NAN, f64::NAN));
    }
    let logits = candle_forward(lin, x).map_err(candle_err)?;
    let loss = candle_nn::loss::cross_entropy(&logits, y)
        .and_then(|l| l.to_scalar::<f32>())
        .map_err(candle_err)? as f64;
    let pred: Vec<u32> = logits
        .argmax(D::Minus1)
        .and_then(|t| t.to_vec1())
        .map_err(candle_err)?;
    let truth: Vec<u32> = y.to_vec1().map_err(candle_err)?;
    let hits = pred.iter().zip(&truth).filter(|(a, b)| a == b).count();
    Ok((loss, hits as f64 / n as f64))
}

/// Seeded PyTorch-style initialisation: weights and biases uniform in `+-1/sqrt(inputs)`.
fn init_layers(dims: &[usize], rng: &mut ChaCha8Rng) -> Vec<Dense> {
    dims.windows(2)
        .map(|w| {
            let (i, o) = (w[0], w[1]);
            let bound = 1.0 / (i as f64).sqrt();
            Dense {
                inputs: i,
                outputs: o,
                weight: (0..i * o)
                    .map(|_| rng.random_range(-bound..bound) as f32)
                    .collect(),
                bias: (0..o)
                    .map(|_| rng.random_range(-bound..bound) as f32)
                    .collect(),
            }
        })
        .collect()
}

/// Splits `n` records into (train, held-out) index lists with a seeded shuffle.
pub fn split(n: usize, holdout: f64, seed: u64) -> (Vec<usize>, Vec<usize>) {
    let mut idx: Vec<usize> = (0..n).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_5b17);
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        idx.swap(i, j);
    }
    let n_hold = ((n as f64) * holdout).round() as usize;
    let n_hold = if n_hold >= n {
        n.saturating_sub(1)
    } else {
        n_hold
    };
    let held = idx[..n_hold].to_vec();
    let mut train = idx[n_hold..].to_vec();
    train.sort_unstable();
    let mut held = held;
    held.sort_unstable();
    (train, held)
}

/// Trains the PGM on a dataset. `progress` is called after each factor with its index.
///
/// Deterministic: the split, the initial weights (ChaCha8 from `config.seed`) and candle's CPU
/// kernels are all deterministic, so the same dataset and settings give the same model bytes.
pub fn train(
    dataset: &Dataset,
    config: &TrainConfig,
    mut progress: impl FnMut(usize),
) -> Result<PgmModel, String> {
    config.validate()?;
    let mut records: Vec<Record> = dataset
        .records
        .iter()
        .filter(|r| r.robust_fell_fraction() <= config.max_fell_fraction)
        .cloned()
        .collect();
    if config.roughness_label == RoughnessLabel::HeightMean {
        relabel_roughness_by_height(&mut records, &dataset.records);
    }
    let records = &records;
    if records.len() < 2 {
        return Err(format!(
            "the dataset has {} records (with a fell fraction <= {}); training needs at least 2",
            records.len(),
            config.max_fell_fraction
        ));
    }
    let binnings = default_binnings();
    let (train_idx, held_idx) = split(records.len(), config.holdout, config.seed);
    let raw: Vec<[f64; CONTEXT_DIM]> = records
        .iter()
        .map(|r| record_context(r, config.behaviour).to_array())
        .collect();
    let train_rows: Vec<[f64; CONTEXT_DIM]> = train_idx.iter().map(|&i| raw[i]).collect();
    let normalisation = Normalisation::fit(&train_rows);
    let ctxs: Vec<[f32; CONTEXT_DIM]> = records
        .iter()
        .map(|r| normalisation.apply(&record_context(r, config.behaviour)))
        .collect();
    let bins: Vec<[usize; NUM_PGM_PARAMS]> = records
        .iter()
        .map(|r| {
            let v = r.pgm.to_vec();
            std::array::from_fn(|i| binnings[i].index(v[i]))
        })
        .collect();
    let dev = Device::Cpu;
    let mut factors = Vec::new();
    let mut reports = Vec::new();
    for variable in 0..NUM_PGM_PARAMS {
        let ps = parents(variable);
        let width = CONTEXT_DIM + ps.iter().map(|&p| binnings[p].input_width()).sum::<usize>();
        let mut rng = ChaCha8Rng::seed_from_u64(
            config.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (variable as u64 + 1),
        );
        let mut dims = vec![width];
        dims.extend([HIDDEN_UNITS; HIDDEN_LAYERS]);
        dims.push(binnings[variable].bins);
        let init = init_layers(&dims, &mut rng);
        let mut factor = Factor {
            variable,
            parents: ps,
            layers: init.clone(),
        };
        let (xtr, ytr, _) = design(&factor, &train_idx, &ctxs, &bins, &binnings);
        let (xho, yho, _) = design(&factor, &held_idx, &ctxs, &bins, &binnings);
        let ntr = ytr.len();
        let nho = yho.len();
        let xtr_t = Tensor::from_vec(xtr, (ntr, width), &dev).map_err(candle_err)?;
        let ytr_t = Tensor::from_vec(ytr, ntr, &dev).map_err(candle_err)?;
        let xho_t = Tensor::from_vec(xho, (nho, width), &dev).map_err(candle_err)?;
        let yho_t = Tensor::from_vec(yho, nho, &dev).map_err(candle_err)?;
        let (lin, vars) = candle_layers(&init, &dev)?;
        let (ho_initial, _) = evaluate_split(&lin, &xho_t, &yho_t, nho)?;
        let mut opt = candle_nn::AdamW::new(
            vars.clone(),
            candle_nn::ParamsAdamW {
                lr: config.learning_rate,
                weight_decay: config.weight_decay,
                ..Default::default()
            },
        )
        .map_err(candle_err)?;
        let mut best = (f64::INFINITY, 0usize, init.clone());
        for epoch in 1..=config.epochs {
            let logits = candle_forward(&lin, &xtr_t).map_err(candle_err)?;
            let loss = candle_nn::loss::cross_entropy(&logits, &ytr_t).map_err(candle_err)?;
            opt.backward_step(&loss).map_err(candle_err)?;
            if nho > 0 && (epoch % config.eval_every == 0 || epoch == config.epochs) {
                let (l, _) = evaluate_split(&lin, &xho_t, &yho_t, nho)?;
                if l < best.0 {
                    best = (l, epoch, snapshot(&vars, &init)?);
                }
            }
        }
        if nho == 0 {
            best = (f64::NAN, config.epochs, snapshot(&vars, &init)?);
        }
        factor.layers = best.2;
        let (lin_best, _) = candle_layers(&factor.layers, &dev)?;
        let (tr_loss, tr_acc) = evaluate_split(&lin_best, &xtr_t, &ytr_t, ntr)?;
        let (ho_loss, ho_acc) = evaluate_split(&lin_best, &xho_t, &yho_t, nho)?;
        reports.push(FactorReport {
            variable: PGM_PARAM_NAMES[variable].to_string(),
            parents: factor
                .parents
                .iter()
                .map(|&p| PGM_PARAM_NAMES[p].to_string())
                .collect(),
            bins: binnings[variable].bins,
            train_loss: tr_loss,
            heldout_loss_initial: ho_initial,
            heldout_loss: ho_loss,
            heldout_log_likelihood: -ho_loss,
            heldout_accuracy: ho_acc,
            train_accuracy: tr_acc,
            best_epoch: best.1,
        });
        factors.push(factor);
        progress(variable);
    }
    let heldout_joint_nll = reports.iter().map(|r| r.heldout_loss).sum();
    let model = PgmModel {
        format: MODEL_FORMAT.into(),
        version: MODEL_VERSION,
        binnings,
        normalisation,
        factors,
        report: TrainingReport {
            config: config.clone(),
            records: records.len(),
            train_records: train_idx.len(),
            heldout_records: held_idx.len(),
            factors: reports,
            heldout_joint_nll,
        },
    };
    model.check()?;
    Ok(model)
}

/// Helpers for tests (a synthetic dataset with a known dependence on `E` and `B`).
pub mod synthetic {
    use super::*;
    use crate::dataset::{Provenance, DATASET_FORMAT, DATASET_VERSION};
    use hexcpg_env::params::Gait;

    /// `n` random records: `a1 - a2` grows with `B`, `b` and `h` grow with `E`, the phase
    /// pattern is tripod on smooth ground and ripple on rough ground, plus noise.
    pub fn dataset(n: usize, seed: u64) -> Dataset {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut records = Vec::new();
        for i in 0..n {
            let e: f64 = rng.random_range(0.0..0.01);
            let c: f64 = [-1.0, -0.4, -0.2, 0.0, 0.2, 0.4, 1.0][rng.random_range(0..7)];
            let noise = |rng: &mut ChaCha8Rng, s: f64| rng.random_range(-s..s);
            let a0 = 0.08 + noise(&mut rng, 0.01);
            let d = 0.5 * c.clamp(-0.8, 0.8) * a0 + noise(&mut rng, 0.004);
            let gait = if e > 0.005 {
                Gait::Ripple
            } else {
                Gait::Tripod
            };
            let pgm = PgmParams {
                a1: (a0 + d).clamp(A_RANGE.0, A_RANGE.1),
                a2: (a0 - d).clamp(A_RANGE.0, A_RANGE.1),
                b: (0.04 + 6.0 * e + noise(&mut rng, 0.005)).clamp(B_RANGE.0, B_RANGE.1),
                h: (0.18 + 4.0 * e + noise(&mut rng, 0.01)).clamp(H_RANGE.0, H_RANGE.1),
                k: gait.k(),
            };
            records.push(Record {
                obstacle_height: e * 10.0,
                roughness: e,
                curvature: c,
                realized_curvature: c,
                robot: "standard".into(),
                model: [1.0, 0.0, 1.0, 0.0],
                pgm,
                cpg: pgm.expand().to_vec(),
                fitness: 1.0,
                fell_fraction: 0.0,
                mirrored: false,
                provenance: Provenance {
                    run: 0,
                    seed,
                    generation: 0,
                    rank: i,
                },
                validation: None,
            });
        }
        Dataset {
            format: DATASET_FORMAT.into(),
            version: DATASET_VERSION,
            config: serde_json::json!({"synthetic": true}),
            runs: vec![],
            records,
        }
    }

    /// A quickly trained model on [`dataset`] (for tests).
    pub fn model(epochs: usize) -> PgmModel {
        let ds = dataset(300, 7);
        let cfg = TrainConfig {
            epochs,
            ..Default::default()
        };
        train(&ds, &cfg, |_| {}).expect("synthetic training works")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::OnceLock;

    fn model() -> &'static PgmModel {
        static M: OnceLock<PgmModel> = OnceLock::new();
        M.get_or_init(|| synthetic::model(400))
    }

    #[test]
    fn train_config_defaults_to_realized_labels_but_old_files_read_commanded() {
        assert_eq!(TrainConfig::default().behaviour, Behaviour::Realized);
        // A model file written before `behaviour` existed was trained on commanded labels.
        let old: TrainConfig = serde_json::from_str(r#"{"epochs": 10}"#).unwrap();
        assert_eq!(old.behaviour, Behaviour::Commanded);
        assert_eq!(old.epochs, 10);
        let new: TrainConfig = serde_json::from_str(r#"{"behaviour": "realized"}"#).unwrap();
        assert_eq!(new.behaviour, Behaviour::Realized);
    }

    #[test]
    fn train_config_defaults_to_height_mean_roughness_but_old_files_read_measured() {
        assert_eq!(
            TrainConfig::default().roughness_label,
            RoughnessLabel::HeightMean
        );
        let old: TrainConfig = serde_json::from_str(r#"{"epochs": 10}"#).unwrap();
        assert_eq!(old.roughness_label, RoughnessLabel::Measured);
        let new: TrainConfig =
            serde_json::from_str(r#"{"roughness_label": "height-mean"}"#).unwrap();
        assert_eq!(new.roughness_label, RoughnessLabel::HeightMean);
        assert_eq!(
            RoughnessLabel::parse("measured"),
            Ok(RoughnessLabel::Measured)
        );
        let e = RoughnessLabel::parse("mean").unwrap_err();
        assert!(e.contains("measured, height-mean"), "{e}");
    }

    #[test]
    fn height_mean_labels_average_every_record_of_a_height() {
        let mut all = synthetic::dataset(4, 1).records;
        for (r, (h, e)) in
            all.iter_mut()
                .zip([(0.1, 0.006), (0.1, 0.010), (0.05, 0.003), (0.1, 0.008)])
        {
            r.obstacle_height = h;
            r.roughness = e;
        }
        // A filtered subset is labelled with the means over the whole dataset.
        let mut kept = vec![all[1].clone(), all[2].clone()];
        let mut stranger = all[0].clone();
        stranger.obstacle_height = 0.2;
        kept.push(stranger);
        relabel_roughness_by_height(&mut kept, &all);
        assert!(
            (kept[0].roughness - 0.008).abs() < 1e-15,
            "{}",
            kept[0].roughness
        );
        assert_eq!(kept[1].roughness, 0.003);
        // A height the dataset does not hold keeps its own value.
        assert_eq!(kept[2].roughness, 0.006);
    }

    #[test]
    fn height_mean_training_ignores_the_spread_of_e_within_a_height() {
        // Two datasets whose records differ only in how E spreads around the same per-height
        // means give the same model with height-mean labels, and different ones with measured.
        let mut a = synthetic::dataset(40, 5);
        for (i, r) in a.records.iter_mut().enumerate() {
            r.obstacle_height = [0.0, 0.05, 0.1][i % 3];
            // Multiples of 2^-10, so every sum below is exact.
            r.roughness = [0.0, 3.0, 7.0][i % 3] / 1024.0;
        }
        let mut b = a.clone();
        // Move E between pairs of records of the same height (i and i + 3): same means.
        for i in (0..b.records.len() - 3).filter(|i| i % 6 == 1 || i % 6 == 2) {
            let d = (i % 2 + 1) as f64 / 1024.0;
            b.records[i].roughness += d;
            b.records[i + 3].roughness -= d;
        }
        assert_ne!(a.records, b.records);
        let cfg = |label| TrainConfig {
            epochs: 30,
            roughness_label: label,
            ..Default::default()
        };
        let json = |ds: &Dataset, label| {
            serde_json::to_string(&train(ds, &cfg(label), |_| {}).unwrap()).unwrap()
        };
        let (ha, hb) = (
            json(&a, RoughnessLabel::HeightMean),
            json(&b, RoughnessLabel::HeightMean),
        );
        assert_eq!(ha, hb);
        assert_ne!(
            json(&a, RoughnessLabel::Measured),
            json(&b, RoughnessLabel::Measured)
        );
    }

    #[test]
    fn phase_bins_hold_every_gait_phase_as_a_centre() {
        let b = Binning::circular(12);
        for g in [
            hexcpg_env::Gait::Tripod,
            hexcpg_env::Gait::Ripple,
            hexcpg_env::Gait::Wave,
        ] {
            for k in g.k() {
                let j = b.index(k);
                assert!((b.centre(j) - k).abs() < 1e-12, "{k} -> {}", b.centre(j));
            }
        }
        let a = Binning::linear(A_RANGE, 14);
        assert_eq!(a.index(A_RANGE.0), 0);
        assert_eq!(a.index(A_RANGE.1), 13);
        assert_eq!(a.index(a.centre(5)), 5);
        assert_eq!(b.index(2.0 * PI - 1e-9), 0);
    }

    #[test]
    fn training_lowers_the_heldout_loss_and_learns_the_dependence() {
        let m = model();
        for f in &m.report.factors {
            assert!(
                f.heldout_loss < f.heldout_loss_initial,
                "{}: {} !< {}",
                f.variable,
                f.heldout_loss,
                f.heldout_loss_initial
            );
        }
        // The a1 factor puts more mass on long right steps for a left turn than a right turn.
        let ctx = |c| Context {
            roughness: 0.002,
            curvature: c,
            model: [1.0, 0.0, 1.0, 0.0],
        };
        let bins = [0; NUM_PGM_PARAMS];
        let mean = |lp: Vec<f64>| -> f64 {
            lp.iter()
                .enumerate()
                .map(|(j, l)| l.exp() * m.binnings[0].centre(j))
                .sum()
        };
        let left = mean(m.factor_log_probs(var::A1, &ctx(1.0), &bins));
        let right = mean(m.factor_log_probs(var::A1, &ctx(-1.0), &bins));
        assert!(left > right + 0.02, "E[a1] left {left} right {right}");
        // Smooth ground -> tripod, rough -> ripple (synthetic rule).
        let smooth = m.beam_search(&ctx(0.0), 5)[0].params;
        let rough = m.beam_search(
            &Context {
                roughness: 0.009,
                ..ctx(0.0)
            },
            5,
        )[0]
        .params;
        assert!(
            (smooth.k[2] - PI).abs() < 1e-9 && (smooth.k[0] - PI).abs() < 1e-9,
            "{smooth:?}"
        );
        assert!((rough.k[0] - 2.0 * PI / 3.0).abs() < 1e-9, "{rough:?}");
    }

    #[test]
    fn training_is_reproducible_bit_for_bit() {
        let ds = synthetic::dataset(120, 3);
        let cfg = TrainConfig {
            epochs: 60,
            ..Default::default()
        };
        let a = train(&ds, &cfg, |_| {}).unwrap().to_json();
        let b = train(&ds, &cfg, |_| {}).unwrap().to_json();
        assert_eq!(a, b);
        let c = train(
            &ds,
            &TrainConfig {
                seed: 1,
                ..cfg.clone()
            },
            |_| {},
        )
        .unwrap()
        .to_json();
        assert_ne!(a, c, "another seed gives another model");
    }

    #[test]
    fn beam_search_returns_k_sorted_sets_that_sum_to_one() {
        let m = model();
        let ctx = Context {
            roughness: 0.004,
            curvature: 0.3,
            model: [1.0, 0.0, 1.0, 0.0],
        };
        for k in [1, 3, 10] {
            let out = m.beam_search(&ctx, k);
            assert_eq!(out.len(), k);
            let s: f64 = out.iter().map(|c| c.probability).sum();
            assert!((s - 1.0).abs() < 1e-12, "{s}");
            for w in out.windows(2) {
                assert!(w[0].probability >= w[1].probability);
                assert!(w[0].log_prob >= w[1].log_prob);
            }
            for c in &out {
                c.params.validate().unwrap();
                assert!((m.log_prob(&ctx, &c.bins) - c.log_prob).abs() < 1e-9);
                assert_eq!(m.bins_of(&c.params), c.bins);
            }
            // Distinct assignments.
            for i in 0..out.len() {
                for j in 0..i {
                    assert_ne!(out[i].bins, out[j].bins);
                }
            }
        }
        // Beam width 1 is greedy; a wider beam never finds a worse best set.
        let g = m.beam_search(&ctx, 1)[0].log_prob;
        let w = m.beam_search(&ctx, 10)[0].log_prob;
        assert!(w >= g - 1e-12);
    }

    #[test]
    fn evidence_clamps_variables() {
        let m = model();
        let ctx = Context {
            roughness: 0.001,
            curvature: 0.0,
            model: [1.0, 0.0, 1.0, 0.0],
        };
        let ripple = m.bins_of(&hexcpg_env::Gait::Ripple.default_params());
        let mut ev: Evidence = [None; NUM_PGM_PARAMS];
        for i in var::K1..NUM_PGM_PARAMS {
            ev[i] = Some(ripple[i]);
        }
        let out = m.beam_search_with_evidence(&ctx, 4, &ev);
        for c in &out {
            assert_eq!(&c.bins[var::K1..], &ripple[var::K1..]);
        }
        let free = m.beam_search(&ctx, 4)[0].log_prob;
        assert!(out[0].log_prob <= free + 1e-12);
    }

    #[test]
    fn each_factor_sees_only_its_conditioning_variables() {
        let m = model();
        let ctx = Context {
            roughness: 0.006,
            curvature: -0.4,
            model: [1.0, 0.0, 1.0, 0.0],
        };
        let base = [3, 9, 4, 5, 6, 6, 4, 8, 8];
        for v in 0..NUM_PGM_PARAMS {
            let ps = parents(v);
            let ref_lp = m.factor_log_probs(v, &ctx, &base);
            for other in 0..NUM_PGM_PARAMS {
                let mut bins = base;
                bins[other] = (base[other] + 5) % m.binnings[other].bins;
                let lp = m.factor_log_probs(v, &ctx, &bins);
                if ps.contains(&other) {
                    assert_ne!(lp, ref_lp, "factor {v} ignores its parent {other}");
                } else {
                    assert_eq!(lp, ref_lp, "factor {v} moved with non-parent {other}");
                }
            }
            // The context always matters.
            let lp = m.factor_log_probs(
                v,
                &Context {
                    roughness: 0.001,
                    ..ctx
                },
                &base,
            );
            assert_ne!(lp, ref_lp, "factor {v} ignores E");
        }
    }

    #[test]
    fn plain_forward_matches_candle() {
        let m = model();
        let ctx = m.normalisation.apply(&Context {
            roughness: 0.003,
            curvature: 0.7,
            model: [1.0, 0.0, 1.0, 0.0],
        });
        for f in &m.factors {
            let mut xs = Vec::new();
            let mut plain = Vec::new();
            let mut width = 0;
            for s in 0..5 {
                let bins: [usize; NUM_PGM_PARAMS] = std::array::from_fn(|i| (i * 3 + s * 2) % 9);
                let x = f.input(&ctx, &bins, &m.binnings);
                width = x.len();
                xs.extend_from_slice(&x);
                plain.push(f.log_probs(&ctx, &bins, &m.binnings));
            }
            let reference = candle_log_probs(&f.layers, &xs, width).unwrap();
            for (p, r) in plain.iter().zip(&reference) {
                for (a, b) in p.iter().zip(r) {
                    assert!((a - *b as f64).abs() < 1e-4, "{a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn model_json_round_trips_and_bad_files_are_named() {
        let m = model();
        let back = PgmModel::from_json(&m.to_json()).unwrap();
        assert!(&back == m, "the model changed in a JSON round trip");
        for bad in ["", "{}", "not json", "{\"format\":\"x\"}"] {
            let e = PgmModel::from_json(bad).unwrap_err();
            assert!(e.starts_with("not a valid PGM model file"), "{e}");
        }
        let mut broken = m.clone();
        broken.factors[4].parents = vec![0];
        let e = PgmModel::from_json(&broken.to_json()).unwrap_err();
        assert!(e.contains("parents"), "{e}");
    }
}
