//! Physics throughput benchmark (`hexcpg bench`): one episode on one thread, then N episodes on
//! N threads.

use std::time::Instant;

use hexcpg_env::batch::BatchEpisodes;
use hexcpg_env::params::Gait;
use hexcpg_env::{ConfigError, Episode, EpisodeConfig};
use serde::Serialize;

/// Figures of the batched part.
#[derive(Debug, Clone, Serialize)]
pub struct BatchedFigures {
    /// Episodes stepped together.
    pub envs: usize,
    /// Threads of the pool.
    pub threads: usize,
    /// Total physics steps per wall second over all episodes.
    pub physics_steps_per_s: f64,
    /// `physics_steps_per_s` over the single-thread figure.
    pub scaling: f64,
}

/// The benchmark report (`hexcpg bench --json`).
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Physics steps per wall second, one episode on one thread.
    pub physics_steps_per_s: f64,
    /// Simulated seconds per wall second, one episode on one thread.
    pub real_time_factor: f64,
    /// Physics rate (Hz).
    pub rate_hz: f64,
    /// Joint formulation.
    pub joints: String,
    /// Simulated seconds per episode.
    pub sim_seconds: f64,
    /// Worst joint anchor error over every episode of the run (mm).
    pub max_joint_error_mm: f64,
    /// Distance walked by the single episode (m): the benchmark walks a tripod gait.
    pub distance_m: f64,
    /// The batched part.
    pub batched: BatchedFigures,
}

/// Runs the benchmark: a tripod walking on flat ground for `seconds` of simulated time.
pub fn run(config: &EpisodeConfig, seconds: f64, threads: usize, envs: usize) -> Result<BenchReport, ConfigError> {
    ConfigError::check_range("seconds", seconds, 0.5, 1e4)?;
    ConfigError::check_range("threads", threads as f64, 1.0, 1024.0)?;
    ConfigError::check_range("envs", envs as f64, 1.0, 4096.0)?;
    let params = Gait::Tripod.default_params().expand();
    let periods = ((seconds / config.control_period).round() as usize).max(1);

    let (mut ep, _) = Episode::reset(0, config)?;
    let t0 = Instant::now();
    for _ in 0..periods {
        if ep.step(&params)?.terminated {
            break;
        }
    }
    let wall = t0.elapsed().as_secs_f64();
    let s = ep.summary();
    let single_sps = s.physics_steps as f64 / wall;
    let mut worst = s.max_joint_error_mm;

    let (mut batch, _) = BatchEpisodes::reset(envs, 0, config, threads)?;
    let t0 = Instant::now();
    let steps: Vec<u64> = batch.par_map(|ep| {
        for _ in 0..periods {
            match ep.step(&params) {
                Ok(r) if !r.terminated => {}
                _ => break,
            }
        }
        ep.summary().physics_steps
    });
    let wall_b = t0.elapsed().as_secs_f64();
    for e in batch.episodes() {
        worst = worst.max(e.summary().max_joint_error_mm);
    }
    let batched_sps = steps.iter().sum::<u64>() as f64 / wall_b;
    Ok(BenchReport {
        physics_steps_per_s: single_sps,
        real_time_factor: s.sim_seconds / wall,
        rate_hz: config.physics.rate_hz,
        joints: format!("{:?}", config.physics.joints).to_lowercase(),
        sim_seconds: s.sim_seconds,
        max_joint_error_mm: worst,
        distance_m: s.distance_m,
        batched: BatchedFigures { envs, threads, physics_steps_per_s: batched_sps, scaling: batched_sps / single_sps },
    })
}
