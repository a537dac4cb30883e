//! Simulated sensing (docs/design.md section 4): a 2.5D height map from downward ray casts (a stand-in
//! for the on-board depth camera), the paper's terrain-roughness estimate `E`, and the obstacle
//! ahead `H` (the tallest terrain in the footprint ahead of the body, `HexCPG-v1`).

use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::robot::{SENSOR_GROUP, TERRAIN_GROUP};

/// Height-map settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HeightMapConfig {
    /// Cell size (m). Default 0.05.
    pub cell: f64,
    /// Half width of the square map around the robot (m). Default 0.5 (a 21 x 21 grid).
    pub half_extent: f64,
    /// Radius (m) around the robot over which `E` averages the measured cells. Default 0.5.
    pub roughness_radius: f64,
    /// Height (m) from which the rays are cast downward. Default 1.0.
    pub ray_height: f64,
    /// Length (m) ahead of the body centre, along its heading, of the footprint over which the
    /// obstacle ahead `H` is the tallest cell. Default 1.0 (Pure Pursuit's look-ahead).
    pub ahead_length: f64,
    /// Half width (m), across the heading, of that footprint. Default 0.4 (the feet's lateral
    /// reach: hip 0.15 m + coxa 0.08 m + neutral reach 0.16 m).
    pub ahead_half_width: f64,
}

impl Default for HeightMapConfig {
    fn default() -> Self {
        HeightMapConfig {
            cell: 0.05,
            half_extent: 0.5,
            roughness_radius: 0.5,
            ray_height: 1.0,
            ahead_length: 1.0,
            ahead_half_width: 0.4,
        }
    }
}

impl HeightMapConfig {
    /// Validates; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::check_range("heightmap.cell", self.cell, 0.005, 1.0)?;
        ConfigError::check_range("heightmap.half_extent", self.half_extent, self.cell, 5.0)?;
        ConfigError::check_range(
            "heightmap.roughness_radius",
            self.roughness_radius,
            0.0,
            5.0,
        )?;
        ConfigError::check_range("heightmap.ray_height", self.ray_height, 0.2, 10.0)?;
        ConfigError::check_range("heightmap.ahead_length", self.ahead_length, 0.0, 5.0)?;
        ConfigError::check_range(
            "heightmap.ahead_half_width",
            self.ahead_half_width,
            0.0,
            5.0,
        )
    }
}

/// A robot-centred, world-aligned grid of terrain heights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeightMap {
    /// World position `(x, y)` of the grid centre (the robot's position when measured).
    pub center: [f64; 2],
    /// Cell size (m).
    pub cell: f64,
    /// Cells per side (odd).
    pub n: usize,
    /// Row-major heights (row = y index, column = x index); `None` where no ray hit.
    pub heights: Vec<Option<f32>>,
}

/// The parts of a rapier world that sensor rays query.
#[derive(Clone, Copy)]
pub struct RayScene<'a> {
    /// The bodies.
    pub bodies: &'a RigidBodySet,
    /// The colliders.
    pub colliders: &'a ColliderSet,
    /// The broad phase (its BVH answers the rays).
    pub broad_phase: &'a BroadPhaseBvh,
    /// The narrow phase (its query dispatcher).
    pub narrow_phase: &'a NarrowPhase,
}

impl<'a> RayScene<'a> {
    /// The ray-query view of a world.
    pub fn of(world: &'a PhysicsWorld) -> RayScene<'a> {
        RayScene {
            bodies: &world.bodies,
            colliders: &world.colliders,
            broad_phase: &world.broad_phase,
            narrow_phase: &world.narrow_phase,
        }
    }

    /// Runs `f` with a caster of one downward ray at `(x, y)` from `ray_height` that sees only
    /// the terrain: the terrain's height there, `None` where no ray hit.
    fn with_terrain_rays<R>(
        &self,
        ray_height: f64,
        f: impl FnOnce(&dyn Fn(f64, f64) -> Option<f32>) -> R,
    ) -> R {
        let filter = QueryFilter::default().groups(InteractionGroups::new(
            SENSOR_GROUP,
            TERRAIN_GROUP,
            InteractionTestMode::And,
        ));
        let query = self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            self.bodies,
            self.colliders,
            filter,
        );
        let top = ray_height as Real;
        f(&|x, y| {
            let ray = Ray::new(
                Vector::new(x as Real, y as Real, top),
                Vector::new(0.0, 0.0, -1.0),
            );
            query
                .cast_ray(&ray, top + 1.0, true)
                .map(|(_, toi)| top - toi)
        })
    }
}

impl HeightMapConfig {
    /// Cells from the centre to an edge of the map (the map has `2 h + 1` cells a side).
    fn half_cells(&self) -> i64 {
        (self.half_extent / self.cell).round() as i64
    }
}

impl HeightMap {
    /// Casts one downward ray per cell centre, seeing only the terrain.
    pub fn measure(config: &HeightMapConfig, center: [f64; 2], scene: RayScene) -> HeightMap {
        let half_cells = config.half_cells();
        let n = (2 * half_cells + 1) as usize;
        let mut heights = Vec::with_capacity(n * n);
        scene.with_terrain_rays(config.ray_height, |cast| {
            for iy in -half_cells..=half_cells {
                for ix in -half_cells..=half_cells {
                    let x = center[0] + ix as f64 * config.cell;
                    let y = center[1] + iy as f64 * config.cell;
                    heights.push(cast(x, y));
                }
            }
        });
        HeightMap {
            center,
            cell: config.cell,
            n,
            heights,
        }
    }

    /// `E` of the map that [`HeightMap::measure`] would give at `center`, taken at its centre
    /// over [`HeightMapConfig::roughness_radius`] (the same value bit for bit), casting only
    /// the rays of the cells within that radius: what an observation needs.
    pub fn roughness_at(config: &HeightMapConfig, center: [f64; 2], scene: RayScene) -> f64 {
        scene.with_terrain_rays(config.ray_height, |cast| {
            let grid = (center, config.cell, config.half_cells());
            mean_height_within(grid, center, config.roughness_radius, |_, _, x, y| {
                cast(x, y)
            })
        })
    }

    /// The obstacle ahead `H` (m): the tallest terrain height under the cells of a body-aligned
    /// grid (the map's cell size) that covers `x` in `(0, ahead_length]` along the heading `yaw`
    /// and `y` in `[-ahead_half_width, ahead_half_width]` across it, from `center`; 0 when no
    /// ray hits. It sees the box the legs will meet, where `E` averages it with the free
    /// ground around the body.
    pub fn obstacle_ahead_at(
        config: &HeightMapConfig,
        center: [f64; 2],
        yaw: f64,
        scene: RayScene,
    ) -> f64 {
        let along = (config.ahead_length / config.cell).round() as i64;
        let across = (config.ahead_half_width / config.cell).round() as i64;
        let (s, c) = yaw.sin_cos();
        scene.with_terrain_rays(config.ray_height, |cast| {
            let mut top = 0.0f64;
            for i in 1..=along {
                for j in -across..=across {
                    let (u, v) = (i as f64 * config.cell, j as f64 * config.cell);
                    let x = center[0] + c * u - s * v;
                    let y = center[1] + s * u + c * v;
                    if let Some(h) = cast(x, y) {
                        top = top.max(h as f64);
                    }
                }
            }
            top
        })
    }

    /// The paper's roughness estimate `E`: mean height of the cells that hold a measurement
    /// within `radius` of `point` (0 when none does).
    pub fn roughness(&self, point: [f64; 2], radius: f64) -> f64 {
        let half = (self.n / 2) as i64;
        let grid = (self.center, self.cell, half);
        mean_height_within(grid, point, radius, |ix, iy, _, _| {
            self.heights[((iy + half) as usize) * self.n + (ix + half) as usize]
        })
    }
}

/// Mean of `height(ix, iy, x, y)` over the cells `(ix, iy)` (from `-half` to `half`, row by
/// row) of the grid `(center, cell, half)` whose centres `(x, y)` lie within `radius` of
/// `point`, skipping cells without a height (0 when none has one). `height` is called only
/// for the cells within the radius.
fn mean_height_within(
    (center, cell, half): ([f64; 2], f64, i64),
    point: [f64; 2],
    radius: f64,
    mut height: impl FnMut(i64, i64, f64, f64) -> Option<f32>,
) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for iy in -half..=half {
        for ix in -half..=half {
            let x = center[0] + ix as f64 * cell;
            let y = center[1] + iy as f64 * cell;
            if (x - point[0]).powi(2) + (y - point[1]).powi(2) <= radius * radius {
                if let Some(h) = height(ix, iy, x, y) {
                    sum += h as f64;
                    count += 1;
                }
            }
        }
    }
    if count == 0 {
        0.0
    } else {
        sum / count as f64
    }
}
