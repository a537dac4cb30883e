//! The paper's evaluation (docs/design.md section 9): 3 paths x 2 terrains (flat and the non-flat
//! course whose obstacle heights rise along the path to 0.10 m) x 10 runs, for each controller
//! (PGM, tripod baseline, tuned tripod, oracle), episodes in parallel; with several seeds, the
//! episodes of each (the protocol's selection and held-out sets, docs/protocol.md).
//!
//! - **Episodes.** [`evaluation_config`] is the exact episode configuration (a path task, Pure
//!   Pursuit with 1 m look-ahead, the parameter ramp, a random CPG start phase so that flat
//!   runs differ) and [`episode_seed`] the seed of each (terrain, path, run): both are pure
//!   functions, so the Python RL benchmark replays the same episodes
//!   (`hexcpg._core.evaluation_episodes`). Every controller meets the same episodes.
//! - **Time limit.** A run may last [`time_limit_s`] = path length / [`MIN_MEAN_SPEED`]
//!   (0.1 m/s, about a third of the tripod's 0.32 m/s): 83 s for path 1, 75 s for path 2, 95 s
//!   for path 3.
//! - **Measures.** Success = reaching the path's end (within the episode's goal radius, 0.3 m).
//!   Cross-track error = distance from the body to the nearest point of the path, sampled at
//!   1 Hz of simulated time; a run's error is the mean of its samples (a run that ends before
//!   its first sample uses its final distance). Tables: mean over all runs, over all runs but
//!   the one with the largest error, and over the successful runs only.
//! - **Comparisons** (docs/protocol.md section 4): per terrain, the first controller against
//!   each other one on the same episodes: McNemar's exact test, Wilson intervals, paired
//!   cross-track intervals ([`report`]).
//! - **Same seed, same report**: the episodes are independent and collected in order, so the
//!   report does not depend on the thread count.
//!
//! Folder: `episodes` (the episodes and their seeds), `runner` (controllers through episodes,
//! in parallel), `metrics` (an episode's measures), `report` (tables and comparisons), `stats`
//! (the protocol's statistics), `protocol` (its seed sets).

use std::path::Path;

use hexcpg_env::path::{evaluation_path, Polyline, V2};
use hexcpg_env::robot::RobotModel;
use hexcpg_env::sensing::HeightMapConfig;
use hexcpg_env::terrain::TerrainConfig;
use hexcpg_env::{ConfigError, Episode, EpisodeConfig, Observation, PgmParams, TaskConfig};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::control::{
    Controller, OracleController, PgmController, StuckEvidence, TripodController, TripodGait,
};
use crate::ga::dataset::Dataset;
use crate::pgm::PgmModel;
use crate::progress::Progress;
use metrics::{periods_per_sample, EpisodeMeter};

pub mod episodes;
pub mod metrics;
pub mod protocol;
pub mod report;
pub mod runner;
pub mod stats;

pub use episodes::*;
pub use report::{
    compare, pair, success_difference, total, Comparison, Outcome, Total, PAPER_ALL, PAPER_SUCCESS,
    PAPER_WORST_REMOVED,
};
pub use runner::*;
