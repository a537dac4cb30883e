//! `hexcpg evaluate`: the paper's evaluation, its tables, and with `--out` results.json and
//! the plots.

use std::path::{Path, PathBuf};

use hexcpg_env::params::B_RANGE;
use hexcpg_env::robot::RobotModel;
use hexcpg_env::{Episode, TaskConfig};
use hexcpg_policy::control::{StuckEvidence, DEFAULT_BEAM_WIDTH, DEFAULT_SWITCH_MARGIN};
use hexcpg_policy::eval::{
    evaluate, evaluation_episodes, ControllerKind, EpisodeSpec, EvalReport, EvalSettings,
    EvalTerrain, PathSpec, DEFAULT_PARAM_RAMP, DEFAULT_ROUGHNESS_RADIUS, ROUGHNESS_RADIUS_RANGE,
};
use hexcpg_policy::ga::dataset::{probe_writable, write_atomic, Dataset};
use hexcpg_policy::pgm::PgmModel;
use hexcpg_policy::studies::tune::TuneFile;
use serde_json::json;

use crate::bar::Bar;
use crate::flags::{
    check_flag, load_dataset, load_model, load_tuned_tripod, parse_list, parse_paths, parse_seeds,
    parse_terrains, seeds_text, JsonFlag, RobotFlag, ThreadsFlag, VideoLookFlags,
};
use crate::output::{emit, to_value};
use crate::video::{record_videos, VideoChoice, VideoSettings};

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
    #[arg(long, conflicts_with = "paths")]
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
    /// The PGM controller decodes whole records (an extension beyond the paper): each period it plays the most probable of the distinct bin assignments of --dataset's records that the model's training kept, instead of beam search's most probable set (the same switch margin). The oracle's dataset is the library.
    #[arg(long)]
    pgm_records: bool,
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
    /// No progress bar (none is drawn under --json either).
    #[arg(long)]
    quiet: bool,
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

/// `hexcpg evaluate`: checks the flags and reads the files (an error before any episode
/// runs), evaluates, prints the report, then writes `--out`'s results and plots and
/// `--video`'s videos.
pub fn run(a: &EvaluateArgs) -> Result<(), String> {
    let flags = parse_flags(a)?;
    let inputs = load_inputs(a, &flags.controllers)?;
    // The `--out` folder is made before the later flags are checked, as it always was.
    prepare_out(a)?;
    let tilt_only_falls = parse_fall_rule(&a.fall_rule)?;
    let specs = episode_specs(a, &flags, tilt_only_falls)?;
    let settings = eval_settings(a, &flags, &inputs, tilt_only_falls);
    let video = prepare_video(a)?;
    let report = evaluate(
        &specs,
        &settings,
        inputs.model.as_ref(),
        inputs.dataset.as_ref(),
        a.threads.threads,
        &Bar::new(!a.quiet && !a.json.json),
    )?;
    print_report(a, &flags, &inputs, &report)?;
    if let Some(out) = &a.out {
        write_results(out, &report, &specs)?;
    }
    if let Some(video) = video {
        write_videos(a, &specs, &report, &inputs, video)?;
    }
    Ok(())
}

/// The flags parsed and range-checked: what `hexcpg evaluate` runs.
struct Flags {
    /// `--controllers`, in the order given.
    controllers: Vec<ControllerKind>,
    /// `--terrains`.
    terrains: Vec<EvalTerrain>,
    /// `--path`'s path, else `--paths`.
    paths: Vec<PathSpec>,
    /// `--seeds`, else `--seed`.
    seeds: Vec<u64>,
    /// The PGM's stuck rule (`--pgm-stuck` and its flags).
    pgm_stuck: Option<StuckEvidence>,
    /// `--robot`'s model.
    robot: RobotModel,
}

/// The files the chosen controllers read: each `None` unless its controller is evaluated.
struct Inputs {
    /// The PGM model (`--model`), for `pgm`.
    model: Option<PgmModel>,
    /// The GA dataset (`--dataset`), for `oracle`.
    dataset: Option<Dataset>,
    /// The tuned tripod's file (`--tuned-tripod`), for `tuned-tripod`.
    tuned: Option<TuneFile>,
}

/// `--video`'s folder, which episodes it films and how.
struct VideoPlan<'a> {
    /// The folder.
    dir: &'a PathBuf,
    /// `--video-episodes`.
    choice: VideoChoice,
    /// Camera, size and frame rate.
    settings: VideoSettings,
}

/// Parses the lists (controllers, terrains, paths, seeds) and checks the numeric flags, the
/// thread count and the robot model, in this order (the first bad flag is the error).
fn parse_flags(a: &EvaluateArgs) -> Result<Flags, String> {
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
    let pgm_stuck = parse_stuck_rule(a)?;
    let (lo, hi) = ROUGHNESS_RADIUS_RANGE;
    check("--roughness-radius", a.roughness_radius, lo, hi)?;
    a.threads.check()?;
    let robot = RobotModel::preset(&a.robot.robot).map_err(|e| format!("--robot: {e}"))?;
    Ok(Flags {
        controllers,
        terrains,
        paths,
        seeds,
        pgm_stuck,
        robot,
    })
}

/// The PGM's stuck rule with `--pgm-stuck` (its four flags checked), else `None` (the flags
/// unchecked).
fn parse_stuck_rule(a: &EvaluateArgs) -> Result<Option<StuckEvidence>, String> {
    if !a.pgm_stuck {
        return Ok(None);
    }
    check_flag("--stuck-window", a.stuck_window as f64, 1.0, 100.0)?;
    check_flag("--stuck-speed", a.stuck_speed, 0.0, 1.0)?;
    check_flag("--stuck-b", a.stuck_b, B_RANGE.0, B_RANGE.1)?;
    check_flag("--stuck-hold", a.stuck_hold as f64, 1.0, 100.0)?;
    Ok(Some(StuckEvidence {
        window: a.stuck_window,
        min_speed: a.stuck_speed,
        b: a.stuck_b,
        hold: a.stuck_hold,
    }))
}

/// Reads the model, the dataset and the tuned tripod's file, each only when its controller
/// is among `controllers` (the dataset also for `--pgm-records`; the embedded defaults
/// without the flag).
fn load_inputs(a: &EvaluateArgs, controllers: &[ControllerKind]) -> Result<Inputs, String> {
    let model = if controllers.contains(&ControllerKind::Pgm) {
        Some(load_model(&a.model)?)
    } else {
        None
    };
    let pgm_library = a.pgm_records && controllers.contains(&ControllerKind::Pgm);
    let dataset = if controllers.contains(&ControllerKind::Oracle) || pgm_library {
        Some(load_dataset(&a.dataset)?)
    } else {
        None
    };
    let tuned = if controllers.contains(&ControllerKind::TunedTripod) {
        Some(load_tuned_tripod(&a.tuned_tripod)?)
    } else {
        None
    };
    Ok(Inputs {
        model,
        dataset,
        tuned,
    })
}

/// With `--out`: makes the folder and checks that results.json can be written there.
fn prepare_out(a: &EvaluateArgs) -> Result<(), String> {
    if let Some(out) = &a.out {
        std::fs::create_dir_all(out).map_err(|e| format!("--out {}: {e}", out.display()))?;
        probe_writable(&out.join("results.json"))?;
    }
    Ok(())
}

/// `--fall-rule`: whether only the tilt is a fall (`tilt-only`) rather than also the body
/// touching the terrain (`main`).
fn parse_fall_rule(rule: &str) -> Result<bool, String> {
    match rule.trim() {
        "main" => Ok(false),
        "tilt-only" => Ok(true),
        other => Err(format!(
            "--fall-rule: unknown rule {other:?}; allowed: main, tilt-only"
        )),
    }
}

/// The evaluation's episodes (every seed, path, terrain and run) under the fall rule.
fn episode_specs(
    a: &EvaluateArgs,
    flags: &Flags,
    tilt_only_falls: bool,
) -> Result<Vec<EpisodeSpec>, String> {
    let mut specs = evaluation_episodes(
        &flags.seeds,
        &flags.paths,
        &flags.terrains,
        a.runs,
        &flags.robot,
        a.param_ramp,
        a.roughness_radius,
    )
    .map_err(|e| e.to_string())?;
    for s in &mut specs {
        s.config.body_contact_falls = !tilt_only_falls;
    }
    Ok(specs)
}

/// The report's settings: the flags, the controllers' parameters and the tuned tripod's
/// winner.
fn eval_settings(
    a: &EvaluateArgs,
    flags: &Flags,
    inputs: &Inputs,
    tilt_only_falls: bool,
) -> EvalSettings {
    EvalSettings {
        seed: flags.seeds[0],
        seeds: flags.seeds.clone(),
        runs: a.runs,
        controllers: flags.controllers.clone(),
        beam_width: a.beam_width,
        switch_margin: a.switch_margin,
        param_ramp: a.param_ramp,
        roughness_radius: a.roughness_radius,
        robot: a.robot.robot.clone(),
        tuned_tripod: inputs.tuned.as_ref().map(|f| f.winner),
        pgm_stuck: flags.pgm_stuck,
        tilt_only_falls,
        pgm_records: a.pgm_records,
    }
}

/// With `--video`: checks `--video-max` and `--video-episodes`, makes the folder, checks that
/// videos.json can be written there, then checks the camera, size and frame rate.
fn prepare_video(a: &EvaluateArgs) -> Result<Option<VideoPlan<'_>>, String> {
    let Some(dir) = &a.video else {
        return Ok(None);
    };
    check_flag("--video-max", a.video_max as f64, 1.0, 10000.0)?;
    let choice = VideoChoice::parse(&a.video_episodes).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(dir).map_err(|e| format!("--video {}: {e}", dir.display()))?;
    probe_writable(&dir.join("videos.json"))?;
    Ok(Some(VideoPlan {
        dir,
        choice,
        settings: a.look.settings()?,
    }))
}

/// Prints the report: with `--json` its summary object, else the header lines and the
/// tables.
fn print_report(
    a: &EvaluateArgs,
    flags: &Flags,
    inputs: &Inputs,
    report: &EvalReport,
) -> Result<(), String> {
    emit(a.json.json, &report.summary_json(), || {
        format!("{}{}", report_header(a, flags, inputs), report.tables())
    })
}

/// The text report's header: what was evaluated (paths, terrains, runs, controllers, seeds,
/// the PGM's parameters), then where the tuned tripod came from when it ran.
fn report_header(a: &EvaluateArgs, flags: &Flags, inputs: &Inputs) -> String {
    let seed = match flags.seeds.as_slice() {
        [s] => format!("seed {s}"),
        many => format!("seeds {} ({} seeds)", seeds_text(many), many.len()),
    };
    let tuned = match &inputs.tuned {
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
        "hexcpg evaluate: {} x {} x {}, controllers {}, {seed}, beam width {}, switch margin {} nats, parameter ramp {} s\n{tuned}",
        crate::output::count(flags.paths.len() as u64, "path"),
        crate::output::count(flags.terrains.len() as u64, "terrain"),
        crate::output::count(a.runs as u64, "run"),
        a.controllers,
        a.beam_width,
        a.switch_margin,
        a.param_ramp,
    )
}

/// Films the chosen episodes into `video`'s folder and writes videos.json listing them.
fn write_videos(
    a: &EvaluateArgs,
    specs: &[EpisodeSpec],
    report: &EvalReport,
    inputs: &Inputs,
    video: VideoPlan,
) -> Result<(), String> {
    let videos = record_videos(
        specs,
        report,
        inputs.model.as_ref(),
        inputs.dataset.as_ref(),
        video.choice,
        a.video_max,
        video.dir,
        &video.settings,
        a.threads.threads,
        &Bar::new(!a.quiet && !a.json.json),
    )?;
    let index = json!({"camera": a.look.camera, "width": a.look.width, "height": a.look.height,
                       "fps": a.look.fps, "videos": videos});
    write_atomic(
        &video.dir.join("videos.json"),
        &serde_json::to_string_pretty(&index).map_err(|e| e.to_string())?,
    )?;
    let why = if videos.is_empty() && video.choice == VideoChoice::Failures {
        " (no episode failed; --video-episodes failures, the default, films falls and time-outs only: --video-episodes all films every episode)"
    } else {
        ""
    };
    eprintln!(
        "wrote {} and videos.json in {}{why}",
        crate::output::count(videos.len() as u64, "video"),
        video.dir.display()
    );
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
