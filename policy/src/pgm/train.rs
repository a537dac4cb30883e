//! Training the PGM on a GA dataset: the labels of each record, the seeded split, one candle-nn
//! network per factor with early stopping on the held-out split, and the report stored with
//! the model.

use candle_core::{Device, Tensor};
use candle_nn::Optimizer;
use hexcpg_env::params::{NUM_PGM_PARAMS, PGM_PARAM_NAMES};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::candle::{candle_err, candle_forward, candle_layers, evaluate_split, snapshot};
use super::{
    default_binnings, parents, Behaviour, Binning, Context, Dense, Factor, Normalisation, PgmModel,
    RoughnessLabel, TerrainDescriptor, TrainConfig, CONTEXT_DIM, HIDDEN_LAYERS, HIDDEN_UNITS,
    MODEL_FORMAT, MODEL_VERSION,
};
use crate::ga::dataset::{Dataset, Record};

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
    /// Training settings. A model file written before the labels were settings was trained
    /// with the paper's (commanded curvature, measured roughness), and its settings read so.
    #[serde(deserialize_with = "stored_config")]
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

/// Reads a model file's stored settings: a missing label is the paper's (the labels a file
/// written before they were settings was trained with); any other missing field is the default.
fn stored_config<'de, D: serde::Deserializer<'de>>(d: D) -> Result<TrainConfig, D::Error> {
    let mut map = serde_json::Map::deserialize(d)?;
    map.entry("behaviour")
        .or_insert_with(|| serde_json::json!(Behaviour::Commanded));
    map.entry("roughness_label")
        .or_insert_with(|| serde_json::json!(RoughnessLabel::Measured));
    serde_json::from_value(serde_json::Value::Object(map)).map_err(serde::de::Error::custom)
}

/// Replaces each record's roughness by the mean roughness of the records of `all` with the
/// same obstacle height (summed in `all`'s order); a height absent from `all` keeps the
/// record's own value.
pub fn relabel_roughness_by_height(records: &mut [Record], all: &[Record]) {
    let means = crate::ga::dataset::mean_by_height(all, |r| r.roughness);
    for r in records {
        if let Some([_, m]) = means.iter().find(|[h, _]| *h == r.obstacle_height) {
            r.roughness = *m;
        }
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
    let records = select_records(dataset, config)?;
    let binnings = default_binnings();
    let (train_idx, held_idx) = split(records.len(), config.holdout, config.seed);
    let normalisation = fit_normalisation(&records, &train_idx, config.behaviour);
    let data = TrainingData {
        ctxs: normalised_contexts(&records, &normalisation, config.behaviour),
        bins: record_bins(&records, &binnings),
        train_idx,
        held_idx,
    };
    let dev = Device::Cpu;
    let mut factors = Vec::new();
    let mut reports = Vec::new();
    for variable in 0..NUM_PGM_PARAMS {
        let (factor, report) = train_factor(variable, &data, &binnings, config, &dev)?;
        reports.push(report);
        factors.push(factor);
        progress(variable);
    }
    let report = training_report(config, records.len(), &data, reports);
    let model = PgmModel {
        format: MODEL_FORMAT.into(),
        version: MODEL_VERSION,
        binnings,
        normalisation,
        factors,
        report,
    };
    model.check()?;
    Ok(model)
}

/// The records training uses: the dataset's with a fell fraction of at most
/// `config.max_fell_fraction`, their terrain input relabelled: by [`relabel_roughness_by_height`]
/// (against all of the dataset's records) with [`RoughnessLabel::HeightMean`], by the record's
/// obstacle height with [`TerrainDescriptor::ObstacleAhead`]. An error if fewer than 2 remain.
fn select_records(dataset: &Dataset, config: &TrainConfig) -> Result<Vec<Record>, String> {
    let mut records: Vec<Record> = dataset
        .records
        .iter()
        .filter(|r| r.robust_fell_fraction() <= config.max_fell_fraction)
        .cloned()
        .collect();
    match config.descriptor {
        TerrainDescriptor::ObstacleAhead => {
            for r in &mut records {
                r.roughness = config.descriptor.of_record(r);
            }
        }
        TerrainDescriptor::Roughness if config.roughness_label == RoughnessLabel::HeightMean => {
            relabel_roughness_by_height(&mut records, &dataset.records);
        }
        TerrainDescriptor::Roughness => {}
    }
    if records.len() < 2 {
        return Err(format!(
            "the dataset has {} records (with a fell fraction <= {}); training needs at least 2",
            records.len(),
            config.max_fell_fraction
        ));
    }
    Ok(records)
}

/// The context normalisation, fitted on the raw contexts of the training split's records.
fn fit_normalisation(
    records: &[Record],
    train_idx: &[usize],
    behaviour: Behaviour,
) -> Normalisation {
    let raw: Vec<[f64; CONTEXT_DIM]> = records
        .iter()
        .map(|r| record_context(r, behaviour).to_array())
        .collect();
    let train_rows: Vec<[f64; CONTEXT_DIM]> = train_idx.iter().map(|&i| raw[i]).collect();
    Normalisation::fit(&train_rows)
}

/// Every record's normalised context (the networks' context input), record order.
fn normalised_contexts(
    records: &[Record],
    normalisation: &Normalisation,
    behaviour: Behaviour,
) -> Vec<[f32; CONTEXT_DIM]> {
    records
        .iter()
        .map(|r| normalisation.apply(&record_context(r, behaviour)))
        .collect()
}

/// Every record's PGM parameters as bin indices (the factors' labels and parent inputs),
/// record order.
fn record_bins(
    records: &[Record],
    binnings: &[Binning; NUM_PGM_PARAMS],
) -> Vec<[usize; NUM_PGM_PARAMS]> {
    records
        .iter()
        .map(|r| {
            let v = r.pgm.to_vec();
            std::array::from_fn(|i| binnings[i].index(v[i]))
        })
        .collect()
}

/// What every factor is fitted on: the seeded split (record indices) and each record's
/// normalised context and bins.
struct TrainingData {
    /// Records of the training split.
    train_idx: Vec<usize>,
    /// Records of the held-out split.
    held_idx: Vec<usize>,
    /// Normalised context of each record.
    ctxs: Vec<[f32; CONTEXT_DIM]>,
    /// Bins of each record's PGM parameters.
    bins: Vec<[usize; NUM_PGM_PARAMS]>,
}

/// One split's design matrix and labels for one factor, as candle tensors.
struct SplitTensors {
    /// Inputs, `(n, width)`.
    x: Tensor,
    /// Output bins, `n`.
    y: Tensor,
    /// Records in the split.
    n: usize,
}

/// Width of a factor's network input: the context and each parent's bin encoding.
fn input_width(parents: &[usize], binnings: &[Binning; NUM_PGM_PARAMS]) -> usize {
    CONTEXT_DIM
        + parents
            .iter()
            .map(|&p| binnings[p].input_width())
            .sum::<usize>()
}

/// The seeded initial network of the factor of `variable`: `width` inputs,
/// `HIDDEN_LAYERS` hidden layers of `HIDDEN_UNITS`, one logit per bin; its ChaCha8 stream
/// comes from `seed` and the variable.
fn initial_layers(
    variable: usize,
    width: usize,
    binnings: &[Binning; NUM_PGM_PARAMS],
    seed: u64,
) -> Vec<Dense> {
    let mut rng =
        ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (variable as u64 + 1));
    let mut dims = vec![width];
    dims.extend([HIDDEN_UNITS; HIDDEN_LAYERS]);
    dims.push(binnings[variable].bins);
    init_layers(&dims, &mut rng)
}

/// A factor's design matrix and labels on the records `rows`, as tensors of `width` columns.
fn split_tensors(
    factor: &Factor,
    rows: &[usize],
    data: &TrainingData,
    binnings: &[Binning; NUM_PGM_PARAMS],
    width: usize,
    dev: &Device,
) -> Result<SplitTensors, String> {
    let (x, y, _) = design(factor, rows, &data.ctxs, &data.bins, binnings);
    let n = y.len();
    Ok(SplitTensors {
        x: Tensor::from_vec(x, (n, width), dev).map_err(candle_err)?,
        y: Tensor::from_vec(y, n, dev).map_err(candle_err)?,
        n,
    })
}

/// Trains the factor of `variable` and reports it: its seeded initial network, fitted on the
/// training split ([`fit_factor`]) and scored on both splits ([`factor_report`]).
fn train_factor(
    variable: usize,
    data: &TrainingData,
    binnings: &[Binning; NUM_PGM_PARAMS],
    config: &TrainConfig,
    dev: &Device,
) -> Result<(Factor, FactorReport), String> {
    let ps = parents(variable);
    let width = input_width(&ps, binnings);
    let init = initial_layers(variable, width, binnings, config.seed);
    let mut factor = Factor {
        variable,
        parents: ps,
        layers: init.clone(),
    };
    let train = split_tensors(&factor, &data.train_idx, data, binnings, width, dev)?;
    let held = split_tensors(&factor, &data.held_idx, data, binnings, width, dev)?;
    let fit = fit_factor(&init, &train, &held, config, dev)?;
    factor.layers = fit.layers;
    let report = factor_report(
        &factor,
        binnings[variable].bins,
        fit.heldout_loss_initial,
        fit.best_epoch,
        &train,
        &held,
        dev,
    )?;
    Ok((factor, report))
}

/// What fitting one factor's network found.
struct Fit {
    /// Held-out cross-entropy with the initial weights (NaN without a held-out split).
    heldout_loss_initial: f64,
    /// Epoch of the kept weights.
    best_epoch: usize,
    /// The kept weights.
    layers: Vec<Dense>,
}

/// Fits a network from `init` by full-batch AdamW on the training split for `config.epochs`
/// steps, scoring the held-out split every `config.eval_every` epochs and at the last: keeps
/// the weights of the best held-out loss (the first epoch of a tie), or the last epoch's
/// without a held-out split.
fn fit_factor(
    init: &[Dense],
    train: &SplitTensors,
    held: &SplitTensors,
    config: &TrainConfig,
    dev: &Device,
) -> Result<Fit, String> {
    let (lin, vars) = candle_layers(init, dev)?;
    let (heldout_loss_initial, _) = evaluate_split(&lin, &held.x, &held.y, held.n)?;
    let mut opt = candle_nn::AdamW::new(
        vars.clone(),
        candle_nn::ParamsAdamW {
            lr: config.learning_rate,
            weight_decay: config.weight_decay,
            ..Default::default()
        },
    )
    .map_err(candle_err)?;
    let mut best = (f64::INFINITY, 0usize, init.to_vec());
    for epoch in 1..=config.epochs {
        let logits = candle_forward(&lin, &train.x).map_err(candle_err)?;
        let loss = candle_nn::loss::cross_entropy(&logits, &train.y).map_err(candle_err)?;
        opt.backward_step(&loss).map_err(candle_err)?;
        if held.n > 0 && (epoch % config.eval_every == 0 || epoch == config.epochs) {
            let (l, _) = evaluate_split(&lin, &held.x, &held.y, held.n)?;
            if l < best.0 {
                best = (l, epoch, snapshot(&vars, init)?);
            }
        }
    }
    if held.n == 0 {
        best = (f64::NAN, config.epochs, snapshot(&vars, init)?);
    }
    Ok(Fit {
        heldout_loss_initial,
        best_epoch: best.1,
        layers: best.2,
    })
}

/// A trained factor's report: its kept weights scored on both splits, with its output's
/// `bins`, the held-out loss of its initial weights and the epoch of the kept weights.
fn factor_report(
    factor: &Factor,
    bins: usize,
    heldout_loss_initial: f64,
    best_epoch: usize,
    train: &SplitTensors,
    held: &SplitTensors,
    dev: &Device,
) -> Result<FactorReport, String> {
    let (lin_best, _) = candle_layers(&factor.layers, dev)?;
    let (tr_loss, tr_acc) = evaluate_split(&lin_best, &train.x, &train.y, train.n)?;
    let (ho_loss, ho_acc) = evaluate_split(&lin_best, &held.x, &held.y, held.n)?;
    Ok(FactorReport {
        variable: PGM_PARAM_NAMES[factor.variable].to_string(),
        parents: factor
            .parents
            .iter()
            .map(|&p| PGM_PARAM_NAMES[p].to_string())
            .collect(),
        bins,
        train_loss: tr_loss,
        heldout_loss_initial,
        heldout_loss: ho_loss,
        heldout_log_likelihood: -ho_loss,
        heldout_accuracy: ho_acc,
        train_accuracy: tr_acc,
        best_epoch,
    })
}

/// The report stored with the model: the settings, the record counts of the whole and of
/// each split, the factors' reports and the sum of their held-out losses.
fn training_report(
    config: &TrainConfig,
    records: usize,
    data: &TrainingData,
    factors: Vec<FactorReport>,
) -> TrainingReport {
    let heldout_joint_nll = factors.iter().map(|r| r.heldout_loss).sum();
    TrainingReport {
        config: config.clone(),
        records,
        train_records: data.train_idx.len(),
        heldout_records: data.held_idx.len(),
        factors,
        heldout_joint_nll,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pgm::synthetic::{self, shared_model as model};
    use crate::pgm::var;
    use std::f64::consts::PI;

    #[test]
    fn a_stored_config_without_the_labels_reads_the_papers() {
        let mut report = serde_json::to_value(&model().report).unwrap();
        let config = report["config"].as_object_mut().unwrap();
        assert_eq!(config["behaviour"], "realized");
        config.remove("behaviour");
        config.remove("roughness_label");
        let old: TrainingReport = serde_json::from_value(report.clone()).unwrap();
        assert_eq!(old.config.behaviour, Behaviour::Commanded);
        assert_eq!(old.config.roughness_label, RoughnessLabel::Measured);
        assert_eq!(old.config.epochs, model().report.config.epochs);
        report["config"]["roughness_label"] = serde_json::json!("height-mean");
        let newer: TrainingReport = serde_json::from_value(report.clone()).unwrap();
        assert_eq!(newer.config.behaviour, Behaviour::Commanded);
        assert_eq!(newer.config.roughness_label, RoughnessLabel::HeightMean);
        report["config"]["nonsense"] = serde_json::json!(1);
        assert!(serde_json::from_value::<TrainingReport>(report).is_err());
        // The shipped model states its settings: the defaults but the training seed, one of the
        // protocol's 0-3 (docs/protocol.md section 5).
        let shipped = crate::defaults::model().unwrap();
        let seed = shipped.report.config.seed;
        assert!(seed <= 3, "seed {seed}");
        assert_eq!(
            shipped.report.config,
            TrainConfig {
                seed,
                ..TrainConfig::default()
            }
        );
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
    fn obstacle_ahead_models_are_labelled_by_height_and_read_h() {
        // Same heights, E scrambled: an obstacle-ahead model is the same whatever E was, its
        // terrain input spans the dataset's heights, and it reads an observation's H, not E.
        let mut a = synthetic::dataset(40, 5);
        for (i, r) in a.records.iter_mut().enumerate() {
            r.obstacle_height = [0.0, 0.05, 0.1][i % 3];
        }
        let mut b = a.clone();
        for (i, r) in b.records.iter_mut().enumerate() {
            r.roughness = (i % 7) as f64 / 1000.0;
        }
        assert_ne!(a.records, b.records);
        let cfg = TrainConfig {
            epochs: 30,
            descriptor: TerrainDescriptor::ObstacleAhead,
            ..Default::default()
        };
        let (ma, mb) = (
            train(&a, &cfg, |_| {}).unwrap(),
            train(&b, &cfg, |_| {}).unwrap(),
        );
        assert_eq!(ma, mb);
        assert_eq!(
            (ma.normalisation.min[0], ma.normalisation.max[0]),
            (0.0, 0.1)
        );
        let (_, mut obs) =
            hexcpg_env::Episode::reset(0, &hexcpg_env::EpisodeConfig::default()).unwrap();
        obs.roughness = 0.003;
        obs.obstacle_ahead = 0.07;
        assert_eq!(ma.context_of(&obs).roughness, 0.07);
        let e_model = train(
            &a,
            &TrainConfig {
                epochs: 30,
                ..Default::default()
            },
            |_| {},
        )
        .unwrap();
        assert_eq!(e_model.context_of(&obs).roughness, 0.003);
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
}
