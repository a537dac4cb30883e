//! # hexcpg-policy
//!
//! The method around the simulator (`hexcpg-env`), one folder a noun:
//!
//! - [`ga`]: the genetic algorithm, its sweep, validation, the dataset and the hazard measures;
//! - [`pgm`]: the probabilistic graphical model (candle-nn factors, beam search);
//! - [`control`]: the closed-loop controllers (PGM, tripod + Pure Pursuit, oracle);
//! - [`eval`]: the paper's evaluation, its episodes, runner, metrics, report, statistics and the
//!   comparison protocol's seeds;
//! - [`studies`]: the tuned tripod's grid search, the headroom study, the library diagnosis;
//! - [`defaults`] (the shipped data embedded), [`params_file`] (parameter files),
//!   [`progress`] (how long loops report progress).
//!
//! The `hexcpg` program is the `hexcpg-cli` crate; the Python extension is `hexcpg-bindings`.

pub mod control;
pub mod defaults;
pub mod eval;
pub mod ga;
pub mod params_file;
pub mod pgm;
pub mod progress;
pub mod studies;
