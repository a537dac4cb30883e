//! The evaluation's episodes (docs/design.md section 9): the terrains, the paths, the exact
//! episode configuration ([`evaluation_config`]) and the seed of every (terrain, path, run)
//! ([`episode_seed`]), both pure functions, so the Python RL benchmark replays the same
//! episodes (`hexcpg._core.evaluation_episodes`); the time limit ([`time_limit_s`]).

use super::*;

/// Slowest mean speed (m/s) a run may average before its time limit.
pub const MIN_MEAN_SPEED: f64 = 0.1;
/// Default parameter ramp (s) of the evaluation episodes.
pub const DEFAULT_PARAM_RAMP: f64 = 0.25;
/// Default radius (m) of the evaluation's roughness estimate `E` (the episodes' height map
/// covers it: half width `max(radius, 0.5)`). A GA record's `E` is a mean over its fields and
/// periods, the same for any radius; on the course (2 boxes per m^2) the environment's 0.5 m
/// disc holds about 1.6 boxes, so one period's `E` is far noisier than that mean, and 1 m
/// (about 6 boxes) measures it with about half the noise.
pub const DEFAULT_ROUGHNESS_RADIUS: f64 = 1.0;
/// Allowed range (m) of the evaluation's roughness radius.
pub const ROUGHNESS_RADIUS_RANGE: (f64, f64) = (0.05, 5.0);
/// Obstacle density of the non-flat course (obstacles per m^2).
pub const COURSE_DENSITY: f64 = 2.0;

/// The evaluation's two terrains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EvalTerrain {
    /// Flat ground.
    Flat,
    /// The course: Poisson obstacles whose heights rise along the path to 0.10 m.
    Nonflat,
}

impl EvalTerrain {
    /// `flat` or `nonflat`.
    pub fn name(self) -> &'static str {
        match self {
            EvalTerrain::Flat => "flat",
            EvalTerrain::Nonflat => "nonflat",
        }
    }

    /// Index (0 flat, 1 non-flat) used by [`episode_seed`] and the paper's tables.
    pub fn index(self) -> usize {
        match self {
            EvalTerrain::Flat => 0,
            EvalTerrain::Nonflat => 1,
        }
    }

    /// Parses `flat` or `nonflat` (also `non-flat`, `course`).
    pub fn parse(s: &str) -> Result<EvalTerrain, ConfigError> {
        match s.trim() {
            "flat" => Ok(EvalTerrain::Flat),
            "nonflat" | "non-flat" | "course" => Ok(EvalTerrain::Nonflat),
            other => Err(ConfigError::invalid(
                "terrains",
                format!("unknown terrain {other:?}; allowed: flat, nonflat"),
            )),
        }
    }
}

/// A path of the evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PathSpec {
    /// 1..=3 for the evaluation paths, 0 for a user path.
    pub id: usize,
    /// Name (`1`, `2`, `3`, or the file's stem).
    pub name: String,
    /// Waypoints (m).
    pub waypoints: Vec<[f64; 2]>,
}

impl PathSpec {
    /// Evaluation path `n` (1..=3) of `env/data/paths.json`.
    pub fn evaluation(n: usize) -> Result<PathSpec, ConfigError> {
        Ok(PathSpec {
            id: n,
            name: n.to_string(),
            waypoints: evaluation_path(n)?,
        })
    }

    /// A path from JSON `{"waypoints": [[x, y], ...]}`: at least 2 finite points.
    pub fn from_json(text: &str, name: &str) -> Result<PathSpec, String> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("not a valid path file: {e}"))?;
        let arr = v
            .get("waypoints")
            .and_then(|w| w.as_array())
            .ok_or("not a valid path file: expected {\"waypoints\": [[x, y], ...]}")?;
        let mut wps = Vec::with_capacity(arr.len());
        for (i, p) in arr.iter().enumerate() {
            let xy = p
                .as_array()
                .filter(|a| a.len() == 2)
                .ok_or_else(|| format!("waypoints[{i}] must be a pair [x, y]"))?;
            let mut q = [0.0; 2];
            for (j, c) in xy.iter().enumerate() {
                q[j] = c
                    .as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("waypoints[{i}][{j}] = {c} is not a finite number"))?;
            }
            wps.push(q);
        }
        Polyline::new(&wps).map_err(|e| format!("path: {e}"))?;
        Ok(PathSpec {
            id: 0,
            name: name.to_string(),
            waypoints: wps,
        })
    }

    /// Reads a path file.
    pub fn load(path: &Path) -> Result<PathSpec, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read --path {}: {e}", path.display()))?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "custom".into());
        PathSpec::from_json(&text, &stem).map_err(|e| format!("--path {}: {e}", path.display()))
    }

    /// Path length (m).
    pub fn length(&self) -> f64 {
        Polyline::new(&self.waypoints)
            .map(|p| p.length())
            .unwrap_or(0.0)
    }
}

/// The exact episode configuration of an evaluation episode: a path task on flat ground or the
/// course (density [`COURSE_DENSITY`]), robot `robot`, parameter ramp `param_ramp_seconds`,
/// roughness radius `roughness_radius` (m; the height map's half width
/// `max(roughness_radius, 0.5)`), a random CPG start phase; everything else at the
/// environment's defaults (0.5 s control period, Pure Pursuit look-ahead 1 m, goal radius
/// 0.3 m).
pub fn evaluation_config(
    terrain: EvalTerrain,
    waypoints: &[[f64; 2]],
    robot: &RobotModel,
    param_ramp_seconds: f64,
    roughness_radius: f64,
) -> Result<EpisodeConfig, ConfigError> {
    let mut cfg = EpisodeConfig {
        terrain: match terrain {
            EvalTerrain::Flat => TerrainConfig::flat(),
            EvalTerrain::Nonflat => TerrainConfig::course(COURSE_DENSITY),
        },
        task: TaskConfig::Path {
            waypoints: waypoints.to_vec(),
        },
        robot: robot.clone(),
        param_ramp_seconds,
        random_start_phase: true,
        ..EpisodeConfig::default()
    };
    cfg.heightmap.roughness_radius = roughness_radius;
    cfg.heightmap.half_extent = roughness_radius.max(HeightMapConfig::default().half_extent);
    cfg.validate()?;
    Ok(cfg)
}

/// The standard SplitMix64 finaliser (Steele et al.): the one seed mixer of the crate (the
/// evaluation's episode seeds, the GA's run and field seeds).
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of evaluation episode (terrain, path, run):
/// `splitmix64(seed ^ splitmix64(terrain_index << 40 | path_id << 20 | run))` with
/// `terrain_index` 0 flat / 1 non-flat, `path_id` 1..=3 (0 for a user path), run 0-based, and
/// `splitmix64` the standard SplitMix64 finaliser (Steele et al.).
pub fn episode_seed(seed: u64, terrain: EvalTerrain, path_id: usize, run: usize) -> u64 {
    let key = ((terrain.index() as u64) << 40)
        | ((path_id as u64 & 0xF_FFFF) << 20)
        | (run as u64 & 0xF_FFFF);
    splitmix64(seed ^ splitmix64(key))
}

/// Time limit (s) of a run on a path of `length` m: `length / MIN_MEAN_SPEED`.
pub fn time_limit_s(length: f64) -> f64 {
    length / MIN_MEAN_SPEED
}

/// One evaluation episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSpec {
    /// The evaluation seed it belongs to (`--seed`, or one of `--seeds`).
    #[serde(default)]
    pub seed: u64,
    /// Terrain.
    pub terrain: EvalTerrain,
    /// Path id (1..=3, 0 for a user path).
    pub path: usize,
    /// Path name.
    pub path_name: String,
    /// Run index (0-based).
    pub run: usize,
    /// The episode's seed ([`episode_seed`]).
    pub episode_seed: u64,
    /// The episode configuration ([`evaluation_config`]).
    pub config: EpisodeConfig,
    /// Control periods before the time limit.
    pub max_steps: usize,
}

/// The evaluation's episodes: seeds (outer) x terrains x paths x runs (inner); one seed is the
/// paper's experiment, several the protocol's sets (docs/protocol.md section 1).
pub fn evaluation_episodes(
    seeds: &[u64],
    paths: &[PathSpec],
    terrains: &[EvalTerrain],
    runs: usize,
    robot: &RobotModel,
    param_ramp_seconds: f64,
    roughness_radius: f64,
) -> Result<Vec<EpisodeSpec>, ConfigError> {
    if seeds.is_empty() {
        return Err(ConfigError::invalid("seeds", "give at least one seed"));
    }
    ConfigError::check_range("runs", runs as f64, 1.0, 1000.0)?;
    ConfigError::check_range("param_ramp", param_ramp_seconds, 0.0, 10.0)?;
    let (lo, hi) = ROUGHNESS_RADIUS_RANGE;
    ConfigError::check_range("roughness_radius", roughness_radius, lo, hi)?;
    let mut out = Vec::new();
    for &seed in seeds {
        for &t in terrains {
            for p in paths {
                let config = evaluation_config(
                    t,
                    &p.waypoints,
                    robot,
                    param_ramp_seconds,
                    roughness_radius,
                )?;
                let max_steps = (time_limit_s(p.length()) / config.control_period).ceil() as usize;
                for run in 0..runs {
                    out.push(EpisodeSpec {
                        seed,
                        terrain: t,
                        path: p.id,
                        path_name: p.name.clone(),
                        run,
                        episode_seed: episode_seed(seed, t, p.id, run),
                        config: config.clone(),
                        max_steps,
                    });
                }
            }
        }
    }
    Ok(out)
}
