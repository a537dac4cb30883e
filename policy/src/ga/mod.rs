//! The offline library (docs/design.md sections 6 and 12): the genetic algorithm over the 9 PGM
//! parameters (`algorithm`), the sweep of one GA per (robot, obstacle height, curvature) with
//! its config, jobs, scores and checkpoint (`sweep`), the local rollout pool and the driver that
//! checkpoints every generation (`driver`), what a gait's rollouts say about a course
//! (`hazard`), the validation on unseen fields (`validate`) and the dataset format (`dataset`).

pub mod algorithm;
pub mod dataset;
pub mod driver;
pub mod hazard;
pub mod sweep;
pub mod validate;

pub use algorithm::{genome_of, params_of, Ga, GaConfig, GenerationStats, Genome};
