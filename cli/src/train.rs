//! `hexcpg train`: trains the PGM on a GA dataset and writes the model.

use std::fmt::Write;
use std::path::PathBuf;
use std::time::Instant;

use hexcpg_policy::ga::dataset::{probe_writable, write_atomic};
use hexcpg_policy::pgm::{train, Behaviour, RoughnessLabel, TerrainDescriptor, TrainConfig};
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;

use crate::flags::{load_dataset, JsonFlag, ThreadsFlag};
use crate::output::{emit, flag_error, to_value};

/// `hexcpg train`'s flags.
#[derive(clap::Args)]
pub struct TrainArgs {
    /// GA dataset (JSON, `hexcpg ga --out`); default: the embedded shipped dataset.
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// The model file to write (JSON).
    #[arg(long)]
    out: PathBuf,
    /// Full-batch AdamW steps per factor, in [1, 1e6].
    #[arg(long, default_value_t = TrainConfig::default().epochs)]
    epochs: usize,
    /// Fraction of the records held out (early stopping and the report), in [0, 0.9].
    #[arg(long, default_value_t = TrainConfig::default().holdout, allow_hyphen_values = true)]
    holdout: f64,
    /// Seed of the split and the initial weights.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Which curvature labels a record's behaviour B: realized (the curvature the record's parameters walked) or commanded (the GA's, the paper's label).
    #[arg(long, default_value = "realized")]
    behaviour: String,
    /// Which roughness labels a record's terrain E: height-mean (the mean measured E of the dataset's records with its obstacle height) or measured (the record's own, the paper's label).
    #[arg(long, default_value = "height-mean")]
    roughness_label: String,
    /// The terrain descriptor the model conditions on: roughness (E, the mean height around the body; HexCPG-v0) or obstacle-ahead (H, the tallest terrain in the footprint ahead, labelled by the record's obstacle height; HexCPG-v1).
    #[arg(long, default_value = "roughness")]
    descriptor: String,
    /// Leave out records that fell on more than this fraction of their fields (the validation's when the record has one, else the GA's), in [0, 1].
    #[arg(long, default_value_t = TrainConfig::default().max_fell_fraction, allow_hyphen_values = true)]
    max_fell_fraction: f64,
    // Threads of the networks' matrix products; the model is the same for any count.
    #[command(flatten)]
    threads: ThreadsFlag,
    #[command(flatten)]
    json: JsonFlag,
    /// No progress bar (none is drawn under --json either).
    #[arg(long)]
    quiet: bool,
}

/// Fixes the thread count candle's matrix products use, once, before any thread starts.
///
/// candle reads `RAYON_NUM_THREADS` at every matrix product, and where it is unset it works
/// the count out from the machine's CPU topology each time (reading `/proc/cpuinfo` and the
/// affinity mask: about 13 file opens per factor per epoch), so an unset variable made training
/// spend most of its time in the kernel. Setting it once makes every product read the count
/// from the environment instead.
fn fix_matmul_threads(threads: usize) {
    let n = if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    };
    // Sound here: `hexcpg train` has started no other thread yet (the progress bar draws on
    // this one), so nothing reads the environment concurrently.
    std::env::set_var("RAYON_NUM_THREADS", n.to_string());
}

/// `hexcpg train`.
pub fn run(a: &TrainArgs) -> Result<(), String> {
    let cfg = TrainConfig {
        epochs: a.epochs,
        holdout: a.holdout,
        seed: a.seed,
        behaviour: Behaviour::parse(&a.behaviour).map_err(|e| format!("--behaviour: {e}"))?,
        roughness_label: RoughnessLabel::parse(&a.roughness_label)
            .map_err(|e| format!("--roughness-label: {e}"))?,
        descriptor: TerrainDescriptor::parse(&a.descriptor)
            .map_err(|e| format!("--descriptor: {e}"))?,
        max_fell_fraction: a.max_fell_fraction,
        ..Default::default()
    };
    cfg.validate().map_err(flag_error)?;
    a.threads.check()?;
    fix_matmul_threads(a.threads.threads);
    let ds = load_dataset(&a.dataset)?;
    probe_writable(&a.out)?;
    let pb = if a.quiet || a.json.json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(9)
    };
    pb.set_style(
        ProgressStyle::with_template("train [{elapsed_precise}] {bar:30} {pos}/{len} factors")
            .expect("valid template"),
    );
    let t0 = Instant::now();
    let model = train(&ds, &cfg, |_| pb.inc(1))?;
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    write_atomic(&a.out, &model.to_json())?;
    let r = &model.report;
    let mut v = to_value(r)?;
    v["out"] = json!(a.out.display().to_string());
    v["wall_seconds"] = json!(wall);
    emit(a.json.json, &v, || {
        let mut text = format!(
            "trained on {} ({} train, {} held out), {}, seed {}, {:.1} s -> {}\n",
            crate::output::count(r.records as u64, "record"),
            r.train_records,
            r.heldout_records,
            crate::output::count(cfg.epochs as u64, "epoch"),
            cfg.seed,
            wall,
            a.out.display()
        );
        let _ = writeln!(
            text,
            "{:<4} {:<22} {:>4} {:>10} {:>12} {:>10} {:>9} {:>6}",
            "var", "parents", "bins", "train CE", "held CE init", "held CE", "held acc", "epoch"
        );
        for f in &r.factors {
            let _ = writeln!(
                text,
                "{:<4} {:<22} {:>4} {:>10.3} {:>12.3} {:>10.3} {:>9.3} {:>6}",
                f.variable,
                f.parents.join(","),
                f.bins,
                f.train_loss,
                f.heldout_loss_initial,
                f.heldout_loss,
                f.heldout_accuracy,
                f.best_epoch
            );
        }
        let _ = writeln!(
            text,
            "held-out joint negative log-likelihood {:.3} nats per record",
            r.heldout_joint_nll
        );
        text
    })
}
