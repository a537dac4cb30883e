//! `hexcpg merge`: concatenates GA datasets into one.

use std::path::PathBuf;

use hexcpg_policy::ga::dataset::{self, Dataset};
use serde_json::json;

use crate::flags::JsonFlag;
use crate::output::emit;

/// `hexcpg merge`'s flags.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The datasets (JSON), comma-separated, at least 2.
    #[arg(long, value_delimiter = ',', required = true)]
    datasets: Vec<PathBuf>,
    /// Where the merged dataset goes (written atomically).
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    json: JsonFlag,
}

/// `hexcpg merge`.
pub fn run(a: &MergeArgs) -> Result<(), String> {
    if a.datasets.len() < 2 {
        return Err(format!(
            "--datasets: {} file given, merge needs at least 2",
            a.datasets.len()
        ));
    }
    let parts = a
        .datasets
        .iter()
        .map(|p| Dataset::load(p).map_err(|e| format!("--datasets: {e}")))
        .collect::<Result<Vec<_>, _>>()?;
    let merged = Dataset::merge(&parts).map_err(|e| format!("--datasets: {e}"))?;
    dataset::write_atomic(&a.out, &merged.to_json()).map_err(|e| format!("--out: {e}"))?;
    let summary = json!({
        "out": a.out.display().to_string(),
        "datasets": a.datasets.len(),
        "runs": merged.runs.len(),
        "records": merged.records.len(),
    });
    emit(a.json.json, &summary, || {
        format!(
            "{} -> {}: {}, {}\n",
            crate::output::count(a.datasets.len() as u64, "dataset"),
            a.out.display(),
            crate::output::count(merged.runs.len() as u64, "GA run"),
            crate::output::count(merged.records.len() as u64, "record")
        )
    })
}
