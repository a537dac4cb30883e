//! The PGM's subcommands of the `hexcpg` program: `train`, `evaluate` and `bench --pgm`.
//! Every error is a one-line message (the program prints `error: ...` and exits with 2).

use std::path::{Path, PathBuf};
use std::time::Instant;

use hexcpg_env::robot::RobotModel;
use hexcpg_env::{Episode, EpisodeConfig};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::controller::{
    observation_context, Controller, PgmController, DEFAULT_BEAM_WIDTH, DEFAULT_SWITCH_MARGIN,
};
use crate::dataset::{probe_writable, write_atomic, Dataset};
use crate::defaults;
use crate::evaluate::{
    evaluate, evaluation_config, evaluation_episodes, ControllerKind, EvalSettings, EvalTerrain,
    PathSpec, DEFAULT_PARAM_RAMP, DEFAULT_ROUGHNESS_RADIUS, ROUGHNESS_RADIUS_RANGE,
};
use crate::pgm::{train, Context, PgmModel, TrainConfig};

/// `hexcpg train` flags.
#[derive(clap::Args, Debug, Clone)]
pub struct TrainArgs {
    /// GA dataset (JSON, `hexcpg ga --out`); default: the embedded shipped dataset.
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// The model file to write (JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Full-batch AdamW steps per factor, in [1, 1e6].
    #[arg(long, default_value_t = TrainConfig::default().epochs)]
    pub epochs: usize,
    /// Fraction of the records held out (early stopping and the report), in [0, 0.9].
    #[arg(long, default_value_t = TrainConfig::default().holdout, allow_hyphen_values = true)]
    pub holdout: f64,
    /// Seed of the split and the initial weights.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Which curvature labels a record's behaviour B: realized (the curvature the record's parameters walked) or commanded (the GA's, the paper's label).
    #[arg(long, default_value = "realized")]
    pub behaviour: String,
    /// Which roughness labels a record's terrain E: height-mean (the mean measured E of the dataset's records with its obstacle height) or measured (the record's own, the paper's label).
    #[arg(long, default_value = "height-mean")]
    pub roughness_label: String,
    /// Leave out records that fell on more than this fraction of their fields (the validation's when the record has one, else the GA's), in [0, 1].
    #[arg(long, default_value_t = TrainConfig::default().max_fell_fraction, allow_hyphen_values = true)]
    pub max_fell_fraction: f64,
    /// Print the training report as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `hexcpg evaluate` flags.
#[derive(clap::Args, Debug, Clone)]
pub struct EvaluateArgs {
    /// PGM model (JSON, `hexcpg train --out`); default: the embedded shipped model.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// GA dataset for the oracle; default: the embedded shipped dataset.
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// Evaluation paths, comma-separated, each in 1..=3 (ignored with --path).
    #[arg(long, default_value = "1,2,3")]
    pub paths: String,
    /// A path file {"waypoints": [[x, y], ...]} (at least 2 finite points) instead of --paths.
    #[arg(long)]
    pub path: Option<PathBuf>,
    /// Terrains, comma-separated: flat, nonflat.
    #[arg(long, default_value = "flat,nonflat")]
    pub terrains: String,
    /// Runs per (terrain, path), in [1, 1000].
    #[arg(long, default_value_t = 10)]
    pub runs: usize,
    /// Seed of the episode seeds.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Controllers, comma-separated: pgm, tripod, oracle.
    #[arg(long, default_value = "pgm,tripod,oracle")]
    pub controllers: String,
    /// Beam width K of the PGM controller, in [1, 1000].
    #[arg(long, default_value_t = DEFAULT_BEAM_WIDTH)]
    pub beam_width: usize,
    /// Phase-pattern hysteresis (nats), in [0, 1000]; 0 = the paper's plain controller.
    #[arg(long, default_value_t = DEFAULT_SWITCH_MARGIN, allow_hyphen_values = true)]
    pub switch_margin: f64,
    /// Seconds over which each period's parameters blend in, in [0, 10].
    #[arg(long, default_value_t = DEFAULT_PARAM_RAMP, allow_hyphen_values = true)]
    pub param_ramp: f64,
    /// Radius (m) of the roughness estimate E around the robot, in [0.05, 5] (the environment's default is 0.5).
    #[arg(long, default_value_t = DEFAULT_ROUGHNESS_RADIUS, allow_hyphen_values = true)]
    pub roughness_radius: f64,
    /// Robot model: standard or weak-leg.
    #[arg(long, default_value = "standard")]
    pub robot: String,
    /// Threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Print one JSON object with the rows instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Write results.json (per-episode 1 Hz trajectories) and the plots here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn load_dataset(path: &Option<PathBuf>) -> Result<Dataset, String> {
    match path {
        Some(p) => Dataset::load(p),
        None => defaults::dataset(),
    }
}

fn load_model(path: &Option<PathBuf>) -> Result<PgmModel, String> {
    match path {
        Some(p) => PgmModel::load(p),
        None => defaults::model(),
    }
}

/// `hexcpg train`.
pub fn run_train(a: &TrainArgs) -> Result<(), String> {
    let cfg = TrainConfig {
        epochs: a.epochs,
        holdout: a.holdout,
        seed: a.seed,
        behaviour: crate::pgm::Behaviour::parse(&a.behaviour)
            .map_err(|e| format!("--behaviour: {e}"))?,
        roughness_label: crate::pgm::RoughnessLabel::parse(&a.roughness_label)
            .map_err(|e| format!("--roughness-label: {e}"))?,
        max_fell_fraction: a.max_fell_fraction,
        ..Default::default()
    };
    cfg.validate()
        .map_err(|e| format!("--{}", e.replacen('_', "-", 1)))?;
    let ds = load_dataset(&a.dataset)?;
    probe_writable(&a.out)?;
    let pb = ProgressBar::new(9);
    pb.set_style(
        ProgressStyle::with_template("train [{elapsed_precise}] {bar:30} {pos}/{len} factors")
            .expect("valid template"),
    );
    let t0 = Instant::now();
    let model = train(&ds, &cfg, |_| pb.inc(1))?;
    pb.finish_and_clear();
    let wall = t0.elapsed().as_secs_f64();
    write_atomic(&a.out, &model.to_json())?;
    let r = &model.report;
    if a.json {
        let mut v = serde_json::to_value(r).map_err(|e| e.to_string())?;
        v["out"] = serde_json::json!(a.out.display().to_string());
        v["wall_seconds"] = serde_json::json!(wall);
        println!("{}", serde_json::to_string(&v).map_err(|e| e.to_string())?);
    } else {
        println!(
            "trained on {} records ({} train, {} held out), {} epochs, seed {}, {:.1} s -> {}",
            r.records,
            r.train_records,
            r.heldout_records,
            cfg.epochs,
            cfg.seed,
            wall,
            a.out.display()
        );
        println!(
            "{:<4} {:<22} {:>4} {:>10} {:>12} {:>10} {:>9} {:>6}",
            "var", "parents", "bins", "train CE", "held CE init", "held CE", "held acc", "epoch"
        );
        for f in &r.factors {
            println!(
                "{:<4} {:<22} {:>4} {:>10.3} {:>12.3} {:>10.3} {:>9.3} {:>6}",
                f.variable,
                f.parents.join(","),
                f.bins,
                f.train_loss,
                f.heldout_loss_initial,
                f.heldout_loss,
                f.heldout_accuracy,
                f.best_epoch
            );
        }
        println!(
            "held-out joint negative log-likelihood {:.3} nats per record",
            r.heldout_joint_nll
        );
    }
    Ok(())
}

fn parse_list<T>(
    flag: &str,
    text: &str,
    f: impl Fn(&str) -> Result<T, String>,
) -> Result<Vec<T>, String> {
    let items: Vec<&str> = text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if items.is_empty() {
        return Err(format!("{flag}: the list is empty"));
    }
    items
        .into_iter()
        .map(|s| f(s).map_err(|e| format!("{flag}: {e}")))
        .collect()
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

/// `hexcpg evaluate`.
pub fn run_evaluate(a: &EvaluateArgs) -> Result<(), String> {
    let controllers = parse_list("--controllers", &a.controllers, |s| {
        ControllerKind::parse(s).map_err(|e| e.to_string())
    })?;
    let terrains = parse_list("--terrains", &a.terrains, |s| {
        EvalTerrain::parse(s).map_err(|e| e.to_string())
    })?;
    let paths: Vec<PathSpec> = match &a.path {
        Some(p) => vec![PathSpec::load(p)?],
        None => parse_list("--paths", &a.paths, |s| {
            let n: usize = s
                .parse()
                .map_err(|_| format!("{s:?} is not a path number (1..=3)"))?;
            PathSpec::evaluation(n).map_err(|e| e.to_string())
        })?,
    };
    let check = |name: &str, v: f64, lo: f64, hi: f64| -> Result<(), String> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(format!("{name} = {v} is out of range [{lo}, {hi}]"))
        }
    };
    check("--runs", a.runs as f64, 1.0, 1000.0)?;
    check("--beam-width", a.beam_width as f64, 1.0, 1000.0)?;
    check("--switch-margin", a.switch_margin, 0.0, 1000.0)?;
    check("--param-ramp", a.param_ramp, 0.0, 10.0)?;
    let (lo, hi) = ROUGHNESS_RADIUS_RANGE;
    check("--roughness-radius", a.roughness_radius, lo, hi)?;
    check("--threads", a.threads as f64, 0.0, 1024.0)?;
    let robot = RobotModel::preset(&a.robot).map_err(|e| format!("--robot: {e}"))?;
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
    if let Some(out) = &a.out {
        std::fs::create_dir_all(out).map_err(|e| format!("--out {}: {e}", out.display()))?;
        probe_writable(&out.join("results.json"))?;
    }
    let specs = evaluation_episodes(
        a.seed,
        &paths,
        &terrains,
        a.runs,
        &robot,
        a.param_ramp,
        a.roughness_radius,
    )
    .map_err(|e| e.to_string())?;
    let settings = EvalSettings {
        seed: a.seed,
        runs: a.runs,
        controllers,
        beam_width: a.beam_width,
        switch_margin: a.switch_margin,
        param_ramp: a.param_ramp,
        roughness_radius: a.roughness_radius,
        robot: a.robot.clone(),
    };
    let report = evaluate(
        &specs,
        &settings,
        model.as_ref(),
        dataset.as_ref(),
        a.threads,
        true,
    )?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&report.summary_json()).map_err(|e| e.to_string())?
        );
    } else {
        println!(
            "hexcpg evaluate: {} paths x {} terrains x {} runs, controllers {}, seed {}, beam width {}, switch margin {} nats, parameter ramp {} s",
            paths.len(),
            terrains.len(),
            a.runs,
            a.controllers,
            a.seed,
            a.beam_width,
            a.switch_margin,
            a.param_ramp
        );
        print!("{}", report.tables());
    }
    if let Some(out) = &a.out {
        // Desired paths and the obstacles of each (terrain, path)'s run 0, for the plots.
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
                hexcpg_env::TaskConfig::Path { waypoints } => waypoints
                    .iter()
                    .step_by(2)
                    .map(|p| [r3(p[0]), r3(p[1])])
                    .collect::<Vec<_>>(),
                _ => vec![],
            };
            scenes.push(serde_json::json!({
                "terrain": s.terrain, "path": s.path, "path_name": s.path_name,
                "episode_seed": s.episode_seed, "waypoints": wps,
                "obstacles": obstacles, "obstacle_fields": ["cx", "cy", "half_x", "half_y", "yaw", "height"],
            }));
        }
        let mut v = serde_json::to_value(&report).map_err(|e| e.to_string())?;
        v["scenes"] = serde_json::json!(scenes);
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
    }
    Ok(())
}

/// `hexcpg bench --pgm --json`.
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
pub fn run_bench_pgm(model_path: &Option<PathBuf>, json: bool) -> Result<(), String> {
    let model = load_model(model_path)?;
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
    let mut c = PgmController::new(&model, k, DEFAULT_SWITCH_MARGIN);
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
    let out = PgmBench {
        beam_search_ms: best,
        beam_searches: ctxs.len(),
        controller_ms_per_period: ctrl_ms,
        controller_fraction_of_period: ctrl_ms / (cfg.control_period * 1e3),
        sensing_ms_per_period: t_obs * 1e3 / n as f64,
        control_period_s: cfg.control_period,
        periods: n,
        beam_width: k,
    };
    if json {
        println!(
            "{}",
            serde_json::to_string(&out).map_err(|e| e.to_string())?
        );
    } else {
        println!(
            "beam search (K = {k}): {:.3} ms; PGM controller: {:.3} ms per {:.1} s period ({:.3} % of it); sensing (height map, E, Pure Pursuit): {:.3} ms per period",
            out.beam_search_ms,
            out.controller_ms_per_period,
            out.control_period_s,
            100.0 * out.controller_fraction_of_period,
            out.sensing_ms_per_period
        );
    }
    Ok(())
}
