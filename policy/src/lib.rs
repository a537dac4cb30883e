//! # hexcpg-policy
//!
//! Controllers around the simulator and the `hexcpg` command-line program's building blocks:
//! the GA dataset format, the genetic algorithm and its sweep, the PGM, Pure Pursuit and the
//! closed-loop controllers, the paper's evaluation, the comparison protocol's seeds and
//! statistics, the tuned tripod's grid search and the headroom study.

pub mod controller;
pub mod dataset;
pub mod defaults;
pub mod evaluate;
pub mod ga;
pub mod ga_driver;
pub mod hazard;
pub mod headroom;
pub mod metrics;
pub mod params_file;
pub mod pgm;
pub mod progress;
pub mod protocol;
pub mod stats;
pub mod studies;
pub mod sweep;
pub mod tune;
pub mod validate;
