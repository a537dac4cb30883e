//! `hexcpg bench`: physics throughput, and with `--pgm` the PGM's cost per control period.

use std::path::PathBuf;

use crate::throughput as bench;
use hexcpg_env::EpisodeConfig;

use crate::flags::{check_flag, load_model, JointsFlag, JsonFlag, PhysicsFlags};
use crate::output::emit;

/// `hexcpg bench`'s flags.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Simulated seconds per episode.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Threads of the batched part.
    #[arg(long, default_value_t = 2)]
    threads: usize,
    /// Episodes of the batched part (default: one per thread).
    #[arg(long)]
    envs: Option<usize>,
    #[command(flatten)]
    joints: JointsFlag,
    #[command(flatten)]
    physics: PhysicsFlags,
    /// Repeats of each part; the fastest is reported.
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    #[command(flatten)]
    json: JsonFlag,
    /// Time the PGM instead: one beam search (K = 10) and the controller per control period.
    #[arg(long)]
    pgm: bool,
    /// PGM model for --pgm (default: the embedded shipped model).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Time the 3D renderer instead, on one thread: every camera on 10 s of a tripod walk over
    /// the course at 30 frames/s, the MP4 encoding, and the simulation alone as the baseline.
    #[arg(long, conflicts_with = "pgm")]
    render: bool,
    /// Frame width and height of --render (pixels, even, in [16, 4096]).
    #[arg(long, default_value_t = 480)]
    size: usize,
}

/// `hexcpg bench` and `hexcpg bench --pgm`.
pub fn run(a: &BenchArgs) -> Result<(), String> {
    if a.pgm {
        run_pgm(a)
    } else if a.render {
        run_render(a)
    } else {
        run_physics(a)
    }
}

/// Physics throughput: one episode on one thread, then N episodes on N threads.
fn run_physics(a: &BenchArgs) -> Result<(), String> {
    let mut cfg = EpisodeConfig::default();
    a.joints
        .apply(&mut cfg.physics)
        .map_err(|e| e.to_string())?;
    a.physics
        .apply(&mut cfg.physics)
        .map_err(|e| e.to_string())?;
    cfg.validate().map_err(|e| e.to_string())?;
    let r = bench::run(
        &cfg,
        a.seconds,
        a.threads,
        a.envs.unwrap_or(a.threads),
        a.repeats,
    )
    .map_err(|e| e.to_string())?;
    emit(a.json.json, &r, || {
        format!(
            "one thread: {:.0} physics steps/s ({:.0}x real time, {} joints at {} Hz), worst joint error {:.2} mm\n\
             {} envs on {}: {:.0} steps/s, {:.2}x the single figure\n",
            r.physics_steps_per_s, r.real_time_factor, r.joints, r.rate_hz, r.max_joint_error_mm,
            r.batched.envs, crate::output::count(r.batched.threads as u64, "thread"), r.batched.physics_steps_per_s, r.batched.scaling
        )
    })
}

/// The renderer on one thread.
fn run_render(a: &BenchArgs) -> Result<(), String> {
    let (lo, hi) = hexcpg_env::render::RENDER_SIDE_RANGE;
    check_flag("--size", a.size as f64, lo as f64, hi as f64)?;
    crate::video::check_video(a.size, a.size, 30.0)
        .map_err(|e| e.replace("--width and --height", "--size"))?;
    check_flag("--repeats", a.repeats as f64, 1.0, 100.0)?;
    let r = bench::render(a.size, a.size, a.repeats)?;
    emit(a.json.json, &r, || {
        let mut s = format!(
            "renderer, one thread, {} x {}, {} frames of a tripod on the course (target {} frames/s):\n",
            r.width, r.height, r.frames, r.target_frames_per_s
        );
        for c in &r.cameras {
            s += &format!(
                "  {:>5}: {:.0} frames/s ({:.2} ms a frame, {:.1}x the target)\n",
                c.camera, c.frames_per_s, c.ms_per_frame, c.ratio_to_target
            );
        }
        s += &format!(
            "  MP4 encoding: {:.0} frames/s\n  simulation alone: {:.1}x real time; with snapshots: {:.1}x; filmed end to end: {:.1}x\n",
            r.encode_frames_per_s, r.physics_real_time_factor, r.recording_real_time_factor, r.filmed_real_time_factor
        );
        s
    })
}

/// The PGM: one beam search and the controller per control period.
fn run_pgm(a: &BenchArgs) -> Result<(), String> {
    let model = load_model(&a.model)?;
    let r = bench::pgm(&model)?;
    emit(a.json.json, &r, || {
        format!(
            "beam search (K = {}): {:.3} ms; PGM controller: {:.3} ms per {:.1} s period ({:.3} % of it); sensing (height map, E, Pure Pursuit): {:.3} ms per period\n",
            r.beam_width,
            r.beam_search_ms,
            r.controller_ms_per_period,
            r.control_period_s,
            100.0 * r.controller_fraction_of_period,
            r.sensing_ms_per_period
        )
    })
}
