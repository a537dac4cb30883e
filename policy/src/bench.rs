//! Physics throughput benchmark (`hexcpg bench`): one episode on one thread, then N episodes on
//! N threads.

use std::time::Instant;

use hexcpg_env::batch::BatchEpisodes;
use hexcpg_env::params::Gait;
use hexcpg_env::{ConfigError, CpgParams, Episode, EpisodeConfig};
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
    /// Where one thread's time goes, per simulated second.
    pub profile: BenchProfile,
}

/// Wall milliseconds per simulated second in each part of an episode's steps, from the fastest
/// of `repeats` more runs of the single-thread episode with [`Episode::enable_profiling`] (a
/// few clock reads per physics step, so the headline figures come from the unprofiled runs).
#[derive(Debug, Clone, Serialize)]
pub struct BenchProfile {
    /// rapier's steps.
    pub physics_ms: f64,
    /// The CPG and the leg IK with the 18 motor targets.
    pub cpg_ik_ms: f64,
    /// The observations' height-map ray casts (one observation per control period).
    pub sensing_ms: f64,
    /// The rest of the steps: reward, fall checks, joint error, the rest of the observation.
    pub other_ms: f64,
}

impl BenchProfile {
    /// One line: `physics 21.3, CPG + IK 1.9, sensing 0.4, other 0.7 ms per simulated s`.
    pub fn summary(&self) -> String {
        format!(
            "physics {:.1}, CPG + IK {:.1}, sensing {:.1}, other {:.1} ms per simulated s",
            self.physics_ms, self.cpg_ik_ms, self.sensing_ms, self.other_ms
        )
    }
}

/// Steps `periods` control periods of `params` (stopping when the episode terminates).
fn walk(ep: &mut Episode, params: &CpgParams, periods: usize) -> Result<(), ConfigError> {
    for _ in 0..periods {
        if ep.step(params)?.terminated {
            break;
        }
    }
    Ok(())
}

/// [`BenchProfile`] of one episode of the benchmark.
fn profile(
    config: &EpisodeConfig,
    params: &CpgParams,
    periods: usize,
) -> Result<BenchProfile, ConfigError> {
    let (mut ep, _) = Episode::reset(0, config)?;
    ep.enable_profiling();
    walk(&mut ep, params, periods)?;
    let p = ep.profile().expect("profiling is on");
    let per_s = 1e3 / ep.sim_time().max(1e-12);
    Ok(BenchProfile {
        physics_ms: p.physics_s * per_s,
        cpg_ik_ms: p.cpg_ik_s * per_s,
        sensing_ms: p.sensing_s * per_s,
        other_ms: (p.total_s - p.physics_s - p.cpg_ik_s - p.sensing_s).max(0.0) * per_s,
    })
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
        walk(&mut ep, &params, periods)?;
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
    let mut fastest: Option<(f64, BenchProfile)> = None;
    for _ in 0..repeats {
        let p = profile(config, &params, periods)?;
        let total = p.physics_ms + p.cpg_ik_ms + p.sensing_ms + p.other_ms;
        if fastest.as_ref().is_none_or(|(t, _)| total < *t) {
            fastest = Some((total, p));
        }
    }
    let (_, profile) = fastest.expect("repeats >= 1");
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
        profile,
    })
}
