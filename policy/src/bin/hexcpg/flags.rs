//! The flags several subcommands share (flattened into their arguments), list parsing, and
//! the embedded defaults of `--model` and `--dataset`.

use std::path::PathBuf;

use hexcpg_env::robot::{JointKind, RobotModel};
use hexcpg_env::terrain::{TerrainConfig, TerrainKind};
use hexcpg_env::{ConfigError, EpisodeConfig, TaskConfig};
use hexcpg_policy::dataset::Dataset;
use hexcpg_policy::defaults;
use hexcpg_policy::pgm::PgmModel;

/// `--json`.
#[derive(clap::Args, Clone)]
pub struct JsonFlag {
    /// Print the result as one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `--threads` of a thread pool.
#[derive(clap::Args, Clone)]
pub struct ThreadsFlag {
    /// Threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

impl ThreadsFlag {
    /// The rollout pool's range: 0 (one per core) to 256.
    pub fn check(&self) -> Result<(), String> {
        if self.threads > 256 {
            return Err(format!(
                "--threads = {} is out of range: allowed [0, 256]",
                self.threads
            ));
        }
        Ok(())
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
        cfg.physics.joints = JointKind::parse(&self.joints.joints)?;
        cfg.robot = RobotModel::preset(&self.robot.robot)?;
        ConfigError::check_range("--curvature", curvature, -2.0, 2.0)?;
        cfg.task = TaskConfig::Curvature { c: curvature };
        cfg.validate()?;
        Ok(cfg)
    }
}

/// Parses a comma-separated list (items trimmed, empty items dropped) item by item; an empty
/// list or a bad item names the flag.
pub fn parse_list<T>(
    flag: &str,
    text: &str,
    parse: impl Fn(&str) -> Result<T, String>,
) -> Result<Vec<T>, String> {
    let items = list_items(text);
    if items.is_empty() {
        return Err(format!("{flag}: the list is empty"));
    }
    items
        .into_iter()
        .map(|s| parse(s).map_err(|e| format!("{flag}: {e}")))
        .collect()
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

/// Parses a comma-separated list of names.
pub fn parse_names(flag: &str, text: &str) -> Result<Vec<String>, String> {
    parse_list(flag, text, |t| Ok(t.to_string()))
}

fn list_items(text: &str) -> Vec<&str> {
    text.split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .collect()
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
