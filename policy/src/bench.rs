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
    /// Repeats of each part (the fastest is reported).
    pub repeats: usize,
    /// The batched part.
    pub batched: BatchedFigures,
}

/// Runs the benchmark: a tripod walking on flat ground for `seconds` of simulated time, each
/// part `repeats` times; the fastest repeat of each part is reported (the work is identical
/// every time, so the spread is machine noise).
pub fn run(
    config: &EpisodeConfig,
    seconds: f64,
    threads: usize,
    envs: usize,
    repeats: usize,
) -> Result<BenchReport, ConfigError> {
    ConfigError::check_range("seconds", seconds, 0.5, 1e4)?;
    ConfigError::check_range("threads", threads as f64, 1.0, 1024.0)?;
    ConfigError::check_range("envs", envs as f64, 1.0, 4096.0)?;
    ConfigError::check_range("repeats", repeats as f64, 1.0, 100.0)?;
    let params = Gait::Tripod.default_params().expand();
    let periods = ((seconds / config.control_period).round() as usize).max(1);

    let mut single_sps: f64 = 0.0;
    let mut s = None;
    for _ in 0..repeats {
        let (mut ep, _) = Episode::reset(0, config)?;
        let t0 = Instant::now();
        for _ in 0..periods {
            if ep.step(&params)?.terminated {
                break;
            }
        }
        let wall = t0.elapsed().as_secs_f64();
        let sum = ep.summary();
        single_sps = single_sps.max(sum.physics_steps as f64 / wall);
        s = Some(sum);
    }
    let s = s.expect("repeats >= 1");
    let mut worst = s.max_joint_error_mm;

    let mut batched_sps: f64 = 0.0;
    for _ in 0..repeats {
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
        batched_sps = batched_sps.max(steps.iter().sum::<u64>() as f64 / wall_b);
    }
    Ok(BenchReport {
        physics_steps_per_s: single_sps,
        real_time_factor: single_sps / config.physics.rate_hz,
        rate_hz: config.physics.rate_hz,
        joints: format!("{:?}", config.physics.joints).to_lowercase(),
        sim_seconds: s.sim_seconds,
        max_joint_error_mm: worst,
        distance_m: s.distance_m,
        repeats,
        batched: BatchedFigures {
            envs,
            threads,
            physics_steps_per_s: batched_sps,
            scaling: batched_sps / single_sps,
        },
    })
}
