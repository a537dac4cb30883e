//! `hexcpg diagnose`: the library diagnosis (docs/design.md section 12).

use std::fmt::Write;
use std::path::PathBuf;

use hexcpg_policy::ga::dataset::write_atomic;
use hexcpg_policy::ga::hazard::SurvivalConfig;
use hexcpg_policy::ga::sweep::DEFAULT_STALL_PROGRESS;
use hexcpg_policy::progress::Progress;
use hexcpg_policy::studies::diagnose::{
    self, DiagnoseConfig, SubjectKind, DIAGNOSIS_STALL_SECONDS,
};

use crate::bar::Bar;
use crate::flags::{load_dataset, load_tuned_tripod, parse_numbers, PoolFlags};
use crate::output::{emit, flag_error};

/// `hexcpg diagnose`'s flags.
#[derive(clap::Args)]
pub struct DiagnoseArgs {
    /// The GA library (JSON); default: the embedded shipped dataset.
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// The tuned tripod's file; default: the embedded shipped one.
    #[arg(long)]
    tuned_tripod: Option<PathBuf>,
    /// Obstacle fields per gait and condition, in [1, 1000].
    #[arg(long, default_value_t = 20)]
    fields: usize,
    /// Simulated seconds per rollout, in [0.5, 600].
    #[arg(long, default_value_t = 40.0, allow_hyphen_values = true)]
    seconds: f64,
    /// Master seed of the diagnosis fields.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The stall rule's window (s), in [0, 60]; 0 = off.
    #[arg(long, default_value_t = DIAGNOSIS_STALL_SECONDS, allow_hyphen_values = true)]
    stall_seconds: f64,
    /// The stall rule's least line-integral gain over the window (m), in [0, 10].
    #[arg(long, default_value_t = DEFAULT_STALL_PROGRESS, allow_hyphen_values = true)]
    stall_progress: f64,
    /// Only these obstacle heights (m, comma-separated); default: all of the library's.
    #[arg(long)]
    heights: Option<String>,
    /// Only these curvatures (1/m, comma-separated); default: all of the library's.
    #[arg(long, allow_hyphen_values = true)]
    curvatures: Option<String>,
    /// Horizon of the survival score (s), in [1, 1000].
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    horizon: f64,
    /// Also write the JSON report to this file (atomically).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    pool: PoolFlags,
}

/// `hexcpg diagnose`.
pub fn run(a: &DiagnoseArgs) -> Result<(), String> {
    let list = |flag: &str, v: &Option<String>| match v {
        Some(t) => parse_numbers(flag, t),
        None => Ok(Vec::new()),
    };
    let config = DiagnoseConfig {
        fields: a.fields,
        seconds: a.seconds,
        seed: a.seed,
        stall_seconds: a.stall_seconds,
        stall_progress: a.stall_progress,
        heights: list("--heights", &a.heights)?,
        curvatures: list("--curvatures", &a.curvatures)?,
        survival: SurvivalConfig {
            horizon: a.horizon,
            ..SurvivalConfig::default()
        },
    };
    config
        .validate()
        .map_err(|e| flag_error(e.to_string().replace("survival.", "")))?;
    a.pool.threads.check()?;
    let dataset = load_dataset(&a.dataset).map_err(|e| format!("--dataset {e}"))?;
    let tuned = load_tuned_tripod(&a.tuned_tripod)?.winner;
    let jobs = diagnose::diagnosis_jobs(&dataset, &config, tuned).len();
    let bar = Bar::new(a.pool.progress());
    bar.start("diagnose", jobs as u64, "rollouts");
    let report = diagnose::run(&dataset, &config, tuned, a.pool.threads.threads, &|| {
        bar.inc()
    })?;
    bar.finish();
    if let Some(out) = &a.out {
        let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
        write_atomic(out, &(text + "\n"))?;
    }
    emit(a.pool.json.json, &report, || {
        let mut t = format!(
            "{} conditions, {} fields x {} s each ({} rollouts, {:.0} s on {}); hazard = falls per 100 s walked [95 %], stuck = stalls per 100 s, v = line integral per s\n",
            report.conditions.len(), a.fields, a.seconds, report.rollouts, report.wall_seconds, crate::output::count(report.threads as u64, "thread")
        );
        for c in &report.conditions {
            let _ = writeln!(
                t,
                "{} h {:.3} m c {:+.3}: {} records beat the tuned tripod ({} clearly)",
                c.robot,
                c.obstacle_height,
                c.curvature,
                c.records_beating_tuned,
                c.records_clearly_beating_tuned
            );
            for s in &c.subjects {
                let name = match s.kind {
                    SubjectKind::Record => format!("record {}", s.record.unwrap_or(0)),
                    SubjectKind::TunedTripod => "tuned tripod".into(),
                    SubjectKind::Tripod => "tripod".into(),
                };
                let _ = writeln!(
                    t,
                    "  {name:14} b {:.3} h {:.3}  hazard {:5.2} [{:.2}, {:.2}]  stuck {:5.2}  v {:.3}  survival {:.2}{}",
                    s.pgm.b, s.pgm.h, s.hazard, s.hazard_ci[0], s.hazard_ci[1], s.stuck,
                    s.progress_rate, s.survival, if s.beats_tuned { "  beats" } else { "" }
                );
            }
        }
        t
    })
}
