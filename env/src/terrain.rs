//! Terrains (docs/design.md section 4): flat ground, or seeded Poisson fields of box obstacles.
//!
//! An obstacle field places box centres by a homogeneous Poisson point process of intensity
//! `density` (obstacles per m^2) over the arena; each box has a square-ish footprint with sides
//! drawn uniformly from `footprint` (m), a random yaw, and the field's obstacle height. A disc of
//! radius `clear_radius` around the start is kept free so the robot never spawns on a box.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Poisson};
use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::path::{Polyline, V2};
use crate::robot::{GROUND_GROUP, OBSTACLE_GROUP, ROBOT_GROUP, SENSOR_GROUP};

/// Obstacle heights used by the paper's GA sweep (m); 0 is flat ground.
pub const PAPER_HEIGHTS: [f64; 6] = [0.0, 0.01, 0.025, 0.035, 0.05, 0.10];

/// Most obstacles a terrain may expect (scatter area x density): bounds the time and memory of
/// generating and simulating it.
pub const MAX_EXPECTED_OBSTACLES: f64 = 50_000.0;

/// Area x density of a scatter region `[x_min, x_max, y_min, y_max]` at most
/// [`MAX_EXPECTED_OBSTACLES`]; the error names `terrain.density` and `region`.
fn check_expected_obstacles(r: [f64; 4], density: f64, region: &str) -> Result<(), ConfigError> {
    let expected = (r[1] - r[0]) * (r[3] - r[2]) * density;
    if expected > MAX_EXPECTED_OBSTACLES {
        return Err(ConfigError::invalid(
            "terrain.density",
            format!(
                "{region} expects {expected:.0} obstacles (area x density); at most \
                 {MAX_EXPECTED_OBSTACLES}"
            ),
        ));
    }
    Ok(())
}

/// Commanded curvatures (1/m) of the paper's GA sweep: what the GA's runs command, and what a
/// `curvature="random"` setting draws from (with a random sign).
pub const PAPER_CURVATURES: [f64; 5] = [0.0, 0.2, 0.286, 0.4, 1.0];

/// The non-zero [`PAPER_HEIGHTS`]: the heights of the sweep's obstacle fields (0 is flat
/// ground, a terrain of its own).
pub fn paper_obstacle_heights() -> Vec<f64> {
    PAPER_HEIGHTS.iter().copied().filter(|&h| h > 0.0).collect()
}

/// Kind of terrain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TerrainKind {
    /// Flat ground.
    Flat,
    /// A Poisson field of box obstacles of one height.
    Obstacles,
    /// The evaluation course: a Poisson field around the task's path whose obstacle heights
    /// rise linearly with the arc length of the nearest path point, from 0 at the start to
    /// `course_max_height` at the end.
    Course,
}

impl TerrainKind {
    /// Parses `flat` or `obstacles`.
    pub fn parse(s: &str) -> Result<TerrainKind, ConfigError> {
        match s {
            "flat" => Ok(TerrainKind::Flat),
            "obstacles" => Ok(TerrainKind::Obstacles),
            "course" => Ok(TerrainKind::Course),
            other => Err(ConfigError::invalid(
                "terrain",
                format!("unknown terrain {other:?}; allowed: flat, obstacles, course"),
            )),
        }
    }
}

/// Terrain configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TerrainConfig {
    /// Flat ground or an obstacle field.
    pub kind: TerrainKind,
    /// Height of every obstacle (m), in `[0, 0.15]`.
    pub obstacle_height: f64,
    /// Poisson intensity (obstacles per m^2), in `[0, 20]`. Default 2.
    pub density: f64,
    /// Range of obstacle side lengths (m). Default `[0.1, 0.3]`.
    pub footprint: [f64; 2],
    /// Arena `[x_min, x_max, y_min, y_max]` (m) over which obstacles are placed.
    /// Default `[-3, 12, -8, 8]`.
    pub arena: [f64; 4],
    /// Radius (m) of the obstacle-free disc around the start. Default 0.6.
    pub clear_radius: f64,
    /// Friction of the ground and the obstacles. Default 1.0.
    pub friction: f64,
    /// Height (m) the course's obstacles reach at the end of the path, in `[0, 0.15]`.
    /// Default 0.10.
    pub course_max_height: f64,
    /// Margin (m) around the path's bounding box over which the course places obstacles.
    /// Default 1.5.
    pub course_margin: f64,
}

impl Default for TerrainConfig {
    fn default() -> Self {
        TerrainConfig {
            kind: TerrainKind::Flat,
            obstacle_height: 0.05,
            density: 2.0,
            footprint: [0.1, 0.3],
            arena: [-3.0, 12.0, -8.0, 8.0],
            clear_radius: 0.6,
            friction: 1.0,
            course_max_height: 0.10,
            course_margin: 1.5,
        }
    }
}

impl TerrainConfig {
    /// Flat ground.
    pub fn flat() -> TerrainConfig {
        TerrainConfig::default()
    }

    /// An obstacle field of the given height and density.
    pub fn obstacles(height: f64, density: f64) -> TerrainConfig {
        TerrainConfig {
            kind: TerrainKind::Obstacles,
            obstacle_height: height,
            density,
            ..Default::default()
        }
    }

    /// Validates; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::check_range("terrain.obstacle_height", self.obstacle_height, 0.0, 0.15)?;
        ConfigError::check_range("terrain.density", self.density, 0.0, 20.0)?;
        ConfigError::check_range("terrain.footprint[0]", self.footprint[0], 0.02, 2.0)?;
        ConfigError::check_range(
            "terrain.footprint[1]",
            self.footprint[1],
            self.footprint[0],
            2.0,
        )?;
        for (i, v) in self.arena.iter().enumerate() {
            ConfigError::check_range(&format!("terrain.arena[{i}]"), *v, -200.0, 200.0)?;
        }
        if self.arena[1] <= self.arena[0] || self.arena[3] <= self.arena[2] {
            return Err(ConfigError::invalid(
                "terrain.arena",
                "need x_min < x_max and y_min < y_max",
            ));
        }
        if self.kind == TerrainKind::Obstacles {
            check_expected_obstacles(self.arena, self.density, "the arena")?;
        }
        ConfigError::check_range("terrain.clear_radius", self.clear_radius, 0.0, 10.0)?;
        ConfigError::check_range("terrain.friction", self.friction, 0.0, 5.0)?;
        ConfigError::check_range(
            "terrain.course_max_height",
            self.course_max_height,
            0.0,
            0.15,
        )?;
        ConfigError::check_range("terrain.course_margin", self.course_margin, 0.0, 20.0)
    }

    /// The rectangle `[x_min, x_max, y_min, y_max]` (m) the boxes are scattered over: the arena,
    /// or for the course the path's bounding box grown by `course_margin`.
    pub fn scatter_region(&self, path: &Polyline) -> [f64; 4] {
        if self.kind != TerrainKind::Course {
            return self.arena;
        }
        let m = self.course_margin;
        let xs = path.points().iter().map(|p| p.x);
        let ys = path.points().iter().map(|p| p.y);
        [
            xs.clone().fold(f64::INFINITY, f64::min) - m,
            xs.fold(f64::NEG_INFINITY, f64::max) + m,
            ys.clone().fold(f64::INFINITY, f64::min) - m,
            ys.fold(f64::NEG_INFINITY, f64::max) + m,
        ]
    }

    /// The course's bound on its cost, which needs the path: its scatter region's area x
    /// density at most [`MAX_EXPECTED_OBSTACLES`] (the other kinds are checked by
    /// [`TerrainConfig::validate`]).
    pub fn validate_for_path(&self, path: &Polyline) -> Result<(), ConfigError> {
        if self.kind != TerrainKind::Course {
            return Ok(());
        }
        check_expected_obstacles(
            self.scatter_region(path),
            self.density,
            "the course around this path (its bounding box grown by course_margin)",
        )
    }

    /// The evaluation course of the given density around the task's path.
    pub fn course(density: f64) -> TerrainConfig {
        TerrainConfig {
            kind: TerrainKind::Course,
            density,
            ..Default::default()
        }
    }
}

/// One box obstacle standing on the ground.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BoxObstacle {
    /// Centre of the footprint `(x, y)` (m).
    pub center: [f64; 2],
    /// Half side lengths of the footprint (m).
    pub half: [f64; 2],
    /// Yaw of the footprint (rad).
    pub yaw: f64,
    /// Height (m).
    pub height: f64,
}

/// A generated terrain: the list of obstacles (empty on flat ground).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Terrain {
    /// Obstacles in generation order.
    pub obstacles: Vec<BoxObstacle>,
    /// Friction of every terrain collider.
    pub friction: f64,
}

impl Terrain {
    /// Generates the terrain of `config` for `seed` (same seed, same field). `path` is the
    /// task's path, used by the course.
    pub fn generate(config: &TerrainConfig, seed: u64, path: &Polyline) -> Terrain {
        let mut obstacles = Vec::new();
        let active = match config.kind {
            TerrainKind::Flat => false,
            TerrainKind::Obstacles => config.obstacle_height > 0.0,
            TerrainKind::Course => config.course_max_height > 0.0,
        };
        if active && config.density > 0.0 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7e44_a1b2_c3d4_e5f6);
            let [x0, x1, y0, y1] = config.scatter_region(path);
            let mean = config.density * (x1 - x0) * (y1 - y0);
            let n = Poisson::new(mean)
                .map(|p| p.sample(&mut rng) as usize)
                .unwrap_or(0);
            for _ in 0..n {
                let cx = rng.random_range(x0..x1);
                let cy = rng.random_range(y0..y1);
                let sx = rng.random_range(config.footprint[0]..=config.footprint[1]);
                let sy = rng.random_range(config.footprint[0]..=config.footprint[1]);
                let yaw = rng.random_range(0.0..std::f64::consts::PI);
                let reach = 0.5 * (sx * sx + sy * sy).sqrt();
                if (cx * cx + cy * cy).sqrt() < config.clear_radius + reach {
                    continue;
                }
                let height = if config.kind == TerrainKind::Course {
                    let s = path.project(V2::new(cx, cy)).s;
                    config.course_max_height * s / path.length()
                } else {
                    config.obstacle_height
                };
                if height < 0.002 {
                    continue;
                }
                obstacles.push(BoxObstacle {
                    center: [cx, cy],
                    half: [sx / 2.0, sy / 2.0],
                    yaw,
                    height,
                });
            }
        }
        Terrain {
            obstacles,
            friction: config.friction,
        }
    }

    /// Inserts the terrain as one fixed body: a ground slab with its top at `z = 0` and the
    /// boxes on it. Its colliders collide only with the robot and are seen by sensor rays.
    pub fn insert(
        &self,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
    ) -> RigidBodyHandle {
        let filter = ROBOT_GROUP | SENSOR_GROUP;
        let ground_groups = InteractionGroups::new(GROUND_GROUP, filter, InteractionTestMode::And);
        let groups = InteractionGroups::new(OBSTACLE_GROUP, filter, InteractionTestMode::And);
        let ground = bodies.insert(RigidBodyBuilder::fixed().build());
        colliders.insert_with_parent(
            ColliderBuilder::cuboid(200.0, 200.0, 0.5)
                .translation(Vector::new(0.0, 0.0, -0.5))
                .friction(self.friction as Real)
                .collision_groups(ground_groups)
                .build(),
            ground,
            bodies,
        );
        for o in &self.obstacles {
            colliders.insert_with_parent(
                ColliderBuilder::cuboid(
                    o.half[0] as Real,
                    o.half[1] as Real,
                    (o.height / 2.0) as Real,
                )
                .position(Pose::new(
                    Vector::new(
                        o.center[0] as Real,
                        o.center[1] as Real,
                        (o.height / 2.0) as Real,
                    ),
                    Vector::new(0.0, 0.0, o.yaw as Real),
                ))
                .friction(self.friction as Real)
                .collision_groups(groups)
                .build(),
                ground,
                bodies,
            );
        }
        ground
    }

    /// Exact terrain height at `(x, y)` from the obstacle list (for tests and plots; the robot
    /// senses the terrain through ray casts, see [`crate::sensing`]).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        let mut h: f64 = 0.0;
        for o in &self.obstacles {
            let (s, c) = o.yaw.sin_cos();
            let dx = x - o.center[0];
            let dy = y - o.center[1];
            let lx = c * dx + s * dy;
            let ly = -s * dx + c * dy;
            if lx.abs() <= o.half[0] && ly.abs() <= o.half[1] {
                h = h.max(o.height);
            }
        }
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poisson_field_is_seeded_and_has_the_expected_density() {
        let cfg = TerrainConfig::obstacles(0.05, 2.0);
        let line = Polyline::arc(0.0, 10.0, 0.1);
        let a = Terrain::generate(&cfg, 3, &line);
        let b = Terrain::generate(&cfg, 3, &line);
        let c = Terrain::generate(&cfg, 4, &line);
        assert_eq!(a, b);
        assert_ne!(a, c);
        let area = 15.0 * 16.0;
        let n = a.obstacles.len() as f64;
        // Poisson count: mean 480, sd ~22; a few boxes removed near the start.
        assert!((n - 2.0 * area).abs() < 100.0, "n = {n}");
        for o in &a.obstacles {
            assert_eq!(o.height, 0.05);
            assert!((o.center[0].powi(2) + o.center[1].powi(2)).sqrt() > 0.6);
        }
        assert!(Terrain::generate(&TerrainConfig::flat(), 3, &line)
            .obstacles
            .is_empty());
    }

    #[test]
    fn course_heights_rise_along_the_path() {
        let path = Polyline::arc(0.0, 10.0, 0.1);
        let t = Terrain::generate(&TerrainConfig::course(2.0), 1, &path);
        assert!(t.obstacles.len() > 50);
        for o in &t.obstacles {
            let s = o.center[0].clamp(0.0, 10.0);
            assert!((o.height - 0.1 * s / 10.0).abs() < 1e-9);
            assert!(o.center[1].abs() <= 1.5 + 1e-9);
        }
        let late = t
            .obstacles
            .iter()
            .filter(|o| o.center[0] > 9.0)
            .map(|o| o.height)
            .fold(0.0, f64::max);
        assert!(late > 0.09, "heights reach ~0.1 m at the end: {late}");
    }

    #[test]
    fn bad_values_are_errors() {
        let mut cfg = TerrainConfig::obstacles(0.5, 2.0);
        assert!(cfg
            .validate()
            .unwrap_err()
            .to_string()
            .contains("terrain.obstacle_height"));
        cfg.obstacle_height = 0.05;
        cfg.density = -1.0;
        assert!(cfg
            .validate()
            .unwrap_err()
            .to_string()
            .contains("terrain.density"));
        cfg.density = 2.0;
        cfg.arena = [1.0, 0.0, 0.0, 1.0];
        assert!(cfg.validate().is_err());
    }
}
