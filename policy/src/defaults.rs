//! The shipped GA dataset, PGM model and tuned tripod, embedded in the program as defaults for
//! `hexcpg train`, `hexcpg evaluate`, the oracle, the `tuned-tripod` baseline and
//! `hexcpg.PGMPolicy.default()`.

/// The shipped GA dataset (`policy/data/ga_dataset.json`).
pub const DATASET_JSON: &str = include_str!("../data/ga_dataset.json");

/// The shipped PGM model (`policy/data/pgm_model.json`, trained from [`DATASET_JSON`] with
/// `hexcpg train`'s defaults).
pub const MODEL_JSON: &str = include_str!("../data/pgm_model.json");

/// The embedded dataset, parsed.
pub fn dataset() -> Result<crate::ga::dataset::Dataset, String> {
    crate::ga::dataset::Dataset::from_json(DATASET_JSON)
        .map_err(|e| format!("embedded dataset: {e}"))
}

/// The embedded model, parsed.
pub fn model() -> Result<crate::pgm::PgmModel, String> {
    crate::pgm::PgmModel::from_json(MODEL_JSON).map_err(|e| format!("embedded model: {e}"))
}

/// The shipped tuned tripod (`policy/data/tuned_tripod.json`, written by `hexcpg tune-tripod`).
pub const TUNED_TRIPOD_JSON: &str = include_str!("../data/tuned_tripod.json");

/// The embedded tuned-tripod file, parsed.
pub fn tuned_tripod() -> Result<crate::studies::tune::TuneFile, String> {
    crate::studies::tune::TuneFile::from_json(TUNED_TRIPOD_JSON)
        .map_err(|e| format!("embedded tuned tripod: {e}"))
}

/// The tuned-tripod file at `path` (an error starts `--tuned-tripod`), else the embedded one.
pub fn tuned_tripod_or(
    path: Option<&std::path::Path>,
) -> Result<crate::studies::tune::TuneFile, String> {
    match path {
        Some(p) => {
            crate::studies::tune::TuneFile::load(p).map_err(|e| format!("--tuned-tripod {e}"))
        }
        None => tuned_tripod(),
    }
}
