//! The episode API: `reset(seed, config)` and `step(params)`.
//!
//! One [`Episode::step`] holds the 18 CPG parameters for one control period (default 0.5 s):
//! at every physics step the CPG advances, the robot turns its foot targets into 18 joint
//! targets (leg IK) for the motors, and rapier steps. The reward is the increment of the
//! paper's line integral through the task's guiding field over the period. The episode
//! terminates when the robot falls (body tilt beyond `fall_tilt_deg`, or the body touching the
//! terrain unless `body_contact_falls` is off) or, on a path task, when it reaches the path's
//! end.

use std::time::Instant;

use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::{EpisodeConfig, TaskConfig};
use crate::cpg::{wrap_pi, Cpg};
use crate::error::ConfigError;
use crate::params::{CpgParams, Gait, NUM_LEGS};
use crate::path::{heading_error, CurvatureField, PathTracker, Polyline, V2};
use crate::render::snapshot::FrameRecorder;
use crate::render::{check_fps, RobotSnapshot};
use crate::robot::Hexapod;
use crate::sensing::{HeightMap, RayScene};
use crate::terrain::Terrain;

/// Length of [`Observation::to_vec`].
pub const OBS_DIM: usize = 29;

/// Height (m) above the standing pose at which the robot is built, so that no foot starts inside
/// the ground; it settles onto its feet during the settle time.
const SPAWN_CLEARANCE_M: f64 = 0.003;

/// Names of the entries of [`Observation::to_vec`], in order.
pub const OBS_NAMES: [&str; OBS_DIM] = [
    "curvature_cmd",
    "roughness_E",
    "M_leg_scale",
    "M_degraded_leg",
    "M_degraded_strength",
    "M_degraded_locked",
    "roll",
    "pitch",
    "yaw_rate",
    "vel_x_body",
    "vel_y_body",
    "vel_z_body",
    "height",
    "cross_track",
    "heading_error",
    "lookahead_x_body",
    "lookahead_y_body",
    "cos_phase_0",
    "sin_phase_0",
    "cos_phase_1",
    "sin_phase_1",
    "cos_phase_2",
    "sin_phase_2",
    "cos_phase_3",
    "sin_phase_3",
    "cos_phase_4",
    "sin_phase_4",
    "cos_phase_5",
    "sin_phase_5",
];

/// What the robot observes at the end of a control period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Commanded curvature `B` (1/m): the task's `c`, or Pure Pursuit's on a path.
    pub curvature_cmd: f64,
    /// Terrain roughness `E` (m) from the height map.
    pub roughness: f64,
    /// The obstacle ahead `H` (m): the tallest terrain in the footprint ahead of the body
    /// ([`HeightMap::obstacle_ahead_at`]); entry 29 of `HexCPG-v1`'s vector
    /// ([`Observation::to_vec_v1`]), not part of `v0`'s.
    #[serde(default)]
    pub obstacle_ahead: f64,
    /// Robot model features `M` ([`crate::robot::RobotModel::features`]).
    pub model: [f64; 4],
    /// Body roll (rad).
    pub roll: f64,
    /// Body pitch (rad).
    pub pitch: f64,
    /// Body yaw rate (rad/s).
    pub yaw_rate: f64,
    /// Body linear velocity in the body frame (m/s).
    pub velocity_body: [f64; 3],
    /// Body centre height above the world's ground plane (m).
    pub height: f64,
    /// Signed cross-track error (m, positive = left of the path).
    pub cross_track: f64,
    /// Path heading minus body yaw (rad).
    pub heading_error: f64,
    /// Pure Pursuit look-ahead point in the body frame (m).
    pub lookahead_body: [f64; 2],
    /// CPG phases (rad) in leg order.
    pub phases: [f64; NUM_LEGS],
}

impl Observation {
    /// The flat float32 vector (order [`OBS_NAMES`]): [`Observation::to_f64_vec`], the one
    /// flattening, rounded to float32.
    pub fn to_vec(&self) -> Vec<f32> {
        self.to_f64_vec().into_iter().map(|x| x as f32).collect()
    }
}

/// Planar-and-height pose of the body.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BodyPose {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// z (m).
    pub z: f64,
    /// Roll (rad).
    pub roll: f64,
    /// Pitch (rad).
    pub pitch: f64,
    /// Yaw (rad), wrapped.
    pub yaw: f64,
}

/// Diagnostics of one step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepInfo {
    /// Reward term: line-integral increment through the guiding field.
    pub reward_line_integral: f64,
    /// Body pose at the end of the period.
    pub pose: BodyPose,
    /// Leg-IK targets clamped onto the workspace during the period (over all legs and steps).
    pub ik_clamps: u64,
    /// The robot fell during the period.
    pub fell: bool,
    /// Why it fell (`None` while it has not).
    #[serde(default)]
    pub fall_cause: Option<FallCause>,
    /// The robot reached the path's end at a period's end without falling in that period (one
    /// outcome per episode: `fell` and `reached_goal` are never both true).
    pub reached_goal: bool,
    /// Arc length of the closest path point (m).
    pub progress: f64,
    /// Simulated time since reset (s).
    pub sim_time: f64,
    /// Physics steps since reset (settling included).
    pub physics_steps: u64,
    /// Worst joint-anchor separation seen so far in the episode (m).
    pub max_joint_error: f64,
}

/// The result of one [`Episode::step`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepResult {
    /// Observation at the end of the period.
    pub observation: Observation,
    /// Line-integral increment over the period.
    pub reward: f64,
    /// Fallen or goal reached.
    pub terminated: bool,
    /// Diagnostics and reward terms.
    pub info: StepInfo,
}

/// Whole-episode figures (what `hexcpg rollout --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSummary {
    /// Planar displacement of the body from its start (m).
    pub distance_m: f64,
    /// Final planar pose.
    pub final_pose: PlanarPose,
    /// Arc length walked (sampled once per control period) over time (m/s).
    pub mean_speed_mps: f64,
    /// Total yaw change over time (rad/s).
    pub yaw_rate_radps: f64,
    /// Total yaw change over arc length (1/m).
    pub realized_curvature: f64,
    /// The line integral (the paper's fitness) so far.
    pub fitness: f64,
    /// The robot fell.
    pub fell: bool,
    /// Why it fell (`None` while it has not).
    #[serde(default)]
    pub fall_cause: Option<FallCause>,
    /// The robot reached the path's end at a period's end without falling in that period (one
    /// outcome per episode: `fell` and `reached_goal` are never both true).
    pub reached_goal: bool,
    /// Simulated time of the stepped periods (settling excluded, s).
    pub sim_seconds: f64,
    /// Physics steps of the stepped periods (settling excluded).
    pub physics_steps: u64,
    /// Worst joint-anchor separation (mm).
    pub max_joint_error_mm: f64,
    /// IK clamps over the episode.
    pub ik_clamps: u64,
    /// Mean cross-track error sampled at every control period (m).
    pub mean_cross_track_m: f64,
}

/// What ended an episode as a fall.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FallCause {
    /// The body tilted beyond [`EpisodeConfig::fall_tilt_deg`].
    Tilt,
    /// The body (not a leg) touched the ground or an obstacle.
    BodyContact,
    /// The simulation blew up: the body's state turned non-finite or left the sane region
    /// ([`SANE_XY_M`], [`SANE_Z_M`], [`SANE_SPEED`], [`SANE_SPIN`]), or a joint tore apart
    /// ([`SANE_JOINT_ERROR_M`], checked where the joint error is sampled). The body is put back
    /// at its last sane pose, at rest, so that the observation and the summary stay finite.
    Physics,
}

impl FallCause {
    /// The name used in JSON and in Python's `info["fall_cause"]`: `tilt`, `body_contact` or
    /// `physics`.
    pub fn as_str(&self) -> &'static str {
        match self {
            FallCause::Tilt => "tilt",
            FallCause::BodyContact => "body_contact",
            FallCause::Physics => "physics",
        }
    }
}

/// `{x, y, yaw}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanarPose {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// yaw (rad).
    pub yaw: f64,
}

/// Wall time (s) an episode's steps spent in each part, once [`Episode::enable_profiling`]
/// is on (`hexcpg bench`'s profile). Resets and their settling are not counted.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StepProfile {
    /// The CPG and the leg IK with the motor targets, every physics step.
    pub cpg_ik_s: f64,
    /// rapier's steps.
    pub physics_s: f64,
    /// The observations' height-map ray casts.
    pub sensing_s: f64,
    /// All of the steps: the parts above and the rest (reward, fall checks, joint error,
    /// the rest of the observation).
    pub total_s: f64,
}

/// The least rate (Hz) at which the worst joint anchor error is sampled: every physics step
/// whose index is a multiple of [`joint_error_every`] (and the last of each control period, and
/// a fall's) measures it, instead of an 18-joint scan every step.
pub const JOINT_ERROR_SAMPLE_HZ: f64 = 60.0;

/// The physics steps between two joint-error samples at `rate_hz`: the most that keeps the
/// sample at [`JOINT_ERROR_SAMPLE_HZ`] or above (4 at 240 Hz, 2 at 120 Hz, 1 at 80 Hz), so
/// that the joint-error bound is measured alike at every rate.
pub fn joint_error_every(rate_hz: f64) -> u64 {
    ((rate_hz / JOINT_ERROR_SAMPLE_HZ).floor() as u64).max(1)
}

/// Largest `|x|`, `|y|` (m) of a sane body position: the arena and the paths lie within 200 m,
/// and with this bound every distance the observation holds stays below [`crate::OBS_BOUND`].
pub const SANE_XY_M: f32 = 700.0;
/// Range of a sane body height `z` (m).
pub const SANE_Z_M: (f32, f32) = (-10.0, 50.0);
/// Largest sane body speed (m/s): the robot walks at about 0.1 m/s.
pub const SANE_SPEED: f32 = 50.0;
/// Largest sane body angular speed (rad/s).
pub const SANE_SPIN: f32 = 200.0;
/// Largest sane joint anchor error (m): half a femur; the simulation's worst in a walk over
/// boxes is a few millimetres, so beyond this a joint has torn apart (or a link's state is
/// no longer finite).
pub const SANE_JOINT_ERROR_M: f64 = 0.10;

/// Whether a body's state is finite and inside the sane region (the `SANE_*` constants).
fn body_state_sane(rb: &RigidBody) -> bool {
    let t = rb.translation();
    let q = rb.rotation();
    // Every comparison is false for NaN, so the bounds also reject a non-finite position or
    // velocity; only the rotation needs its own check.
    t.x.abs() <= SANE_XY_M
        && t.y.abs() <= SANE_XY_M
        && (SANE_Z_M.0..=SANE_Z_M.1).contains(&t.z)
        && rb.linvel().length() <= SANE_SPEED
        && rb.angvel().length() <= SANE_SPIN
        && (q.w + q.x + q.y + q.z).is_finite()
}

/// One running episode.
pub struct Episode {
    config: EpisodeConfig,
    seed: u64,
    world: PhysicsWorld,
    robot: Hexapod,
    terrain: Terrain,
    cpg: Cpg,
    params: CpgParams,
    path: Polyline,
    field: Option<CurvatureField>,
    tracker: PathTracker,
    dt: f64,
    settle_steps: u64,
    physics_steps: u64,
    periods: u64,
    fitness: f64,
    prev_xy: V2,
    prev_yaw: f64,
    yaw_change: f64,
    arc_length: f64,
    last_sample_xy: V2,
    start_xy: V2,
    fell: bool,
    fall_cause: Option<FallCause>,
    reached_goal: bool,
    max_joint_error: f64,
    /// [`joint_error_every`] of the episode's rate.
    joint_error_every: u64,
    ik_clamps: u64,
    cross_track_sum: f64,
    trajectory: Vec<[f64; 4]>,
    last_yaw_rate: f64,
    start_phase: f64,
    profile: Option<StepProfile>,
    /// The body's pose after the last physics step whose state was sane: where a blow-up
    /// ([`FallCause::Physics`]) puts the body back.
    last_sane_pose: Pose,
    /// Frames being recorded ([`Episode::record_frames`]); `None` (the default) records none.
    recorder: Option<FrameRecorder>,
}

/// Blend of two parameter sets for the parameter ramp ([`EpisodeConfig::param_ramp_seconds`]):
/// `a`, `b`, `h` linearly, the phase offsets `k` along the shorter arc (wrapped into
/// `[0, 2 pi)`); `alpha >= 1` gives `to` exactly, `alpha <= 0` gives `from`.
pub fn blend_params(from: &CpgParams, to: &CpgParams, alpha: f64) -> CpgParams {
    if alpha >= 1.0 {
        return *to;
    }
    if alpha <= 0.0 {
        return *from;
    }
    let lerp = |x: f64, y: f64| x + alpha * (y - x);
    CpgParams {
        a: std::array::from_fn(|i| lerp(from.a[i], to.a[i])),
        b: std::array::from_fn(|i| lerp(from.b[i], to.b[i])),
        k: std::array::from_fn(|i| {
            crate::params::wrap_2pi(from.k[i] + alpha * wrap_pi(to.k[i] - from.k[i]))
        }),
        h: lerp(from.h, to.h),
    }
}

/// The CPG's start phase for a seed when [`EpisodeConfig::random_start_phase`] is on: uniform
/// in `[0, 2 pi)` from a ChaCha8 stream of the seed (independent of the terrain's stream).
pub fn start_phase_for_seed(seed: u64) -> f64 {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7374_6172_745f_7068);
    rng.random_range(0.0..2.0 * std::f64::consts::PI)
}

fn quat_to_rpy(q: &Rotation) -> (f64, f64, f64) {
    let (w, x, y, z) = (q.w as f64, q.x as f64, q.y as f64, q.z as f64);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    (roll, pitch, yaw)
}

impl Episode {
    /// Starts an episode: validates the configuration, generates the terrain for `seed`, builds
    /// the robot standing at the origin heading `+x`, lets it settle, and returns the first
    /// observation.
    pub fn reset(seed: u64, config: &EpisodeConfig) -> Result<(Episode, Observation), ConfigError> {
        let path = config.validated_path()?;
        Ok(Episode::start(seed, config, path))
    }

    /// [`Episode::reset`] of a configuration already validated, given the task's path that
    /// [`EpisodeConfig::validated_path`] returned for it.
    pub(crate) fn start(
        seed: u64,
        config: &EpisodeConfig,
        path: Polyline,
    ) -> (Episode, Observation) {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        let ip = &mut world.integration_parameters;
        ip.dt = (1.0 / config.physics.rate_hz) as Real;
        ip.num_solver_iterations = config.physics.solver_iterations;
        ip.num_internal_pgs_iterations = config.physics.pgs_iterations;
        ip.num_internal_stabilization_iterations = config.physics.stabilization_iterations;
        ip.max_ccd_substeps = usize::from(config.physics.ccd);
        ip.warmstart_joints = config.physics.warmstart_joints;
        ip.joint_row_reuse_angle = config.physics.joint_row_reuse_deg.to_radians() as Real;
        let field = match &config.task {
            TaskConfig::Curvature { c } => Some(CurvatureField {
                c: *c,
                k_e: config.k_e,
            }),
            TaskConfig::Path { .. } => None,
        };
        let terrain = Terrain::generate(&config.terrain, seed, &path);
        terrain.insert(&mut world.bodies, &mut world.colliders);
        let g = &config.geometry;
        let z0 = g.stand_height + g.foot_radius + SPAWN_CLEARANCE_M;
        let robot = Hexapod::build(
            g,
            &config.robot,
            config.physics.joints,
            z0,
            &mut world.bodies,
            &mut world.colliders,
            &mut world.impulse_joints,
            &mut world.multibody_joints,
        );
        let params = Gait::Tripod.default_params().expand();
        let start_phase = if config.random_start_phase {
            start_phase_for_seed(seed)
        } else {
            0.0
        };
        let cpg = Cpg::new_locked(config.cpg, &params, start_phase);
        let dt = 1.0 / config.physics.rate_hz;
        let spawn_pose = *world.bodies[robot.body].position();
        let mut ep = Episode {
            config: config.clone(),
            seed,
            world,
            robot,
            terrain,
            cpg,
            params,
            path,
            field,
            tracker: PathTracker { s: 0.0 },
            dt,
            settle_steps: 0,
            physics_steps: 0,
            periods: 0,
            fitness: 0.0,
            prev_xy: V2::zeros(),
            prev_yaw: 0.0,
            yaw_change: 0.0,
            arc_length: 0.0,
            last_sample_xy: V2::zeros(),
            start_xy: V2::zeros(),
            fell: false,
            fall_cause: None,
            reached_goal: false,
            max_joint_error: 0.0,
            joint_error_every: joint_error_every(config.physics.rate_hz),
            ik_clamps: 0,
            cross_track_sum: 0.0,
            trajectory: Vec::new(),
            last_yaw_rate: 0.0,
            start_phase,
            profile: None,
            last_sane_pose: spawn_pose,
            recorder: None,
        };
        // Settle holding the feet where the (tripod, phase 0) CPG puts them, so that the first
        // step starts without a jump; IK clamps while settling are not counted.
        let settle = (config.settle_seconds / dt).round() as u64;
        ep.command_joints();
        ep.ik_clamps = 0;
        for _ in 0..settle {
            ep.world.step();
            if !ep.check_physics() {
                break;
            }
        }
        ep.settle_steps = settle;
        let pose = ep.body_pose();
        ep.start_xy = V2::new(pose.x, pose.y);
        ep.prev_xy = ep.start_xy;
        ep.last_sample_xy = ep.start_xy;
        ep.prev_yaw = pose.yaw;
        ep.trajectory.push([0.0, pose.x, pose.y, pose.yaw]);
        let obs = ep.observe();
        (ep, obs)
    }

    /// The configuration.
    pub fn config(&self) -> &EpisodeConfig {
        &self.config
    }

    /// The seed this episode was reset with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The generated terrain.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }

    /// The desired path (for a curvature task, the arc of curvature `c`).
    pub fn path(&self) -> &Polyline {
        &self.path
    }

    /// `[t, x, y, yaw]` of the body at reset and at the end of every control period.
    pub fn trajectory(&self) -> &[[f64; 4]] {
        &self.trajectory
    }

    /// Fallen or goal reached.
    pub fn is_terminated(&self) -> bool {
        self.fell || self.reached_goal
    }

    /// The CPG parameters in force.
    pub fn params(&self) -> &CpgParams {
        &self.params
    }

    /// The CPG state.
    pub fn cpg(&self) -> &Cpg {
        &self.cpg
    }

    /// Current body pose.
    pub fn body_pose(&self) -> BodyPose {
        let rb = &self.world.bodies[self.robot.body];
        let t = rb.translation();
        let (roll, pitch, yaw) = quat_to_rpy(rb.rotation());
        BodyPose {
            x: t.x as f64,
            y: t.y as f64,
            z: t.z as f64,
            roll,
            pitch,
            yaw,
        }
    }

    /// The robot now, read from the rapier bodies: body pose, both ends of every link, which
    /// feet touch the terrain (what a rendered frame shows).
    pub fn snapshot(&self) -> RobotSnapshot {
        let bodies = &self.world.bodies;
        let rb = &bodies[self.robot.body];
        let t = rb.translation();
        let q = rb.rotation();
        let links = std::array::from_fn(|i| {
            std::array::from_fn(|k| {
                let pose = bodies[self.robot.links[i][k]].position();
                self.robot.link_ends[i][k].map(|e| {
                    let w = pose * e;
                    [w.x, w.y, w.z]
                })
            })
        });
        let stance = std::array::from_fn(|i| {
            self.world
                .narrow_phase
                .contact_pairs_with(self.robot.feet[i])
                .any(|c| c.has_any_active_contact())
        });
        RobotSnapshot {
            time: self.sim_time(),
            body_translation: [t.x, t.y, t.z],
            body_rotation: [q.x, q.y, q.z, q.w],
            links,
            stance,
            fell: self.fell,
        }
    }

    /// Starts recording a [`RobotSnapshot`] every `1 / fps` s of simulated time while the
    /// episode steps (the first one now), replacing any frames not yet taken. `fps` in
    /// `(0, 1000]`; the error names `render_fps`.
    pub fn record_frames(&mut self, fps: f64) -> Result<(), ConfigError> {
        check_fps(fps)?;
        let interval = 1.0 / fps;
        let per_period = (self.config.control_period * fps).ceil() as usize + 1;
        let mut frames = Vec::with_capacity(per_period.max(2));
        frames.push(self.snapshot());
        self.recorder = Some(FrameRecorder {
            interval,
            next: self.sim_time() + interval,
            frames,
        });
        Ok(())
    }

    /// Stops recording frames (those not yet taken are dropped).
    pub fn stop_recording(&mut self) {
        self.recorder = None;
    }

    /// The frames recorded since the last call (empty when not recording), oldest first.
    pub fn take_frames(&mut self) -> Vec<RobotSnapshot> {
        match &mut self.recorder {
            Some(r) => {
                let cap = r.frames.capacity();
                std::mem::replace(&mut r.frames, Vec::with_capacity(cap))
            }
            None => Vec::new(),
        }
    }

    /// Simulated time of the stepped periods (s).
    pub fn sim_time(&self) -> f64 {
        self.physics_steps as f64 * self.dt
    }

    /// Holds `params` for one control period. Invalid parameters are an error and leave the
    /// episode unchanged; stepping a terminated episode is an error.
    pub fn step(&mut self, params: &CpgParams) -> Result<StepResult, ConfigError> {
        params.validate()?;
        if self.is_terminated() {
            return Err(ConfigError::invalid(
                "step",
                "the episode has terminated; reset it first",
            ));
        }
        Ok(self.advance(params))
    }

    /// [`Episode::step`] with parameters already validated, on an episode not terminated.
    pub(crate) fn advance(&mut self, params: &CpgParams) -> StepResult {
        let t0 = self.profile.map(|_| Instant::now());
        let (reward, info) = self.advance_blind(params);
        let t1 = self.profile.map(|_| Instant::now());
        let terrain = self.terrain_features();
        if let (Some(p), Some(t1)) = (&mut self.profile, t1) {
            p.sensing_s += t1.elapsed().as_secs_f64();
        }
        let observation = self.observation(terrain);
        if let (Some(p), Some(t0)) = (&mut self.profile, t0) {
            p.total_s += t0.elapsed().as_secs_f64();
        }
        StepResult {
            observation,
            reward,
            terminated: self.is_terminated(),
            info,
        }
    }

    /// [`Episode::advance`] without the observation (no sensing): the period's reward and
    /// diagnostics, for callers that observe nothing ([`rollout`]).
    fn advance_blind(&mut self, params: &CpgParams) -> (f64, StepInfo) {
        let ramp = self.config.param_ramp_seconds > 0.0;
        if self.periods == 0 && !ramp {
            // Start the oscillators phase-locked on the first parameters' cycles (the feet jump
            // to them). With a ramp the network instead continues from the settled tripod and
            // the ramp blends from the tripod's parameters into the first ones.
            self.cpg = Cpg::new_locked(self.config.cpg, params, self.start_phase);
        }
        // The parameter ramp blends from the parameters in force (the settled tripod's before
        // the first step).
        let from = self.params;
        let ramp_steps = if ramp {
            ((self.config.param_ramp_seconds / self.dt).round() as usize).max(1)
        } else {
            0
        };
        self.params = *params;
        let fitness_before = self.fitness;
        let clamps_before = self.ik_clamps;
        let n = self.config.steps_per_period();
        let yaw_before = self.yaw_change;
        let t_before = self.sim_time();
        for j in 0..n {
            if j < ramp_steps {
                self.params = blend_params(&from, params, (j + 1) as f64 / ramp_steps as f64);
            }
            self.physics_step(j + 1 == n);
            if self.fell {
                break;
            }
        }
        self.periods += 1;
        let pose = self.body_pose();
        let xy = V2::new(pose.x, pose.y);
        self.arc_length += (xy - self.last_sample_xy).norm();
        self.last_sample_xy = xy;
        let elapsed = (self.sim_time() - t_before).max(self.dt);
        self.last_yaw_rate = (self.yaw_change - yaw_before) / elapsed;
        self.trajectory
            .push([self.sim_time(), pose.x, pose.y, pose.yaw]);
        let proj = self.tracker.update(&self.path, xy);
        self.cross_track_sum += proj.signed_distance.abs();
        // One outcome per episode (design.md section 5): the goal is checked at the period's
        // end, and a period in which the robot fell ends as a fall, even where its body came
        // down within the goal radius.
        if self.field.is_none() && !self.fell {
            let end_near = (xy - self.path.end()).norm() <= self.config.goal_radius;
            if end_near && self.tracker.s >= self.path.length() - 1.0 {
                self.reached_goal = true;
            }
        }
        let reward = self.fitness - fitness_before;
        let info = StepInfo {
            reward_line_integral: reward,
            pose,
            ik_clamps: self.ik_clamps - clamps_before,
            fell: self.fell,
            fall_cause: self.fall_cause,
            reached_goal: self.reached_goal,
            progress: self.tracker.s,
            sim_time: self.sim_time(),
            physics_steps: self.settle_steps + self.physics_steps,
            max_joint_error: self.max_joint_error,
        };
        (reward, info)
    }

    /// Hands the CPG's current foot targets to the robot (IK and motors).
    fn command_joints(&mut self) {
        self.ik_clamps += self.robot.apply_foot_targets(
            &self.cpg.foot_offsets(&self.params),
            &mut self.world.impulse_joints,
            &mut self.world.multibody_joints,
        );
    }

    fn physics_step(&mut self, last_of_period: bool) {
        let t0 = self.profile.map(|_| Instant::now());
        self.cpg.step(&self.params, self.dt);
        self.command_joints();
        let t1 = self.profile.map(|_| Instant::now());
        self.world.step();
        if let (Some(p), Some(t0), Some(t1)) = (&mut self.profile, t0, t1) {
            p.cpg_ik_s += (t1 - t0).as_secs_f64();
            p.physics_s += t1.elapsed().as_secs_f64();
        }
        self.physics_steps += 1;
        let sane = self.check_physics();
        self.record_frame_if_due();
        if !sane {
            return;
        }

        let rb = &self.world.bodies[self.robot.body];
        let t = rb.translation();
        let rot = *rb.rotation();
        let xy = V2::new(t.x as f64, t.y as f64);
        let dir = match &self.field {
            Some(f) => f.direction(self.prev_xy),
            None => {
                let proj = self.tracker.update(&self.path, self.prev_xy);
                self.path.direction(&proj, self.config.k_e)
            }
        };
        self.fitness += dir.dot(&(xy - self.prev_xy));
        self.prev_xy = xy;
        let (_, _, yaw) = quat_to_rpy(&rot);
        self.yaw_change += wrap_pi(yaw - self.prev_yaw);
        self.prev_yaw = yaw;
        // Tilt: angle between the body's z axis and the world's.
        let (qx, qy) = (rot.x as f64, rot.y as f64);
        let cos_tilt = 1.0 - 2.0 * (qx * qx + qy * qy);
        let body_down = self.config.body_contact_falls
            && self
                .world
                .narrow_phase
                .contact_pairs_with(self.robot.body_collider)
                .any(|c| c.has_any_active_contact());
        let tilted = cos_tilt < self.config.fall_tilt_deg.to_radians().cos();
        if (tilted || body_down) && !self.fell {
            self.fell = true;
            self.fall_cause = Some(if tilted {
                FallCause::Tilt
            } else {
                FallCause::BodyContact
            });
        }
        if self.physics_steps.is_multiple_of(self.joint_error_every) || last_of_period || self.fell
        {
            let err = self.robot.max_joint_error(&self.world.bodies);
            // A joint torn apart (or a link whose state turned non-finite: NaN fails `<=`).
            if !(err <= SANE_JOINT_ERROR_M) {
                self.physics_fault();
                return;
            }
            if err > self.max_joint_error {
                self.max_joint_error = err;
            }
        }
    }

    /// Takes a snapshot if frames are being recorded and the next one is due.
    fn record_frame_if_due(&mut self) {
        let due = match &self.recorder {
            Some(r) => self.sim_time() + 1e-9 >= r.next,
            None => false,
        };
        if due {
            let snap = self.snapshot();
            if let Some(r) = &mut self.recorder {
                r.frames.push(snap);
                r.next += r.interval;
            }
        }
    }

    /// After a physics step: whether the body's state is sane ([`body_state_sane`]). If not,
    /// the episode falls with [`FallCause::Physics`] and the body is put back at its last sane
    /// pose with zero velocity, so that everything read from it afterwards stays finite.
    fn check_physics(&mut self) -> bool {
        let body = self.robot.body;
        if body_state_sane(&self.world.bodies[body]) {
            self.last_sane_pose = *self.world.bodies[body].position();
            return true;
        }
        self.physics_fault();
        false
    }

    /// The simulation blew up: the episode falls with [`FallCause::Physics`] and the body goes
    /// back to its last sane pose, at rest.
    fn physics_fault(&mut self) {
        let rb = &mut self.world.bodies[self.robot.body];
        rb.set_position(self.last_sane_pose, false);
        rb.set_linvel(Vector::ZERO, false);
        rb.set_angvel(Vector::ZERO, false);
        if !self.fell {
            self.fell = true;
            self.fall_cause = Some(FallCause::Physics);
        }
    }

    /// The terrain seen from the body now: the roughness `E` (the ray casts of the height
    /// map's cells within the roughness radius, [`HeightMap::roughness_at`]) and the obstacle
    /// ahead `H` ([`HeightMap::obstacle_ahead_at`]).
    fn terrain_features(&self) -> (f64, f64) {
        let p = self.body_pose();
        let scene = RayScene::of(&self.world);
        let hm = &self.config.heightmap;
        (
            HeightMap::roughness_at(hm, [p.x, p.y], scene),
            HeightMap::obstacle_ahead_at(hm, [p.x, p.y], p.yaw, scene),
        )
    }

    /// Builds the observation (roughness and the obstacle ahead from the height map, Pure
    /// Pursuit, body state, phases).
    pub fn observe(&self) -> Observation {
        self.observation(self.terrain_features())
    }

    /// The observation, given the roughness `E` and the obstacle ahead `H` measured now.
    fn observation(&self, (roughness, obstacle_ahead): (f64, f64)) -> Observation {
        let rb = &self.world.bodies[self.robot.body];
        let pose = self.body_pose();
        let xy = V2::new(pose.x, pose.y);
        let proj = self.tracker.project(&self.path, xy);
        let pp = self
            .path
            .pure_pursuit(xy, pose.yaw, proj.s, self.config.lookahead);
        let curvature_cmd = match &self.field {
            Some(f) => f.c,
            None => pp.curvature,
        };
        let v = rb.linvel();
        let vb = rb.rotation().inverse() * v;
        Observation {
            curvature_cmd,
            roughness,
            obstacle_ahead,
            model: self.config.robot.features(),
            roll: pose.roll,
            pitch: pose.pitch,
            yaw_rate: rb.angvel().z as f64,
            velocity_body: [vb.x as f64, vb.y as f64, vb.z as f64],
            height: pose.z,
            cross_track: proj.signed_distance,
            heading_error: heading_error(proj.tangent, pose.yaw),
            lookahead_body: pp.goal_body,
            phases: self.cpg.phases(&self.params),
        }
    }

    /// Whole-episode figures so far.
    pub fn summary(&self) -> EpisodeSummary {
        let pose = self.body_pose();
        let t = self.sim_time().max(1e-12);
        EpisodeSummary {
            distance_m: (V2::new(pose.x, pose.y) - self.start_xy).norm(),
            final_pose: PlanarPose {
                x: pose.x,
                y: pose.y,
                yaw: pose.yaw,
            },
            mean_speed_mps: self.arc_length / t,
            yaw_rate_radps: self.yaw_change / t,
            realized_curvature: if self.arc_length > 1e-6 {
                self.yaw_change / self.arc_length
            } else {
                0.0
            },
            fitness: self.fitness,
            fell: self.fell,
            fall_cause: self.fall_cause,
            reached_goal: self.reached_goal,
            sim_seconds: self.sim_time(),
            physics_steps: self.physics_steps,
            max_joint_error_mm: self.max_joint_error * 1000.0,
            ik_clamps: self.ik_clamps,
            mean_cross_track_m: if self.periods > 0 {
                self.cross_track_sum / self.periods as f64
            } else {
                0.0
            },
        }
    }

    /// The yaw rate over the last control period (rad/s).
    pub fn last_yaw_rate(&self) -> f64 {
        self.last_yaw_rate
    }

    /// Starts timing the parts of every later step ([`Episode::profile`]), at the cost of a
    /// few clock reads per physics step.
    pub fn enable_profiling(&mut self) {
        self.profile = Some(StepProfile::default());
    }

    /// The time spent so far in each part of the steps since [`Episode::enable_profiling`].
    pub fn profile(&self) -> Option<StepProfile> {
        self.profile
    }
}

/// Runs one episode with fixed parameters for `seconds` of simulated time (or until it
/// terminates) and returns the episode (its [`Episode::summary`] holds the figures).
pub fn rollout(
    seed: u64,
    config: &EpisodeConfig,
    params: &CpgParams,
    seconds: f64,
) -> Result<Episode, ConfigError> {
    params.validate()?;
    ConfigError::check_range("seconds", seconds, 0.0, 1e5)?;
    let (mut ep, _) = Episode::reset(seed, config)?;
    let periods = (seconds / config.control_period).round() as usize;
    for _ in 0..periods {
        ep.advance_blind(params);
        if ep.is_terminated() {
            break;
        }
    }
    Ok(ep)
}

#[cfg(test)]
mod physics_fault_tests {
    use super::*;

    fn tripod() -> CpgParams {
        Gait::Tripod.default_params().expand()
    }

    /// A body whose state turns non-finite (or is flung out of the sane region) ends the
    /// episode as a `physics` fall with finite observations, reward and summary.
    #[test]
    fn a_blown_up_body_is_a_physics_fall_with_finite_values() {
        for (label, vel) in [
            ("NaN velocity", Vector::new(f32::NAN, 0.0, 0.0)),
            ("1 km/s", Vector::new(1000.0, 0.0, 0.0)),
        ] {
            let (mut ep, _) = Episode::reset(3, &EpisodeConfig::default()).unwrap();
            ep.step(&tripod()).unwrap();
            let before = ep.body_pose();
            let body = ep.robot.body;
            ep.world.bodies[body].set_linvel(vel, true);
            let r = ep.step(&tripod()).unwrap();
            let rb = &ep.world.bodies[body];
            assert!(
                r.terminated,
                "{label}: {:?} {:?} {:?}",
                rb.translation(),
                rb.linvel(),
                r.info
            );
            assert_eq!(r.info.fall_cause, Some(FallCause::Physics), "{label}");
            assert!(r.reward.is_finite(), "{label}: reward {}", r.reward);
            let obs = r.observation.to_vec();
            assert!(obs.iter().all(|x| x.is_finite()), "{label}: {obs:?}");
            let after = ep.body_pose();
            assert!(
                (after.x - before.x).abs() < 0.05,
                "{label}: body put back near {before:?}, got {after:?}"
            );
            let s = ep.summary();
            assert!(s.distance_m.is_finite() && s.fitness.is_finite(), "{label}");
            assert_eq!(s.fall_cause, Some(FallCause::Physics));
            assert!(ep.step(&tripod()).is_err(), "{label}: terminated");
        }
    }

    /// An ordinary walk never trips the check.
    #[test]
    fn a_walk_is_never_a_physics_fall() {
        let ep = rollout(0, &EpisodeConfig::default(), &tripod(), 10.0).unwrap();
        assert_eq!(ep.summary().fall_cause, None);
    }
}
