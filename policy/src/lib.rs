//! # hexcpg-policy
//!
//! Controllers around the simulator (GA, PGM, Pure Pursuit; later issues) and the `hexcpg`
//! command-line program's building blocks.

pub mod bench;
pub mod params_file;
