//! What a gait's rollouts say about an evaluation-length walk (docs/design.md section 12): the
//! seconds walked, the falls and stalls among them, and the progress made, pooled over any
//! number of rollouts, with the rates the diagnosis reports and the survival score the GA can
//! rank on.
//!
//! - **Fall hazard** `lambda_f` = falls / seconds walked (a fall ends a rollout, so each
//!   rollout contributes its walked seconds as exposure): the rate of a Poisson process of
//!   falls, reported per 100 s with Garwood's exact 95 % interval ([`poisson_interval`]).
//! - **Stuck rate** = stalls / seconds walked, a stall being the GA's stall rule
//!   ([`crate::ga::sweep::SweepConfig::stall_seconds`]: less than `stall_progress` of line integral
//!   gained over the window; it ends the rollout too).
//! - **Progress rate** `v` = line integral / seconds walked (m/s).
//! - **Survival score** over a horizon `T`: `v T exp(-lambda T)`, the progress of a `T`-second
//!   walk that counts only if the walk ends without a failure, where `lambda` is the posterior
//!   mean of the failure rate (falls + stalls) under a Gamma prior of `prior_events` events in
//!   `prior_seconds` seconds: `(failures + prior_events) / (seconds + prior_seconds)`. The prior
//!   keeps one lucky field from hiding a fall rate: a gait never seen to fall in 72 s of walking
//!   still carries the prior's rate.

use serde::{Deserialize, Serialize};

use crate::eval::stats::poisson_interval;
use crate::ga::sweep::Outcome;

/// Pooled counts of rollouts of one gait.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Exposure {
    /// Rollouts pooled.
    pub rollouts: u64,
    /// Simulated seconds walked (up to the fall or stall that ended a rollout).
    pub seconds: f64,
    /// Rollouts that ended in a fall.
    pub falls: u64,
    /// Rollouts that ended in a stall.
    pub stalls: u64,
    /// Line integral gained, summed (m).
    pub progress: f64,
}

/// The survival score's settings ([`Exposure::survival`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SurvivalConfig {
    /// Horizon `T` (s), in `[1, 1000]`: about an evaluation episode (the course's paths take
    /// 80-95 s at the time limit). Default 90.
    pub horizon: f64,
    /// Prior failures, in `[0, 100]`. Default 1.
    pub prior_events: f64,
    /// Prior exposure (s), in `[1, 1e6]`. Default 100 (a prior rate of 1 failure per 100 s).
    pub prior_seconds: f64,
}

impl Default for SurvivalConfig {
    fn default() -> Self {
        SurvivalConfig {
            horizon: 90.0,
            prior_events: 1.0,
            prior_seconds: 100.0,
        }
    }
}

impl SurvivalConfig {
    /// Checks every field; the error names the first bad one and its allowed range.
    pub fn validate(&self) -> Result<(), hexcpg_env::ConfigError> {
        use hexcpg_env::ConfigError;
        ConfigError::check_range("survival.horizon", self.horizon, 1.0, 1000.0)?;
        ConfigError::check_range("survival.prior_events", self.prior_events, 0.0, 100.0)?;
        ConfigError::check_range("survival.prior_seconds", self.prior_seconds, 1.0, 1e6)
    }
}

impl Exposure {
    /// The exposure of some rollouts.
    pub fn of(outcomes: &[Outcome]) -> Exposure {
        let mut e = Exposure::default();
        for o in outcomes {
            e.add(o);
        }
        e
    }

    /// Adds one rollout.
    pub fn add(&mut self, o: &Outcome) {
        self.rollouts += 1;
        self.seconds += o.seconds;
        self.falls += u64::from(o.fell);
        self.stalls += u64::from(o.stalled && !o.fell);
        self.progress += o.fitness;
    }

    /// Adds another exposure.
    pub fn merge(&mut self, other: &Exposure) {
        self.rollouts += other.rollouts;
        self.seconds += other.seconds;
        self.falls += other.falls;
        self.stalls += other.stalls;
        self.progress += other.progress;
    }

    /// Falls per 100 s walked (0 when nothing was walked).
    pub fn hazard_per_100s(&self) -> f64 {
        rate(self.falls, self.seconds)
    }

    /// Garwood's exact 95 % interval of [`Exposure::hazard_per_100s`].
    pub fn hazard_interval(&self) -> [f64; 2] {
        interval(self.falls, self.seconds)
    }

    /// Stalls per 100 s walked.
    pub fn stuck_per_100s(&self) -> f64 {
        rate(self.stalls, self.seconds)
    }

    /// Garwood's exact 95 % interval of [`Exposure::stuck_per_100s`].
    pub fn stuck_interval(&self) -> [f64; 2] {
        interval(self.stalls, self.seconds)
    }

    /// Line integral per second walked (m/s; 0 when nothing was walked).
    pub fn progress_rate(&self) -> f64 {
        if self.seconds > 0.0 {
            self.progress / self.seconds
        } else {
            0.0
        }
    }

    /// The survival score (module doc): `v T exp(-lambda T)` (m).
    pub fn survival(&self, c: &SurvivalConfig) -> f64 {
        let failures = (self.falls + self.stalls) as f64;
        let lambda = (failures + c.prior_events) / (self.seconds + c.prior_seconds);
        self.progress_rate() * c.horizon * (-lambda * c.horizon).exp()
    }
}

fn rate(events: u64, seconds: f64) -> f64 {
    if seconds > 0.0 {
        100.0 * events as f64 / seconds
    } else {
        0.0
    }
}

fn interval(events: u64, seconds: f64) -> [f64; 2] {
    if seconds <= 0.0 {
        return [0.0, f64::INFINITY];
    }
    let [lo, hi] = poisson_interval(events, 0.05);
    [100.0 * lo / seconds, 100.0 * hi / seconds]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walk(seconds: f64, fitness: f64, fell: bool, stalled: bool) -> Outcome {
        Outcome {
            fitness,
            realized_curvature: 0.0,
            roughness: 0.0,
            fell,
            stalled,
            physics_steps: 1,
            seconds,
        }
    }

    #[test]
    fn rates_are_events_over_seconds_walked() {
        let e = Exposure::of(&[
            walk(40.0, 8.0, false, false),
            walk(10.0, 2.0, true, false),
            walk(50.0, 5.0, false, true),
        ]);
        assert_eq!(e.rollouts, 3);
        assert_eq!(e.seconds, 100.0);
        assert_eq!(e.hazard_per_100s(), 1.0);
        assert_eq!(e.stuck_per_100s(), 1.0);
        assert!((e.progress_rate() - 0.15).abs() < 1e-12);
        let [lo, hi] = e.hazard_interval();
        assert!(lo < 1.0 && hi > 1.0 && lo > 0.0);
        let mut pooled = e;
        pooled.merge(&e);
        assert_eq!(pooled.seconds, 200.0);
        assert_eq!(pooled.hazard_per_100s(), 1.0);
        let [plo, phi] = pooled.hazard_interval();
        assert!(plo > lo && phi < hi, "more exposure, a narrower interval");
    }

    #[test]
    fn the_survival_score_charges_the_prior_and_every_failure() {
        let c = SurvivalConfig::default();
        let safe = Exposure::of(&[walk(72.0, 21.6, false, false)]);
        let fell = Exposure::of(&[walk(72.0, 21.6, true, false)]);
        // v = 0.3 m/s, lambda = 1/172 and 2/172.
        let want = |lambda: f64| 0.3 * 90.0 * (-lambda * 90.0).exp();
        assert!((safe.survival(&c) - want(1.0 / 172.0)).abs() < 1e-9);
        assert!((fell.survival(&c) - want(2.0 / 172.0)).abs() < 1e-9);
        assert!(safe.survival(&c) > fell.survival(&c));
        assert_eq!(Exposure::default().survival(&c), 0.0);
        assert!(SurvivalConfig { horizon: 0.0, ..c }
            .validate()
            .unwrap_err()
            .to_string()
            .contains("survival.horizon"));
    }
}
