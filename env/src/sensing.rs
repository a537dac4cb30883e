//! Simulated sensing (docs/design.md section 4): a 2.5D height map from downward ray casts (a stand-in
//! for the on-board depth camera) and the paper's terrain-roughness estimate `E`.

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
}

impl Default for HeightMapConfig {
    fn default() -> Self {
        HeightMapConfig {
            cell: 0.05,
            half_extent: 0.5,
            roughness_radius: 0.5,
            ray_height: 1.0,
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
        ConfigError::check_range("heightmap.ray_height", self.ray_height, 0.2, 10.0)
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

impl HeightMap {
    /// Casts one downward ray per cell centre, seeing only the terrain.
    pub fn measure(
        config: &HeightMapConfig,
        center: [f64; 2],
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        broad_phase: &BroadPhaseBvh,
        narrow_phase: &NarrowPhase,
    ) -> HeightMap {
        let half_cells = (config.half_extent / config.cell).round() as i64;
        let n = (2 * half_cells + 1) as usize;
        let filter = QueryFilter::default().groups(InteractionGroups::new(
            SENSOR_GROUP,
            TERRAIN_GROUP,
            InteractionTestMode::And,
        ));
        let query = broad_phase.as_query_pipeline(
            narrow_phase.query_dispatcher(),
            bodies,
            colliders,
            filter,
        );
        let top = config.ray_height as Real;
        let mut heights = Vec::with_capacity(n * n);
        for iy in -half_cells..=half_cells {
            for ix in -half_cells..=half_cells {
                let x = center[0] + ix as f64 * config.cell;
                let y = center[1] + iy as f64 * config.cell;
                let ray = Ray::new(
                    Vector::new(x as Real, y as Real, top),
                    Vector::new(0.0, 0.0, -1.0),
                );
                heights.push(
                    query
                        .cast_ray(&ray, top + 1.0, true)
                        .map(|(_, toi)| top - toi),
                );
            }
        }
        HeightMap {
            center,
            cell: config.cell,
            n,
            heights,
        }
    }

    /// The paper's roughness estimate `E`: mean height of the cells that hold a measurement
    /// within `radius` of `point` (0 when none does).
    pub fn roughness(&self, point: [f64; 2], radius: f64) -> f64 {
        let half = (self.n / 2) as i64;
        let (mut sum, mut count) = (0.0, 0usize);
        for iy in 0..self.n {
            for ix in 0..self.n {
                let x = self.center[0] + (ix as i64 - half) as f64 * self.cell;
                let y = self.center[1] + (iy as i64 - half) as f64 * self.cell;
                if (x - point[0]).powi(2) + (y - point[1]).powi(2) <= radius * radius {
                    if let Some(h) = self.heights[iy * self.n + ix] {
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
}
