//! `hexcpg table-records`: what a fitted table plays over a grid of contexts, as dataset
//! records a PGM trains on (issue 35 step 3, docs/protocol.md), alone or after a GA library's.

use std::path::PathBuf;

use hexcpg_policy::ga::dataset::{probe_writable, write_atomic, Dataset};
use hexcpg_policy::studies::fit_table::{grid, table_records};
use serde_json::json;

use crate::flags::{check_flag, JsonFlag};
use crate::output::{count, emit};

/// `hexcpg table-records`' flags; the defaults are the registered grid.
#[derive(clap::Args)]
pub struct TableRecordsArgs {
    /// The table dataset (`hexcpg fit-table --out`).
    #[arg(long)]
    table: PathBuf,
    /// A GA library whose records (and runs and config) come first, e.g.
    /// policy/data/ga_dataset.json; default: the table's records alone.
    #[arg(long)]
    with: Option<PathBuf>,
    /// The grid's largest obstacle ahead H (m), in [0, 0.5]; H runs 0, step, ..., max.
    #[arg(long, default_value_t = 0.10, allow_hyphen_values = true)]
    h_max: f64,
    /// The grid's H step (m), in [0.001, 0.5].
    #[arg(long, default_value_t = 0.01, allow_hyphen_values = true)]
    h_step: f64,
    /// The grid's largest commanded curvature |B| (1/m), in [0, 2]; B runs -max, ..., max.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    b_max: f64,
    /// The grid's B step (1/m), in [0.001, 2].
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    b_step: f64,
    /// The dataset to write (JSON), for `hexcpg train --dataset`.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    json: JsonFlag,
}

/// `hexcpg table-records`.
pub fn run(a: &TableRecordsArgs) -> Result<(), String> {
    check_flag("--h-max", a.h_max, 0.0, 0.5)?;
    check_flag("--h-step", a.h_step, 0.001, 0.5)?;
    check_flag("--b-max", a.b_max, 0.0, 2.0)?;
    check_flag("--b-step", a.b_step, 0.001, 2.0)?;
    let table = Dataset::load(&a.table).map_err(|e| format!("--table: {e}"))?;
    let with = a
        .with
        .as_ref()
        .map(|p| Dataset::load(p).map_err(|e| format!("--with: {e}")))
        .transpose()?;
    probe_writable(&a.out).map_err(|e| format!("--out: {e}"))?;
    let (hs, bs) = (
        grid(a.h_max, a.h_step, false),
        grid(a.b_max, a.b_step, true),
    );
    let command = format!(
        "hexcpg table-records --table {}{} --h-max {} --h-step {} --b-max {} --b-step {} --out {}",
        a.table.display(),
        a.with
            .as_ref()
            .map(|p| format!(" --with {}", p.display()))
            .unwrap_or_default(),
        a.h_max,
        a.h_step,
        a.b_max,
        a.b_step,
        a.out.display()
    );
    let ds = table_records(&table, with.as_ref(), &hs, &bs, &command)
        .map_err(|e| format!("--table: {e}"))?;
    write_atomic(&a.out, &ds.to_json()).map_err(|e| format!("--out: {e}"))?;
    let played = hs.len() * bs.len();
    let summary = json!({
        "out": a.out.display().to_string(),
        "records": ds.records.len(),
        "table_records": played,
        "with_records": ds.records.len() - played,
        "heights": hs.len(),
        "curvatures": bs.len(),
        "command": command,
    });
    emit(a.json.json, &summary, || {
        format!(
            "{} ({} of the table's play on {} x {} points{}) -> {}\n",
            count(ds.records.len() as u64, "record"),
            played,
            hs.len(),
            bs.len(),
            if ds.records.len() > played {
                format!(", after {} of --with", ds.records.len() - played)
            } else {
                String::new()
            },
            a.out.display()
        )
    })
}
