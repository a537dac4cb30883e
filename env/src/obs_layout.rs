//! Where each quantity sits in the flat observation vector ([`Observation::to_vec`], names
//! [`OBS_NAMES`]), and the way back from such a vector to an [`Observation`], so that code
//! holding the vector (a Python policy, a batch) can run the Rust controllers on it.
//!
//! `HexCPG-v0`'s vector has [`OBS_DIM`] entries; `HexCPG-v1`'s ([`Observation::to_vec_v1`])
//! appends the obstacle ahead `H` as entry [`OBS_OBSTACLE_AHEAD`], [`OBS_DIM_V1`] in all.

use std::ops::Range;

use crate::episode::{Observation, OBS_DIM, OBS_NAMES};
use crate::error::ConfigError;
use crate::params::NUM_LEGS;

/// Bound of every observation entry: `|x| <= OBS_BOUND` always holds (the body stays within
/// [`crate::episode::SANE_XY_M`] of the origin and the paths within 200 m, so distances stay
/// below it; a blow-up is caught before it reaches the observation). The Python observation
/// space is `Box(-OBS_BOUND, OBS_BOUND)`.
pub const OBS_BOUND: f32 = 1000.0;

/// Length of `HexCPG-v1`'s vector ([`Observation::to_vec_v1`]): `v0`'s and `H`.
pub const OBS_DIM_V1: usize = OBS_DIM + 1;
/// Index of the obstacle ahead `H` (m) in `HexCPG-v1`'s vector.
pub const OBS_OBSTACLE_AHEAD: usize = OBS_DIM;
/// Name of entry [`OBS_OBSTACLE_AHEAD`] of `HexCPG-v1`'s vector.
pub const OBS_OBSTACLE_AHEAD_NAME: &str = "obstacle_ahead_H";

/// Index of the commanded curvature `B` (1/m).
pub const OBS_CURVATURE: usize = 0;
/// Index of the terrain roughness `E` (m).
pub const OBS_ROUGHNESS: usize = 1;
/// Indices of the robot model features `M` ([`crate::robot::RobotModel::features`]).
pub const OBS_MODEL: Range<usize> = 2..6;
/// Index of the body roll (rad).
pub const OBS_ROLL: usize = 6;
/// Index of the body pitch (rad).
pub const OBS_PITCH: usize = 7;
/// Index of the body yaw rate (rad/s).
pub const OBS_YAW_RATE: usize = 8;
/// Indices of the body velocity in the body frame (m/s).
pub const OBS_VELOCITY: Range<usize> = 9..12;
/// Index of the body height above the ground plane (m).
pub const OBS_HEIGHT: usize = 12;
/// Index of the signed cross-track error (m).
pub const OBS_CROSS_TRACK: usize = 13;
/// Index of the heading error (rad).
pub const OBS_HEADING_ERROR: usize = 14;
/// Indices of the Pure Pursuit look-ahead point in the body frame (m).
pub const OBS_LOOKAHEAD: Range<usize> = 15..17;
/// Indices of the legs' `(cos, sin)` phase pairs, leg order.
pub const OBS_PHASES: Range<usize> = 17..OBS_DIM;

impl Observation {
    /// The flat vector of [`Observation::to_vec`] in float64 (`to_vec` is this rounded to
    /// float32).
    pub fn to_f64_vec(&self) -> Vec<f64> {
        let mut v = vec![0.0; OBS_DIM];
        v[OBS_CURVATURE] = self.curvature_cmd;
        v[OBS_ROUGHNESS] = self.roughness;
        v[OBS_MODEL].copy_from_slice(&self.model);
        v[OBS_ROLL] = self.roll;
        v[OBS_PITCH] = self.pitch;
        v[OBS_YAW_RATE] = self.yaw_rate;
        v[OBS_VELOCITY].copy_from_slice(&self.velocity_body);
        v[OBS_HEIGHT] = self.height;
        v[OBS_CROSS_TRACK] = self.cross_track;
        v[OBS_HEADING_ERROR] = self.heading_error;
        v[OBS_LOOKAHEAD].copy_from_slice(&self.lookahead_body);
        for (l, p) in self.phases.iter().enumerate() {
            v[OBS_PHASES.start + 2 * l] = p.cos();
            v[OBS_PHASES.start + 2 * l + 1] = p.sin();
        }
        v
    }

    /// `HexCPG-v1`'s flat float64 vector: [`Observation::to_f64_vec`] and the obstacle ahead
    /// `H` ([`OBS_DIM_V1`] entries).
    pub fn to_f64_vec_v1(&self) -> Vec<f64> {
        let mut v = self.to_f64_vec();
        v.push(self.obstacle_ahead);
        v
    }

    /// `HexCPG-v1`'s flat float32 vector: [`Observation::to_f64_vec_v1`] rounded.
    pub fn to_vec_v1(&self) -> Vec<f32> {
        self.to_f64_vec_v1().into_iter().map(|x| x as f32).collect()
    }

    /// The observation of a flat vector in the order of [`Observation::to_vec`] (length
    /// [`OBS_DIM`]) or of [`Observation::to_vec_v1`] (length [`OBS_DIM_V1`]), finite entries;
    /// each leg's phase is `atan2(sin, cos)` of its pair. A `v0` vector has no `H`: it reads
    /// as 0 (flat ahead), so a controller that needs `H` checks the vector's length first.
    pub fn from_slice(v: &[f64]) -> Result<Observation, ConfigError> {
        if v.len() != OBS_DIM && v.len() != OBS_DIM_V1 {
            return Err(ConfigError::invalid(
                "observation",
                format!(
                    "expected {OBS_DIM} (HexCPG-v0) or {OBS_DIM_V1} (HexCPG-v1) values, got {}",
                    v.len()
                ),
            ));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(ConfigError::NotFinite {
                field: format!(
                    "observation[{i}] ({})",
                    OBS_NAMES.get(i).copied().unwrap_or(OBS_OBSTACLE_AHEAD_NAME)
                ),
                value: v[i],
            });
        }
        let pair = |r: Range<usize>| [v[r.start], v[r.start + 1]];
        let m = &v[OBS_MODEL];
        let vel = &v[OBS_VELOCITY];
        let ph = &v[OBS_PHASES];
        Ok(Observation {
            curvature_cmd: v[OBS_CURVATURE],
            roughness: v[OBS_ROUGHNESS],
            obstacle_ahead: v.get(OBS_OBSTACLE_AHEAD).copied().unwrap_or(0.0),
            model: [m[0], m[1], m[2], m[3]],
            roll: v[OBS_ROLL],
            pitch: v[OBS_PITCH],
            yaw_rate: v[OBS_YAW_RATE],
            velocity_body: [vel[0], vel[1], vel[2]],
            height: v[OBS_HEIGHT],
            cross_track: v[OBS_CROSS_TRACK],
            heading_error: v[OBS_HEADING_ERROR],
            lookahead_body: pair(OBS_LOOKAHEAD),
            phases: std::array::from_fn(|l| ph[2 * l + 1].atan2(ph[2 * l])),
        })
    }
}

const _: () = assert!(OBS_PHASES.end - OBS_PHASES.start == 2 * NUM_LEGS);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_indices_name_the_entries_of_to_vec_and_from_slice_inverts_it() {
        let o = Observation {
            curvature_cmd: 0.4,
            roughness: 0.02,
            obstacle_ahead: 0.07,
            model: [1.1, 2.0 / 6.0, 0.3, 1.0],
            roll: 0.01,
            pitch: -0.02,
            yaw_rate: 0.3,
            velocity_body: [0.25, -0.01, 0.002],
            height: 0.21,
            cross_track: -0.15,
            heading_error: 0.05,
            lookahead_body: [0.9, 0.2],
            phases: [0.0, 1.0, 2.0, 3.0, -3.0, -1.0],
        };
        let wide = o.to_f64_vec();
        let narrow: Vec<f32> = wide.iter().map(|&x| x as f32).collect();
        assert_eq!(narrow, o.to_vec(), "to_vec is to_f64_vec rounded");
        assert_eq!(
            Observation::from_slice(&wide).unwrap().roughness,
            o.roughness
        );
        let v: Vec<f64> = o.to_vec().iter().map(|&x| x as f64).collect();
        let back = Observation::from_slice(&v).unwrap();
        assert_eq!(back.curvature_cmd, v[OBS_CURVATURE]);
        assert!((back.curvature_cmd - o.curvature_cmd).abs() < 1e-7);
        assert!((back.roughness - o.roughness).abs() < 1e-7);
        assert!((back.cross_track - o.cross_track).abs() < 1e-7);
        assert!((back.height - o.height).abs() < 1e-7);
        for (a, b) in back.phases.iter().zip(o.phases) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
        // Every entry but the phase pairs (recovered through atan2) comes back exactly.
        let again = back.to_vec();
        assert_eq!(again[..OBS_PHASES.start], o.to_vec()[..OBS_PHASES.start]);
        assert_eq!(OBS_NAMES[OBS_CURVATURE], "curvature_cmd");
        assert_eq!(OBS_NAMES[OBS_ROUGHNESS], "roughness_E");
        assert!(OBS_NAMES[OBS_MODEL].iter().all(|n| n.starts_with("M_")));
        assert_eq!(OBS_NAMES[OBS_CROSS_TRACK], "cross_track");
        assert_eq!(OBS_NAMES[OBS_PHASES.start], "cos_phase_0");
        // v1 appends H; v0's vector reads it as 0.
        let v1 = o.to_f64_vec_v1();
        assert_eq!(v1.len(), OBS_DIM_V1);
        assert_eq!(v1[..OBS_DIM], wide[..]);
        assert_eq!(v1[OBS_OBSTACLE_AHEAD], 0.07);
        assert_eq!(Observation::from_slice(&v1).unwrap().obstacle_ahead, 0.07);
        assert_eq!(Observation::from_slice(&wide).unwrap().obstacle_ahead, 0.0);
    }

    #[test]
    fn bad_vectors_name_the_problem() {
        let e = Observation::from_slice(&[0.0; 3]).unwrap_err().to_string();
        assert!(
            e.contains("expected 29 (HexCPG-v0) or 30 (HexCPG-v1) values, got 3"),
            "{e}"
        );
        let mut v = vec![0.0; OBS_DIM];
        v[OBS_ROUGHNESS] = f64::NAN;
        let e = Observation::from_slice(&v).unwrap_err().to_string();
        assert!(e.contains("observation[1] (roughness_E)"), "{e}");
        let mut v = vec![0.0; OBS_DIM_V1];
        v[OBS_OBSTACLE_AHEAD] = f64::INFINITY;
        let e = Observation::from_slice(&v).unwrap_err().to_string();
        assert!(e.contains("observation[29] (obstacle_ahead_H)"), "{e}");
    }
}
