//! `hexcpg`: the command-line program of the hexcpg project.
//!
//! Subcommands: `rollout` (one episode with fixed CPG parameters), `bench` (physics
//! throughput), the GA pipeline (`ga`, `validate`, `merge`) and the PGM's (`train`,
//! `evaluate`). Errors print one line naming the bad field and exit with status 2.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand};
use hexcpg_env::params::Gait;
use hexcpg_env::robot::{JointKind, RobotModel};
use hexcpg_env::terrain::{TerrainConfig, TerrainKind};
use hexcpg_env::{ConfigError, EpisodeConfig, TaskConfig};
use hexcpg_policy::cli_pgm;
use hexcpg_policy::ga::GaConfig;
use hexcpg_policy::sweep::SweepConfig;
use hexcpg_policy::{bench, dataset, ga_driver, params_file, validate};
use serde_json::json;

#[derive(Parser)]
#[command(
    name = "hexcpg",
    version,
    about = "Hexapod CPG simulator and controllers"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone)]
struct SimArgs {
    /// Terrain: flat, obstacles (a seeded Poisson field of boxes) or course (heights rising
    /// along the path to 0.10 m).
    #[arg(long, default_value = "flat")]
    terrain: String,
    /// Obstacle height (m), in [0, 0.15].
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    obstacle_height: f64,
    /// Obstacle density (obstacles per m^2), in [0, 20].
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    density: f64,
    /// Joint formulation: impulse (fast, default) or multibody (exact, ~14x slower).
    #[arg(long, default_value = "impulse")]
    joints: String,
    /// Robot model: standard or weak-leg.
    #[arg(long, default_value = "standard")]
    robot: String,
}

impl SimArgs {
    fn config(&self, curvature: f64) -> Result<EpisodeConfig, ConfigError> {
        let mut cfg = EpisodeConfig::default();
        cfg.terrain = match TerrainKind::parse(&self.terrain)? {
            TerrainKind::Flat => TerrainConfig::flat(),
            TerrainKind::Obstacles => TerrainConfig::obstacles(self.obstacle_height, self.density),
            TerrainKind::Course => TerrainConfig::course(self.density),
        };
        // Range checks apply whatever the terrain, so a typo is never silently ignored.
        ConfigError::check_range("--obstacle-height", self.obstacle_height, 0.0, 0.15)?;
        ConfigError::check_range("--density", self.density, 0.0, 20.0)?;
        cfg.physics.joints = JointKind::parse(&self.joints)?;
        cfg.robot = RobotModel::preset(&self.robot)?;
        ConfigError::check_range("--curvature", curvature, -2.0, 2.0)?;
        cfg.task = TaskConfig::Curvature { c: curvature };
        cfg.validate()?;
        Ok(cfg)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Train the PGM on a GA dataset (one candle-nn network per factor) and write the model.
    Train(cli_pgm::TrainArgs),
    /// The paper's evaluation: paths x terrains x runs for the PGM and the baselines,
    /// Tables I-III, results.json and plots with --out.
    Evaluate(cli_pgm::EvaluateArgs),
    /// Run one episode with fixed CPG parameters.
    Rollout {
        /// Named gait when no --params file is given: tripod, ripple or wave.
        #[arg(long, default_value = "tripod")]
        gait: String,
        /// JSON file with {"a1","a2","b","h","k":[5]} or {"cpg":[18 values]}.
        #[arg(long)]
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
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Write the trajectory, terrain and path as JSON here (for plots).
        #[arg(long)]
        trace: Option<PathBuf>,
    },
    /// The GA sweep (DESIGN.md section 6): one genetic algorithm per (robot, obstacle height,
    /// curvature), rollouts on a thread pool, a checkpoint after every generation, the dataset
    /// written atomically at the end. Defaults are the paper's budget.
    Ga {
        /// Obstacle heights (m), comma-separated, each in [0, 0.15]; 0 = flat ground.
        #[arg(
            long,
            default_value = "0,0.01,0.025,0.035,0.05,0.1",
            allow_hyphen_values = true
        )]
        heights: String,
        /// Commanded curvatures (1/m), comma-separated, each in [-2, 2].
        #[arg(
            long,
            default_value = "0,0.2,0.286,0.4,1.0",
            allow_hyphen_values = true
        )]
        curvatures: String,
        /// Robot models, comma-separated: standard, weak-leg.
        #[arg(long, default_value = "standard")]
        robots: String,
        /// Individuals per generation, at least 2.
        #[arg(long, default_value_t = 100)]
        population: usize,
        /// Generations, at least 1.
        #[arg(long, default_value_t = 200)]
        generations: usize,
        /// Obstacle fields per fitness evaluation, in [1, 1000].
        #[arg(long, default_value_t = 10)]
        fields: usize,
        /// Simulated seconds per rollout, in [0.5, 600].
        #[arg(long, default_value_t = 10.0, allow_hyphen_values = true)]
        seconds: f64,
        /// Master seed (GA runs and obstacle fields).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Distinct individuals kept per run, in [1, population] (default: 9, or the population
        /// when smaller).
        #[arg(long)]
        keep: Option<usize>,
        /// Elite individuals copied unchanged, below the population.
        #[arg(long, default_value_t = 2)]
        elite: usize,
        /// Obstacle density (obstacles per m^2), in [0, 20].
        #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
        density: f64,
        /// Subtracted from a rollout's line integral when the robot fell (m), in [0, 100];
        /// 0 = the paper's fitness.
        #[arg(long, default_value_t = hexcpg_policy::sweep::DEFAULT_FALL_PENALTY, allow_hyphen_values = true)]
        fall_penalty: f64,
        /// The dataset file to write (JSON).
        #[arg(long)]
        out: PathBuf,
        /// Folder of the checkpoint file ga-checkpoint.json (default: the dataset's folder).
        #[arg(long)]
        checkpoint: Option<PathBuf>,
        /// Continue from the checkpoint; it must come from the same flags.
        #[arg(long)]
        resume: bool,
        /// Rollout threads (0 = one per core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Print one JSON object with the run's figures.
        #[arg(long)]
        json: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Re-scores every record of a GA dataset on obstacle fields the GA never saw, and writes
    /// the dataset with each record's `validation` (train's --max-fell-fraction uses it).
    Validate {
        /// The GA dataset (JSON).
        #[arg(long)]
        dataset: PathBuf,
        /// Where the validated dataset goes (may be the same file; written atomically).
        #[arg(long)]
        out: PathBuf,
        /// Unseen obstacle fields per record, in [1, 1000].
        #[arg(long, default_value_t = 4)]
        fields: usize,
        /// Simulated seconds per rollout, in [0.5, 600].
        #[arg(long, default_value_t = 25.0, allow_hyphen_values = true)]
        seconds: f64,
        /// Master seed of the validation fields.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Subtracted from a rollout's line integral when the robot fell (m), in [0, 100].
        #[arg(long, default_value_t = hexcpg_policy::sweep::DEFAULT_FALL_PENALTY, allow_hyphen_values = true)]
        fall_penalty: f64,
        /// Rollout threads (0 = one per core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Print one JSON object with the figures.
        #[arg(long)]
        json: bool,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Concatenates GA datasets (same obstacle density, no GA run twice) into one: runs in
    /// order, record provenance re-indexed, each part's config kept under config.merged.
    Merge {
        /// The datasets (JSON), comma-separated, at least 2.
        #[arg(long, value_delimiter = ',', required = true)]
        datasets: Vec<PathBuf>,
        /// Where the merged dataset goes (written atomically).
        #[arg(long)]
        out: PathBuf,
        /// Print one JSON object with the figures.
        #[arg(long)]
        json: bool,
    },
    /// Physics throughput: one episode on one thread, then N episodes on N threads.
    Bench {
        /// Simulated seconds per episode.
        #[arg(long, default_value_t = 10.0)]
        seconds: f64,
        /// Threads of the batched part.
        #[arg(long, default_value_t = 2)]
        threads: usize,
        /// Episodes of the batched part (default: one per thread).
        #[arg(long)]
        envs: Option<usize>,
        /// Joint formulation: impulse or multibody.
        #[arg(long, default_value = "impulse")]
        joints: String,
        /// Repeats of each part; the fastest is reported.
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Time the PGM instead: one beam search (K = 10) and the controller per control period.
        #[arg(long)]
        pgm: bool,
        /// PGM model for --pgm (default: the embedded shipped model).
        #[arg(long)]
        model: Option<PathBuf>,
    },
}

/// A config check's error as a flag's: `heights = 0.5 ...` becomes `--heights = 0.5 ...`.
fn flag_error(e: ConfigError) -> String {
    format!("--{}", e.to_string().replacen('_', "-", 1))
}

/// `--threads` of the rollout pool: 0 (one per core) to 256.
fn check_threads(threads: usize) -> Result<(), String> {
    if threads > 256 {
        return Err(format!(
            "--threads = {threads} is out of range: allowed [0, 256]"
        ));
    }
    Ok(())
}

/// Parses a comma-separated list of numbers; an empty list or a non-number names the flag.
fn parse_list(flag: &str, text: &str) -> Result<Vec<f64>, String> {
    let items: Vec<&str> = text
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .collect();
    if items.is_empty() {
        return Err(format!(
            "{flag}: the list is empty: give comma-separated numbers"
        ));
    }
    items
        .iter()
        .map(|t| {
            t.parse::<f64>()
                .map_err(|_| format!("{flag}: {t:?} is not a number"))
                .and_then(|v| {
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(format!("{flag}: {t:?} is not a finite number"))
                    }
                })
        })
        .collect()
}

/// Parses a comma-separated list of names; an empty list names the flag.
fn parse_names(flag: &str, text: &str) -> Result<Vec<String>, String> {
    let items: Vec<String> = text
        .split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .map(String::from)
        .collect();
    if items.is_empty() {
        return Err(format!("{flag}: the list is empty"));
    }
    Ok(items)
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Train(a) => cli_pgm::run_train(&a),
        Command::Evaluate(a) => cli_pgm::run_evaluate(&a),
        Command::Rollout {
            gait,
            params,
            sim,
            curvature,
            seconds,
            seed,
            json,
            trace,
        } => {
            let cfg = sim.config(curvature).map_err(|e| e.to_string())?;
            ConfigError::check_range("--seconds", seconds, 0.0, 1e5).map_err(|e| e.to_string())?;
            let (p, pgm) = match &params {
                Some(path) => {
                    let text = std::fs::read_to_string(path)
                        .map_err(|e| format!("--params {}: {e}", path.display()))?;
                    let pf = params_file::parse_params(&text)
                        .map_err(|e| format!("--params {}: {e}", path.display()))?;
                    (pf.cpg, pf.pgm)
                }
                None => {
                    let g = Gait::parse(&gait).map_err(|e| e.to_string())?;
                    (g.default_params().expand(), Some(g.default_params()))
                }
            };
            let t0 = Instant::now();
            let ep = hexcpg_env::rollout(seed, &cfg, &p, seconds).map_err(|e| e.to_string())?;
            let wall = t0.elapsed().as_secs_f64();
            let s = ep.summary();
            let mut out = serde_json::to_value(&s).map_err(|e| e.to_string())?;
            out["wall_seconds"] = json!(wall);
            out["seed"] = json!(seed);
            out["curvature"] = json!(curvature);
            out["terrain"] = json!(sim.terrain);
            out["cpg"] = json!(p.to_vec());
            if let Some(pgm) = pgm {
                out["pgm"] = serde_json::to_value(pgm).map_err(|e| e.to_string())?;
            }
            if let Some(path) = &trace {
                let tr = json!({
                    "summary": out,
                    "trajectory": ep.trajectory(),
                    "obstacles": ep.terrain().obstacles,
                    "path": ep.path().points().iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
                });
                let text = serde_json::to_string_pretty(&tr).map_err(|e| e.to_string())?;
                dataset::write_atomic(path, &text)?;
            }
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&out).map_err(|e| e.to_string())?
                );
            } else {
                println!(
                    "{} s on {} (seed {}): distance {:.2} m, final pose ({:.2}, {:.2}, yaw {:.2} rad), speed {:.3} m/s, \
                     realized curvature {:.3} 1/m, fitness {:.3}, fell {}, {} physics steps in {:.2} s wall",
                    s.sim_seconds, sim.terrain, seed, s.distance_m, s.final_pose.x, s.final_pose.y, s.final_pose.yaw,
                    s.mean_speed_mps, s.realized_curvature, s.fitness, s.fell, s.physics_steps, wall
                );
            }
            Ok(())
        }
        Command::Ga {
            heights,
            curvatures,
            robots,
            population,
            generations,
            fields,
            seconds,
            seed,
            keep,
            elite,
            density,
            fall_penalty,
            out,
            checkpoint,
            resume,
            threads,
            json,
            quiet,
        } => {
            let config = SweepConfig {
                heights: parse_list("--heights", &heights)?,
                curvatures: parse_list("--curvatures", &curvatures)?,
                robots: parse_names("--robots", &robots)?,
                ga: GaConfig {
                    population,
                    generations,
                    elite,
                    ..GaConfig::default()
                },
                fields,
                seconds,
                density,
                seed,
                keep: keep.unwrap_or(population.min(9)),
                fall_penalty,
            };
            config.validate().map_err(flag_error)?;
            check_threads(threads)?;
            let opts = ga_driver::DriverOptions {
                out,
                checkpoint_dir: checkpoint,
                resume,
                threads,
                progress: !quiet && !json,
            };
            let r = ga_driver::run(config, &opts)?;
            if json {
                println!("{}", serde_json::to_string(&r).map_err(|e| e.to_string())?);
            } else {
                println!(
                    "{} GA runs, {} records -> {}; {} rollouts ({:.1}/s, {:.0} physics steps/s) on {} threads in {:.1} s",
                    r.runs, r.records, r.out, r.rollouts, r.rollouts_per_s, r.physics_steps_per_s,
                    r.threads, r.wall_seconds
                );
            }
            Ok(())
        }
        Command::Validate {
            dataset,
            out,
            fields,
            seconds,
            seed,
            fall_penalty,
            threads,
            json,
            quiet,
        } => {
            let config = validate::ValidationConfig {
                fields,
                seconds,
                seed,
                fall_penalty,
            };
            config.validate().map_err(flag_error)?;
            check_threads(threads)?;
            let text = std::fs::read_to_string(&dataset)
                .map_err(|e| format!("--dataset {}: {e}", dataset.display()))?;
            let mut d = dataset::Dataset::from_json(&text)
                .map_err(|e| format!("--dataset {}: {e}", dataset.display()))?;
            dataset::probe_writable(&out).map_err(|e| format!("--out: {e}"))?;
            let mut r = validate::run(&mut d, &config, threads, !quiet && !json)?;
            dataset::write_atomic(&out, &d.to_json())?;
            r.out = out.display().to_string();
            if json {
                println!("{}", serde_json::to_string(&r).map_err(|e| e.to_string())?);
            } else {
                println!(
                    "{} records validated on {} unseen fields x {} s ({} rollouts, {:.1} s on {} threads) -> {}; {} fell on at most a quarter of the fields",
                    r.records, fields, seconds, r.rollouts, r.wall_seconds, r.threads, r.out,
                    r.records_fell_at_most_a_quarter
                );
                for [h, f] in &r.fell_fraction_by_height {
                    println!("  obstacle height {h:.3} m: mean fell fraction {f:.2}");
                }
            }
            Ok(())
        }
        Command::Merge {
            datasets,
            out,
            json,
        } => {
            if datasets.len() < 2 {
                return Err(format!(
                    "--datasets: {} file given, merge needs at least 2",
                    datasets.len()
                ));
            }
            let parts = datasets
                .iter()
                .map(|p| dataset::Dataset::load(p).map_err(|e| format!("--datasets: {e}")))
                .collect::<Result<Vec<_>, _>>()?;
            let merged = dataset::Dataset::merge(&parts).map_err(|e| format!("--datasets: {e}"))?;
            dataset::write_atomic(&out, &merged.to_json()).map_err(|e| format!("--out: {e}"))?;
            if json {
                println!(
                    "{}",
                    json!({
                        "out": out.display().to_string(),
                        "datasets": datasets.len(),
                        "runs": merged.runs.len(),
                        "records": merged.records.len(),
                    })
                );
            } else {
                println!(
                    "{} datasets -> {}: {} GA runs, {} records",
                    datasets.len(),
                    out.display(),
                    merged.runs.len(),
                    merged.records.len()
                );
            }
            Ok(())
        }
        Command::Bench {
            seconds,
            threads,
            envs,
            joints,
            repeats,
            json,
            pgm,
            model,
        } => {
            if pgm {
                return cli_pgm::run_bench_pgm(&model, json);
            }
            let mut cfg = EpisodeConfig::default();
            cfg.physics.joints = JointKind::parse(&joints).map_err(|e| e.to_string())?;
            let r = bench::run(&cfg, seconds, threads, envs.unwrap_or(threads), repeats)
                .map_err(|e| e.to_string())?;
            if json {
                println!("{}", serde_json::to_string(&r).map_err(|e| e.to_string())?);
            } else {
                println!(
                    "one thread: {:.0} physics steps/s ({:.0}x real time, {} joints at {} Hz), worst joint error {:.2} mm\n\
                     {} envs on {} threads: {:.0} steps/s, {:.2}x the single figure",
                    r.physics_steps_per_s, r.real_time_factor, r.joints, r.rate_hz, r.max_joint_error_mm,
                    r.batched.envs, r.batched.threads, r.batched.physics_steps_per_s, r.batched.scaling
                );
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
