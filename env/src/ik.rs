//! Closed-form leg inverse kinematics (docs/design.md section 3).
//!
//! A leg is a coxa (yaw about the vertical axis at the hip), a femur and a tibia (pitch joints
//! about the horizontal axis perpendicular to the leg). Coordinates are in the body frame
//! relative to the hip, `z` up. The leg's outward direction at coxa angle 0 is
//! `o = (cos psi, sin psi, 0)` and its pitch axis `p = z x o`.
//!
//! Angles: `q0` coxa (positive turns `o` toward `p`, i.e. counter-clockwise seen from above),
//! `q1` femur below the horizontal (positive = down), `q2` tibia relative to the femur
//! (positive = down; the knee points up).

use serde::{Deserialize, Serialize};

/// Link lengths of a leg (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LegLengths {
    /// Coxa length (hip yaw axis to femur joint).
    pub coxa: f64,
    /// Femur length.
    pub femur: f64,
    /// Tibia length (knee to foot centre).
    pub tibia: f64,
}

/// Result of one IK solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSolution {
    /// Joint angles `[q0, q1, q2]` (rad).
    pub q: [f64; 3],
    /// True when the target was outside the workspace and was clamped onto it.
    pub clamped: bool,
}

/// Coxa angles beyond this (rad) are clamped: the leg would swing into its neighbours.
pub const COXA_LIMIT: f64 = 1.3;

impl LegLengths {
    /// Largest femur-joint-to-foot distance used (slightly inside full extension).
    pub fn max_reach(&self) -> f64 {
        (self.femur + self.tibia) * 0.995
    }

    /// Smallest femur-joint-to-foot distance used.
    pub fn min_reach(&self) -> f64 {
        (self.femur - self.tibia).abs() + 0.02
    }

    /// Solves for the joint angles that put the foot at `target` (relative to the hip, body
    /// frame) for a leg whose outward direction has yaw `psi`. Unreachable targets are clamped
    /// onto the workspace (`clamped = true`); the result is never NaN for finite input.
    pub fn solve(&self, target: [f64; 3], psi: f64) -> IkSolution {
        self.solve_sin_cos(target, psi.sin_cos())
    }

    /// [`LegLengths::solve`] given `psi.sin_cos()` (a leg's yaw is fixed: its robot computes
    /// the pair once, not every step).
    pub fn solve_sin_cos(&self, target: [f64; 3], (so, co): (f64, f64)) -> IkSolution {
        let o = [co, so];
        let p = [-so, co];
        let fo = target[0] * o[0] + target[1] * o[1];
        let fp = target[0] * p[0] + target[1] * p[1];
        let mut clamped = false;
        let mut q0 = fp.atan2(fo);
        if q0.abs() > COXA_LIMIT {
            q0 = q0.clamp(-COXA_LIMIT, COXA_LIMIT);
            clamped = true;
        }
        let mut rho = (fo * fo + fp * fp).sqrt() - self.coxa;
        if rho < -1e-9 {
            // Inside the coxa circle: put the foot under the femur joint instead.
            rho = 0.0;
            clamped = true;
        }
        let mut z = target[2];
        let dist = (rho * rho + z * z).sqrt();
        let (lo, hi) = (self.min_reach(), self.max_reach());
        if dist > hi || dist < lo {
            clamped = true;
            let want = dist.clamp(lo, hi);
            if dist < 1e-9 {
                rho = want;
                z = 0.0;
            } else {
                rho *= want / dist;
                z *= want / dist;
            }
        }
        let (l1, l2) = (self.femur, self.tibia);
        let d2 = rho * rho + z * z;
        let c2 = ((d2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)).clamp(-1.0, 1.0);
        let q2 = c2.acos();
        let q1 = (-z).atan2(rho) - (l2 * q2.sin()).atan2(l1 + l2 * q2.cos());
        IkSolution {
            q: [q0, q1, q2],
            clamped,
        }
    }

    /// Forward kinematics: foot position relative to the hip (body frame) for angles `q`.
    pub fn forward(&self, q: [f64; 3], psi: f64) -> [f64; 3] {
        let (l1, l2) = (self.femur, self.tibia);
        let radial = self.coxa + l1 * q[1].cos() + l2 * (q[1] + q[2]).cos();
        let z = -l1 * q[1].sin() - l2 * (q[1] + q[2]).sin();
        let yaw = psi + q[0];
        [radial * yaw.cos(), radial * yaw.sin(), z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    const LEG: LegLengths = LegLengths {
        coxa: 0.08,
        femur: 0.20,
        tibia: 0.28,
    };

    fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
    }

    #[test]
    fn ik_then_fk_returns_target_over_reachable_workspace() {
        let mut checked = 0;
        for psi in [-FRAC_PI_2, FRAC_PI_2, 0.3] {
            for ix in -8..=8 {
                for ir in 0..=10 {
                    for iz in 0..=10 {
                        let fwd = ix as f64 * 0.025; // along the body
                        let out = 0.05 + ir as f64 * 0.03; // outward from the hip
                        let z = -0.05 - iz as f64 * 0.03;
                        // Target expressed in the body frame for this leg direction.
                        let (s, c) = psi.sin_cos();
                        let t = [out * c - fwd * s, out * s + fwd * c, z];
                        let sol = LEG.solve(t, psi);
                        let rho = (out * out + fwd * fwd).sqrt() - LEG.coxa;
                        let d = (rho * rho + z * z).sqrt();
                        let yaw = fwd.atan2(out);
                        let reachable = rho >= 0.0
                            && d >= LEG.min_reach()
                            && d <= LEG.max_reach()
                            && yaw.abs() <= COXA_LIMIT;
                        if reachable {
                            assert!(!sol.clamped, "{t:?} psi {psi} d {d}");
                            let back = LEG.forward(sol.q, psi);
                            assert!(dist(back, t) < 1e-3, "target {t:?} -> {back:?}");
                            assert!(sol.q[2] >= 0.0, "knee up");
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert!(checked > 1000, "only {checked} reachable targets checked");
    }

    #[test]
    fn unreachable_targets_are_clamped_onto_the_workspace() {
        let psi = -FRAC_PI_2;
        for t in [
            [0.0, -1.0, -0.5],
            [0.0, -0.08, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, -0.3, -2.0],
        ] {
            let sol = LEG.solve(t, psi);
            assert!(sol.clamped, "{t:?}");
            assert!(sol.q.iter().all(|q| q.is_finite()));
            let back = LEG.forward(sol.q, psi);
            let rho = (back[0] * back[0] + back[1] * back[1]).sqrt() - LEG.coxa;
            let d = (rho * rho + back[2] * back[2]).sqrt();
            assert!(
                d <= LEG.max_reach() + 1e-9 && d >= LEG.min_reach() - 1e-9,
                "d = {d}"
            );
        }
        // Behind the hip: the coxa limit clamps.
        let sol = LEG.solve([0.3, 0.05, -0.2], psi);
        assert!(sol.clamped && sol.q[0].abs() <= COXA_LIMIT);
    }
}
