//! # hexcpg-env
//!
//! An 18-joint hexapod simulated in rapier3d and driven by a task-space central pattern
//! generator (CPG), with leg inverse kinematics, terrains, paths and guiding vector fields,
//! a simulated height map, and an episode API with a batched, multi-threaded version.
//!
//! The equations and numbers follow `docs/design.md`; module names follow the domain objects.

pub mod batch;
pub mod config;
pub mod cpg;
pub mod episode;
pub mod error;
pub mod ik;
pub mod obs_layout;
pub mod params;
pub mod path;
pub mod render;
pub mod robot;
pub mod sensing;
pub mod settings;
pub mod terrain;
pub mod walking;

pub use batch::BatchEpisodes;
pub use config::{EpisodeConfig, PhysicsConfig, TaskConfig};
pub use episode::{
    rollout, Episode, EpisodeSummary, FallCause, Observation, StepInfo, StepProfile, StepResult,
    OBS_DIM, OBS_NAMES,
};
pub use error::ConfigError;
pub use obs_layout::OBS_BOUND;
pub use params::{CpgParams, Gait, PgmParams};
