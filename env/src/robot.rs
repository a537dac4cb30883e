//! The hexapod in rapier3d: geometry, robot model `M`, construction, foot targets to motor
//! targets (leg IK), and state.
//!
//! Frames: world `z` up; the robot starts at the origin heading `+x` (`y` to its left).
//! Leg order `0 RF, 1 RM, 2 RH, 3 LH, 4 LM, 5 LF`. Every link is built at the standing pose with
//! the body's orientation, so that joint angle 0 *is* the standing pose (needed by multibody
//! joints, which re-place links from angle 0); the motors are commanded the IK angle minus the
//! standing angle.
//!
//! Settings that make the fast impulse-joint robot walk well (docs/design.md section 1a): extra
//! rotational inertia on every link (a stand-in for servo armature), colliders on the feet, the
//! body and the tibias, in a group that meets only the terrain (the tibias only its obstacles),
//! force-based position motors, no sleeping, solver passes instead of a smaller time step.

use std::f64::consts::FRAC_PI_2;

use rapier3d::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::ik::LegLengths;
use crate::params::NUM_LEGS;

/// Collision group of the robot's colliders (feet, body and leg links).
pub const ROBOT_GROUP: Group = Group::GROUP_1;
/// Collision group of the terrain's obstacles (the boxes).
pub const OBSTACLE_GROUP: Group = Group::GROUP_2;
/// Collision group of the terrain's ground plane.
pub const GROUND_GROUP: Group = Group::GROUP_4;
/// All of the terrain: what the feet, the body and the sensor rays meet.
pub const TERRAIN_GROUP: Group = OBSTACLE_GROUP.union(GROUND_GROUP);
/// Collision group used by sensor rays (they see only the terrain).
pub const SENSOR_GROUP: Group = Group::GROUP_3;

/// Physical description of the robot (docs/design.md section 1). Defaults: body 0.50 x 0.30 x 0.08 m,
/// 8 kg; coxa 0.08, femur 0.20, tibia 0.28 m; 0.3 kg per link plus 0.03 kg m^2 of rotor inertia;
/// foot sphere r = 0.02 m, friction 1.0; position motors kp 300 N m/rad, kd 3, max 30 N m;
/// capsules of r = 0.015 m along the tibias meet the terrain too.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotGeometry {
    /// Body box size (x, y, z), m.
    pub body_size: [f64; 3],
    /// Body mass, kg.
    pub body_mass: f64,
    /// Hip positions `(x, y)` in the body frame, in leg order; hips lie at the body centre height.
    pub hips: [[f64; 2]; NUM_LEGS],
    /// Link lengths of every leg (before the model's leg scale).
    pub leg: LegLengths,
    /// Mass of each link, kg.
    pub link_mass: f64,
    /// Extra rotational inertia on every link, kg m^2 (servo armature stand-in).
    pub link_inertia: f64,
    /// Foot sphere radius, m.
    pub foot_radius: f64,
    /// Foot friction coefficient.
    pub foot_friction: f64,
    /// Horizontal distance from the hip (coxa axis) to the neutral foot, m.
    pub neutral_reach: f64,
    /// Body height `h` of the standing pose the robot is built in, m.
    pub stand_height: f64,
    /// Motor stiffness, N m/rad.
    pub kp: f64,
    /// Motor damping, N m s/rad.
    pub kd: f64,
    /// Motor torque limit, N m.
    pub max_torque: f64,
    /// Which leg links, besides the feet, collide with the terrain (never with each other or
    /// the body).
    pub leg_colliders: LegColliders,
    /// Radius of the leg links' capsule colliders, m.
    pub link_radius: f64,
}

/// Which leg links get colliders that meet the terrain (the feet always do).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LegColliders {
    /// Only the foot spheres: a shin passes through the side of a box.
    Feet,
    /// The feet and a capsule along each tibia (from the knee to 0.05 m above the foot).
    Tibias,
    /// The feet, the tibias' capsules and a capsule along each femur.
    Legs,
}

/// The tibia capsule stops this far (m) from the foot's centre along the tibia, so that on
/// flat ground it stays beyond rapier's contact prediction distance while the foot stands.
const TIBIA_CAPSULE_GAP: f64 = 0.05;

/// The least fraction of its motor damping a degraded leg keeps (its stiffness and torque scale
/// with the strength alone): without damping a weak motor's joint oscillates.
const MIN_DAMPING_FRACTION: f64 = 0.05;

impl Default for RobotGeometry {
    fn default() -> Self {
        RobotGeometry {
            body_size: [0.50, 0.30, 0.08],
            body_mass: 8.0,
            hips: [
                [0.20, -0.15],
                [0.0, -0.15],
                [-0.20, -0.15],
                [-0.20, 0.15],
                [0.0, 0.15],
                [0.20, 0.15],
            ],
            leg: LegLengths {
                coxa: 0.08,
                femur: 0.20,
                tibia: 0.28,
            },
            link_mass: 0.3,
            link_inertia: 0.03,
            foot_radius: 0.02,
            foot_friction: 1.0,
            neutral_reach: 0.16,
            stand_height: 0.20,
            kp: 300.0,
            kd: 3.0,
            max_torque: 30.0,
            leg_colliders: LegColliders::Tibias,
            link_radius: 0.015,
        }
    }
}

impl RobotGeometry {
    /// Validates the geometry; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (i, s) in self.body_size.iter().enumerate() {
            ConfigError::check_range(&format!("robot.geometry.body_size[{i}]"), *s, 0.01, 2.0)?;
        }
        ConfigError::check_range("robot.geometry.body_mass", self.body_mass, 0.1, 100.0)?;
        ConfigError::check_range("robot.geometry.leg.coxa", self.leg.coxa, 0.0, 0.5)?;
        ConfigError::check_range("robot.geometry.leg.femur", self.leg.femur, 0.02, 1.0)?;
        ConfigError::check_range("robot.geometry.leg.tibia", self.leg.tibia, 0.02, 1.0)?;
        ConfigError::check_range("robot.geometry.link_mass", self.link_mass, 0.01, 10.0)?;
        ConfigError::check_range("robot.geometry.link_inertia", self.link_inertia, 0.0, 1.0)?;
        ConfigError::check_range("robot.geometry.foot_radius", self.foot_radius, 0.005, 0.1)?;
        ConfigError::check_range("robot.geometry.foot_friction", self.foot_friction, 0.0, 5.0)?;
        ConfigError::check_range("robot.geometry.neutral_reach", self.neutral_reach, 0.0, 1.0)?;
        ConfigError::check_range("robot.geometry.stand_height", self.stand_height, 0.05, 1.0)?;
        ConfigError::check_range("robot.geometry.kp", self.kp, 1.0, 1e5)?;
        ConfigError::check_range("robot.geometry.kd", self.kd, 0.0, 1e4)?;
        ConfigError::check_range("robot.geometry.max_torque", self.max_torque, 0.1, 1e4)?;
        ConfigError::check_range("robot.geometry.link_radius", self.link_radius, 0.001, 0.05)
    }

    /// Yaw of leg `i`'s outward direction: `-pi/2` for the right legs, `+pi/2` for the left.
    pub fn leg_yaw(i: usize) -> f64 {
        if i < 3 {
            -FRAC_PI_2
        } else {
            FRAC_PI_2
        }
    }
}

/// The robot model `M` that the PGM conditions on (docs/design.md section 1): a leg-length scale and
/// optionally one degraded leg whose motors are weak (a fraction of stiffness and torque) or
/// locked at the standing pose.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotModel {
    /// Scale of every leg length (coxa, femur, tibia and neutral reach), in `[0.8, 1.25]`.
    pub leg_scale: f64,
    /// Index of the degraded leg (leg order), if any.
    pub degraded_leg: Option<usize>,
    /// Fraction of stiffness and torque that the degraded leg keeps, in `[0, 1]`.
    pub degraded_strength: f64,
    /// If true, the degraded leg's joints hold the standing pose instead of following the CPG.
    pub degraded_locked: bool,
}

/// Names of the robot model presets ([`RobotModel::preset`]).
pub const ROBOT_PRESETS: [&str; 2] = ["standard", "weak-leg"];

impl Default for RobotModel {
    fn default() -> Self {
        RobotModel::standard()
    }
}

impl RobotModel {
    /// The standard robot: unit leg scale, no degraded leg.
    pub fn standard() -> RobotModel {
        RobotModel {
            leg_scale: 1.0,
            degraded_leg: None,
            degraded_strength: 1.0,
            degraded_locked: false,
        }
    }

    /// The degraded robot of the `weak-leg` preset: the right middle leg (RM) at 30 % strength.
    pub fn weak_leg() -> RobotModel {
        RobotModel {
            leg_scale: 1.0,
            degraded_leg: Some(1),
            degraded_strength: 0.3,
            degraded_locked: false,
        }
    }

    /// Looks up a named preset: `standard` or `weak-leg`.
    pub fn preset(name: &str) -> Result<RobotModel, ConfigError> {
        match name {
            "standard" => Ok(RobotModel::standard()),
            "weak-leg" => Ok(RobotModel::weak_leg()),
            other => Err(ConfigError::invalid(
                "robot",
                format!("unknown robot model {other:?}; allowed: standard, weak-leg"),
            )),
        }
    }

    /// A short name: `standard`, `weak-leg` or `custom`.
    pub fn name(&self) -> &'static str {
        if *self == RobotModel::standard() {
            "standard"
        } else if *self == RobotModel::weak_leg() {
            "weak-leg"
        } else {
            "custom"
        }
    }

    /// Validates the model; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::check_range("robot.leg_scale", self.leg_scale, 0.8, 1.25)?;
        if let Some(l) = self.degraded_leg {
            if l >= NUM_LEGS {
                return Err(ConfigError::OutOfRange {
                    field: "robot.degraded_leg".into(),
                    value: l as f64,
                    allowed: "0..=5 (leg order RF, RM, RH, LH, LM, LF)".into(),
                });
            }
        }
        ConfigError::check_range("robot.degraded_strength", self.degraded_strength, 0.0, 1.0)
    }

    /// The numeric features of `M` used as the PGM's input and in observations:
    /// `[leg_scale, (degraded_leg + 1) / 6 (0 when none), degraded strength (1 when none),
    /// locked (0/1)]`.
    pub fn features(&self) -> [f64; 4] {
        match self.degraded_leg {
            None => [self.leg_scale, 0.0, 1.0, 0.0],
            Some(l) => [
                self.leg_scale,
                (l + 1) as f64 / NUM_LEGS as f64,
                self.degraded_strength,
                if self.degraded_locked { 1.0 } else { 0.0 },
            ],
        }
    }
}

/// Which rapier joint formulation connects the links.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// Impulse joints (maximal coordinates): fast, small anchor drift. The default.
    Impulse,
    /// One reduced-coordinate multibody: exact joints, several times slower (the measured
    /// ratio and its commands are in docs/design.md section 1a).
    Multibody,
}

impl JointKind {
    /// Parses `impulse` or `multibody`.
    pub fn parse(s: &str) -> Result<JointKind, ConfigError> {
        match s {
            "impulse" => Ok(JointKind::Impulse),
            "multibody" => Ok(JointKind::Multibody),
            other => Err(ConfigError::invalid(
                "joints",
                format!("unknown joint kind {other:?}; allowed: impulse, multibody"),
            )),
        }
    }
}

/// A joint's two bodies and its anchor in each body's frame.
type JointAnchors = (RigidBodyHandle, RigidBodyHandle, Vector, Vector);

enum JointRef {
    Impulse(ImpulseJointHandle),
    Multibody(MultibodyJointHandle),
}

/// Per-leg data derived from the geometry and model.
#[derive(Debug, Clone, Copy)]
pub struct LegSetup {
    /// Hip position in the body frame (x, y, 0).
    pub hip: [f64; 3],
    /// Outward yaw of the leg.
    pub yaw: f64,
    /// `yaw.sin_cos()`, for the leg IK of every step.
    pub yaw_sin_cos: (f64, f64),
    /// Scaled link lengths.
    pub lengths: LegLengths,
    /// Horizontal neutral foot position relative to the hip (body frame).
    pub neutral: [f64; 2],
    /// Joint angles of the standing pose (angle 0 of the rapier joints).
    pub q_stand: [f64; 3],
    /// Motor stiffness, damping and torque limit of this leg.
    pub motor: [f64; 3],
    /// True if this leg holds its standing pose.
    pub locked: bool,
}

/// The robot inside a rapier world: body handles, joints and per-leg setup.
pub struct Hexapod {
    /// The body's rigid body.
    pub body: RigidBodyHandle,
    /// The body's collider.
    pub body_collider: ColliderHandle,
    /// Foot colliders, leg order.
    pub feet: [ColliderHandle; NUM_LEGS],
    /// All link bodies, `[coxa, femur, tibia]` per leg.
    pub links: [[RigidBodyHandle; 3]; NUM_LEGS],
    /// Per-leg setup.
    pub legs: [LegSetup; NUM_LEGS],
    /// Each link's two ends in the link's own frame, `[coxa, femur, tibia]` per leg: hip to
    /// femur joint, femur joint to knee, knee to foot centre (what the renderer draws).
    pub link_ends: [[[Vector; 2]; 3]; NUM_LEGS],
    joints: Vec<JointRef>,
    /// Each joint's two bodies and its anchor in each body's frame, in joint order: what
    /// [`Hexapod::max_joint_error`] compares, without looking the joints up.
    anchors: Vec<JointAnchors>,
    /// Joint kind in use.
    pub joint_kind: JointKind,
}

fn v3(x: f64, y: f64, z: f64) -> Vector {
    Vector::new(x as Real, y as Real, z as Real)
}

/// `a - c` as a rapier vector: a world point relative to a link's centre (every body has the
/// identity orientation at build time, so this is the point in the link's own frame).
fn offset(a: [f64; 3], c: [f64; 3]) -> Vector {
    v3(a[0] - c[0], a[1] - c[1], a[2] - c[2])
}

/// The point `s` (m) along `dir` from `a`.
fn add(a: [f64; 3], dir: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] + dir[0] * s, a[1] + dir[1] * s, a[2] + dir[2] * s]
}

/// Interaction groups of the body's and the feet's colliders: they meet all of the terrain.
const BODY_AND_FEET_GROUPS: InteractionGroups =
    InteractionGroups::new(ROBOT_GROUP, TERRAIN_GROUP, InteractionTestMode::And);

/// Interaction groups of the leg links' capsules. A leg link reaches the ground plane only after
/// its foot (or with the robot upside down), so the links meet the obstacles alone: no
/// broad-phase pair with the ground.
const LINK_GROUPS: InteractionGroups =
    InteractionGroups::new(ROBOT_GROUP, OBSTACLE_GROUP, InteractionTestMode::And);

/// Inserts the body's rigid body at `(0, 0, z0)` and then its box collider (which carries the
/// body's mass); returns both handles.
fn insert_body(
    geom: &RobotGeometry,
    z0: f64,
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
) -> (RigidBodyHandle, ColliderHandle) {
    let body = bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(v3(0.0, 0.0, z0))
            .can_sleep(false)
            .build(),
    );
    let [sx, sy, sz] = geom.body_size;
    let body_collider = colliders.insert_with_parent(
        ColliderBuilder::cuboid((sx / 2.0) as Real, (sy / 2.0) as Real, (sz / 2.0) as Real)
            .mass(geom.body_mass as Real)
            .friction(0.5)
            .collision_groups(BODY_AND_FEET_GROUPS)
            .build(),
        body,
        bodies,
    );
    (body, body_collider)
}

/// One leg at the standing pose in world coordinates (body centre at `(0, 0, z0)`): its joints,
/// its foot and the centres of its links, m.
struct LegPose {
    /// Hip: the coxa (yaw) joint, at the body centre height.
    hip: [f64; 3],
    /// Femur joint, at the outer end of the coxa.
    femur_joint: [f64; 3],
    /// Knee: the tibia joint, at the outer end of the femur.
    knee: [f64; 3],
    /// Foot centre, at the lower end of the tibia.
    foot: [f64; 3],
    /// Unit direction of the tibia, from the knee to the foot.
    tibia_dir: [f64; 3],
    /// Centres of the coxa, femur and tibia: their bodies' positions.
    centres: [[f64; 3]; 3],
    /// Axis of the femur and knee joints: horizontal, across the leg.
    pitch_axis: [f64; 3],
}

impl LegPose {
    /// The leg at its standing angles `leg.q_stand` (the coxa's yaw is the leg's own yaw).
    fn standing(leg: &LegSetup, z0: f64) -> LegPose {
        let (so, co) = leg.yaw.sin_cos();
        let outward = [co, so, 0.0];
        let [_, q1, q2] = leg.q_stand;
        let l = leg.lengths;
        let hip = [leg.hip[0], leg.hip[1], z0];
        let femur_dir = [outward[0] * q1.cos(), outward[1] * q1.cos(), -q1.sin()];
        let tibia_dir = [
            outward[0] * (q1 + q2).cos(),
            outward[1] * (q1 + q2).cos(),
            -(q1 + q2).sin(),
        ];
        let femur_joint = add(hip, outward, l.coxa);
        let knee = add(femur_joint, femur_dir, l.femur);
        let foot = add(knee, tibia_dir, l.tibia);
        let centres = [
            add(hip, outward, l.coxa / 2.0),
            add(femur_joint, femur_dir, l.femur / 2.0),
            add(knee, tibia_dir, l.tibia / 2.0),
        ];
        LegPose {
            hip,
            femur_joint,
            knee,
            foot,
            tibia_dir,
            centres,
            pitch_axis: [-so, co, 0.0],
        }
    }

    /// Each link's two ends in its own frame, `[coxa, femur, tibia]`: hip to femur joint, femur
    /// joint to knee, knee to foot centre ([`Hexapod::link_ends`]).
    fn link_ends(&self) -> [[Vector; 2]; 3] {
        let ends = [
            (self.hip, self.femur_joint),
            (self.femur_joint, self.knee),
            (self.knee, self.foot),
        ];
        std::array::from_fn(|k| {
            let (c, (a, b)) = (self.centres[k], ends[k]);
            [offset(a, c), offset(b, c)]
        })
    }
}

/// Mass properties of a leg link of length `len` (m): the link mass, with the inertia of a
/// slender rod about its transverse axes plus the rotor inertia `geom.link_inertia` on every axis.
fn link_mass_properties(geom: &RobotGeometry, len: f64) -> MassProperties {
    let inertia = geom.link_inertia as Real;
    let rod = (geom.link_mass * len * len / 12.0) as Real;
    MassProperties::new(
        Vector::ZERO,
        geom.link_mass as Real,
        Vector::new(inertia + rod, inertia + rod, inertia + rod),
    )
}

/// Inserts a leg's coxa, femur and tibia bodies, in that order, at their standing-pose
/// centres; returns their handles.
fn insert_links(
    geom: &RobotGeometry,
    leg: &LegSetup,
    pose: &LegPose,
    bodies: &mut RigidBodySet,
) -> [RigidBodyHandle; 3] {
    let l = leg.lengths;
    let lens = [l.coxa.max(0.02), l.femur, l.tibia];
    let mut links = [RigidBodyHandle::invalid(); 3];
    for k in 0..3 {
        let c = pose.centres[k];
        links[k] = bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(v3(c[0], c[1], c[2]))
                .additional_mass_properties(link_mass_properties(geom, lens[k]))
                .can_sleep(false)
                .build(),
        );
    }
    links
}

/// A massless capsule collider of radius `geom.link_radius` from `a` to `b` on the link
/// centred at `c`, meeting only the obstacles.
fn link_capsule(geom: &RobotGeometry, a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Collider {
    ColliderBuilder::capsule_from_endpoints(offset(a, c), offset(b, c), geom.link_radius as Real)
        .density(0.0)
        .friction(0.5)
        .collision_groups(LINK_GROUPS)
        .build()
}

/// Inserts a leg's colliders on its links (`[coxa, femur, tibia]` handles), in this order: the
/// foot's massless sphere on the tibia; with [`LegColliders::Tibias`] or
/// [`LegColliders::Legs`] a capsule along the tibia from the knee to [`TIBIA_CAPSULE_GAP`]
/// short of the foot's centre; with [`LegColliders::Legs`] a capsule along the femur. Returns
/// the foot's handle.
fn insert_leg_colliders(
    geom: &RobotGeometry,
    pose: &LegPose,
    links: &[RigidBodyHandle; 3],
    bodies: &mut RigidBodySet,
    colliders: &mut ColliderSet,
) -> ColliderHandle {
    let tc = pose.centres[2];
    let foot = colliders.insert_with_parent(
        ColliderBuilder::ball(geom.foot_radius as Real)
            .translation(offset(pose.foot, tc))
            .density(0.0)
            .friction(geom.foot_friction as Real)
            .collision_groups(BODY_AND_FEET_GROUPS)
            .build(),
        links[2],
        bodies,
    );
    if geom.leg_colliders != LegColliders::Feet {
        let shin_end = add(pose.foot, pose.tibia_dir, -TIBIA_CAPSULE_GAP);
        colliders.insert_with_parent(
            link_capsule(geom, pose.knee, shin_end, tc),
            links[2],
            bodies,
        );
    }
    if geom.leg_colliders == LegColliders::Legs {
        colliders.insert_with_parent(
            link_capsule(geom, pose.femur_joint, pose.knee, pose.centres[1]),
            links[1],
            bodies,
        );
    }
    foot
}

/// A leg's three joints with their (parent, child) bodies, in order: body to coxa about the
/// vertical at the hip, coxa to femur and femur to tibia about the pitch axis at the femur
/// joint and the knee. Each is a force-based position motor with the leg's `motor` gains and
/// torque limit, its target 0 (the standing pose), and no contacts between its two bodies.
fn leg_joints(
    leg: &LegSetup,
    pose: &LegPose,
    z0: f64,
    body: RigidBodyHandle,
    links: &[RigidBodyHandle; 3],
) -> [(RigidBodyHandle, RigidBodyHandle, RevoluteJoint); 3] {
    let body_c = [0.0, 0.0, z0];
    let c = pose.centres;
    // (parent's centre, child's centre, joint position), in world coordinates.
    let anchors = [
        (body_c, c[0], pose.hip),
        (c[0], c[1], pose.femur_joint),
        (c[1], c[2], pose.knee),
    ];
    let parents = [body, links[0], links[1]];
    let axes = [[0.0, 0.0, 1.0], pose.pitch_axis, pose.pitch_axis];
    let [kp, kd, max] = leg.motor;
    std::array::from_fn(|k| {
        let (c1, c2, a) = anchors[k];
        let joint = RevoluteJointBuilder::new(v3(axes[k][0], axes[k][1], axes[k][2]))
            .local_anchor1(offset(a, c1))
            .local_anchor2(offset(a, c2))
            .contacts_enabled(false)
            .motor_model(MotorModel::ForceBased)
            .motor_position(0.0, kp as Real, kd as Real)
            .motor_max_force(max as Real)
            .build();
        (parents[k], links[k], joint)
    })
}

/// Inserts a leg's joints ([`leg_joints`]) in order as `joint_kind` joints, appending each
/// one's handle to `refs` and, for impulse joints, its bodies and local anchors to `anchors`
/// (what [`Hexapod::max_joint_error`] compares).
fn insert_leg_joints(
    leg_joints: [(RigidBodyHandle, RigidBodyHandle, RevoluteJoint); 3],
    joint_kind: JointKind,
    impulse_joints: &mut ImpulseJointSet,
    multibody_joints: &mut MultibodyJointSet,
    refs: &mut Vec<JointRef>,
    anchors: &mut Vec<JointAnchors>,
) {
    for (parent, child, joint) in leg_joints {
        if joint_kind == JointKind::Impulse {
            anchors.push((parent, child, joint.local_anchor1(), joint.local_anchor2()));
        }
        refs.push(match joint_kind {
            JointKind::Impulse => {
                JointRef::Impulse(impulse_joints.insert(parent, child, joint, true))
            }
            JointKind::Multibody => JointRef::Multibody(
                multibody_joints
                    .insert(parent, child, joint, true)
                    .expect("a tree of revolute joints is always a valid multibody"),
            ),
        });
    }
}

impl Hexapod {
    /// Computes the per-leg setup for a geometry and model.
    pub fn leg_setups(geom: &RobotGeometry, model: &RobotModel) -> [LegSetup; NUM_LEGS] {
        std::array::from_fn(|i| {
            let s = model.leg_scale;
            let lengths = LegLengths {
                coxa: geom.leg.coxa * s,
                femur: geom.leg.femur * s,
                tibia: geom.leg.tibia * s,
            };
            let yaw = RobotGeometry::leg_yaw(i);
            let reach = geom.neutral_reach * s;
            let neutral = [reach * yaw.cos(), reach * yaw.sin()];
            let q_stand = lengths
                .solve([neutral[0], neutral[1], -geom.stand_height], yaw)
                .q;
            let degraded = model.degraded_leg == Some(i);
            let f = if degraded {
                model.degraded_strength
            } else {
                1.0
            };
            LegSetup {
                hip: [geom.hips[i][0], geom.hips[i][1], 0.0],
                yaw,
                yaw_sin_cos: yaw.sin_cos(),
                lengths,
                neutral,
                q_stand,
                motor: [
                    geom.kp * f,
                    geom.kd * f.max(MIN_DAMPING_FRACTION),
                    geom.max_torque * f,
                ],
                locked: degraded && model.degraded_locked,
            }
        })
    }

    /// Builds the robot standing with its body centre at `(0, 0, z0)` and its motors at the
    /// standing pose.
    ///
    /// Insertion order (rapier's results depend on it): the body and its collider, then leg by
    /// leg its three link bodies, its colliders and its three joints.
    pub fn build(
        geom: &RobotGeometry,
        model: &RobotModel,
        joint_kind: JointKind,
        z0: f64,
        bodies: &mut RigidBodySet,
        colliders: &mut ColliderSet,
        impulse_joints: &mut ImpulseJointSet,
        multibody_joints: &mut MultibodyJointSet,
    ) -> Hexapod {
        let legs = Self::leg_setups(geom, model);
        let (body, body_collider) = insert_body(geom, z0, bodies, colliders);
        let mut joints = Vec::with_capacity(3 * NUM_LEGS);
        let mut anchors = Vec::with_capacity(3 * NUM_LEGS);
        let mut links = [[body; 3]; NUM_LEGS];
        let mut feet = [body_collider; NUM_LEGS];
        let mut link_ends = [[[Vector::ZERO; 2]; 3]; NUM_LEGS];
        for (i, leg) in legs.iter().enumerate() {
            let pose = LegPose::standing(leg, z0);
            link_ends[i] = pose.link_ends();
            links[i] = insert_links(geom, leg, &pose, bodies);
            feet[i] = insert_leg_colliders(geom, &pose, &links[i], bodies, colliders);
            insert_leg_joints(
                leg_joints(leg, &pose, z0, body, &links[i]),
                joint_kind,
                impulse_joints,
                multibody_joints,
                &mut joints,
                &mut anchors,
            );
        }
        Hexapod {
            body,
            body_collider,
            feet,
            links,
            legs,
            link_ends,
            joints,
            anchors,
            joint_kind,
        }
    }

    /// Turns foot targets into motor targets: `offsets[i]` is leg `i`'s foot in its sagittal
    /// plane (forward of the neutral foot, height relative to the hip plane; the CPG's
    /// [`crate::cpg::Cpg::foot_offsets`]), solved by leg IK and sent to the motors through
    /// [`Hexapod::set_joint_targets`]. Returns how many legs' targets IK clamped onto the
    /// workspace.
    pub fn apply_foot_targets(
        &self,
        offsets: &[[f64; 2]; NUM_LEGS],
        impulse_joints: &mut ImpulseJointSet,
        multibody_joints: &mut MultibodyJointSet,
    ) -> u64 {
        let mut clamps = 0;
        let mut q = [[0.0; 3]; NUM_LEGS];
        for (i, leg) in self.legs.iter().enumerate() {
            let off = offsets[i];
            let target = [leg.neutral[0] + off[0], leg.neutral[1], off[1]];
            let sol = leg.lengths.solve_sin_cos(target, leg.yaw_sin_cos);
            if sol.clamped {
                clamps += 1;
            }
            q[i] = sol.q;
        }
        self.set_joint_targets(&q, impulse_joints, multibody_joints);
        clamps
    }

    /// Sets the 18 motor targets: `q[i]` are leg `i`'s IK angles; the motors receive
    /// `q - q_stand`. A locked leg keeps its standing pose.
    pub fn set_joint_targets(
        &self,
        q: &[[f64; 3]; NUM_LEGS],
        impulse_joints: &mut ImpulseJointSet,
        multibody_joints: &mut MultibodyJointSet,
    ) {
        for (i, leg) in self.legs.iter().enumerate() {
            let [kp, kd, _] = leg.motor;
            for k in 0..3 {
                let target = if leg.locked {
                    0.0
                } else {
                    (q[i][k] - leg.q_stand[k]) as Real
                };
                match &self.joints[3 * i + k] {
                    JointRef::Impulse(h) => {
                        // Keeps rapier's cached joint assembly (vendor/rapier3d's patch).
                        impulse_joints.set_motor_position(
                            *h,
                            JointAxis::AngX,
                            target,
                            kp as Real,
                            kd as Real,
                            false,
                        );
                    }
                    JointRef::Multibody(h) => {
                        if let Some((mb, link_id)) = multibody_joints.get_mut(*h) {
                            if let Some(link) = mb.link_mut(link_id) {
                                link.joint.data.set_motor_position(
                                    JointAxis::AngX,
                                    target,
                                    kp as Real,
                                    kd as Real,
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// Worst distance (m) between the two world-space anchors of any joint: how far the joint
    /// constraints have drifted apart (0 for multibody joints).
    pub fn max_joint_error(&self, bodies: &RigidBodySet) -> f64 {
        let mut worst: f64 = 0.0;
        for (b1, b2, l1, l2) in &self.anchors {
            let a1 = bodies[*b1].position() * *l1;
            let a2 = bodies[*b2].position() * *l2;
            worst = worst.max((a1 - a2).length() as f64);
        }
        worst
    }
}
