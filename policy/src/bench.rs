//! Benchmarks: physics throughput (`hexcpg bench`: one episode on one thread, then N episodes
//! on N threads) and the PGM's cost per control period (`hexcpg bench --pgm`).

use std::time::Instant;

use hexcpg_env::batch::BatchEpisodes;
use hexcpg_env::params::Gait;
use hexcpg_env::robot::RobotModel;
use hexcpg_env::{ConfigError, CpgParams, Episode, EpisodeConfig};
use serde::Serialize;

use crate::controller::{observation_context, Controller, PgmController, DEFAULT_SWITCH_MARGIN};
use crate::evaluate::{
    evaluation_config, EvalTerrain, PathSpec, DEFAULT_PARAM_RAMP, DEFAULT_ROUGHNESS_RADIUS,
};
use crate::pgm::{Context, PgmModel};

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

/// The PGM benchmark's report (`hexcpg bench --pgm --json`).
#[derive(Debug, Clone, Serialize)]
pub struct PgmBench {
    /// Mean wall time of one beam search with K = 10 (ms).
    pub beam_search_ms: f64,
    /// Beam searches timed.
    pub beam_searches: usize,
    /// Mean wall time of the PGM controller per control period (beam search, hysteresis,
    /// expansion to 18 parameters) over a closed-loop episode (ms).
    pub controller_ms_per_period: f64,
    /// `controller_ms_per_period` over the control period.
    pub controller_fraction_of_period: f64,
    /// Mean wall time of the observation per period: height-map ray casts, roughness E,
    /// Pure Pursuit (ms).
    pub sensing_ms_per_period: f64,
    /// Control period (s).
    pub control_period_s: f64,
    /// Periods of the closed-loop episode.
    pub periods: usize,
    /// Beam width.
    pub beam_width: usize,
}

/// Times the PGM: `beam_search_ms` over a grid of contexts, and the controller in a
/// closed-loop episode on evaluation path 3 over the course.
pub fn pgm(model: &PgmModel) -> Result<PgmBench, String> {
    let k = 10;
    let mut ctxs = Vec::new();
    for i in 0..20 {
        for j in 0..25 {
            ctxs.push(Context {
                roughness: 0.0005 * i as f64,
                curvature: -1.2 + 0.1 * j as f64,
                model: [1.0, 0.0, 1.0, 0.0],
            });
        }
    }
    // Warm-up, then the fastest of 3 passes.
    let mut sink = 0.0;
    for c in ctxs.iter().take(50) {
        sink += model.beam_search(c, k)[0].log_prob;
    }
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let t0 = Instant::now();
        for c in &ctxs {
            sink += model.beam_search(c, k)[0].log_prob;
        }
        best = best.min(t0.elapsed().as_secs_f64() * 1e3 / ctxs.len() as f64);
    }
    let path = PathSpec::evaluation(3).map_err(|e| e.to_string())?;
    let cfg: EpisodeConfig = evaluation_config(
        EvalTerrain::Nonflat,
        &path.waypoints,
        &RobotModel::standard(),
        DEFAULT_PARAM_RAMP,
        DEFAULT_ROUGHNESS_RADIUS,
    )
    .map_err(|e| e.to_string())?;
    let (mut ep, mut obs) = Episode::reset(1, &cfg).map_err(|e| e.to_string())?;
    let mut c = PgmController::new(model, k, DEFAULT_SWITCH_MARGIN);
    let (mut t_ctrl, mut t_obs, mut n) = (0.0, 0.0, 0usize);
    for _ in 0..120 {
        let t0 = Instant::now();
        let p = c.act(&obs);
        t_ctrl += t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let o2 = ep.observe();
        t_obs += t1.elapsed().as_secs_f64();
        sink += observation_context(&o2).roughness;
        let r = ep.step(&p).map_err(|e| e.to_string())?;
        n += 1;
        obs = r.observation;
        if r.terminated {
            break;
        }
    }
    std::hint::black_box(sink);
    let ctrl_ms = t_ctrl * 1e3 / n as f64;
    Ok(PgmBench {
        beam_search_ms: best,
        beam_searches: ctxs.len(),
        controller_ms_per_period: ctrl_ms,
        controller_fraction_of_period: ctrl_ms / (cfg.control_period * 1e3),
        sensing_ms_per_period: t_obs * 1e3 / n as f64,
        control_period_s: cfg.control_period,
        periods: n,
        beam_width: k,
    })
}
