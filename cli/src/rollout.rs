//! `hexcpg rollout`: one episode with fixed CPG parameters.

use std::path::PathBuf;
use std::time::Instant;

use crate::video::EpisodeVideo;
use hexcpg_env::params::Gait;
use hexcpg_env::{ConfigError, Episode};
use hexcpg_policy::ga::dataset;
use hexcpg_policy::params_file;
use serde_json::json;

use crate::flags::{JsonFlag, SimArgs, VideoLookFlags};
use crate::output::{emit, to_value};

/// `hexcpg rollout`'s flags.
#[derive(clap::Args)]
pub struct RolloutArgs {
    /// Named gait when no --params file is given: tripod, ripple or wave.
    #[arg(long, default_value = "tripod")]
    gait: String,
    /// JSON file with {"a1","a2","b","h","k":[5]} or {"cpg":[18 values]} (instead of --gait).
    #[arg(long, conflicts_with = "gait")]
    params: Option<PathBuf>,
    #[command(flatten)]
    sim: SimArgs,
    /// Commanded curvature (1/m) whose vector field scores the run (`fitness`).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    curvature: f64,
    /// Simulated seconds.
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    seconds: f64,
    /// Seed (terrain field).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    json: JsonFlag,
    /// Write the trajectory, terrain and path as JSON here (for plots).
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Write an MP4 video of the run here (3D, software-rendered; see --camera).
    #[arg(long)]
    video: Option<PathBuf>,
    #[command(flatten)]
    look: VideoLookFlags,
}

/// `hexcpg rollout`.
pub fn run(a: &RolloutArgs) -> Result<(), String> {
    let cfg = a.sim.config(a.curvature).map_err(|e| e.to_string())?;
    ConfigError::check_range("--seconds", a.seconds, 0.0, 1e5).map_err(|e| e.to_string())?;
    let (p, pgm) = match &a.params {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("--params {}: {e}", path.display()))?;
            let pf = params_file::parse_params(&text)
                .map_err(|e| format!("--params {}: {e}", path.display()))?;
            (pf.cpg, pf.pgm)
        }
        None => {
            let g = Gait::parse(&a.gait).map_err(|e| e.to_string())?;
            (g.default_params().expand(), Some(g.default_params()))
        }
    };
    let video = match &a.video {
        Some(path) => Some((path, a.look.settings()?)),
        None => None,
    };
    let t0 = Instant::now();
    let mut frames = None;
    let ep = match video {
        None => hexcpg_env::rollout(a.seed, &cfg, &p, a.seconds).map_err(|e| e.to_string())?,
        Some((path, settings)) => {
            // The same periods as `rollout`, each followed by its frames.
            let (mut ep, _) = Episode::reset(a.seed, &cfg).map_err(|e| e.to_string())?;
            let mut v = EpisodeVideo::create(path, &settings)?;
            v.begin(&mut ep)?;
            let periods = (a.seconds / cfg.control_period).round() as usize;
            for _ in 0..periods {
                ep.step(&p).map_err(|e| e.to_string())?;
                v.flush(&mut ep)?;
                if ep.is_terminated() {
                    break;
                }
            }
            frames = Some(v.finish()?);
            ep
        }
    };
    let wall = t0.elapsed().as_secs_f64();
    let s = ep.summary();
    let mut out = to_value(&s)?;
    out["wall_seconds"] = json!(wall);
    out["seed"] = json!(a.seed);
    out["curvature"] = json!(a.curvature);
    out["terrain"] = json!(a.sim.terrain);
    out["cpg"] = json!(p.to_vec());
    if let Some(pgm) = pgm {
        out["pgm"] = to_value(&pgm)?;
    }
    if let (Some(path), Some(n)) = (&a.video, frames) {
        out["video"] = json!({"file": path.display().to_string(), "frames": n});
        eprintln!("wrote {} ({n} frames)", path.display());
    }
    if let Some(path) = &a.trace {
        let tr = json!({
            "summary": out,
            "trajectory": ep.trajectory(),
            "obstacles": ep.terrain().obstacles,
            "path": ep.path().points().iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
        });
        let text = serde_json::to_string_pretty(&tr).map_err(|e| e.to_string())?;
        dataset::write_atomic(path, &text)?;
    }
    emit(a.json.json, &out, || {
        format!(
            "{} s on {} (seed {}): distance {:.2} m, final pose ({:.2}, {:.2}, yaw {:.2} rad), speed {:.3} m/s, \
             realized curvature {:.3} 1/m, fitness {:.3}, fell {}, {} physics steps in {:.2} s wall\n",
            s.sim_seconds, a.sim.terrain, a.seed, s.distance_m, s.final_pose.x, s.final_pose.y, s.final_pose.yaw,
            s.mean_speed_mps, s.realized_curvature, s.fitness, s.fell, s.physics_steps, wall
        )
    })
}
