//! The headroom study of issue 17 (docs/design.md section 9, "Headroom"): how many of a fixed
//! tripod's failed course episodes one change of base gait, chosen with hindsight, would have
//! saved. It bounds what an adaptive controller can gain over the fixed gait with the gaits it
//! could switch to, and says which failures (falls or time-outs) and which gaits matter.
//!
//! For every episode the base gait fails, the failure time is the fall (the episode's end) or,
//! for a time-out, the time the robot got stuck: the first 1 Hz sample after which it never
//! moves more than [`STUCK_RADIUS_M`] away. The episode is replayed from its reset (the
//! simulation is deterministic, so the replay is the same episode up to the switch) with the
//! base gait until `rewind` seconds before that time, then each candidate gait for `hold`
//! seconds, then the base gait again. A failure is *saved* by a candidate when that replay
//! reaches the goal.

use hexcpg_env::params::PgmParams;
use hexcpg_env::path::Polyline;
use hexcpg_env::terrain::Terrain;
use hexcpg_env::{ConfigError, Observation, TaskConfig};
use serde::{Deserialize, Serialize};

use crate::control::{Controller, TripodController, TripodGait};
use crate::eval::{run_episode_with, EpisodeResult, EpisodeSpec};
use crate::progress::Progress;

/// A time-out's robot is stuck from the first 1 Hz sample after which it stays within this
/// distance (m) of that sample's position.
pub const STUCK_RADIUS_M: f64 = 0.3;

/// Radius (m) around a failure's position within which the tallest box is reported.
pub const FAILURE_BOX_RADIUS_M: f64 = 0.4;

/// The study's settings. Defaults: 3 s before a fall, 1 s before a time-out's stuck time, the
/// candidate held 5 s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadroomConfig {
    /// The fixed gait whose failures are replayed (the tuned tripod).
    pub base: TripodGait,
    /// The gaits switched to, each steered by the same law.
    pub candidates: Vec<TripodGait>,
    /// Seconds before a fall at which the candidate takes over, in `[0.5, 30]`.
    pub rewind_fall: f64,
    /// Seconds before a time-out's stuck time at which the candidate takes over, in `[0, 30]`.
    pub rewind_stuck: f64,
    /// Seconds the candidate is held before the base gait resumes, in `[0.5, 600]`.
    pub hold: f64,
    /// The control: also replay every *success* of the base gait with each candidate, switched
    /// at the period where the observed roughness `E` peaked (what a controller reacting to
    /// `E` would do), and count the successes it breaks. On a chaotic course any change of
    /// gait saves some failures by luck; the saves minus the breaks is what the switch is
    /// worth. Missing: off.
    #[serde(default)]
    pub control_successes: bool,
}

impl HeadroomConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.base.validate()?;
        if self.candidates.is_empty() {
            return Err(ConfigError::invalid(
                "candidates",
                "the list is empty: give at least one gait",
            ));
        }
        for c in &self.candidates {
            c.validate()?;
        }
        ConfigError::check_range("rewind_fall", self.rewind_fall, 0.5, 30.0)?;
        ConfigError::check_range("rewind_stuck", self.rewind_stuck, 0.0, 30.0)?;
        ConfigError::check_range("hold", self.hold, 0.5, 600.0)
    }
}

/// The tripod law with the base gait, except from period `from` (inclusive) to `to`
/// (exclusive), where it uses another gait.
#[derive(Debug, Clone)]
struct SwitchingTripod {
    base: TripodController,
    other: TripodController,
    from: usize,
    to: usize,
    period: usize,
}

impl Controller for SwitchingTripod {
    fn name(&self) -> &'static str {
        "tripod-switch"
    }

    fn reset(&mut self) {
        self.period = 0;
    }

    fn act_pgm(&mut self, obs: &Observation) -> PgmParams {
        let c = if (self.from..self.to).contains(&self.period) {
            &self.other
        } else {
            &self.base
        };
        self.period += 1;
        c.params_for(obs.curvature_cmd)
    }
}

/// One failure of the base gait and what the replays did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailureReplay {
    /// The evaluation seed, path and run of the episode.
    pub seed: u64,
    /// Path id.
    pub path: usize,
    /// Run index.
    pub run: usize,
    /// The episode's seed.
    pub episode_seed: u64,
    /// `fall` or `time-out`.
    pub failure: String,
    /// The fall's time, or the time-out's stuck time (s).
    pub failed_at_s: f64,
    /// When the candidates took over (s).
    pub switch_at_s: f64,
    /// The roughness `E` the base gait observed at the switch.
    pub roughness_at_switch: f64,
    /// The tallest box within [`FAILURE_BOX_RADIUS_M`] of the failure's position (m; 0 when
    /// none).
    pub box_height_at_failure_m: f64,
    /// Indices (into the candidates) of the gaits whose replay reached the goal.
    pub saved_by: Vec<usize>,
}

/// One candidate's tally.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateTally {
    /// The gait.
    pub gait: TripodGait,
    /// Failures it saved.
    pub saved: usize,
    /// Of which falls.
    pub saved_falls: usize,
    /// Of which time-outs.
    pub saved_timeouts: usize,
    /// Successes of the base gait that the same switch turned into failures (0 without the
    /// control).
    #[serde(default)]
    pub broken: usize,
}

/// The study's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeadroomReport {
    /// Settings.
    pub config: HeadroomConfig,
    /// Episodes run with the base gait.
    pub episodes: usize,
    /// Its successes.
    pub base_successes: usize,
    /// Its falls.
    pub base_falls: usize,
    /// Its time-outs.
    pub base_timeouts: usize,
    /// Failures saved by at least one candidate.
    pub saved_by_any: usize,
    /// Of which falls.
    pub saved_falls_by_any: usize,
    /// Of which time-outs.
    pub saved_timeouts_by_any: usize,
    /// Per candidate.
    pub candidates: Vec<CandidateTally>,
    /// Every failure.
    pub failures: Vec<FailureReplay>,
    /// Successes replayed by the control (0 without it).
    #[serde(default)]
    pub successes_replayed: usize,
    /// Episodes simulated in all (base runs and replays).
    pub episodes_simulated: usize,
}

/// The time (s) from which a timed-out episode's robot stayed within [`STUCK_RADIUS_M`] of
/// where it was, from its 1 Hz trajectory (`[t, x, y]`); the last sample's time when it never
/// settled.
pub fn stuck_time(trajectory: &[[f64; 3]]) -> f64 {
    for (i, s) in trajectory.iter().enumerate() {
        let stays = trajectory[i..]
            .iter()
            .all(|q| (q[1] - s[1]).hypot(q[2] - s[2]) <= STUCK_RADIUS_M);
        if stays {
            return s[0];
        }
    }
    trajectory.last().map(|s| s[0]).unwrap_or(0.0)
}

/// The tallest box of an episode's terrain within `radius` of `(x, y)` (0 when none).
fn box_height_near(spec: &EpisodeSpec, x: f64, y: f64, radius: f64) -> Result<f64, ConfigError> {
    let waypoints = match &spec.config.task {
        TaskConfig::Path { waypoints } => waypoints.clone(),
        TaskConfig::Curvature { .. } => {
            return Err(ConfigError::invalid("task", "the study runs path episodes"))
        }
    };
    let path = Polyline::new(&waypoints)?;
    let terrain = Terrain::generate(&spec.config.terrain, spec.episode_seed, &path);
    Ok(terrain
        .obstacles
        .iter()
        .filter(|o| (o.center[0] - x).hypot(o.center[1] - y) <= radius + o.half[0].max(o.half[1]))
        .map(|o| o.height)
        .fold(0.0, f64::max))
}

/// A replay: episode `i` with candidate gait `c` in place of the base from period `from` to
/// period `to` (exclusive).
#[derive(Debug, Clone, Copy)]
struct Replay {
    episode: usize,
    candidate: usize,
    from: usize,
    to: usize,
}

/// The base gait's run of every episode, with the roughness `E` it observed each period.
fn run_base(
    specs: &[EpisodeSpec],
    base: TripodController,
    pool: &rayon::ThreadPool,
    progress: &dyn Progress,
) -> Result<Vec<(EpisodeResult, Vec<f64>)>, String> {
    use rayon::prelude::*;
    progress.start("base gait", specs.len() as u64, "episodes");
    let runs = pool.install(|| {
        specs
            .par_iter()
            .map(|s| {
                let mut c = base;
                let mut e = Vec::new();
                let r = run_episode_with(s, &mut c, |o, _| e.push(o.roughness));
                progress.inc();
                r.map(|r| (r, e)).map_err(|e| e.to_string())
            })
            .collect::<Result<Vec<_>, String>>()
    })?;
    progress.finish();
    Ok(runs)
}

/// The replays of one successful base run (with `control_successes`): every candidate over
/// the `hold` seconds from the period of the run's highest roughness.
fn control_replays(i: usize, roughness: &[f64], dt: f64, config: &HeadroomConfig) -> Vec<Replay> {
    let from = roughness
        .iter()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |(bi, bv), (j, &v)| {
            if v > bv {
                (j, v)
            } else {
                (bi, bv)
            }
        })
        .0;
    let to = from + (config.hold / dt).round().max(1.0) as usize;
    (0..config.candidates.len())
        .map(|candidate| Replay {
            episode: i,
            candidate,
            from,
            to,
        })
        .collect()
}

/// A failed base run: what failed where, and the window its replays switch gait in (from
/// `rewind_fall` or `rewind_stuck` seconds before the failure, for `hold` seconds).
fn failure_of(
    spec: &EpisodeSpec,
    r: &EpisodeResult,
    roughness: &[f64],
    config: &HeadroomConfig,
) -> Result<(FailureReplay, usize, usize), String> {
    let dt = spec.config.control_period;
    let (failure, failed_at) = if r.fell {
        ("fall", r.time_s)
    } else {
        ("time-out", stuck_time(&r.trajectory))
    };
    let rewind = if r.fell {
        config.rewind_fall
    } else {
        config.rewind_stuck
    };
    let from = ((failed_at - rewind).max(0.0) / dt).floor() as usize;
    let to = from + (config.hold / dt).round().max(1.0) as usize;
    let last = r.trajectory.last().copied().unwrap_or([0.0; 3]);
    let at = r
        .trajectory
        .iter()
        .rev()
        .find(|s| s[0] <= failed_at)
        .copied()
        .unwrap_or(last);
    let replay = FailureReplay {
        seed: r.seed,
        path: r.path,
        run: r.run,
        episode_seed: r.episode_seed,
        failure: failure.into(),
        failed_at_s: failed_at,
        switch_at_s: from as f64 * dt,
        roughness_at_switch: roughness.get(from).copied().unwrap_or(0.0),
        box_height_at_failure_m: box_height_near(spec, at[1], at[2], FAILURE_BOX_RADIUS_M)
            .map_err(|e| e.to_string())?,
        saved_by: Vec::new(),
    };
    Ok((replay, from, to))
}

/// Whether each replay reaches the goal, in order.
fn run_replays(
    specs: &[EpisodeSpec],
    base: TripodController,
    config: &HeadroomConfig,
    replays: &[Replay],
    pool: &rayon::ThreadPool,
    progress: &dyn Progress,
) -> Result<Vec<bool>, String> {
    use rayon::prelude::*;
    pool.install(|| {
        replays
            .par_iter()
            .map(|r| {
                let mut ctl = SwitchingTripod {
                    base,
                    other: TripodController::tuned(config.candidates[r.candidate]),
                    from: r.from,
                    to: r.to,
                    period: 0,
                };
                let out = run_episode_with(&specs[r.episode], &mut ctl, |_, _| {})
                    .map(|r| r.success)
                    .map_err(|e| e.to_string());
                progress.inc();
                out
            })
            .collect::<Result<Vec<_>, String>>()
    })
}

/// Per candidate: the failures it saved (falls, time-outs) and the successes it broke.
fn tally(
    config: &HeadroomConfig,
    failures: &[FailureReplay],
    broken: &[usize],
) -> Vec<CandidateTally> {
    config
        .candidates
        .iter()
        .enumerate()
        .map(|(c, &gait)| {
            let by: Vec<&FailureReplay> = failures
                .iter()
                .filter(|f| f.saved_by.contains(&c))
                .collect();
            CandidateTally {
                gait,
                saved: by.len(),
                saved_falls: by.iter().filter(|f| f.is_fall()).count(),
                saved_timeouts: by.iter().filter(|f| !f.is_fall()).count(),
                broken: broken[c],
            }
        })
        .collect()
}

impl FailureReplay {
    fn is_fall(&self) -> bool {
        self.failure == "fall"
    }
}

/// Runs the study on `specs` (the course episodes of the selection seeds) on `pool`: the base
/// gait on every episode, then each candidate replayed over each failure's window (and, with
/// `control_successes`, over each success's roughest stretch).
pub fn run(
    specs: &[EpisodeSpec],
    config: &HeadroomConfig,
    pool: &rayon::ThreadPool,
    progress: &dyn Progress,
) -> Result<HeadroomReport, String> {
    config.validate().map_err(|e| e.to_string())?;
    let base = TripodController::tuned(config.base);
    let base_runs = run_base(specs, base, pool, progress)?;
    let mut failures = Vec::new();
    let mut plans: Vec<(usize, Replay)> = Vec::new();
    let mut controls = Vec::new();
    for (i, (r, e)) in base_runs.iter().enumerate() {
        if r.success {
            if config.control_successes {
                controls.extend(control_replays(
                    i,
                    e,
                    specs[i].config.control_period,
                    config,
                ));
            }
            continue;
        }
        let (failure, from, to) = failure_of(&specs[i], r, e, config)?;
        failures.push(failure);
        for candidate in 0..config.candidates.len() {
            plans.push((
                failures.len() - 1,
                Replay {
                    episode: i,
                    candidate,
                    from,
                    to,
                },
            ));
        }
    }
    progress.start("replays", (plans.len() + controls.len()) as u64, "episodes");
    let kept = run_replays(specs, base, config, &controls, pool, progress)?;
    let mut broken = vec![0usize; config.candidates.len()];
    for (r, &ok) in controls.iter().zip(&kept) {
        if !ok {
            broken[r.candidate] += 1;
        }
    }
    let failure_replays: Vec<Replay> = plans.iter().map(|&(_, r)| r).collect();
    let saved = run_replays(specs, base, config, &failure_replays, pool, progress)?;
    progress.finish();
    for (&(f, r), &ok) in plans.iter().zip(&saved) {
        if ok {
            failures[f].saved_by.push(r.candidate);
        }
    }
    let candidates = tally(config, &failures, &broken);
    let any: Vec<&FailureReplay> = failures.iter().filter(|f| !f.saved_by.is_empty()).collect();
    let results: Vec<&EpisodeResult> = base_runs.iter().map(|(r, _)| r).collect();
    Ok(HeadroomReport {
        config: config.clone(),
        episodes: specs.len(),
        base_successes: results.iter().filter(|r| r.success).count(),
        base_falls: results.iter().filter(|r| r.fell).count(),
        base_timeouts: results.iter().filter(|r| r.timed_out).count(),
        saved_by_any: any.len(),
        saved_falls_by_any: any.iter().filter(|f| f.is_fall()).count(),
        saved_timeouts_by_any: any.iter().filter(|f| !f.is_fall()).count(),
        candidates,
        failures,
        successes_replayed: if config.control_successes {
            controls.len() / config.candidates.len()
        } else {
            0
        },
        episodes_simulated: specs.len() + plans.len() + controls.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stuck_time_is_where_the_robot_stopped_moving() {
        let t = [
            [0.0, 0.0, 0.0],
            [1.0, 0.3, 0.0],
            [2.0, 0.6, 0.0],
            [3.0, 0.65, 0.0],
            [4.0, 0.7, 0.1],
            [5.0, 0.6, 0.05],
        ];
        assert_eq!(stuck_time(&t), 2.0);
        let moving = [[0.0, 0.0, 0.0], [1.0, 0.5, 0.0], [2.0, 1.0, 0.0]];
        assert_eq!(stuck_time(&moving), 2.0, "only the last sample stays put");
    }

    #[test]
    fn the_switching_tripod_uses_the_other_gait_only_in_its_window() {
        let base = TripodController::tuned(TripodGait {
            a0: 0.08,
            b: 0.05,
            h: 0.2,
        });
        let other = TripodController::tuned(TripodGait {
            a0: 0.08,
            b: 0.08,
            h: 0.24,
        });
        let mut c = SwitchingTripod {
            base,
            other,
            from: 2,
            to: 4,
            period: 0,
        };
        let (ep, obs) =
            hexcpg_env::Episode::reset(0, &hexcpg_env::EpisodeConfig::default()).unwrap();
        drop(ep);
        let bs: Vec<f64> = (0..6).map(|_| c.act_pgm(&obs).b).collect();
        assert_eq!(bs, vec![0.05, 0.05, 0.08, 0.08, 0.05, 0.05]);
        c.reset();
        assert_eq!(c.act_pgm(&obs).b, 0.05);
        let bad = HeadroomConfig {
            base: base.gait,
            candidates: vec![],
            rewind_fall: 3.0,
            rewind_stuck: 1.0,
            hold: 5.0,
            control_successes: false,
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("candidates"));
    }
}
