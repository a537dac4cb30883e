//! The flags several subcommands share (flattened into their arguments), list and range
//! parsing, and the embedded defaults of `--model`, `--dataset` and `--tuned-tripod`.

use std::path::PathBuf;

use hexcpg_env::batch::MAX_THREADS;
use hexcpg_env::robot::{JointKind, RobotModel};
use hexcpg_env::terrain::{TerrainConfig, TerrainKind};
use hexcpg_env::{ConfigError, EpisodeConfig, TaskConfig};
use hexcpg_policy::control::TripodGait;
use hexcpg_policy::defaults;
pub use hexcpg_policy::eval::protocol::{list_items, parse_list, parse_seeds, seeds_text};
use hexcpg_policy::eval::{EpisodeSpec, EvalTerrain, PathSpec};
use hexcpg_policy::ga::dataset::Dataset;
use hexcpg_policy::pgm::PgmModel;
use hexcpg_policy::studies::tune::Selection;
use hexcpg_policy::studies::tune::TuneFile;

/// `--json`.
#[derive(clap::Args, Clone)]
pub struct JsonFlag {
    /// Print the result as one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// How `--video` films: `--camera`, `--width`, `--height`, `--fps`.
#[derive(clap::Args, Clone)]
pub struct VideoLookFlags {
    /// Camera of the videos: chase (behind and above), side (from the left) or top (the map).
    #[arg(long, default_value = "chase")]
    pub camera: String,
    /// Video width in pixels (even, in [16, 4096]).
    #[arg(long, default_value_t = 480)]
    pub width: usize,
    /// Video height in pixels (even, in [16, 4096]).
    #[arg(long, default_value_t = 480)]
    pub height: usize,
    /// Video frames per simulated second (the video plays in real time), in (0, 1000].
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub fps: f64,
}

impl VideoLookFlags {
    /// The settings; the error names the flag.
    pub fn settings(&self) -> Result<crate::video::VideoSettings, String> {
        crate::video::VideoSettings::from_flags(&self.camera, self.width, self.height, self.fps)
    }
}

/// `--threads` of a thread pool.
#[derive(clap::Args, Clone)]
pub struct ThreadsFlag {
    /// Threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

impl ThreadsFlag {
    /// The pool's range: 0 (one per core) to [`MAX_THREADS`], the one thread limit.
    pub fn check(&self) -> Result<(), String> {
        check_flag("--threads", self.threads as f64, 0.0, MAX_THREADS as f64)
    }
}

/// The flags of a long run on the rollout pool (`ga`, `validate`).
#[derive(clap::Args, Clone)]
pub struct PoolFlags {
    #[command(flatten)]
    pub threads: ThreadsFlag,
    #[command(flatten)]
    pub json: JsonFlag,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl PoolFlags {
    /// Whether to draw a progress bar: neither `--quiet` nor `--json`.
    pub fn progress(&self) -> bool {
        !self.quiet && !self.json.json
    }
}

/// `--joints`.
#[derive(clap::Args, Clone)]
pub struct JointsFlag {
    /// Joint formulation: impulse (fast, default) or multibody (exact, much slower).
    #[arg(long, default_value = "impulse")]
    pub joints: String,
}

impl JointsFlag {
    /// Sets `--joints` on `physics`.
    pub fn apply(&self, physics: &mut hexcpg_env::PhysicsConfig) -> Result<(), ConfigError> {
        physics.joints = JointKind::parse(&self.joints)?;
        Ok(())
    }
}

/// The solver's flags: `--rate-hz`, `--solver-iterations`, `--pgs-iterations`,
/// `--stabilization-iterations`, `--joint-row-reuse` (each unset = the default of
/// `hexcpg_env::PhysicsConfig`).
#[derive(clap::Args, Clone, Default)]
pub struct PhysicsFlags {
    /// Physics rate (Hz), in [60, 2000] (default 120; HexCPG-v0's 240).
    #[arg(long, allow_hyphen_values = true)]
    pub rate_hz: Option<f64>,
    /// Solver iterations per physics step, in [1, 32] (default 2; HexCPG-v0's 1).
    #[arg(long, allow_hyphen_values = true)]
    pub solver_iterations: Option<i64>,
    /// PGS passes per solver iteration, in [1, 32] (default 4, as HexCPG-v0's).
    #[arg(long, allow_hyphen_values = true)]
    pub pgs_iterations: Option<i64>,
    /// Position-stabilization passes per solver iteration, in [0, 32] (default 1).
    #[arg(long, allow_hyphen_values = true)]
    pub stabilization_iterations: Option<i64>,
    /// Impulse joints' row reuse bound (degrees, in [0, 10]; default 0 = rebuild every step): a
    /// joint's constraint rows are kept until one of its frames rotated more than this.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub joint_row_reuse: Option<f64>,
}

impl PhysicsFlags {
    /// Sets the given flags on `physics`; the error names the flag and its range.
    pub fn apply(&self, physics: &mut hexcpg_env::PhysicsConfig) -> Result<(), ConfigError> {
        if let Some(r) = self.rate_hz {
            ConfigError::check_range("--rate-hz", r, 60.0, 2000.0)?;
            physics.rate_hz = r;
        }
        if let Some(deg) = self.joint_row_reuse {
            ConfigError::check_range("--joint-row-reuse", deg, 0.0, 10.0)?;
            physics.joint_row_reuse_deg = deg;
        }
        let counts = [
            (
                "--solver-iterations",
                self.solver_iterations,
                1.0,
                &mut physics.solver_iterations,
            ),
            (
                "--pgs-iterations",
                self.pgs_iterations,
                1.0,
                &mut physics.pgs_iterations,
            ),
            (
                "--stabilization-iterations",
                self.stabilization_iterations,
                0.0,
                &mut physics.stabilization_iterations,
            ),
        ];
        for (flag, value, lo, field) in counts {
            if let Some(n) = value {
                ConfigError::check_range(flag, n as f64, lo, 32.0)?;
                *field = n as usize;
            }
        }
        Ok(())
    }
}

/// `--robot`.
#[derive(clap::Args, Clone)]
pub struct RobotFlag {
    /// Robot model: standard or weak-leg.
    #[arg(long, default_value = "standard")]
    pub robot: String,
}

/// The simulator's flags: terrain, obstacles, joints, robot.
#[derive(clap::Args, Clone)]
pub struct SimArgs {
    /// Terrain: flat, obstacles (a seeded Poisson field of boxes) or course (heights rising
    /// along the path to 0.10 m).
    #[arg(long, default_value = "flat")]
    pub terrain: String,
    /// Obstacle height (m), in [0, 0.15].
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    pub obstacle_height: f64,
    /// Obstacle density (obstacles per m^2), in [0, 20].
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    pub density: f64,
    #[command(flatten)]
    pub joints: JointsFlag,
    #[command(flatten)]
    pub robot: RobotFlag,
    #[command(flatten)]
    pub physics: PhysicsFlags,
}

impl SimArgs {
    /// The episode configuration of these flags with a curvature task.
    pub fn config(&self, curvature: f64) -> Result<EpisodeConfig, ConfigError> {
        let mut cfg = EpisodeConfig::default();
        cfg.terrain = match TerrainKind::parse(&self.terrain)? {
            TerrainKind::Flat => TerrainConfig::flat(),
            TerrainKind::Obstacles => TerrainConfig::obstacles(self.obstacle_height, self.density),
            TerrainKind::Course => TerrainConfig::course(self.density),
        };
        // Range checks apply whatever the terrain, so a typo is never silently ignored.
        ConfigError::check_range("--obstacle-height", self.obstacle_height, 0.0, 0.15)?;
        ConfigError::check_range("--density", self.density, 0.0, 20.0)?;
        self.joints.apply(&mut cfg.physics)?;
        cfg.robot = RobotModel::preset(&self.robot.robot)?;
        ConfigError::check_range("--curvature", curvature, -2.0, 2.0)?;
        cfg.task = TaskConfig::Curvature { c: curvature };
        self.physics.apply(&mut cfg.physics)?;
        cfg.validate()?;
        Ok(cfg)
    }
}

/// Parses a comma-separated list of finite numbers.
pub fn parse_numbers(flag: &str, text: &str) -> Result<Vec<f64>, String> {
    if list_items(text).is_empty() {
        return Err(format!(
            "{flag}: the list is empty: give comma-separated numbers"
        ));
    }
    parse_list(flag, text, |t| match t.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("{t:?} is not a finite number")),
        Err(_) => Err(format!("{t:?} is not a number")),
    })
}

/// Parses `--paths`: evaluation path numbers 1..=3.
pub fn parse_paths(text: &str) -> Result<Vec<PathSpec>, String> {
    parse_list("--paths", text, |s| {
        let n: usize = s
            .parse()
            .map_err(|_| format!("{s:?} is not a path number (1..=3)"))?;
        PathSpec::evaluation(n).map_err(|e| e.to_string())
    })
}

/// Parses `--terrains`: flat, nonflat.
pub fn parse_terrains(text: &str) -> Result<Vec<EvalTerrain>, String> {
    parse_list("--terrains", text, |s| {
        EvalTerrain::parse(s).map_err(|e| e.to_string())
    })
}

/// Checks that a flag's value is finite and in `[lo, hi]` (the one range check,
/// [`ConfigError::check_range`]): `--flag = v is out of range: allowed [lo, hi]`.
pub fn check_flag(name: &str, v: f64, lo: f64, hi: f64) -> Result<(), String> {
    ConfigError::check_range(name, v, lo, hi).map_err(|e| e.to_string())
}

/// The tuned tripod of `--tuned-tripod`, else the embedded shipped one.
pub fn load_tuned_tripod(path: &Option<PathBuf>) -> Result<TuneFile, String> {
    defaults::tuned_tripod_or(path.as_deref())
}

/// Parses a tripod base gait: `tuned` (the file of `tuned` or the embedded tuned tripod),
/// `tripod` (the shipped one) or three numbers `A0,B,H` (m); the error names the flag.
pub fn parse_tripod(flag: &str, text: &str, tuned: &Option<PathBuf>) -> Result<TripodGait, String> {
    let gait = match text {
        "tuned" => load_tuned_tripod(tuned)?.winner,
        "tripod" => TripodGait::shipped(),
        _ => {
            let v = parse_numbers(flag, text)?;
            if v.len() != 3 {
                return Err(format!(
                    "{flag} {text:?}: give tuned, tripod or three numbers A0,B,H (m)"
                ));
            }
            TripodGait {
                a0: v[0],
                b: v[1],
                h: v[2],
            }
        }
    };
    gait.validate().map_err(|e| format!("{flag}: {e}"))?;
    Ok(gait)
}

/// Parses a comma-separated list of names.
pub fn parse_names(flag: &str, text: &str) -> Result<Vec<String>, String> {
    parse_list(flag, text, |t| Ok(t.to_string()))
}

/// The GA dataset of `--dataset`, else the embedded shipped one.
pub fn load_dataset(path: &Option<PathBuf>) -> Result<Dataset, String> {
    match path {
        Some(p) => Dataset::load(p),
        None => defaults::dataset(),
    }
}

/// The PGM model of `--model`, else the embedded shipped one.
pub fn load_model(path: &Option<PathBuf>) -> Result<PgmModel, String> {
    match path {
        Some(p) => PgmModel::load(p),
        None => defaults::model(),
    }
}

/// The course episodes of `seeds` x `paths` x `runs` for the robot preset `robot`, as
/// `hexcpg evaluate` builds them (its default ramp and roughness radius), and the
/// [`Selection`] that describes them.
pub fn course_episodes(
    seeds: &[u64],
    runs: usize,
    paths: &[PathSpec],
    robot: &str,
) -> Result<(Vec<EpisodeSpec>, Selection), String> {
    let ids: Vec<usize> = paths.iter().map(|p| p.id).collect();
    Selection::course(seeds, runs, &ids, robot)
}
