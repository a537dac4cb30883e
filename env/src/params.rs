//! CPG parameter vectors: the 18-parameter form (the environment's action) and the paper's
//! 9-parameter PGM form, with the one expansion 9 -> 18 and the left/right mirror.
//!
//! Symbols follow the paper (docs/design.md section 2): `a` step-length semi-axis, `b` step-height
//! semi-axis, `k` phase offsets between consecutive legs, `h` body height (the cycle centre lies
//! `h` below the hip plane). Leg order everywhere: `0 RF, 1 RM, 2 RH, 3 LH, 4 LM, 5 LF`.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;

/// Number of legs.
pub const NUM_LEGS: usize = 6;
/// Length of the full CPG parameter vector (the environment's action).
pub const NUM_CPG_PARAMS: usize = 18;
/// Length of the PGM parameter vector.
pub const NUM_PGM_PARAMS: usize = 9;

/// Range of the step-length semi-axes `a` (m).
pub const A_RANGE: (f64, f64) = (0.01, 0.15);
/// Range of the step-height semi-axes `b` (m).
pub const B_RANGE: (f64, f64) = (0.01, 0.12);
/// Range of the phase offsets `k` (rad). The upper end is exclusive in meaning (`2 pi == 0`),
/// but accepted so that affine maps from `[-1, 1]` can reach it.
pub const K_RANGE: (f64, f64) = (0.0, 2.0 * PI);
/// Range of the body height `h` (m).
pub const H_RANGE: (f64, f64) = (0.12, 0.30);

/// Names of the 18 CPG parameters in vector order.
pub const CPG_PARAM_NAMES: [&str; NUM_CPG_PARAMS] = [
    "a0", "a1", "a2", "a3", "a4", "a5", "b0", "b1", "b2", "b3", "b4", "b5", "k1", "k2", "k3", "k4",
    "k5", "h",
];

/// Names of the 9 PGM parameters in vector order.
pub const PGM_PARAM_NAMES: [&str; NUM_PGM_PARAMS] =
    ["a1", "a2", "b", "h", "k1", "k2", "k3", "k4", "k5"];

/// Lower and upper bound of each of the 18 CPG parameters, in vector order.
pub fn cpg_bounds() -> [(f64, f64); NUM_CPG_PARAMS] {
    let mut out = [(0.0, 0.0); NUM_CPG_PARAMS];
    for (i, o) in out.iter_mut().enumerate() {
        *o = match i {
            0..=5 => A_RANGE,
            6..=11 => B_RANGE,
            12..=16 => K_RANGE,
            _ => H_RANGE,
        };
    }
    out
}

/// Lower and upper bound of each of the 9 PGM parameters, in vector order.
pub fn pgm_bounds() -> [(f64, f64); NUM_PGM_PARAMS] {
    [
        A_RANGE, A_RANGE, B_RANGE, H_RANGE, K_RANGE, K_RANGE, K_RANGE, K_RANGE, K_RANGE,
    ]
}

/// The 18 CPG parameters: per-leg step length `a_i` and step height `b_i`, the five phase
/// offsets `k_1..k_5` (`k_m` = desired phase of leg `m` minus that of leg `m-1`), and the body
/// height `h`. Vector order: `a0..a5, b0..b5, k1..k5, h`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CpgParams {
    /// Step-length semi-axis `a_i` of each leg (m), range [`A_RANGE`].
    pub a: [f64; NUM_LEGS],
    /// Step-height semi-axis `b_i` of each leg (m), range [`B_RANGE`].
    pub b: [f64; NUM_LEGS],
    /// Phase offsets `k_1..k_5` (rad), range [`K_RANGE`].
    pub k: [f64; 5],
    /// Body height `h` (m), range [`H_RANGE`].
    pub h: f64,
}

/// The paper's 9 PGM parameters: `a1` step length of the right legs, `a2` of the left legs,
/// `b` one step height for all legs, `h` body height, `k1..k5` phase offsets.
/// Turning comes from `a1 != a2` (`a1 > a2` turns left).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PgmParams {
    /// Step length of the right legs (RF, RM, RH), m.
    pub a1: f64,
    /// Step length of the left legs (LH, LM, LF), m.
    pub a2: f64,
    /// Step height of every leg, m.
    pub b: f64,
    /// Body height, m.
    pub h: f64,
    /// Phase offsets `k1..k5`, rad.
    pub k: [f64; 5],
}

/// A named gait: a phase-offset pattern `k`.
///
/// A leg whose desired phase `Phi` is larger reaches lift-off earlier, so the swing order in time
/// is by decreasing `Phi`. The CPG's duty factor is fixed at 0.5 (the lower half of the cycle is
/// stance), so three legs are on the ground at any time; six evenly spaced phases then keep the
/// robot up only if the legs alternate sides in swing order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Gait {
    /// Tripod: {RF, RH, LM} and {RM, LH, LF} in anti-phase, `k = (pi, pi, pi, pi, pi)`.
    Tripod,
    /// Ripple: on each side a back-to-front wave 120 deg apart, the two sides in anti-phase
    /// (swing order RH, LF, RM, LH, RF, LM, 60 deg apart):
    /// `k = (2pi/3, 2pi/3, pi, 4pi/3, 4pi/3)`.
    Ripple,
    /// Wave: one leg at a time, back to front, alternating sides (swing order RH, LH, RM, LM,
    /// RF, LF, 60 deg apart): `k = (2pi/3, 2pi/3, 5pi/3, 4pi/3, 4pi/3)`. (The ring pattern
    /// `k = pi/3` of docs/design.md puts the three right legs in stance together while the left ones
    /// swing, and the robot falls over: measured, so it is not used.)
    Wave,
}

impl Gait {
    /// The phase offsets `k1..k5` of this gait.
    pub fn k(self) -> [f64; 5] {
        const T: f64 = 2.0 * PI / 3.0;
        match self {
            Gait::Tripod => [PI; 5],
            Gait::Ripple => [T, T, PI, 2.0 * T, 2.0 * T],
            Gait::Wave => [T, T, 5.0 * PI / 3.0, 2.0 * T, 2.0 * T],
        }
    }

    /// Parses `tripod`, `ripple` or `wave`.
    pub fn parse(name: &str) -> Result<Gait, ConfigError> {
        match name {
            "tripod" => Ok(Gait::Tripod),
            "ripple" => Ok(Gait::Ripple),
            "wave" => Ok(Gait::Wave),
            other => Err(ConfigError::invalid(
                "gait",
                format!("unknown gait {other:?}; allowed: tripod, ripple, wave"),
            )),
        }
    }

    /// The default straight-walking PGM parameters of this gait: `a = 0.08`, `b = 0.06`,
    /// `h = 0.20` (the prototype's tripod of docs/design.md section 1a).
    pub fn default_params(self) -> PgmParams {
        PgmParams {
            a1: 0.08,
            a2: 0.08,
            b: 0.06,
            h: 0.20,
            k: self.k(),
        }
    }
}

/// Checks `values[i]` against `bounds[i]` in order; the first one out of range is an error
/// named `names[i]`. Allocates only on that error, so that a step's check costs no allocation.
fn check_all<const N: usize>(
    names: &[&str; N],
    values: [f64; N],
    bounds: [(f64, f64); N],
) -> Result<(), ConfigError> {
    for ((name, v), (lo, hi)) in names.iter().zip(values).zip(bounds) {
        ConfigError::check_range(name, v, lo, hi)?;
    }
    Ok(())
}

/// Wraps an angle into `[0, 2 pi)`.
pub fn wrap_2pi(x: f64) -> f64 {
    let y = x.rem_euclid(2.0 * PI);
    if y >= 2.0 * PI {
        0.0
    } else {
        y
    }
}

impl CpgParams {
    /// Builds from a vector in the order `a0..a5, b0..b5, k1..k5, h`, validating every entry.
    pub fn from_slice(v: &[f64]) -> Result<CpgParams, ConfigError> {
        if v.len() != NUM_CPG_PARAMS {
            return Err(ConfigError::invalid(
                "cpg",
                format!("expected {NUM_CPG_PARAMS} values, got {}", v.len()),
            ));
        }
        let mut p = CpgParams {
            a: [0.0; 6],
            b: [0.0; 6],
            k: [0.0; 5],
            h: v[17],
        };
        p.a.copy_from_slice(&v[0..6]);
        p.b.copy_from_slice(&v[6..12]);
        p.k.copy_from_slice(&v[12..17]);
        p.validate()?;
        Ok(p)
    }

    /// The vector form, order `a0..a5, b0..b5, k1..k5, h`.
    pub fn to_vec(&self) -> Vec<f64> {
        self.to_array().to_vec()
    }

    /// The vector form as an array (no allocation), order `a0..a5, b0..b5, k1..k5, h`.
    pub fn to_array(&self) -> [f64; NUM_CPG_PARAMS] {
        let mut v = [0.0; NUM_CPG_PARAMS];
        v[0..6].copy_from_slice(&self.a);
        v[6..12].copy_from_slice(&self.b);
        v[12..17].copy_from_slice(&self.k);
        v[17] = self.h;
        v
    }

    /// Checks every parameter against its range, in vector order; the error names the
    /// parameter as in [`CPG_PARAM_NAMES`] (`a3 = 0.2 is out of range: ...`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_all(&CPG_PARAM_NAMES, self.to_array(), cpg_bounds())
    }

    /// Absolute desired phase of each leg relative to leg 0: `Phi_0 = 0`,
    /// `Phi_m = Phi_(m-1) + k_m`.
    pub fn leg_phase_offsets(&self) -> [f64; NUM_LEGS] {
        let mut phi = [0.0; NUM_LEGS];
        for m in 1..NUM_LEGS {
            phi[m] = phi[m - 1] + self.k[m - 1];
        }
        phi
    }
}

impl PgmParams {
    /// Builds from a vector in the order `a1, a2, b, h, k1..k5`, validating every entry.
    pub fn from_slice(v: &[f64]) -> Result<PgmParams, ConfigError> {
        if v.len() != NUM_PGM_PARAMS {
            return Err(ConfigError::invalid(
                "pgm",
                format!("expected {NUM_PGM_PARAMS} values, got {}", v.len()),
            ));
        }
        let p = PgmParams {
            a1: v[0],
            a2: v[1],
            b: v[2],
            h: v[3],
            k: [v[4], v[5], v[6], v[7], v[8]],
        };
        p.validate()?;
        Ok(p)
    }

    /// The vector form, order `a1, a2, b, h, k1..k5`.
    pub fn to_vec(&self) -> Vec<f64> {
        self.to_array().to_vec()
    }

    /// The vector form as an array (no allocation), order `a1, a2, b, h, k1..k5`.
    pub fn to_array(&self) -> [f64; NUM_PGM_PARAMS] {
        let k = self.k;
        [
            self.a1, self.a2, self.b, self.h, k[0], k[1], k[2], k[3], k[4],
        ]
    }

    /// Checks every parameter against its range, in vector order; the error names the
    /// parameter as in [`PGM_PARAM_NAMES`] (`b = 0.5 is out of range: ...`).
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_all(&PGM_PARAM_NAMES, self.to_array(), pgm_bounds())
    }

    /// The expansion 9 -> 18: right legs (0 RF, 1 RM, 2 RH) get `a1`, left legs (3 LH, 4 LM,
    /// 5 LF) get `a2`; every leg gets `b`; `k` and `h` are copied. The only place this mapping
    /// is defined.
    pub fn expand(&self) -> CpgParams {
        CpgParams {
            a: [self.a1, self.a1, self.a1, self.a2, self.a2, self.a2],
            b: [self.b; NUM_LEGS],
            k: self.k,
            h: self.h,
        }
    }

    /// Left/right mirror image: the gait that walks the mirrored path (curvature `-c`).
    ///
    /// Mirroring maps leg `m` to leg `5 - m` (RF<->LF, RM<->LM, RH<->LH), so `a1` and `a2`
    /// swap and the phase offsets become `k'_m = -k_(6-m)` (wrapped into `[0, 2 pi)`).
    /// The tripod (`k = pi`) is its own mirror.
    pub fn mirror(&self) -> PgmParams {
        let k = self.k;
        PgmParams {
            a1: self.a2,
            a2: self.a1,
            b: self.b,
            h: self.h,
            k: [
                wrap_2pi(-k[4]),
                wrap_2pi(-k[3]),
                wrap_2pi(-k[2]),
                wrap_2pi(-k[1]),
                wrap_2pi(-k[0]),
            ],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expansion_maps_sides_and_copies_shared_values() {
        let p = PgmParams {
            a1: 0.1,
            a2: 0.05,
            b: 0.07,
            h: 0.22,
            k: [1.0, 2.0, 3.0, 4.0, 5.0],
        };
        let c = p.expand();
        assert_eq!(c.a, [0.1, 0.1, 0.1, 0.05, 0.05, 0.05]);
        assert_eq!(c.b, [0.07; 6]);
        assert_eq!(c.k, p.k);
        assert_eq!(c.h, 0.22);
        let v = c.to_vec();
        assert_eq!(v.len(), 18);
        assert_eq!(CpgParams::from_slice(&v).unwrap(), c);
        assert_eq!(PgmParams::from_slice(&p.to_vec()).unwrap(), p);
    }

    #[test]
    fn mirror_is_an_involution_and_tripod_is_symmetric() {
        let p = PgmParams {
            a1: 0.1,
            a2: 0.05,
            b: 0.07,
            h: 0.22,
            k: [1.0, 2.0, 3.0, 4.0, 5.0],
        };
        let m = p.mirror();
        assert_eq!((m.a1, m.a2), (0.05, 0.1));
        let mm = m.mirror();
        for i in 0..5 {
            assert!((mm.k[i] - p.k[i]).abs() < 1e-12);
        }
        let t = Gait::Tripod.default_params();
        let tm = t.mirror();
        for i in 0..5 {
            assert!((tm.k[i] - PI).abs() < 1e-12);
        }
    }

    #[test]
    fn out_of_range_values_name_the_field() {
        let mut p = Gait::Tripod.default_params();
        p.b = 0.5;
        let e = p.validate().unwrap_err();
        assert!(e.to_string().contains("b = 0.5"), "{e}");
        p.b = f64::NAN;
        assert!(matches!(
            p.validate().unwrap_err(),
            ConfigError::NotFinite { .. }
        ));
        let e = CpgParams::from_slice(&[0.05; 17]).unwrap_err();
        assert!(e.to_string().contains("expected 18"), "{e}");
        let mut v = Gait::Tripod.default_params().expand().to_vec();
        v[3] = 0.2;
        let e = CpgParams::from_slice(&v).unwrap_err();
        assert!(e.to_string().starts_with("a3 = 0.2"), "{e}");
    }

    #[test]
    fn leg_phase_offsets_accumulate_k() {
        // Wave: swing order RH, LH, RM, LM, RF, LF means Phi = 300, 240, 180, 120, 60, 0 deg
        // for RH, LH, RM, LM, RF, LF.
        let c = Gait::Wave.default_params().expand();
        let phi = c.leg_phase_offsets();
        let deg = [60.0, 180.0, 300.0, 240.0, 120.0, 0.0]; // leg order RF, RM, RH, LH, LM, LF
        for m in 0..6 {
            let want = (deg[m] - 60.0_f64).to_radians();
            assert!((wrap_2pi(phi[m]) - wrap_2pi(want)).abs() < 1e-9, "leg {m}");
        }
    }
}

/// Maps an action in `[-1, 1]^18` affinely onto the physical ranges of the 18 CPG parameters
/// (`-1` = lower bound, `+1` = upper bound; `k` spans `[0, 2 pi]`). Finite values outside
/// `[-1, 1]` are clipped; a wrong length or a NaN/infinite entry is an error naming the index.
pub fn action_to_cpg(action: &[f64]) -> Result<CpgParams, ConfigError> {
    if action.len() != NUM_CPG_PARAMS {
        return Err(ConfigError::invalid(
            "action",
            format!(
                "expected shape ({NUM_CPG_PARAMS},), got {} values",
                action.len()
            ),
        ));
    }
    let bounds = cpg_bounds();
    let mut v = [0.0; NUM_CPG_PARAMS];
    for i in 0..NUM_CPG_PARAMS {
        let a = action[i];
        if !a.is_finite() {
            return Err(ConfigError::NotFinite {
                field: format!("action[{i}] ({})", CPG_PARAM_NAMES[i]),
                value: a,
            });
        }
        let (lo, hi) = bounds[i];
        v[i] = lo + (a.clamp(-1.0, 1.0) + 1.0) * 0.5 * (hi - lo);
    }
    CpgParams::from_slice(&v)
}

/// The inverse of [`action_to_cpg`]: physical parameters to an action in `[-1, 1]^18`.
pub fn cpg_to_action(p: &CpgParams) -> [f64; NUM_CPG_PARAMS] {
    let bounds = cpg_bounds();
    let v = p.to_array();
    std::array::from_fn(|i| {
        let (lo, hi) = bounds[i];
        (2.0 * (v[i] - lo) / (hi - lo) - 1.0).clamp(-1.0, 1.0)
    })
}

#[cfg(test)]
mod action_tests {
    use super::*;

    #[test]
    fn action_map_round_trips_and_hits_the_bounds() {
        let p = Gait::Ripple.default_params().expand();
        let a = cpg_to_action(&p);
        let q = action_to_cpg(&a).unwrap();
        for (x, y) in p.to_vec().iter().zip(q.to_vec()) {
            assert!((x - y).abs() < 1e-12);
        }
        let lo = action_to_cpg(&[-1.0; 18]).unwrap();
        assert_eq!(lo.a[0], A_RANGE.0);
        assert_eq!(lo.h, H_RANGE.0);
        let hi = action_to_cpg(&[5.0; 18]).unwrap();
        assert_eq!(hi.b[3], B_RANGE.1);
        let mut bad = [0.0; 18];
        bad[4] = f64::NAN;
        assert!(action_to_cpg(&bad)
            .unwrap_err()
            .to_string()
            .contains("action[4]"));
        assert!(action_to_cpg(&[0.0; 3])
            .unwrap_err()
            .to_string()
            .contains("shape"));
    }
}
