//! The evaluation's per-episode measures (docs/design.md section 9), accumulated period by period.
//! One definition serves `hexcpg evaluate` ([`crate::eval::run_episode`]) and the Python
//! benchmark's batch runner ([`MeteredBatch`], `hexcpg._core.MeteredBatch`).
//!
//! - **Cross-track error**: the distance from the body to the nearest point of the path (on a
//!   curvature task, the observation's absolute cross-track error), sampled at 1 Hz of
//!   simulated time (every `round(1 / control_period)` periods); a run's error is the mean of
//!   its samples, and a run that ends before its first sample uses its final distance.
//! - **Return**: the sum of the rewards. **Mean roughness**: the mean `E` the controller saw.

use hexcpg_env::batch::BatchEpisodes;
use hexcpg_env::episode::BodyPose;
use hexcpg_env::path::{Polyline, V2};
use hexcpg_env::{
    ConfigError, CpgParams, Episode, EpisodeConfig, Observation, StepResult, TaskConfig,
};
use serde::{Deserialize, Serialize};

/// Control periods between two cross-track samples: 1 s of simulated time.
pub fn periods_per_sample(control_period: f64) -> usize {
    ((1.0 / control_period).round() as usize).max(1)
}

/// One episode's measures so far.
#[derive(Debug, Clone)]
pub struct EpisodeMeter {
    path: Option<Polyline>,
    per_sample: usize,
    steps: usize,
    samples: Vec<f64>,
    roughness_sum: f64,
    reward_sum: f64,
}

/// What [`EpisodeMeter::finish`] reports of an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMeasures {
    /// Reached the path's end.
    pub success: bool,
    /// Fell.
    pub fell: bool,
    /// Control periods stepped.
    pub steps: usize,
    /// Simulated time of the stepped periods (s).
    pub sim_time: f64,
    /// `sim_time` of a successful run, `None` otherwise.
    pub time_to_goal: Option<f64>,
    /// Mean of the 1 Hz cross-track samples (m).
    pub mean_cross_track: f64,
    /// Largest 1 Hz cross-track sample (m).
    pub max_cross_track: f64,
    /// Sum of the rewards.
    #[serde(rename = "return")]
    pub ret: f64,
    /// Mean roughness `E` of the observations acted on.
    pub mean_roughness: f64,
}

impl EpisodeMeter {
    /// A meter for an episode of `config`.
    pub fn new(config: &EpisodeConfig) -> Result<EpisodeMeter, ConfigError> {
        let path = match &config.task {
            TaskConfig::Path { waypoints } => Some(Polyline::new(waypoints)?),
            TaskConfig::Curvature { .. } => None,
        };
        Ok(EpisodeMeter {
            path,
            per_sample: periods_per_sample(config.control_period),
            steps: 0,
            samples: Vec::new(),
            roughness_sum: 0.0,
            reward_sum: 0.0,
        })
    }

    /// The cross-track distance of a body pose (and the observation made there).
    pub fn distance(&self, pose: &BodyPose, obs: &Observation) -> f64 {
        match &self.path {
            Some(p) => p.project(V2::new(pose.x, pose.y)).signed_distance.abs(),
            None => obs.cross_track.abs(),
        }
    }

    /// Records one control period: the observation the controller acted on and the step's result.
    pub fn record(&mut self, acted_on: &Observation, r: &StepResult) {
        self.roughness_sum += acted_on.roughness;
        self.reward_sum += r.reward;
        self.steps += 1;
        if self.steps.is_multiple_of(self.per_sample) {
            self.samples
                .push(self.distance(&r.info.pose, &r.observation));
        }
    }

    /// Control periods recorded.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The measures of `ep`, the episode this meter recorded, as it stands now.
    pub fn finish(&self, ep: &Episode) -> EpisodeMeasures {
        let mut samples = self.samples.clone();
        if samples.is_empty() {
            samples.push(self.distance(&ep.body_pose(), &ep.observe()));
        }
        let s = ep.summary();
        EpisodeMeasures {
            success: s.reached_goal,
            fell: s.fell,
            steps: self.steps,
            sim_time: s.sim_seconds,
            time_to_goal: s.reached_goal.then_some(s.sim_seconds),
            mean_cross_track: samples.iter().sum::<f64>() / samples.len() as f64,
            max_cross_track: samples.iter().cloned().fold(0.0, f64::max),
            ret: self.reward_sum,
            mean_roughness: self.roughness_sum / self.steps.max(1) as f64,
        }
    }
}

/// Episodes stepped together on a thread pool ([`BatchEpisodes`]), each until it terminates
/// or reaches its step limit, each with its [`EpisodeMeter`]: the Python benchmark's runner.
pub struct MeteredBatch {
    batch: BatchEpisodes,
    meters: Vec<EpisodeMeter>,
    max_steps: Vec<usize>,
    observations: Vec<Observation>,
    live: Vec<bool>,
}

impl MeteredBatch {
    /// Episode `i` reset with `seeds[i]` and `configs[i]`, run for at most `max_steps[i]`
    /// periods, on `threads` threads (0 = one per core).
    pub fn new(
        seeds: &[u64],
        configs: &[EpisodeConfig],
        max_steps: &[usize],
        threads: usize,
    ) -> Result<MeteredBatch, ConfigError> {
        if seeds.len() != configs.len() || max_steps.len() != configs.len() {
            return Err(ConfigError::invalid(
                "max_steps",
                format!(
                    "one seed, config and step limit per episode: got {} seeds, {} configs, {} limits",
                    seeds.len(),
                    configs.len(),
                    max_steps.len()
                ),
            ));
        }
        let meters = configs
            .iter()
            .map(EpisodeMeter::new)
            .collect::<Result<Vec<_>, _>>()?;
        let (batch, observations) = BatchEpisodes::from_seeds(seeds, configs, threads)?;
        Ok(MeteredBatch {
            batch,
            meters,
            max_steps: max_steps.to_vec(),
            observations,
            live: max_steps.iter().map(|&m| m > 0).collect(),
        })
    }

    /// Number of episodes.
    pub fn len(&self) -> usize {
        self.meters.len()
    }

    /// True for a batch of no episodes.
    pub fn is_empty(&self) -> bool {
        self.meters.is_empty()
    }

    /// Each episode's latest observation (an ended episode keeps its last one).
    pub fn observations(&self) -> &[Observation] {
        &self.observations
    }

    /// Which episodes are still running.
    pub fn live(&self) -> &[bool] {
        &self.live
    }

    /// Indices of the running episodes, in order.
    pub fn live_indices(&self) -> Vec<usize> {
        (0..self.len()).filter(|&i| self.live[i]).collect()
    }

    /// One control period of every running episode, `params[k]` for the `k`-th of
    /// [`MeteredBatch::live_indices`].
    pub fn step_live(&mut self, params: &[CpgParams]) -> Result<(), ConfigError> {
        let idx = self.live_indices();
        let results = self.batch.step_indices(&idx, params)?;
        for (&i, r) in idx.iter().zip(results) {
            self.meters[i].record(&self.observations[i], &r);
            if r.terminated || self.meters[i].steps() >= self.max_steps[i] {
                self.live[i] = false;
            }
            self.observations[i] = r.observation;
        }
        Ok(())
    }

    /// Every episode's measures, as they stand now.
    pub fn results(&self) -> Vec<EpisodeMeasures> {
        self.meters
            .iter()
            .zip(self.batch.episodes())
            .map(|(m, ep)| m.finish(ep))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use hexcpg_env::Gait;

    fn path_config() -> EpisodeConfig {
        EpisodeConfig {
            task: TaskConfig::Path {
                waypoints: vec![[0.0, 0.0], [1.5, 0.0], [2.5, 0.5]],
            },
            ..EpisodeConfig::default()
        }
    }

    #[test]
    fn samples_at_1_hz_and_falls_back_to_the_final_distance() {
        assert_eq!(periods_per_sample(0.5), 2);
        assert_eq!(periods_per_sample(2.0), 1);
        let cfg = path_config();
        let tripod = Gait::Tripod.default_params().expand();
        let (mut ep, mut obs) = Episode::reset(3, &cfg).unwrap();
        let mut m = EpisodeMeter::new(&cfg).unwrap();
        let r = ep.step(&tripod).unwrap();
        m.record(&obs, &r);
        obs = r.observation.clone();
        // One period (0.5 s): no sample yet, the final distance stands in.
        let one = m.finish(&ep);
        let want = m.distance(&ep.body_pose(), &obs);
        assert_eq!((one.mean_cross_track, one.max_cross_track), (want, want));
        assert_eq!(one.steps, 1);
        assert_eq!(one.ret, r.reward);
        let r2 = ep.step(&tripod).unwrap();
        m.record(&obs, &r2);
        let two = m.finish(&ep);
        assert_eq!(
            two.mean_cross_track,
            m.distance(&r2.info.pose, &r2.observation)
        );
        assert_eq!(
            two.mean_roughness,
            (obs.roughness + one.mean_roughness) / 2.0
        );
    }

    #[test]
    fn the_batch_runs_each_episode_to_its_limit_like_a_single_meter() {
        let cfg = path_config();
        let tripod = Gait::Tripod.default_params().expand();
        let mut b = MeteredBatch::new(&[1, 2], &[cfg.clone(), cfg.clone()], &[3, 5], 2).unwrap();
        while !b.live_indices().is_empty() {
            let n = b.live_indices().len();
            b.step_live(&vec![tripod; n]).unwrap();
        }
        let got = b.results();
        assert_eq!((got[0].steps, got[1].steps), (3, 5));
        // Episode 1 alone, metered by hand.
        let (mut ep, mut obs) = Episode::reset(2, &cfg).unwrap();
        let mut m = EpisodeMeter::new(&cfg).unwrap();
        for _ in 0..5 {
            let r = ep.step(&tripod).unwrap();
            m.record(&obs, &r);
            obs = r.observation;
        }
        assert_eq!(got[1], m.finish(&ep));
        assert!(MeteredBatch::new(&[1], &[cfg], &[], 1).is_err());
    }
}
