//! `hexcpg validate`: re-scores a GA dataset's records on obstacle fields the GA never saw.

use std::fmt::Write;
use std::path::PathBuf;

use hexcpg_policy::ga::dataset::{self, Dataset};
use hexcpg_policy::ga::sweep::DEFAULT_FALL_PENALTY;
use hexcpg_policy::ga::validate::{self, ValidationConfig};

use crate::bar::Bar;
use crate::flags::{parse_tripod, PoolFlags};
use crate::output::{emit, flag_error};

/// `hexcpg validate`'s flags.
#[derive(clap::Args)]
pub struct ValidateArgs {
    /// The GA dataset (JSON).
    #[arg(long)]
    dataset: PathBuf,
    /// Where the validated dataset goes (may be the same file; written atomically).
    #[arg(long)]
    out: PathBuf,
    /// Unseen obstacle fields per record, in [1, 1000].
    #[arg(long, default_value_t = 4)]
    fields: usize,
    /// Simulated seconds per rollout, in [0.5, 600].
    #[arg(long, default_value_t = 25.0, allow_hyphen_values = true)]
    seconds: f64,
    /// Master seed of the validation fields.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Subtracted from a rollout's line integral when the robot fell (m), in [0, 100].
    #[arg(long, default_value_t = DEFAULT_FALL_PENALTY, allow_hyphen_values = true)]
    fall_penalty: f64,
    /// Before validating, add the tripod to the library: for every GA run a record of this
    /// tripod's steering law at the run's curvature (and its mirror at -c), scored as the GA
    /// scored the run: `tuned` (the embedded tuned tripod, or --tuned-tripod's), `tripod` or
    /// `A0,B,H` (m).
    #[arg(long)]
    add_tripod: Option<String>,
    /// The tuned tripod file of --add-tripod tuned; default: the embedded one.
    #[arg(long)]
    tuned_tripod: Option<PathBuf>,
    #[command(flatten)]
    pool: PoolFlags,
}

/// `hexcpg validate`.
pub fn run(a: &ValidateArgs) -> Result<(), String> {
    let config = ValidationConfig {
        fields: a.fields,
        seconds: a.seconds,
        seed: a.seed,
        fall_penalty: a.fall_penalty,
    };
    config.validate().map_err(flag_error)?;
    a.pool.threads.check()?;
    let text = std::fs::read_to_string(&a.dataset)
        .map_err(|e| format!("--dataset {}: {e}", a.dataset.display()))?;
    let mut d =
        Dataset::from_json(&text).map_err(|e| format!("--dataset {}: {e}", a.dataset.display()))?;
    dataset::probe_writable(&a.out).map_err(|e| format!("--out: {e}"))?;
    let gait = match &a.add_tripod {
        Some(t) => Some(parse_tripod("--add-tripod", t, &a.tuned_tripod)?),
        None => None,
    };
    let added = match gait {
        Some(g) => validate::add_tripod_records(&mut d, g, a.pool.threads.threads)?,
        None => 0,
    };
    let mut r = validate::run(
        &mut d,
        &config,
        a.pool.threads.threads,
        &Bar::new(a.pool.progress()),
    )?;
    dataset::write_atomic(&a.out, &d.to_json())?;
    r.out = a.out.display().to_string();
    r.tripod_records_added = added;
    emit(a.pool.json.json, &r, || {
        let mut text = format!(
            "{}{} validated on {} x {} s ({}, {:.1} s on {}) -> {}; {} fell on at most a quarter of the fields\n",
            if added > 0 { format!("{added} tripod records added; ") } else { String::new() },
            crate::output::count(r.records as u64, "record"),
            crate::output::count(a.fields as u64, "unseen field"),
            a.seconds,
            crate::output::count(r.rollouts as u64, "rollout"), r.wall_seconds, crate::output::count(r.threads as u64, "thread"), r.out,
            r.records_fell_at_most_a_quarter
        );
        for [h, f] in &r.fell_fraction_by_height {
            let _ = writeln!(
                text,
                "  obstacle height {h:.3} m: mean fell fraction {f:.2}"
            );
        }
        text
    })
}
