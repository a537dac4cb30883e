//! `hexcpg evaluate`: the paper's evaluation, its tables, and with `--out` results.json and
//! the plots.

use std::path::{Path, PathBuf};

use hexcpg_env::params::B_RANGE;
use hexcpg_env::robot::RobotModel;
use hexcpg_env::{Episode, TaskConfig};
use hexcpg_policy::control::{StuckEvidence, DEFAULT_BEAM_WIDTH, DEFAULT_SWITCH_MARGIN};
use hexcpg_policy::eval::{
    evaluate, evaluation_episodes, ControllerKind, EpisodeSpec, EvalReport, EvalSettings, PathSpec,
    DEFAULT_PARAM_RAMP, DEFAULT_ROUGHNESS_RADIUS, ROUGHNESS_RADIUS_RANGE,
};
use hexcpg_policy::ga::dataset::{probe_writable, write_atomic};
use serde_json::json;

use crate::bar::Bar;
use crate::flags::{
    check_flag, load_dataset, load_model, load_tuned_tripod, parse_list, parse_paths, parse_seeds,
    parse_terrains, seeds_text, JsonFlag, RobotFlag, ThreadsFlag, VideoLookFlags,
};
use crate::output::{emit, to_value};
use crate::video::{record_videos, VideoChoice};

/// `hexcpg evaluate`'s flags.
#[derive(clap::Args)]
pub struct EvaluateArgs {
    /// PGM model (JSON, `hexcpg train --out`); default: the embedded shipped model.
    #[arg(long)]
    model: Option<PathBuf>,
    /// GA dataset for the oracle; default: the embedded shipped dataset.
    #[arg(long)]
    dataset: Option<PathBuf>,
    /// Evaluation paths, comma-separated, each in 1..=3 (ignored with --path).
    #[arg(long, default_value = "1,2,3")]
    paths: String,
    /// A path file {"waypoints": [[x, y], ...]} (at least 2 finite points) instead of --paths.
    #[arg(long)]
    path: Option<PathBuf>,
    /// Terrains, comma-separated: flat, nonflat.
    #[arg(long, default_value = "flat,nonflat")]
    terrains: String,
    /// Runs per (terrain, path), in [1, 1000].
    #[arg(long, default_value_t = 10)]
    runs: usize,
    /// Seed of the episode seeds.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Several seeds instead of --seed, comma-separated, each a number or a range A-B
    /// (`100-107`): the episodes of every one (docs/protocol.md).
    #[arg(long, conflicts_with = "seed")]
    seeds: Option<String>,
    /// Controllers, comma-separated: pgm, tripod, tuned-tripod, oracle.
    #[arg(long, default_value = "pgm,tripod,tuned-tripod,oracle")]
    controllers: String,
    /// The tuned tripod's file (`hexcpg tune-tripod --out`); default: the embedded
    /// policy/data/tuned_tripod.json.
    #[arg(long)]
    tuned_tripod: Option<PathBuf>,
    /// Beam width K of the PGM controller, in [1, 1000].
    #[arg(long, default_value_t = DEFAULT_BEAM_WIDTH)]
    beam_width: usize,
    /// Phase-pattern hysteresis (nats), in [0, 1000]; 0 = the paper's plain controller.
    #[arg(long, default_value_t = DEFAULT_SWITCH_MARGIN, allow_hyphen_values = true)]
    switch_margin: f64,
    /// The PGM controller's stuck rule (an extension beyond the paper): after --stuck-window
    /// periods with a mean forward speed below --stuck-speed, the beam search runs with the
    /// evidence b = --stuck-b for --stuck-hold periods. Off: the paper's controller.
    #[arg(long)]
    pgm_stuck: bool,
    /// Periods averaged by the stuck rule, in [1, 100].
    #[arg(long, default_value_t = StuckEvidence::default().window)]
    stuck_window: usize,
    /// Mean forward speed (m/s) below which the robot is stuck, in [0, 1].
    #[arg(long, default_value_t = StuckEvidence::default().min_speed, allow_hyphen_values = true)]
    stuck_speed: f64,
    /// Step height b (m) clamped while stuck, in [0.01, 0.12].
    #[arg(long, default_value_t = StuckEvidence::default().b, allow_hyphen_values = true)]
    stuck_b: f64,
    /// Periods the stuck evidence is held, in [1, 100].
    #[arg(long, default_value_t = StuckEvidence::default().hold)]
    stuck_hold: usize,
    /// Failure rule (docs/protocol.md section 3): `main` (a tilt beyond 60 deg or the body
    /// touching the terrain is a fall and ends the episode) or `tilt-only` (the secondary
    /// rule: only the tilt).
    #[arg(long, default_value = "main")]
    fall_rule: String,
    /// Seconds over which each period's parameters blend in, in [0, 10].
    #[arg(long, default_value_t = DEFAULT_PARAM_RAMP, allow_hyphen_values = true)]
    param_ramp: f64,
    /// Radius (m) of the roughness estimate E around the robot, in [0.05, 5] (the environment's default is 0.5).
    #[arg(long, default_value_t = DEFAULT_ROUGHNESS_RADIUS, allow_hyphen_values = true)]
    roughness_radius: f64,
    #[command(flatten)]
    robot: RobotFlag,
    #[command(flatten)]
    threads: ThreadsFlag,
    #[command(flatten)]
    json: JsonFlag,
    /// Write results.json (per-episode 1 Hz trajectories) and the plots here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write MP4 videos of chosen episodes into this folder (one per episode, replayed after
    /// the evaluation, with videos.json listing them); see --video-episodes and --camera.
    #[arg(long)]
    video: Option<PathBuf>,
    /// Which episodes --video films: failures (falls and time-outs) or all.
    #[arg(long, default_value = "failures")]
    video_episodes: String,
    /// At most this many videos (the first chosen episodes in report order), in [1, 10000].
    #[arg(long, default_value_t = 10)]
    video_max: usize,
    #[command(flatten)]
    look: VideoLookFlags,
}

/// `hexcpg evaluate`.
pub fn run(a: &EvaluateArgs) -> Result<(), String> {
    let controllers = parse_list("--controllers", &a.controllers, |s| {
        ControllerKind::parse(s).map_err(|e| e.to_string())
    })?;
    let terrains = parse_terrains(&a.terrains)?;
    let paths: Vec<PathSpec> = match &a.path {
        Some(p) => vec![PathSpec::load(p)?],
        None => parse_paths(&a.paths)?,
    };
    let seeds = match &a.seeds {
        Some(t) => parse_seeds("--seeds", t)?,
        None => vec![a.seed],
    };
    let check = check_flag;
    check("--runs", a.runs as f64, 1.0, 1000.0)?;
    check("--beam-width", a.beam_width as f64, 1.0, 1000.0)?;
    check("--switch-margin", a.switch_margin, 0.0, 1000.0)?;
    check("--param-ramp", a.param_ramp, 0.0, 10.0)?;
    let pgm_stuck = if a.pgm_stuck {
        check("--stuck-window", a.stuck_window as f64, 1.0, 100.0)?;
        check("--stuck-speed", a.stuck_speed, 0.0, 1.0)?;
        check("--stuck-b", a.stuck_b, B_RANGE.0, B_RANGE.1)?;
        check("--stuck-hold", a.stuck_hold as f64, 1.0, 100.0)?;
        Some(StuckEvidence {
            window: a.stuck_window,
            min_speed: a.stuck_speed,
            b: a.stuck_b,
            hold: a.stuck_hold,
        })
    } else {
        None
    };
    let (lo, hi) = ROUGHNESS_RADIUS_RANGE;
    check("--roughness-radius", a.roughness_radius, lo, hi)?;
    a.threads.check()?;
    let robot = RobotModel::preset(&a.robot.robot).map_err(|e| format!("--robot: {e}"))?;
    let model = if controllers.contains(&ControllerKind::Pgm) {
        Some(load_model(&a.model)?)
    } else {
        None
    };
    let dataset = if controllers.contains(&ControllerKind::Oracle) {
        Some(load_dataset(&a.dataset)?)
    } else {
        None
    };
    let tuned = if controllers.contains(&ControllerKind::TunedTripod) {
        Some(load_tuned_tripod(&a.tuned_tripod)?)
    } else {
        None
    };
    if let Some(out) = &a.out {
        std::fs::create_dir_all(out).map_err(|e| format!("--out {}: {e}", out.display()))?;
        probe_writable(&out.join("results.json"))?;
    }
    let tilt_only_falls = match a.fall_rule.trim() {
        "main" => false,
        "tilt-only" => true,
        other => {
            return Err(format!(
                "--fall-rule: unknown rule {other:?}; allowed: main, tilt-only"
            ))
        }
    };
    let mut specs = evaluation_episodes(
        &seeds,
        &paths,
        &terrains,
        a.runs,
        &robot,
        a.param_ramp,
        a.roughness_radius,
    )
    .map_err(|e| e.to_string())?;
    for s in &mut specs {
        s.config.body_contact_falls = !tilt_only_falls;
    }
    let settings = EvalSettings {
        seed: seeds[0],
        seeds: seeds.clone(),
        runs: a.runs,
        controllers,
        beam_width: a.beam_width,
        switch_margin: a.switch_margin,
        param_ramp: a.param_ramp,
        roughness_radius: a.roughness_radius,
        robot: a.robot.robot.clone(),
        tuned_tripod: tuned.as_ref().map(|f| f.winner),
        pgm_stuck,
        tilt_only_falls,
    };
    let video = match &a.video {
        Some(dir) => {
            check("--video-max", a.video_max as f64, 1.0, 10000.0)?;
            let choice = VideoChoice::parse(&a.video_episodes).map_err(|e| e.to_string())?;
            std::fs::create_dir_all(dir).map_err(|e| format!("--video {}: {e}", dir.display()))?;
            probe_writable(&dir.join("videos.json"))?;
            Some((dir, choice, a.look.settings()?))
        }
        None => None,
    };
    let report = evaluate(
        &specs,
        &settings,
        model.as_ref(),
        dataset.as_ref(),
        a.threads.threads,
        &Bar::new(true),
    )?;
    emit(a.json.json, &report.summary_json(), || {
        let seed = match seeds.as_slice() {
            [s] => format!("seed {s}"),
            many => format!("seeds {} ({} seeds)", seeds_text(many), many.len()),
        };
        let tuned = match &tuned {
            Some(f) => format!(
                "tuned-tripod from {}: {}\n",
                a.tuned_tripod
                    .as_ref()
                    .map(|p| p.display().to_string())
                    .unwrap_or_else(|| "the embedded policy/data/tuned_tripod.json".into()),
                f.describe()
            ),
            None => String::new(),
        };
        format!(
            "hexcpg evaluate: {} paths x {} terrains x {} runs, controllers {}, {seed}, beam width {}, switch margin {} nats, parameter ramp {} s\n{tuned}{}",
            paths.len(),
            terrains.len(),
            a.runs,
            a.controllers,
            a.beam_width,
            a.switch_margin,
            a.param_ramp,
            report.tables()
        )
    })?;
    if let Some(out) = &a.out {
        write_results(out, &report, &specs)?;
    }
    if let Some((dir, choice, settings)) = video {
        let videos = record_videos(
            &specs,
            &report,
            model.as_ref(),
            dataset.as_ref(),
            choice,
            a.video_max,
            dir,
            &settings,
            a.threads.threads,
            &Bar::new(true),
        )?;
        let index = json!({"camera": a.look.camera, "width": a.look.width, "height": a.look.height,
                           "fps": a.look.fps, "videos": videos});
        write_atomic(
            &dir.join("videos.json"),
            &serde_json::to_string_pretty(&index).map_err(|e| e.to_string())?,
        )?;
        eprintln!(
            "wrote {} videos and videos.json in {}",
            videos.len(),
            dir.display()
        );
    }
    Ok(())
}

/// Writes `results.json` (the report, and the scene of each (terrain, path)'s run 0 for the
/// plots) into `out`, then runs the plot script on it.
fn write_results(out: &Path, report: &EvalReport, specs: &[EpisodeSpec]) -> Result<(), String> {
    let mut v = to_value(report)?;
    v["scenes"] = json!(scenes(specs)?);
    let file = out.join("results.json");
    write_atomic(
        &file,
        &serde_json::to_string(&v).map_err(|e| e.to_string())?,
    )?;
    let py = python();
    let status = std::process::Command::new(&py)
        .arg(plot_script())
        .arg(&file)
        .arg("--out")
        .arg(out)
        // The script's messages go to stderr, so `--json` stays one object on stdout.
        .stdout(std::process::Stdio::from(std::io::stderr()))
        .status();
    match status {
        Ok(s) if s.success() => {
            eprintln!(
                "wrote {} and the plots in {}",
                file.display(),
                out.display()
            )
        }
        Ok(s) => eprintln!(
            "warning: the plot script exited with {s}; {} is written",
            file.display()
        ),
        Err(e) => eprintln!(
            "warning: cannot run {} for the plots ({e}); {} is written",
            py.display(),
            file.display()
        ),
    }
    Ok(())
}

/// The desired path and the obstacles of each (terrain, path)'s run 0, for the plots.
fn scenes(specs: &[EpisodeSpec]) -> Result<Vec<serde_json::Value>, String> {
    let mut scenes = Vec::new();
    for s in specs.iter().filter(|s| s.run == 0) {
        let (ep, _) = Episode::reset(s.episode_seed, &s.config).map_err(|e| e.to_string())?;
        let r3 = |x: f64| (x * 1000.0).round() / 1000.0;
        let obstacles: Vec<[f64; 6]> = ep
            .terrain()
            .obstacles
            .iter()
            .map(|o| {
                [
                    r3(o.center[0]),
                    r3(o.center[1]),
                    r3(o.half[0]),
                    r3(o.half[1]),
                    r3(o.yaw),
                    r3(o.height),
                ]
            })
            .collect();
        let wps = match &s.config.task {
            TaskConfig::Path { waypoints } => waypoints
                .iter()
                .step_by(2)
                .map(|p| [r3(p[0]), r3(p[1])])
                .collect::<Vec<_>>(),
            _ => vec![],
        };
        scenes.push(json!({
            "terrain": s.terrain, "path": s.path, "path_name": s.path_name,
            "episode_seed": s.episode_seed, "waypoints": wps,
            "obstacles": obstacles, "obstacle_fields": ["cx", "cy", "half_x", "half_y", "yaw", "height"],
        }));
    }
    Ok(scenes)
}

/// Finds the Python that runs the plot script: `$HEXCPG_PYTHON`, else `.venv/bin/python`
/// (from the current folder or the repository this program was built in), else `python3`.
fn python() -> PathBuf {
    if let Ok(p) = std::env::var("HEXCPG_PYTHON") {
        return PathBuf::from(p);
    }
    for base in [
        PathBuf::from("."),
        PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/..")),
    ] {
        let p = base.join(".venv/bin/python");
        if p.exists() {
            return p;
        }
    }
    PathBuf::from("python3")
}

/// The plot script: `scripts/plot_eval.py` of the current folder, else of the repository this
/// program was built in.
fn plot_script() -> PathBuf {
    let local = Path::new("scripts/plot_eval.py");
    if local.exists() {
        local.to_path_buf()
    } else {
        PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scripts/plot_eval.py"
        ))
    }
}
