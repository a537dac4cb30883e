//! The task-space central pattern generator (docs/design.md section 2).
//!
//! One limit-cycle oscillator per leg. Oscillator `i` has a state `z_i = (x_i, y_i)` in the
//! leg's sagittal plane (`x` forward, `y` up, origin at the hip plane below the neutral foot).
//! Its limit cycle is the super-ellipse
//!
//! ```text
//! H_i(x, y) = |(x - cx_i) / a_i|^d + |(y - cy_i) / b_i|^d = 1,   (cx_i, cy_i) = (0, -h)
//! ```
//!
//! and the dynamics are
//!
//! ```text
//! dz_i/dt = gamma (1 - r_i) l_i n_i + v_i t_i + sum_j lambda [ f_i^-1(R(psi_ij) f_j(z_j)) - z_i ]
//! ```
//!
//! with `r_i = H_i^(1/d)`, `l_i = (a_i + b_i) / 2`, `n_i` the unit normal, `t_i` the unit tangent
//! in the direction of motion, `v_i` the speed that advances the phase uniformly at
//! `2 pi f_gait`, and the coupling over the two ring neighbours of leg `i` in the leg order.
//!
//! **Phase convention.** The phase `theta` increases in the direction of motion: `theta = 0` at
//! the front of the cycle (touch-down, `x = +a`), `pi/2` mid-stance (bottom), `pi` at lift-off
//! (`x = -a`), `3 pi/2` top of the swing. In the normalised plane the phase map is
//! `f(z) = (sgn(u) |u/r|^(d/2), -sgn(w) |w/r|^(d/2))` with `(u, w) = ((x - cx)/a, (y - cy)/b)`;
//! the minus sign on the second component makes the rotation `R(psi)` (counter-clockwise in that
//! plane) advance the phase. `k_m` is then the desired phase of leg `m` minus that of leg `m - 1`.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::error::ConfigError;
use crate::params::{CpgParams, NUM_LEGS};

/// Constants of the oscillator network (not part of the 18 parameters).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CpgConfig {
    /// `gamma`: gain of the attraction onto the limit cycle (1/s). Default 20.
    pub gamma: f64,
    /// `lambda`: phase-coupling gain (1/s). Default 6.
    pub lambda: f64,
    /// `f_gait`: gait frequency, equal for all legs (Hz). Default 1.
    pub f_gait: f64,
    /// `d`: super-ellipse exponent (2 = ellipse). Default 2; a fixed constant.
    pub d: f64,
    /// Which pairs of legs are phase-coupled. Default [`Coupling::All`].
    pub coupling: Coupling,
}

/// Coupling topology of the oscillator network.
///
/// The paper couples each leg to its two neighbours around the body. Measured here, that ring
/// has stable *twisted* states: from a random start a tripod often locks with every neighbour
/// offset by `pi +- pi/3` instead of `pi` (the offsets still close around the ring), and never
/// leaves it. Coupling every pair with the consistent lags `psi_ij = Phi_i - Phi_j` has the
/// intended pattern as its only stable state, so it is the default; `Ring` is kept for the
/// paper's form. The per-pair gain is scaled so that both give each leg the same total gain
/// `2 lambda`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Coupling {
    /// Each leg coupled to its two ring neighbours in the leg order (the paper's form).
    Ring,
    /// Each leg coupled to all five others (default).
    All,
}

impl Coupling {
    fn couples(self, i: usize, j: usize) -> bool {
        match self {
            Coupling::Ring => j == (i + 1) % NUM_LEGS || i == (j + 1) % NUM_LEGS,
            Coupling::All => i != j,
        }
    }

    fn pair_gain(self) -> f64 {
        match self {
            Coupling::Ring => 1.0,
            Coupling::All => 2.0 / (NUM_LEGS as f64 - 1.0),
        }
    }
}

impl Default for CpgConfig {
    fn default() -> Self {
        CpgConfig {
            gamma: 20.0,
            lambda: 6.0,
            f_gait: 1.0,
            d: 2.0,
            coupling: Coupling::All,
        }
    }
}

impl CpgConfig {
    /// Validates the constants; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::check_range("cpg.gamma", self.gamma, 0.0, 200.0)?;
        ConfigError::check_range("cpg.lambda", self.lambda, 0.0, 50.0)?;
        ConfigError::check_range("cpg.f_gait", self.f_gait, 0.1, 5.0)?;
        ConfigError::check_range("cpg.d", self.d, 1.0, 8.0)
    }
}

/// Geometry of one oscillator's limit cycle: semi-axes and centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycle {
    /// Step-length semi-axis `a` (m).
    pub a: f64,
    /// Step-height semi-axis `b` (m).
    pub b: f64,
    /// Centre `cx` (m), 0.
    pub cx: f64,
    /// Centre `cy` (m), `-h`.
    pub cy: f64,
    /// Exponent `d`.
    pub d: f64,
}

impl Cycle {
    /// Normalised coordinates `(u, w) = ((x - cx)/a, (y - cy)/b)`.
    #[inline]
    pub fn normalise(&self, z: [f64; 2]) -> (f64, f64) {
        ((z[0] - self.cx) / self.a, (z[1] - self.cy) / self.b)
    }

    /// `H(z)`; 1 on the limit cycle.
    #[inline]
    pub fn h_value(&self, z: [f64; 2]) -> f64 {
        let (u, w) = self.normalise(z);
        u.abs().powf(self.d) + w.abs().powf(self.d)
    }

    /// Phase map `f(z)` onto the unit circle (see the module doc for the sign convention).
    pub fn phase_map(&self, z: [f64; 2]) -> [f64; 2] {
        let (u, w) = self.normalise(z);
        if self.d == 2.0 {
            let r = (u * u + w * w).sqrt();
            if r < 1e-12 {
                return [1.0, 0.0];
            }
            return [u / r, -w / r];
        }
        let r = (u.abs().powf(self.d) + w.abs().powf(self.d)).powf(1.0 / self.d);
        if r < 1e-12 {
            return [1.0, 0.0];
        }
        let e = self.d / 2.0;
        [
            u.signum() * (u / r).abs().powf(e),
            -w.signum() * (w / r).abs().powf(e),
        ]
    }

    /// Inverse phase map `f^-1(p, q)` onto the cycle `H = 1`.
    pub fn inverse_phase_map(&self, pq: [f64; 2]) -> [f64; 2] {
        if self.d == 2.0 {
            return [self.cx + self.a * pq[0], self.cy - self.b * pq[1]];
        }
        let e = 2.0 / self.d;
        [
            self.cx + self.a * pq[0].signum() * pq[0].abs().powf(e),
            self.cy - self.b * pq[1].signum() * pq[1].abs().powf(e),
        ]
    }

    /// Phase `theta` in `[0, 2 pi)` of a state.
    pub fn phase(&self, z: [f64; 2]) -> f64 {
        let pq = self.phase_map(z);
        pq[1].atan2(pq[0]).rem_euclid(2.0 * PI)
    }

    /// The point of the cycle at phase `theta`.
    pub fn point_at(&self, theta: f64) -> [f64; 2] {
        self.inverse_phase_map([theta.cos(), theta.sin()])
    }

    /// `|dP/dtheta|`, the speed along the cycle per unit phase, at the phase whose unit-circle
    /// point is `pq = (cos theta, sin theta)`.
    fn arc_rate_pq(&self, pq: [f64; 2]) -> f64 {
        if self.d == 2.0 {
            let (c, s) = (pq[0], pq[1]);
            (self.a * self.a * s * s + self.b * self.b * c * c).sqrt()
        } else {
            let theta = pq[1].atan2(pq[0]);
            let eps = 1e-4;
            let p0 = self.point_at(theta - eps);
            let p1 = self.point_at(theta + eps);
            ((p1[0] - p0[0]).powi(2) + (p1[1] - p0[1]).powi(2)).sqrt() / (2.0 * eps)
        }
    }

    /// Unit normal `n = grad H / |grad H|` and the normalised radius `r = H^(1/d)`.
    fn normal_and_radius(&self, z: [f64; 2]) -> ([f64; 2], f64) {
        let (u, w) = self.normalise(z);
        let d = self.d;
        let (gu, gw, r) = if d == 2.0 {
            (2.0 * u / self.a, 2.0 * w / self.b, (u * u + w * w).sqrt())
        } else {
            (
                d * u.signum() * u.abs().powf(d - 1.0) / self.a,
                d * w.signum() * w.abs().powf(d - 1.0) / self.b,
                (u.abs().powf(d) + w.abs().powf(d)).powf(1.0 / d),
            )
        };
        let g = (gu * gu + gw * gw).sqrt();
        if g < 1e-12 {
            ([0.0, 0.0], r)
        } else {
            ([gu / g, gw / g], r)
        }
    }
}

/// The network of six coupled oscillators.
#[derive(Debug, Clone, PartialEq)]
pub struct Cpg {
    /// Oscillator states `z_i = (x_i, y_i)` in metres.
    pub z: [[f64; 2]; NUM_LEGS],
    /// Network constants.
    pub config: CpgConfig,
    /// `sin_cos(phi_i - phi_j)` of the last phase offsets stepped with.
    rotations: RotationCache,
}

/// The coupling rotations `sin_cos(phi_i - phi_j)` of every leg pair for the phase offsets
/// `phi`: they change only with the parameters, so [`Cpg::step`] computes them once per
/// parameter set instead of 30 times a step. A cache, not state: it never makes two networks
/// unequal.
#[derive(Debug, Clone, Copy, Default)]
struct RotationCache(Option<([f64; NUM_LEGS], [[(f64, f64); NUM_LEGS]; NUM_LEGS])>);

impl PartialEq for RotationCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl RotationCache {
    /// Makes the cache hold the rotations for `phi` (computed unless it already does).
    fn update(&mut self, phi: &[f64; NUM_LEGS]) {
        if self.0.as_ref().is_none_or(|(p, _)| p != phi) {
            let sc = std::array::from_fn(|i| std::array::from_fn(|j| (phi[i] - phi[j]).sin_cos()));
            self.0 = Some((*phi, sc));
        }
    }

    /// The rotations of the last [`RotationCache::update`].
    fn table(&self) -> &[[(f64, f64); NUM_LEGS]; NUM_LEGS] {
        &self.0.as_ref().expect("updated before use").1
    }
}

/// Limit on the normalised state `|u|, |w|`: the state is clamped here so it can never diverge.
const STATE_CLAMP: f64 = 3.0;

impl Cpg {
    /// The limit cycle of leg `i` under `params`.
    #[inline]
    pub fn cycle(&self, params: &CpgParams, i: usize) -> Cycle {
        Cycle {
            a: params.a[i],
            b: params.b[i],
            cx: 0.0,
            cy: -params.h,
            d: self.config.d,
        }
    }

    /// A network started on its limit cycles, phase-locked: leg `i` at phase
    /// `theta0 + Phi_i` (`Phi_i` from [`CpgParams::leg_phase_offsets`]).
    pub fn new_locked(config: CpgConfig, params: &CpgParams, theta0: f64) -> Cpg {
        let mut cpg = Cpg {
            z: [[0.0; 2]; NUM_LEGS],
            config,
            rotations: RotationCache::default(),
        };
        let phi = params.leg_phase_offsets();
        for i in 0..NUM_LEGS {
            cpg.z[i] = cpg.cycle(params, i).point_at(theta0 + phi[i]);
        }
        cpg
    }

    /// A network started from arbitrary states (normalised coordinates `uw[i]`, each component
    /// in `[-STATE_CLAMP, STATE_CLAMP]`), e.g. a random start.
    pub fn new_from_normalised(
        config: CpgConfig,
        params: &CpgParams,
        uw: [[f64; 2]; NUM_LEGS],
    ) -> Cpg {
        let mut cpg = Cpg {
            z: [[0.0; 2]; NUM_LEGS],
            config,
            rotations: RotationCache::default(),
        };
        for i in 0..NUM_LEGS {
            let c = cpg.cycle(params, i);
            cpg.z[i] = [c.cx + c.a * uw[i][0], c.cy + c.b * uw[i][1]];
        }
        cpg
    }

    /// Phase of each oscillator.
    pub fn phases(&self, params: &CpgParams) -> [f64; NUM_LEGS] {
        let mut out = [0.0; NUM_LEGS];
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.cycle(params, i).phase(self.z[i]);
        }
        out
    }

    /// Advances the network by `dt` seconds (explicit Euler; the state is then clamped).
    pub fn step(&mut self, params: &CpgParams, dt: f64) {
        let cfg = self.config;
        let omega = 2.0 * PI * cfg.f_gait;
        let lambda_pair = cfg.lambda * cfg.coupling.pair_gain();
        let phi = params.leg_phase_offsets();
        self.rotations.update(&phi);
        let rot = self.rotations.table();
        let cycles: [Cycle; NUM_LEGS] = std::array::from_fn(|i| self.cycle(params, i));
        let maps: [[f64; 2]; NUM_LEGS] = std::array::from_fn(|i| cycles[i].phase_map(self.z[i]));
        let mut dz = [[0.0; 2]; NUM_LEGS];
        for i in 0..NUM_LEGS {
            let c = &cycles[i];
            let z = self.z[i];
            let (n, r) = c.normal_and_radius(z);
            let l = 0.5 * (c.a + c.b);
            // Tangent in the direction of motion: forward (+x) on top, backward in stance.
            let t = [n[1], -n[0]];
            let v = omega * c.arc_rate_pq(maps[i]);
            let mut d = [
                cfg.gamma * (1.0 - r) * l * n[0] + v * t[0],
                cfg.gamma * (1.0 - r) * l * n[1] + v * t[1],
            ];
            for j in 0..NUM_LEGS {
                if !cfg.coupling.couples(i, j) {
                    continue;
                }
                let (s, co) = rot[i][j];
                let pj = maps[j];
                let rot = [co * pj[0] - s * pj[1], s * pj[0] + co * pj[1]];
                let target = c.inverse_phase_map(rot);
                d[0] += lambda_pair * (target[0] - z[0]);
                d[1] += lambda_pair * (target[1] - z[1]);
            }
            dz[i] = d;
        }
        for i in 0..NUM_LEGS {
            let c = &cycles[i];
            let x = self.z[i][0] + dt * dz[i][0];
            let y = self.z[i][1] + dt * dz[i][1];
            self.z[i] = [
                x.clamp(c.cx - STATE_CLAMP * c.a, c.cx + STATE_CLAMP * c.a),
                y.clamp(c.cy - STATE_CLAMP * c.b, c.cy + STATE_CLAMP * c.b),
            ];
        }
    }

    /// Foot offset of leg `i` in its sagittal plane: `(x_i, max(y_i, cy_i))`: forward offset from
    /// the neutral foot and height relative to the hip plane. The lower half of the cycle is
    /// flattened onto the stance line `y = -h`.
    pub fn foot_offset(&self, params: &CpgParams, i: usize) -> [f64; 2] {
        [self.z[i][0], self.z[i][1].max(-params.h)]
    }

    /// [`Cpg::foot_offset`] of every leg, in leg order: the targets the robot's IK follows.
    pub fn foot_offsets(&self, params: &CpgParams) -> [[f64; 2]; NUM_LEGS] {
        std::array::from_fn(|i| self.foot_offset(params, i))
    }
}

/// Wraps an angle into `(-pi, pi]`.
pub fn wrap_pi(x: f64) -> f64 {
    let y = (x + PI).rem_euclid(2.0 * PI) - PI;
    if y <= -PI {
        y + 2.0 * PI
    } else {
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{Gait, PgmParams};
    use rand::{Rng, SeedableRng};

    fn random_cpg(params: &CpgParams, seed: u64) -> Cpg {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let uw =
            std::array::from_fn(|_| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)]);
        Cpg::new_from_normalised(CpgConfig::default(), params, uw)
    }

    fn run(cpg: &mut Cpg, params: &CpgParams, seconds: f64) {
        let dt = 1.0 / 240.0;
        for _ in 0..(seconds / dt).round() as usize {
            cpg.step(params, dt);
        }
    }

    fn max_phase_error(cpg: &Cpg, params: &CpgParams) -> f64 {
        let th = cpg.phases(params);
        (1..NUM_LEGS)
            .map(|m| wrap_pi(th[m] - th[m - 1] - params.k[m - 1]).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn phase_map_and_inverse_round_trip() {
        for d in [2.0, 3.0, 4.0] {
            let c = Cycle {
                a: 0.07,
                b: 0.04,
                cx: 0.0,
                cy: -0.2,
                d,
            };
            for k in 0..64 {
                let theta = k as f64 * 2.0 * PI / 64.0;
                let p = c.point_at(theta);
                assert!((c.h_value(p) - 1.0).abs() < 1e-9, "point on cycle, d={d}");
                let back = c.phase(p);
                assert!(
                    wrap_pi(back - theta).abs() < 1e-9,
                    "d={d} theta={theta} back={back}"
                );
                let pq = c.phase_map(p);
                let p2 = c.inverse_phase_map(pq);
                assert!((p2[0] - p[0]).abs() < 1e-12 && (p2[1] - p[1]).abs() < 1e-12);
            }
            // Off the cycle, f maps onto the unit circle, to the image of the cycle's point on
            // the ray from the centre through the state.
            let z = [0.02, -0.25];
            let pq = c.phase_map(z);
            assert!(
                ((pq[0] * pq[0] + pq[1] * pq[1]).sqrt() - 1.0).abs() < 1e-9,
                "d={d}"
            );
            let r = c.h_value(z).powf(1.0 / d);
            let on_cycle = [c.cx + (z[0] - c.cx) / r, c.cy + (z[1] - c.cy) / r];
            let pq_on = c.phase_map(on_cycle);
            assert!(
                (pq_on[0] - pq[0]).abs() < 1e-12 && (pq_on[1] - pq[1]).abs() < 1e-12,
                "d={d}: {pq:?} vs {pq_on:?}"
            );
        }
    }

    #[test]
    fn phase_convention_stance_moves_backward() {
        let c = Cycle {
            a: 0.08,
            b: 0.05,
            cx: 0.0,
            cy: -0.2,
            d: 2.0,
        };
        let p0 = c.point_at(0.0);
        assert!((p0[0] - 0.08).abs() < 1e-12, "theta=0 at the front");
        let mid = c.point_at(PI / 2.0);
        assert!((mid[1] + 0.25).abs() < 1e-12, "theta=pi/2 at the bottom");
        let top = c.point_at(1.5 * PI);
        assert!((top[1] + 0.15).abs() < 1e-12, "theta=3pi/2 at the top");
    }

    #[test]
    fn converges_to_limit_cycle_from_random_start() {
        let params = Gait::Tripod.default_params().expand();
        for seed in 0..10 {
            let mut cpg = random_cpg(&params, seed);
            run(&mut cpg, &params, 1.0);
            for i in 0..NUM_LEGS {
                let h = cpg.cycle(&params, i).h_value(cpg.z[i]);
                assert!((h - 1.0).abs() < 0.02, "seed {seed} leg {i}: H = {h}");
            }
        }
    }

    #[test]
    fn phases_advance_at_gait_frequency() {
        let params = Gait::Tripod.default_params().expand();
        let mut cpg = Cpg::new_locked(CpgConfig::default(), &params, 0.3);
        let before = cpg.phases(&params)[0];
        run(&mut cpg, &params, 0.25);
        let after = cpg.phases(&params)[0];
        assert!(
            (wrap_pi(after - before) - PI / 2.0).abs() < 0.01,
            "{before} -> {after}"
        );
    }

    #[test]
    fn phase_locks_within_three_cycles_for_every_gait_and_while_turning() {
        let mut cases: Vec<CpgParams> = [Gait::Tripod, Gait::Ripple, Gait::Wave]
            .iter()
            .map(|g| g.default_params().expand())
            .collect();
        for g in [Gait::Tripod, Gait::Ripple, Gait::Wave] {
            let mut p: PgmParams = g.default_params();
            p.a1 = 0.12;
            p.a2 = 0.03;
            cases.push(p.expand());
            p.a1 = 0.02;
            p.a2 = 0.14;
            p.b = 0.1;
            cases.push(p.expand());
        }
        for (ci, params) in cases.iter().enumerate() {
            for seed in 0..5 {
                let mut cpg = random_cpg(params, 100 + seed);
                run(&mut cpg, params, 3.0); // 3 cycles at 1 Hz
                let err = max_phase_error(&cpg, params);
                assert!(err < 0.05, "case {ci} seed {seed}: phase error {err}");
            }
        }
    }

    #[test]
    fn state_never_diverges_for_extreme_parameters() {
        let mut p = Gait::Wave.default_params();
        p.a1 = 0.01;
        p.a2 = 0.15;
        p.b = 0.01;
        let params = p.expand();
        let mut cpg = random_cpg(&params, 7);
        run(&mut cpg, &params, 5.0);
        for z in cpg.z {
            assert!(z[0].is_finite() && z[1].is_finite());
        }
    }
}
