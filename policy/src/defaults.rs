//! The shipped GA dataset and PGM model, embedded in the program as defaults for
//! `hexcpg train`, `hexcpg evaluate`, the oracle and `hexcpg.PGMPolicy.default()`.

/// The shipped GA dataset (`policy/data/ga_dataset.json`), when the build has one.
pub const DATASET_JSON: Option<&str> = Some(include_str!("../data/ga_dataset.json"));

/// The shipped PGM model (`policy/data/pgm_model.json`, trained from [`DATASET_JSON`] with
/// `hexcpg train`'s defaults), when the build has one.
pub const MODEL_JSON: Option<&str> = Some(include_str!("../data/pgm_model.json"));

/// The embedded dataset, parsed.
pub fn dataset() -> Result<crate::dataset::Dataset, String> {
    let text = DATASET_JSON.ok_or("this build embeds no GA dataset: give --dataset FILE.json")?;
    crate::dataset::Dataset::from_json(text).map_err(|e| format!("embedded dataset: {e}"))
}

/// The embedded model, parsed.
pub fn model() -> Result<crate::pgm::PgmModel, String> {
    let text = MODEL_JSON.ok_or("this build embeds no PGM model: give --model FILE.json")?;
    crate::pgm::PgmModel::from_json(text).map_err(|e| format!("embedded model: {e}"))
}
