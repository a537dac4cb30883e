//! # hexcpg-env
//!
//! An 18-joint hexapod simulated in rapier3d and driven by a task-space central pattern
//! generator (CPG), with leg inverse kinematics, terrains, paths and guiding vector fields,
//! a simulated height map, and an episode API with a batched, multi-threaded version.
//!
//! The equations and numbers follow `DESIGN.md`; module names follow the domain objects.

pub mod cpg;
pub mod error;
pub mod ik;
pub mod params;
pub mod robot;

pub use error::ConfigError;
