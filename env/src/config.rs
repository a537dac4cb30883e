//! Episode configuration: serde structs with defaults, validated once at the boundary.

use serde::{Deserialize, Serialize};

use crate::cpg::CpgConfig;
use crate::error::ConfigError;
use crate::path::Polyline;
use crate::robot::{JointKind, RobotGeometry, RobotModel};
use crate::sensing::HeightMapConfig;
use crate::terrain::TerrainConfig;

/// Physics settings. Defaults: 120 Hz, 2 solver iterations (substeps) of 4 PGS passes and 1
/// stabilization pass each, impulse joints with warm-start, CCD off (the fast configuration of
/// docs/design.md section 1a; `HexCPG-v2`/`-v3`'s physics). [`PhysicsConfig::V0`] is the
/// physics of `HexCPG-v0`/`-v1` (240 Hz, 1 iteration of 4 PGS passes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsConfig {
    /// Physics rate (Hz), in `[60, 2000]`.
    pub rate_hz: f64,
    /// Solver iterations per step, in `1..=32` (rapier's iterations act as substeps: each
    /// rebuilds the constraints).
    pub solver_iterations: usize,
    /// Projected Gauss-Seidel passes inside each solver iteration, in `1..=32` (rapier's
    /// `num_internal_pgs_iterations`): cheaper than a solver iteration, no constraint rebuild.
    pub pgs_iterations: usize,
    /// Position-stabilization passes inside each solver iteration, in `0..=32` (rapier's
    /// `num_internal_stabilization_iterations`).
    pub stabilization_iterations: usize,
    /// Continuous collision detection (rapier's CCD substeps on/off). Nothing in these
    /// scenes moves fast enough to tunnel, so it is off by default.
    pub ccd: bool,
    /// Joint formulation.
    pub joints: JointKind,
    /// Warm-start impulse joints from the previous step's impulses.
    pub warmstart_joints: bool,
    /// Reuse bound (degrees) of the impulse joints' constraint rows, in `[0, 10]`: a joint's
    /// rows (their orthogonalized jacobians and effective masses) are kept from the step that
    /// built them until one of the joint's two bodies has rotated more than this since, and
    /// only their position errors and motor targets are refreshed (rapier's
    /// `IntegrationParameters::joint_row_reuse_angle`, patched in). 0 rebuilds every joint's
    /// rows every step: the trajectories of before the setting, bit for bit.
    pub joint_row_reuse_deg: f64,
}

impl PhysicsConfig {
    /// The physics of `HexCPG-v0` and `-v1` (and the default before `HexCPG-v2`): 240 Hz, 1
    /// solver iteration of 4 PGS passes, 1 stabilization pass; otherwise the default's.
    pub const V0: PhysicsConfig = PhysicsConfig {
        rate_hz: 240.0,
        solver_iterations: 1,
        pgs_iterations: 4,
        stabilization_iterations: 1,
        ..PhysicsConfig::DEFAULT
    };

    /// [`PhysicsConfig::default`] as a constant.
    pub const DEFAULT: PhysicsConfig = PhysicsConfig {
        rate_hz: 120.0,
        solver_iterations: 2,
        pgs_iterations: 4,
        stabilization_iterations: 1,
        ccd: false,
        joints: JointKind::Impulse,
        warmstart_joints: true,
        joint_row_reuse_deg: 0.0,
    };
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        PhysicsConfig::DEFAULT
    }
}

/// What the episode asks of the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum TaskConfig {
    /// Hold a commanded curvature `c` (1/m) from the origin heading `+x` (the GA's setting);
    /// the reward uses the closed-form curvature field.
    Curvature {
        /// Commanded signed curvature (1/m), in `[-2, 2]`.
        c: f64,
    },
    /// Follow a polyline path; the episode ends at the path's end.
    Path {
        /// Waypoints `[[x, y], ...]` (m); at least 2.
        waypoints: Vec<[f64; 2]>,
    },
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig::Curvature { c: 0.0 }
    }
}

/// Everything that defines an episode (apart from the seed and the CPG parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EpisodeConfig {
    /// Physics settings.
    pub physics: PhysicsConfig,
    /// Control period (s): how long one `step` holds the CPG parameters. Default 0.5.
    pub control_period: f64,
    /// CPG constants.
    pub cpg: CpgConfig,
    /// Robot geometry.
    pub geometry: RobotGeometry,
    /// Robot model `M`.
    pub robot: RobotModel,
    /// Terrain.
    pub terrain: TerrainConfig,
    /// Task.
    pub task: TaskConfig,
    /// Guiding-field gain `k_e` (1/m). Default 1.
    pub k_e: f64,
    /// Pure Pursuit look-ahead `L` (m). Default 1.
    pub lookahead: f64,
    /// Distance (m) to a path's end point that counts as reaching it. Default 0.3.
    pub goal_radius: f64,
    /// Body tilt (deg) beyond which the robot has fallen. Default 60.
    pub fall_tilt_deg: f64,
    /// Simulated time (s) the robot stands still after spawning, before the first step.
    /// Default 0.5.
    pub settle_seconds: f64,
    /// Height map and roughness estimate.
    pub heightmap: HeightMapConfig,
    /// Seconds (in `[0, 10]`) over which a step blends from the previous period's parameters
    /// to the new ones (linearly; the phase offsets `k` along the shorter arc). Default 0: the
    /// new parameters act at once (the GA's setting). The closed-loop controllers use 0.25.
    /// With a ramp the first step also blends, from the settled tripod, instead of re-placing
    /// the feet on the first parameters' cycles.
    pub param_ramp_seconds: f64,
    /// Start the CPG at a phase drawn from the seed instead of phase 0, so that repeated runs
    /// on the same (e.g. flat) terrain differ. Default false.
    pub random_start_phase: bool,
    /// Whether the body touching the terrain counts as a fall (and ends the episode), beside
    /// a tilt beyond `fall_tilt_deg`. Default true (the main failure rule of
    /// docs/protocol.md); false = the secondary rule, only the tilt is a fall (the paper
    /// defines no fall).
    pub body_contact_falls: bool,
}

impl Default for EpisodeConfig {
    fn default() -> Self {
        EpisodeConfig {
            physics: PhysicsConfig::default(),
            control_period: 0.5,
            cpg: CpgConfig::default(),
            geometry: RobotGeometry::default(),
            robot: RobotModel::default(),
            terrain: TerrainConfig::default(),
            task: TaskConfig::default(),
            k_e: 1.0,
            lookahead: 1.0,
            goal_radius: 0.3,
            fall_tilt_deg: 60.0,
            settle_seconds: 0.5,
            heightmap: HeightMapConfig::default(),
            param_ramp_seconds: 0.0,
            random_start_phase: false,
            body_contact_falls: true,
        }
    }
}

impl EpisodeConfig {
    /// Validates every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validated_path().map(|_| ())
    }

    /// [`EpisodeConfig::validate`], returning the task's path (the polyline through the
    /// waypoints, or the 60 m arc of curvature `c`): a reset validates through this, so that
    /// the waypoints are checked and joined once.
    pub(crate) fn validated_path(&self) -> Result<Polyline, ConfigError> {
        ConfigError::check_range("physics.rate_hz", self.physics.rate_hz, 60.0, 2000.0)?;
        ConfigError::check_range(
            "physics.solver_iterations",
            self.physics.solver_iterations as f64,
            1.0,
            32.0,
        )?;
        ConfigError::check_range(
            "physics.pgs_iterations",
            self.physics.pgs_iterations as f64,
            1.0,
            32.0,
        )?;
        ConfigError::check_range(
            "physics.stabilization_iterations",
            self.physics.stabilization_iterations as f64,
            0.0,
            32.0,
        )?;
        ConfigError::check_range(
            "physics.joint_row_reuse_deg",
            self.physics.joint_row_reuse_deg,
            0.0,
            10.0,
        )?;
        ConfigError::check_range(
            "control_period",
            self.control_period,
            1.0 / self.physics.rate_hz,
            10.0,
        )?;
        self.cpg.validate()?;
        self.geometry.validate()?;
        self.robot.validate()?;
        self.terrain.validate()?;
        let path = match &self.task {
            TaskConfig::Curvature { c } => {
                ConfigError::check_range("task.c", *c, -2.0, 2.0)?;
                Polyline::arc(*c, 60.0, 0.05)
            }
            TaskConfig::Path { waypoints } => {
                Polyline::new(waypoints).map_err(|e| e.within("task"))?
            }
        };
        self.terrain.validate_for_path(&path)?;
        ConfigError::check_range("k_e", self.k_e, 0.0, 100.0)?;
        ConfigError::check_range("lookahead", self.lookahead, 0.05, 10.0)?;
        ConfigError::check_range("goal_radius", self.goal_radius, 0.01, 10.0)?;
        ConfigError::check_range("fall_tilt_deg", self.fall_tilt_deg, 5.0, 180.0)?;
        ConfigError::check_range("settle_seconds", self.settle_seconds, 0.0, 10.0)?;
        ConfigError::check_range("param_ramp_seconds", self.param_ramp_seconds, 0.0, 10.0)?;
        self.heightmap.validate()?;
        Ok(path)
    }

    /// Physics steps per control period (at least 1).
    pub fn steps_per_period(&self) -> usize {
        ((self.control_period * self.physics.rate_hz).round() as usize).max(1)
    }
}
