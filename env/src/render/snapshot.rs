//! What a frame shows of the robot: its body and link poses read from rapier at one instant.

use crate::params::NUM_LEGS;

/// The robot's state at one instant, as read from the rapier bodies (not replayed from the
/// CPG): the body's pose, both ends of every link and which feet touch the terrain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSnapshot {
    /// Simulated time of the episode (s, from the end of the settling).
    pub time: f64,
    /// Body centre, world frame (m).
    pub body_translation: [f32; 3],
    /// Body orientation, unit quaternion `[x, y, z, w]`.
    pub body_rotation: [f32; 4],
    /// Both ends of every link in the world frame (m), leg order, `[coxa, femur, tibia]` per
    /// leg: hip to femur joint, femur joint to knee, knee to foot centre.
    pub links: [[[[f32; 3]; 2]; 3]; NUM_LEGS],
    /// Whether each foot is in contact with the terrain (stance), leg order.
    pub stance: [bool; NUM_LEGS],
    /// Whether the episode had fallen by this instant.
    pub fell: bool,
}

impl RobotSnapshot {
    /// The body's heading (rad): the yaw of its `x` axis.
    pub fn yaw(&self) -> f32 {
        let [x, y, z, w] = self.body_rotation;
        (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
    }

    /// Rotates a body-frame vector into the world frame.
    pub fn rotate(&self, v: [f32; 3]) -> [f32; 3] {
        let [qx, qy, qz, qw] = self.body_rotation;
        // v + 2 w (q x v) + 2 q x (q x v)
        let (ux, uy, uz) = (qx, qy, qz);
        let c1 = [
            uy * v[2] - uz * v[1],
            uz * v[0] - ux * v[2],
            ux * v[1] - uy * v[0],
        ];
        let c2 = [
            uy * c1[2] - uz * c1[1],
            uz * c1[0] - ux * c1[2],
            ux * c1[1] - uy * c1[0],
        ];
        [
            v[0] + 2.0 * (qw * c1[0] + c2[0]),
            v[1] + 2.0 * (qw * c1[1] + c2[1]),
            v[2] + 2.0 * (qw * c1[2] + c2[2]),
        ]
    }
}

/// Snapshots taken at a fixed rate of simulated time while an episode runs
/// ([`crate::Episode::record_frames`]).
#[derive(Debug, Clone)]
pub(crate) struct FrameRecorder {
    /// Seconds of simulated time between frames.
    pub interval: f64,
    /// Simulated time of the next frame (s).
    pub next: f64,
    /// Frames not yet taken.
    pub frames: Vec<RobotSnapshot>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotation_and_yaw_of_a_quarter_turn() {
        let h = std::f32::consts::FRAC_1_SQRT_2;
        let s = RobotSnapshot {
            time: 0.0,
            body_translation: [0.0; 3],
            body_rotation: [0.0, 0.0, h, h],
            links: [[[[0.0; 3]; 2]; 3]; NUM_LEGS],
            stance: [false; NUM_LEGS],
            fell: false,
        };
        let v = s.rotate([1.0, 0.0, 0.0]);
        assert!((v[0]).abs() < 1e-6 && (v[1] - 1.0).abs() < 1e-6, "{v:?}");
        assert!((s.yaw() - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    }
}
