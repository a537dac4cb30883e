//! Benchmarks: physics throughput (`hexcpg bench`: one episode on one thread, then N episodes
//! on N threads) and the PGM's cost per control period (`hexcpg bench --pgm`).

use std::time::Instant;

use hexcpg_env::batch::BatchEpisodes;
use hexcpg_env::params::Gait;
use hexcpg_env::robot::RobotModel;
use hexcpg_env::{ConfigError, CpgParams, Episode, EpisodeConfig};
use serde::Serialize;

use hexcpg_policy::control::{
    observation_context, Controller, PgmController, DEFAULT_SWITCH_MARGIN,
};
use hexcpg_policy::eval::{
    evaluation_config, EvalTerrain, PathSpec, DEFAULT_PARAM_RAMP, DEFAULT_ROUGHNESS_RADIUS,
};
use hexcpg_policy::pgm::{Context, PgmModel};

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

/// Figures of one camera in [`render`].
#[derive(Debug, Clone, Serialize)]
pub struct CameraFigures {
    /// Camera name.
    pub camera: String,
    /// Frames drawn per wall second on one thread (the fastest repeat).
    pub frames_per_s: f64,
    /// Wall time per frame (ms).
    pub ms_per_frame: f64,
    /// `frames_per_s` over the target, [`RENDER_TARGET_FPS`].
    pub ratio_to_target: f64,
}

/// The rendering target of the benchmark (frames per second at 480 x 480 on one core).
pub const RENDER_TARGET_FPS: f64 = 30.0;

/// What `hexcpg bench --render` measured.
#[derive(Debug, Clone, Serialize)]
pub struct RenderBench {
    /// Frame size (pixels).
    pub width: usize,
    /// Frame size (pixels).
    pub height: usize,
    /// Frames drawn per camera and repeat: every 1/30 s of a tripod walk over the course.
    pub frames: usize,
    /// Target frames per second.
    pub target_frames_per_s: f64,
    /// Per camera.
    pub cameras: Vec<CameraFigures>,
    /// H.264 encoding of the chase frames into an MP4 (frames per wall second, one thread).
    pub encode_frames_per_s: f64,
    /// The same walk simulated without recording: simulated seconds per wall second (the
    /// baseline of this run).
    pub physics_real_time_factor: f64,
    /// Simulated with the snapshots recorded (30 per simulated second).
    pub recording_real_time_factor: f64,
    /// A filmed episode end to end (simulation, snapshots, chase frames, encoding):
    /// simulated seconds per wall second.
    pub filmed_real_time_factor: f64,
}

/// Times the renderer on one thread: a tripod walks 10 s of evaluation path 1 over the
/// course, its snapshots at 30 frames/s are drawn by every camera at `width` x `height`, and
/// the chase frames are encoded; the fastest of `repeats` runs of each part.
pub fn render(width: usize, height: usize, repeats: usize) -> Result<RenderBench, String> {
    use crate::video::VideoWriter;
    use hexcpg_env::render::{CameraKind, RenderConfig, Renderer};

    let fps = 30.0;
    let seconds = 10.0;
    let wp = hexcpg_env::path::evaluation_path(1).map_err(|e| e.to_string())?;
    let cfg = evaluation_config(
        EvalTerrain::Nonflat,
        &wp,
        &RobotModel::standard(),
        DEFAULT_PARAM_RAMP,
        DEFAULT_ROUGHNESS_RADIUS,
    )
    .map_err(|e| e.to_string())?;
    let tripod = Gait::Tripod.default_params().expand();
    let periods = (seconds / cfg.control_period).round() as usize;
    let walk = |record: bool| -> Result<(Episode, f64), String> {
        let t0 = Instant::now();
        let (mut ep, _) = Episode::reset(0, &cfg).map_err(|e| e.to_string())?;
        if record {
            ep.record_frames(fps).map_err(|e| e.to_string())?;
        }
        for _ in 0..periods {
            ep.step(&tripod).map_err(|e| e.to_string())?;
        }
        Ok((ep, t0.elapsed().as_secs_f64()))
    };
    let repeats = repeats.max(1);
    let mut plain_s = f64::INFINITY;
    let mut rec_s = f64::INFINITY;
    let mut recorded = None;
    for _ in 0..repeats {
        plain_s = plain_s.min(walk(false)?.1);
        let (mut ep, s) = walk(true)?;
        rec_s = rec_s.min(s);
        let frames = ep.take_frames();
        recorded = Some((ep, frames));
    }
    let (ep, frames) = recorded.expect("at least one repeat");
    let sim_s = ep.sim_time();
    let mut cameras = Vec::new();
    let mut chase_frames: Vec<Vec<u8>> = Vec::new();
    let mut chase_s = 0.0;
    for camera in [CameraKind::Chase, CameraKind::Side, CameraKind::Top] {
        let mut r = Renderer::new(RenderConfig {
            width,
            height,
            camera,
        })
        .map_err(|e| e.to_string())?;
        let mut best = f64::INFINITY;
        for _ in 0..repeats {
            let t0 = Instant::now();
            let mut checksum = 0u64;
            for f in &frames {
                let img = r.render(&ep, f);
                checksum = checksum.wrapping_add(img[img.len() / 2] as u64);
            }
            std::hint::black_box(checksum);
            best = best.min(t0.elapsed().as_secs_f64());
        }
        if camera == CameraKind::Chase {
            chase_s = best;
            chase_frames = frames.iter().map(|f| r.render(&ep, f).to_vec()).collect();
        }
        let fps = frames.len() as f64 / best;
        cameras.push(CameraFigures {
            camera: camera.name().into(),
            frames_per_s: fps,
            ms_per_frame: 1000.0 / fps,
            ratio_to_target: fps / RENDER_TARGET_FPS,
        });
    }
    let dir = std::env::temp_dir().join(format!("hexcpg-bench-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let mut encode_s = f64::INFINITY;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let mut v = VideoWriter::create(&dir.join("bench.mp4"), width, height, fps)?;
        for f in &chase_frames {
            v.push(f)?;
        }
        v.finish()?;
        encode_s = encode_s.min(t0.elapsed().as_secs_f64());
    }
    std::fs::remove_dir_all(&dir).map_err(|e| e.to_string())?;
    Ok(RenderBench {
        width,
        height,
        frames: frames.len(),
        target_frames_per_s: RENDER_TARGET_FPS,
        cameras,
        encode_frames_per_s: chase_frames.len() as f64 / encode_s,
        physics_real_time_factor: sim_s / plain_s,
        recording_real_time_factor: sim_s / rec_s,
        filmed_real_time_factor: sim_s / (rec_s + chase_s + encode_s),
    })
}
