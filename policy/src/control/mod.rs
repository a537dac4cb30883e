//! Closed-loop controllers (docs/design.md section 8): each control period they map the robot's
//! observation — terrain roughness `E` from the height map, Pure Pursuit's curvature `B`
//! (1 m look-ahead) and the robot model `M` — to the 18 CPG parameters.
//!
//! - [`PgmController`]: the paper's controller. Beam search over the PGM gives `P*`, the most
//!   probable parameter set, replanned every period. With a positive switch margin it keeps
//!   the current phase pattern `k` unless the unconstrained `P*` beats the best set with `k`
//!   clamped to the current pattern by more than the margin (nats), so that the phase pattern
//!   does not flip from one period to the next (docs/experiments.md). Margin 0 is the paper's
//!   plain controller.
//! - [`TripodController`]: the baseline, a fixed tripod gait steered by Pure Pursuit through
//!   `a1 = a0 (1 + g B)`, `a2 = a0 (1 - g B)` (clamped to the range of `a`), `a0 = 0.08 m`,
//!   `b = 0.06 m`, `h = 0.20 m`, `g` = [`TRIPOD_STEERING_GAIN`]. The `tuned-tripod` baseline
//!   is the same law with the base gait `(a0, b, h)` that `hexcpg tune-tripod` chose
//!   ([`TripodController::tuned`], `policy/data/tuned_tripod.json`).
//! - [`OracleController`]: the GA dataset's record nearest to `(E, B)` for the robot's `M`
//!   (a lookup instead of inference; on `(H, B)` beside a model trained on the obstacle ahead).
//!   Over a table dataset (`hexcpg fit-table`) it plays the table.
//! - [`TableController`]: the fitted table of issue 35, one parameter set per bin of
//!   `(H, |B|)` ([`Bins`]), through the tripod's steering law ([`steer`]).

use hexcpg_env::params::{CpgParams, Gait, PgmParams, A_RANGE, B_RANGE, H_RANGE, NUM_PGM_PARAMS};
use hexcpg_env::{ConfigError, Observation};
use serde::{Deserialize, Serialize};

use crate::ga::dataset::{Dataset, Record};
use crate::pgm::{var, Context, Evidence, PgmModel, TerrainDescriptor};

/// Steering gain `g` (m) of the tripod baseline's law `a1 = a0 (1 + g B)`, `a2 = a0 (1 - g B)`.
///
/// Calibrated from a turning test on flat ground (`hexcpg rollout --params` with
/// `a1 = 0.08 (1 + d)`, `a2 = 0.08 (1 - d)`, tripod phases, `b = 0.06`, `h = 0.20`, 20 s):
/// the realized curvature is linear in `d`, `kappa = 3.1 d` 1/m (d = 0.1: 0.315, 0.2: 0.624,
/// 0.3: 0.932, 0.4: 1.237 1/m, the same for seeds 0 and 1), so `g = 1 / 3.1 = 0.32 m` makes
/// the realized curvature equal the commanded `B`.
pub const TRIPOD_STEERING_GAIN: f64 = 0.32;

/// Default switch margin (nats) of the PGM controller's phase-pattern hysteresis.
pub const DEFAULT_SWITCH_MARGIN: f64 = 3.0;
/// Default beam width `K`.
pub const DEFAULT_BEAM_WIDTH: usize = 10;

/// The PGM's context of an observation.
pub fn observation_context(obs: &Observation) -> Context {
    Context {
        roughness: obs.roughness,
        curvature: obs.curvature_cmd,
        model: obs.model,
    }
}

/// A controller run once per control period.
pub trait Controller: Send {
    /// Short name (`pgm`, `tripod`, `oracle`).
    fn name(&self) -> &'static str;
    /// Forgets any state (a new episode starts).
    fn reset(&mut self);
    /// The 9 PGM parameters for this period.
    fn act_pgm(&mut self, obs: &Observation) -> PgmParams;
    /// The 18 CPG parameters for this period.
    fn act(&mut self, obs: &Observation) -> CpgParams {
        self.act_pgm(obs).expand()
    }
}

/// A controller's decisions along one episode's observations, in order, from a reset: what
/// the evaluation's runner would decide had the episode shown it these observations.
pub fn decide_sequence(
    controller: &mut dyn Controller,
    observations: &[Observation],
) -> Vec<PgmParams> {
    controller.reset();
    observations.iter().map(|o| controller.act_pgm(o)).collect()
}

/// What one PGM decision did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The parameters chosen.
    pub params: PgmParams,
    /// Their joint log-probability.
    pub log_prob: f64,
    /// The chosen phase pattern differs from the previous period's.
    pub switched: bool,
}

/// The stuck rule of the PGM controller, an extension beyond the paper (docs/design.md
/// section 8): when the body's mean forward speed over the last `window` periods is below
/// `min_speed`, the robot is taken to be stuck (against a box), and for the next `hold`
/// periods the beam search runs with the evidence `b = ` the bin of `b` (a high step), instead
/// of re-inferring, every period, the gait that got stuck. The factor graph conditions the
/// other parameters on that `b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StuckEvidence {
    /// Periods averaged, in `1..=100`.
    pub window: usize,
    /// Mean forward body speed (m/s) below which the robot is stuck, in `[0, 1]`.
    pub min_speed: f64,
    /// Step height `b` (m) clamped while stuck, in the range of `b`.
    pub b: f64,
    /// Periods the evidence is held once the rule fires, in `1..=100`.
    pub hold: usize,
}

impl Default for StuckEvidence {
    /// 4 periods (2 s) below 0.05 m/s; `b` 0.085 m (a bin above every gait the GA kept for the
    /// course's low boxes) for 4 periods.
    fn default() -> Self {
        StuckEvidence {
            window: 4,
            min_speed: 0.05,
            b: 0.085,
            hold: 4,
        }
    }
}

impl StuckEvidence {
    /// Each value within its range; the error names the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::check_range("stuck.window", self.window as f64, 1.0, 100.0)?;
        ConfigError::check_range("stuck.min_speed", self.min_speed, 0.0, 1.0)?;
        ConfigError::check_range("stuck.b", self.b, B_RANGE.0, B_RANGE.1)?;
        ConfigError::check_range("stuck.hold", self.hold as f64, 1.0, 100.0)
    }
}

mod oracle;
mod pgm;
mod table;
mod tripod;

pub use oracle::OracleController;
pub use pgm::PgmController;
pub use table::{
    steer, tripod_entry, Bins, TableBin, TableCell, TableController, TablePlay, B_EDGES, H_EDGES,
    MAX_CELLS, MIN_TIME_FRACTION,
};
pub use tripod::{TripodController, TripodGait, SHIPPED_TRIPOD_A0};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pgm::synthetic;

    fn obs(e: f64, c: f64) -> Observation {
        let (ep, mut o) =
            hexcpg_env::Episode::reset(0, &hexcpg_env::EpisodeConfig::default()).unwrap();
        drop(ep);
        o.roughness = e;
        o.curvature_cmd = c;
        o
    }

    /// The standard robot's context with terrain `e` and curvature `c`.
    fn ctx(e: f64, c: f64) -> Context {
        Context {
            roughness: e,
            curvature: c,
            model: [1.0, 0.0, 1.0, 0.0],
        }
    }

    #[test]
    fn tripod_law_turns_the_right_way_and_clamps() {
        let t = TripodController::default();
        let p = t.params_for(0.5);
        assert!(p.a1 > p.a2);
        assert_eq!(p.k, Gait::Tripod.k());
        let q = t.params_for(-0.5);
        assert_eq!((q.a1, q.a2), (p.a2, p.a1));
        let big = t.params_for(100.0);
        assert_eq!((big.a1, big.a2), (A_RANGE.1, A_RANGE.0));
        big.validate().unwrap();
    }

    #[test]
    fn tuned_tripod_is_the_tripods_law_with_other_base_params() {
        let shipped = TripodController::default();
        assert_eq!(shipped.name(), "tripod");
        assert_eq!(shipped.gait, TripodGait::shipped());
        // The shipped gait is the tripod gait's own b and h: the baseline is unchanged.
        let p0 = Gait::Tripod.default_params();
        assert_eq!((shipped.gait.b, shipped.gait.h), (p0.b, p0.h));
        let gait = TripodGait {
            a0: 0.07,
            b: 0.04,
            h: 0.22,
        };
        let tuned = TripodController::tuned(gait);
        assert_eq!(tuned.name(), "tuned-tripod");
        assert_eq!(tuned.gain, shipped.gain);
        for c in [-3.0, -0.7, 0.0, 0.25, 1.9] {
            let (p, q) = (shipped.params_for(c), tuned.params_for(c));
            // Only the base gait differs: the steering law scales a0 the same way, and the
            // phases are the tripod's.
            assert_eq!(q.k, p.k);
            assert_eq!((q.b, q.h), (0.04, 0.22));
            let law = |a0: f64, s: f64| (a0 * (1.0 + s * 0.32 * c)).clamp(A_RANGE.0, A_RANGE.1);
            assert_eq!((q.a1, q.a2), (law(0.07, 1.0), law(0.07, -1.0)));
            assert_eq!((p.a1, p.a2), (law(0.08, 1.0), law(0.08, -1.0)));
            q.validate().unwrap();
        }
        // The same gait as the shipped one: the same decisions.
        let same = TripodController::tuned(TripodGait::shipped());
        assert_eq!(same.params_for(0.4), shipped.params_for(0.4));
        gait.validate().unwrap();
        let e = TripodGait { b: 0.5, ..gait }.validate().unwrap_err();
        assert!(e.to_string().contains('b'), "{e}");
        assert!(TripodGait {
            a0: f64::NAN,
            ..gait
        }
        .validate()
        .is_err());
    }

    #[test]
    fn decide_sequence_resets_then_acts_in_order() {
        let m = synthetic::model(300);
        let seq = [obs(0.0, 0.0), obs(0.0095, 0.0), obs(0.0, 0.3)];
        let mut c = PgmController::new(&m, 5, 0.0);
        c.act(&obs(0.0095, 0.5));
        let got = decide_sequence(&mut c, &seq);
        let mut fresh = PgmController::new(&m, 5, 0.0);
        let want: Vec<PgmParams> = seq.iter().map(|o| fresh.act_pgm(o)).collect();
        assert_eq!(got, want);
        let t = decide_sequence(&mut TripodController::default(), &seq);
        assert_eq!(t[2], TripodController::default().params_for(0.3));
    }

    #[test]
    fn pgm_controller_hysteresis_keeps_the_pattern_unless_beaten_by_the_margin() {
        let m = synthetic::model(300);
        let (smooth, rough) = (ctx(0.0, 0.0), ctx(0.0095, 0.0));
        let tripod = PgmController::decide(&m, &smooth, None, 5, 3.0);
        assert_eq!(tripod.params.k, Gait::Tripod.k());
        let plain = PgmController::decide(&m, &rough, Some(&tripod.params), 5, 0.0);
        assert!(plain.switched, "margin 0 follows P*");
        let free = m.beam_search(&rough, 5)[0].log_prob;
        // A huge margin never switches; the kept set has the current phases.
        let kept = PgmController::decide(&m, &rough, Some(&tripod.params), 5, 1e9);
        assert!(!kept.switched);
        assert_eq!(kept.params.k, tripod.params.k);
        assert!(kept.log_prob <= free);
        // A margin below the gap switches.
        let gap = free - kept.log_prob;
        let sw = PgmController::decide(&m, &rough, Some(&tripod.params), 5, gap * 0.5);
        assert!(sw.switched && gap > 0.0);
        // The trait object path replans every period and counts switches.
        let mut c = PgmController::new(&m, 5, 0.0);
        c.act(&obs(0.0, 0.0));
        c.act(&obs(0.0095, 0.0));
        assert_eq!(c.switches, 1);
        c.reset();
        assert!(c.current().is_none());
    }

    #[test]
    fn record_decoding_plays_the_most_probable_record_of_the_library() {
        let m = synthetic::model(300);
        let ds = synthetic::dataset(300, 7);
        let lib = PgmController::library_of(&m, &ds);
        assert!(lib.len() > 10 && lib.len() <= ds.records.len());
        for ctx in [ctx(0.0, 0.0), ctx(0.0095, 0.4)] {
            // The cached scores are log_prob's, bit for bit.
            let lp = m.log_probs_of(&ctx, &lib);
            for (a, l) in lib.iter().zip(&lp) {
                assert_eq!(m.log_prob(&ctx, a), *l);
            }
            let d = PgmController::decide_in_library(&m, &ctx, &lib, None, 3.0);
            let best = lp.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(d.log_prob, best);
            assert!(
                lib.contains(&m.bins_of(&d.params)),
                "a record of the library"
            );
            // Beam search may find a set no record has; it is never less probable.
            assert!(m.beam_search(&ctx, 10)[0].log_prob >= best - 1e-9);
        }
        // The hysteresis: a huge margin keeps the current phase bins, margin 0 follows the best.
        let (smooth, rough) = (ctx(0.0, 0.0), ctx(0.0095, 0.0));
        let first = PgmController::decide_in_library(&m, &smooth, &lib, None, 3.0);
        let free = PgmController::decide_in_library(&m, &rough, &lib, Some(&first.params), 0.0);
        let kept = PgmController::decide_in_library(&m, &rough, &lib, Some(&first.params), 1e9);
        assert!(!kept.switched);
        assert_eq!(
            m.bins_of(&kept.params)[var::K1..],
            m.bins_of(&first.params)[var::K1..]
        );
        assert!(kept.log_prob <= free.log_prob);
        // The controller with a library acts by it.
        let mut c = PgmController::new(&m, 10, 3.0).with_library(Some(&lib));
        let p = c.act_pgm(&obs(0.0095, 0.4));
        assert!(lib.contains(&m.bins_of(&p)));
    }

    #[test]
    fn the_stuck_rule_clamps_b_after_a_slow_window_and_holds_it() {
        let m = synthetic::model(300);
        let rule = StuckEvidence {
            window: 3,
            min_speed: 0.05,
            b: 0.105,
            hold: 2,
        };
        let at = |speed: f64| {
            let mut o = obs(0.0, 0.0);
            o.velocity_body[0] = speed;
            o
        };
        let mut plain = PgmController::new(&m, 5, 3.0);
        let mut c = PgmController::new(&m, 5, 3.0).with_stuck(Some(rule));
        let high = m.binnings[var::B].index(rule.b);
        let bin_b = |p: &PgmParams| m.binnings[var::B].index(p.b);
        // Walking: the rule never fires and the decisions are the paper's controller's.
        for _ in 0..5 {
            assert_eq!(c.act_pgm(&at(0.3)), plain.act_pgm(&at(0.3)));
        }
        assert_eq!(c.stuck_events, 0);
        // Two slow periods are not a full window of them (the fast ones still count).
        c.act_pgm(&at(0.0));
        c.act_pgm(&at(0.0));
        assert_eq!(c.stuck_events, 0);
        // The third makes the window's mean slow: b is clamped for this period and the hold.
        let p = c.act_pgm(&at(0.0));
        assert_eq!((c.stuck_events, bin_b(&p)), (1, high));
        assert_ne!(
            bin_b(&plain.act_pgm(&at(0.0))),
            high,
            "the free search picks another b"
        );
        assert_eq!(bin_b(&c.act_pgm(&at(0.3))), high, "held although moving");
        assert_eq!(c.stuck_events, 1);
        // After the hold the window starts empty, so the rule cannot fire at once again.
        c.act_pgm(&at(0.0));
        c.act_pgm(&at(0.0));
        assert_eq!(c.stuck_events, 1);
        c.reset();
        assert_eq!(c.stuck_events, 0);
        assert!(StuckEvidence { b: 0.5, ..rule }
            .validate()
            .unwrap_err()
            .to_string()
            .contains("stuck.b"));
    }

    #[test]
    fn oracle_returns_the_fittest_record_of_the_nearest_run() {
        let mut ds = synthetic::dataset(50, 1);
        for (i, r) in ds.records.iter_mut().enumerate() {
            r.fitness = i as f64;
        }
        let o = OracleController::new(&ds).unwrap();
        let ctx = Context {
            roughness: 0.004,
            curvature: 0.38,
            model: [1.0, 0.0, 1.0, 0.0],
        };
        let r = o.lookup(&ctx);
        assert_eq!(r.curvature, 0.4);
        let best = ds
            .records
            .iter()
            .filter(|x| x.obstacle_height == r.obstacle_height && x.curvature == 0.4)
            .map(|x| x.fitness)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(r.fitness, best);
        assert!(OracleController::new(&synthetic::dataset(0, 1)).is_err());
    }

    #[test]
    fn oracle_on_the_obstacle_ahead_looks_up_by_obstacle_height() {
        let mut ds = synthetic::dataset(60, 1);
        for (i, r) in ds.records.iter_mut().enumerate() {
            r.obstacle_height = [0.0, 0.05, 0.1][i % 3];
            // E says the opposite of the height, so the two lookups disagree.
            r.roughness = [0.01, 0.005, 0.0][i % 3];
        }
        let mut o =
            OracleController::with_descriptor(&ds, TerrainDescriptor::ObstacleAhead).unwrap();
        let mut e = OracleController::new(&ds).unwrap();
        let mut x = obs(0.0, 0.4);
        x.obstacle_ahead = 0.1;
        let by_h = o.act_pgm(&x);
        let by_e = e.act_pgm(&x);
        let rec = |p: &PgmParams| ds.records.iter().find(|r| r.pgm == *p).unwrap();
        assert_eq!(rec(&by_h).obstacle_height, 0.1);
        assert_eq!(rec(&by_e).obstacle_height, 0.1);
        x.obstacle_ahead = 0.0;
        assert_eq!(rec(&o.act_pgm(&x)).obstacle_height, 0.0);
        assert_eq!(rec(&e.act_pgm(&x)).obstacle_height, 0.1);
    }
}
