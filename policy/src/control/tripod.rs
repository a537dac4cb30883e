//! The tripod baseline and the tuned tripod: a fixed tripod gait steered by Pure Pursuit
//! (module doc of [`crate::control`]).

use super::*;

/// The shipped tripod's straight-walking step length `a0` (m): `4 a0 f` = 0.32 m/s at 1 Hz.
pub const SHIPPED_TRIPOD_A0: f64 = 0.08;

/// The base gait of a fixed tripod: the straight-walking step length `a0`, the step height `b`
/// and the body height `h` (m); Pure Pursuit's steering law turns `a0` into `a1`, `a2`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TripodGait {
    /// Straight-walking step length (m), in the range of `a`.
    pub a0: f64,
    /// Step height (m), in the range of `b`.
    pub b: f64,
    /// Body height (m), in the range of `h`.
    pub h: f64,
}

impl TripodGait {
    /// The shipped tripod's: `a0` = [`SHIPPED_TRIPOD_A0`] and the tripod gait's `b`, `h` (0.06,
    /// 0.20 m).
    pub fn shipped() -> TripodGait {
        let p = Gait::Tripod.default_params();
        TripodGait {
            a0: SHIPPED_TRIPOD_A0,
            b: p.b,
            h: p.h,
        }
    }

    /// Each value finite and within its parameter's range; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::check_range("a0", self.a0, A_RANGE.0, A_RANGE.1)?;
        ConfigError::check_range("b", self.b, B_RANGE.0, B_RANGE.1)?;
        ConfigError::check_range("h", self.h, H_RANGE.0, H_RANGE.1)
    }
}

/// The fixed-tripod baseline steered by Pure Pursuit (module doc): `tripod` with the shipped
/// base gait, `tuned-tripod` with a chosen one; the same law either way.
#[derive(Debug, Clone, Copy)]
pub struct TripodController {
    /// The base gait.
    pub gait: TripodGait,
    /// Steering gain `g` (m).
    pub gain: f64,
    name: &'static str,
}

impl Default for TripodController {
    fn default() -> Self {
        TripodController {
            gait: TripodGait::shipped(),
            gain: TRIPOD_STEERING_GAIN,
            name: "tripod",
        }
    }
}

impl TripodController {
    /// The `tuned-tripod` baseline: the tripod's law with the base gait `gait`.
    pub fn tuned(gait: TripodGait) -> Self {
        TripodController {
            gait,
            name: "tuned-tripod",
            ..TripodController::default()
        }
    }

    /// The tripod parameters for a desired curvature `B`.
    pub fn params_for(&self, curvature: f64) -> PgmParams {
        let mut p = Gait::Tripod.default_params();
        let a0 = self.gait.a0;
        p.a1 = (a0 * (1.0 + self.gain * curvature)).clamp(A_RANGE.0, A_RANGE.1);
        p.a2 = (a0 * (1.0 - self.gain * curvature)).clamp(A_RANGE.0, A_RANGE.1);
        p.b = self.gait.b;
        p.h = self.gait.h;
        p
    }
}

impl Controller for TripodController {
    fn name(&self) -> &'static str {
        self.name
    }

    fn reset(&mut self) {}

    fn act_pgm(&mut self, obs: &Observation) -> PgmParams {
        self.params_for(obs.curvature_cmd)
    }
}
