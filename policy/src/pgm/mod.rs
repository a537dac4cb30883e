//! The probabilistic graphical model (docs/design.md section 7): a factor graph of neural
//! factors over the paper's 9 CPG parameters, trained on the GA dataset, and beam-search
//! inference.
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
//!
//! Files: `binning` (the bins of each variable), `context` (the evidence `C` and its
//! normalisation), `factor` (the graph's conditioning sets and one factor's network), `model`
//! (the trained model, its file format and beam search), `config` (training settings and
//! labels), `train` (the split and the training loop), `candle` (the candle-nn graph of a
//! factor), `synthetic` (test data; feature `synthetic`).

mod binning;
mod candle;
mod config;
mod context;
mod factor;
mod model;
#[cfg(any(test, feature = "synthetic"))]
pub mod synthetic;
mod train;

pub use binning::{default_binnings, Binning};
pub use candle::{candle_forward, candle_log_probs};
pub use config::{Behaviour, RoughnessLabel, TerrainDescriptor, TrainConfig};
pub use context::{Context, Normalisation, CONTEXT_DIM};
pub use factor::{parents, var, Dense, Factor, HIDDEN_LAYERS, HIDDEN_UNITS};
pub use model::{Candidate, Evidence, PgmModel, BEAM_STAGES, MODEL_FORMAT, MODEL_VERSION};
pub use train::{
    record_context, relabel_roughness_by_height, split, train, FactorReport, TrainingReport,
};
