//! The GA dataset: the library of near-optimal CPG parameters that the PGM learns from.
//!
//! One [`Record`] per kept individual of each GA run (docs/design.md section 6): environment
//! (obstacle height and measured roughness `E`), behaviour (commanded curvature `B` and the
//! realized one), robot model `M`, the 9 PGM and 18 CPG parameters, fitness and provenance.
//! Records with `c > 0` on a left/right-symmetric robot get a mirrored twin with `-c`
//! ([`PgmParams::mirror`]: `a1` and `a2` swap, the phase pattern is mirrored), flagged
//! `mirrored: true`.
//!
//! The file is JSON (`serde_json`); every field is required, so a file with a missing field is
//! an error that names it.

use std::path::Path;

use hexcpg_env::params::PgmParams;
use serde::{Deserialize, Serialize};

/// Value of [`Dataset::format`].
pub const DATASET_FORMAT: &str = "hexcpg-ga-dataset";
/// Current [`Dataset::version`].
pub const DATASET_VERSION: u32 = 1;

/// Where a record came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// Index of the GA run in [`Dataset::runs`].
    pub run: usize,
    /// Seed of that GA run.
    pub seed: u64,
    /// Generation the individual was evaluated in (the final one for kept individuals).
    pub generation: usize,
    /// Rank in the final population (0 = best).
    pub rank: usize,
}

/// One kept individual.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Record {
    /// Obstacle height of the fields it was scored on (m; 0 = flat).
    pub obstacle_height: f64,
    /// Measured terrain roughness `E`: the mean over fields and control periods of the
    /// height-map estimate (docs/design.md section 4).
    pub roughness: f64,
    /// Commanded curvature `B` (1/m, positive = left).
    pub curvature: f64,
    /// Realized curvature (yaw change over arc length), mean over fields.
    pub realized_curvature: f64,
    /// Robot model preset name (`standard`, `weak-leg`).
    pub robot: String,
    /// Robot model features `M` ([`hexcpg_env::robot::RobotModel::features`]).
    pub model: [f64; 4],
    /// The 9 PGM parameters.
    pub pgm: PgmParams,
    /// The same parameters expanded to the 18 CPG parameters (vector order `a0..a5, b0..b5,
    /// k1..k5, h`).
    pub cpg: Vec<f64>,
    /// Fitness: mean over the fields of the line integral through the curvature's guiding
    /// field, minus the sweep's fall penalty for each fall (m).
    pub fitness: f64,
    /// Fraction of the fields on which the robot fell.
    pub fell_fraction: f64,
    /// True for the mirror image of a record with the opposite curvature.
    pub mirrored: bool,
    /// Provenance.
    pub provenance: Provenance,
    /// The record re-scored on unseen fields (`hexcpg validate`); absent until validated.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<Validation>,
    /// The tripod base gait whose Pure Pursuit law at the record's curvature this record is,
    /// for a record added to the library rather than found by the GA
    /// (`hexcpg validate --add-tripod`); absent for the GA's records.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tripod: Option<crate::control::TripodGait>,
    /// The bin of a fitted table this record plays (`hexcpg fit-table`): the oracle of a
    /// dataset whose records carry one plays the table ([`crate::control::TableController`]);
    /// absent for the GA's records.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table_bin: Option<crate::control::TableBin>,
    /// For a record of what a fitted table plays at the record's context (`hexcpg
    /// table-records`, a PGM's training data): the bin that plays there; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table_play: Option<crate::control::TablePlay>,
}

/// A record re-scored on obstacle fields the GA never saw ([`crate::ga::validate`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Validation {
    /// Unseen fields.
    pub fields: usize,
    /// Simulated seconds per rollout.
    pub seconds: f64,
    /// Master seed of the validation fields.
    pub seed: u64,
    /// Fall penalty of the fitness (m).
    pub fall_penalty: f64,
    /// Mean fitness over the fields (line integral minus the fall penalty, m).
    pub fitness: f64,
    /// Fraction of the fields on which the robot fell.
    pub fell_fraction: f64,
    /// Mean realized curvature (1/m).
    pub realized_curvature: f64,
}

impl Record {
    /// A record the GA did not find (a fitted table's entry or play): the parameters at a
    /// context, its CPG expansion, `roughness`, `fitness` and `fell_fraction` 0 (not scored),
    /// not mirrored, never validated, no `tripod`, `table_bin` or `table_play` (the caller sets
    /// the one that applies).
    pub fn unscored(
        obstacle_height: f64,
        curvature: f64,
        realized_curvature: f64,
        robot: &str,
        model: [f64; 4],
        pgm: PgmParams,
        provenance: Provenance,
    ) -> Record {
        Record {
            obstacle_height,
            roughness: 0.0,
            curvature,
            realized_curvature,
            robot: robot.to_string(),
            model,
            pgm,
            cpg: pgm.expand().to_vec(),
            fitness: 0.0,
            fell_fraction: 0.0,
            mirrored: false,
            provenance,
            validation: None,
            tripod: None,
            table_bin: None,
            table_play: None,
        }
    }

    /// The fall fraction that says how robust the record is: the validation's when it has
    /// one, else the GA's own.
    pub fn robust_fell_fraction(&self) -> f64 {
        self.validation
            .as_ref()
            .map(|v| v.fell_fraction)
            .unwrap_or(self.fell_fraction)
    }
}

/// `[height, mean of value]` for each obstacle height of `records`, heights ascending; each
/// mean sums its records in their order.
pub fn mean_by_height(records: &[Record], value: impl Fn(&Record) -> f64) -> Vec<[f64; 2]> {
    let mut heights: Vec<f64> = records.iter().map(|r| r.obstacle_height).collect();
    heights.sort_by(f64::total_cmp);
    heights.dedup();
    heights
        .iter()
        .map(|&h| {
            let v: Vec<f64> = records
                .iter()
                .filter(|r| r.obstacle_height == h)
                .map(&value)
                .collect();
            [h, v.iter().sum::<f64>() / v.len().max(1) as f64]
        })
        .collect()
}

/// Summary of one GA run (one (height, curvature, robot) triple).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSummary {
    /// Obstacle height (m).
    pub obstacle_height: f64,
    /// Commanded curvature the GA ran for (1/m).
    pub curvature: f64,
    /// Robot model preset name.
    pub robot: String,
    /// Seed of this run's GA.
    pub seed: u64,
    /// Best fitness of each generation.
    pub best_fitness: Vec<f64>,
    /// Mean fitness of each generation.
    pub mean_fitness: Vec<f64>,
    /// The fixed tripod gait's fitness on the same fields and curvature.
    pub tripod_fitness: f64,
    /// The best individual's realized curvature (mean over fields).
    pub best_realized_curvature: f64,
    /// The best individual's fraction of fields with a fall.
    pub best_fell_fraction: f64,
    /// Rollouts this run spent (tripod included).
    pub rollouts: u64,
}

/// A whole dataset file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dataset {
    /// Always [`DATASET_FORMAT`].
    pub format: String,
    /// [`DATASET_VERSION`].
    pub version: u32,
    /// The sweep and GA configuration that made it (free-form JSON, for provenance).
    pub config: serde_json::Value,
    /// One summary per GA run.
    pub runs: Vec<RunSummary>,
    /// The records.
    pub records: Vec<Record>,
}

impl Dataset {
    /// Parses a dataset from JSON text; the error names the missing or bad field.
    pub fn from_json(text: &str) -> Result<Dataset, String> {
        let d: Dataset =
            serde_json::from_str(text).map_err(|e| format!("not a valid GA dataset: {e}"))?;
        if d.format != DATASET_FORMAT {
            return Err(format!(
                "not a valid GA dataset: format is {:?}, expected {DATASET_FORMAT:?}",
                d.format
            ));
        }
        if d.version != DATASET_VERSION {
            return Err(format!(
                "not a valid GA dataset: version {} (this program reads version {DATASET_VERSION})",
                d.version
            ));
        }
        for (i, r) in d.records.iter().enumerate() {
            r.pgm
                .validate()
                .map_err(|e| format!("not a valid GA dataset: records[{i}].pgm: {e}"))?;
            for (name, v) in [
                ("roughness", r.roughness),
                ("curvature", r.curvature),
                ("fitness", r.fitness),
            ] {
                if !v.is_finite() {
                    return Err(format!(
                        "not a valid GA dataset: records[{i}].{name} is not finite"
                    ));
                }
            }
        }
        Ok(d)
    }

    /// Reads a dataset file.
    pub fn load(path: &Path) -> Result<Dataset, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read dataset {}: {e}", path.display()))?;
        Dataset::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The obstacle density the dataset's GA used (its `config.density`; 2 when absent, as
    /// in files written before the sweep recorded it).
    pub fn density(&self) -> f64 {
        self.config
            .get("density")
            .and_then(|v| v.as_f64())
            .unwrap_or(2.0)
    }

    /// Concatenates datasets (`hexcpg merge`): the runs in order, the records with their
    /// `provenance.run` shifted to index the merged run list, and `config` =
    /// `{"density": d, "merged": [each part's config]}` for provenance.
    ///
    /// The parts must share one obstacle density (validation re-scores every record at the
    /// dataset's density) and must not hold the same GA run twice (same height, curvature,
    /// robot and seed), which would count its records twice in training.
    pub fn merge(parts: &[Dataset]) -> Result<Dataset, String> {
        let first = parts.first().ok_or("merge needs at least one dataset")?;
        let density = first.density();
        let mut runs: Vec<RunSummary> = Vec::new();
        let mut records = Vec::new();
        let mut configs = Vec::new();
        for (p, part) in parts.iter().enumerate() {
            if part.density() != density {
                return Err(format!(
                    "dataset {p} has obstacle density {} but dataset 0 has {density}: \
                     merged datasets must share one density",
                    part.density()
                ));
            }
            for r in &part.runs {
                if let Some(q) = runs.iter().position(|o| {
                    o.obstacle_height == r.obstacle_height
                        && o.curvature == r.curvature
                        && o.robot == r.robot
                        && o.seed == r.seed
                }) {
                    return Err(format!(
                        "dataset {p} repeats GA run {q} (height {}, curvature {}, robot {}, seed {})",
                        r.obstacle_height, r.curvature, r.robot, r.seed
                    ));
                }
                runs.push(r.clone());
            }
            let offset = runs.len() - part.runs.len();
            for (i, r) in part.records.iter().enumerate() {
                if r.provenance.run >= part.runs.len() {
                    return Err(format!(
                        "dataset {p}: records[{i}].provenance.run = {} but it has {} runs",
                        r.provenance.run,
                        part.runs.len()
                    ));
                }
                let mut r = r.clone();
                r.provenance.run += offset;
                records.push(r);
            }
            configs.push(part.config.clone());
        }
        Ok(Dataset {
            format: DATASET_FORMAT.to_string(),
            version: DATASET_VERSION,
            config: serde_json::json!({ "density": density, "merged": configs }),
            runs,
            records,
        })
    }

    /// The dataset as pretty JSON (f64 values round-trip exactly).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a dataset always serialises")
    }
}

/// Writes `text` to `path` atomically: a temporary file in the same folder, fsync, rename.
/// A crash leaves either the old file or the new one, never half of one.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), String> {
    use std::io::Write;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or_else(|| Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| format!("{}: not a file path", path.display()))?
        .to_string_lossy();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let mut f =
        std::fs::File::create(&tmp).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    f.write_all(text.as_bytes())
        .and_then(|_| f.sync_all())
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        format!("cannot write {}: {e}", path.display())
    })
}

/// Checks that `path` can be written (creates and removes a probe file beside it), so a long
/// job fails before it starts rather than after.
pub fn probe_writable(path: &Path) -> Result<(), String> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or_else(|| Path::new("."));
    if path.is_dir() {
        return Err(format!("{} is a folder, not a file path", path.display()));
    }
    let probe = dir.join(format!(".hexcpg-probe{}", std::process::id()));
    std::fs::write(&probe, b"").map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_field_is_named() {
        let text = r#"{"format":"hexcpg-ga-dataset","version":1,"config":{},"runs":[],
            "records":[{"obstacle_height":0.0,"roughness":0.0,"curvature":0.0}]}"#;
        let e = Dataset::from_json(text).unwrap_err();
        assert!(e.contains("missing field"), "{e}");
    }

    /// Two disjoint parts of the shipped dataset: its first 3 runs and the 3 after them.
    fn two_parts() -> (Dataset, Dataset) {
        let full = crate::defaults::dataset().unwrap();
        let part = |runs: std::ops::Range<usize>| {
            let mut d = full.clone();
            d.runs = full.runs[runs.clone()].to_vec();
            d.records = full
                .records
                .iter()
                .filter(|r| runs.contains(&r.provenance.run))
                .map(|r| {
                    let mut r = r.clone();
                    r.provenance.run -= runs.start;
                    r
                })
                .collect();
            d
        };
        (part(0..3), part(3..6))
    }

    #[test]
    fn merge_reindexes_provenance_and_keeps_both_configs() {
        let (a, b) = two_parts();
        let m = Dataset::merge(&[a.clone(), b.clone()]).unwrap();
        assert_eq!(m.runs.len(), a.runs.len() + b.runs.len());
        assert_eq!(m.records.len(), a.records.len() + b.records.len());
        assert_eq!(m.density(), a.density());
        assert_eq!(m.config["merged"][1], b.config);
        // Every record still points at the run it came from.
        for r in &m.records {
            let run = &m.runs[r.provenance.run];
            assert_eq!(
                (run.obstacle_height, run.seed),
                (r.obstacle_height, r.provenance.seed)
            );
        }
        // The merged file reads back as a dataset.
        assert_eq!(Dataset::from_json(&m.to_json()).unwrap(), m);
    }

    #[test]
    fn merge_rejects_a_repeated_run_and_a_second_density() {
        let (a, mut b) = two_parts();
        let e = Dataset::merge(&[a.clone(), a.clone()]).unwrap_err();
        assert!(e.contains("repeats GA run 0"), "{e}");
        b.config = serde_json::json!({"density": 3.0});
        let e = Dataset::merge(&[a, b]).unwrap_err();
        assert!(e.contains("density 3"), "{e}");
    }

    #[test]
    fn atomic_write_replaces_the_file() {
        let dir = std::env::temp_dir().join(format!("hexcpg-ds-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("x.json");
        write_atomic(&p, "one").unwrap();
        write_atomic(&p, "two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
