//! One world: a `HexCPG-v0` env inside the server, with its settings, its random generator and
//! its current episode. Plain synchronous code; the service runs it on the physics threads.
//!
//! A world's life follows dm_env_rpc: the first Step after JoinWorld, Reset, ResetWorld or the
//! end of a sequence begins a new sequence (an episode) and ignores its actions; later Steps
//! apply the action for one control period. A sequence ends TERMINATED (a fall or the path's
//! end; discount 0) or INTERRUPTED (`max_episode_steps` reached; discount 1).

use std::collections::HashMap;

use hexcpg_env::params::{action_to_cpg, CpgParams};
use hexcpg_env::settings::{
    base_config, episode_config, obs_version, ENV_VERSIONS, EPISODE_OPTIONS, TASKS, TERRAINS,
};
use hexcpg_env::terrain::{paper_obstacle_heights, PAPER_CURVATURES};
use hexcpg_env::{Episode, EpisodeConfig, Observation, StepResult};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Map, Value};

use crate::error::RpcError;
use crate::proto::{EnvironmentStateType, StepResponse, Tensor};
use crate::specs::{self, ACTION};
use crate::tensor;

/// The CreateWorld settings (these and [`EPISODE_OPTIONS`]): the keywords of
/// `gymnasium.make("HexCPG-v0", ...)` that shape an
/// episode, plus `config_json`, `max_episode_steps` and `seed`.
///
/// | setting | type | default | meaning |
/// |---|---|---|---|
/// | `task` | string | `"curvature"` | `"curvature"` or `"path"` |
/// | `curvature` | number or `"random"` | 0 | commanded curvature (1/m), in [-2, 2] |
/// | `path` | int, string or float `[n, 2]` | `"random"` | 1-3, `"random"` or waypoints (m) |
/// | `terrain` | string | `"flat"` | `"flat"`, `"obstacles"`, `"course"` or `"random"` |
/// | `obstacle_height` | number | 0.05 | box height (m), in [0, 0.15] |
/// | `density` | number | 2 | obstacles per m^2, in [0, 20] |
/// | `robot` | string | `"standard"` | a preset name, or JSON text of `RobotModel` fields |
/// | `control_period` | number | 0.5 | seconds per step |
/// | `joints` | string | `"impulse"` | `"impulse"` or `"multibody"` |
/// | `config` | string | none | JSON text of `EpisodeConfig` overrides (the env's `config=`) |
/// | `config_json` | string | none | a complete `EpisodeConfig` (JSON) used for every episode |
/// | `max_episode_steps` | int | 200 | steps before a sequence is INTERRUPTED (the registration's) |
/// | `seed` | int | from the clock | seeds the world's generator (episode seeds, random choices) |
/// | `version` | int | 0 | the env version `HexCPG-v<version>`, 0-3: 0 and 2 observe float32 `[29]`, 1 and 3 `[30]` (the obstacle ahead `H` appended); 0 and 1 run the 240 Hz physics of `PhysicsConfig::V0`, 2 and 3 the default (`hexcpg_env::settings::version_physics`) |
/// The world settings besides the per-episode options ([`EPISODE_OPTIONS`]), which a world
/// also takes as its defaults.
pub const WORLD_ONLY_SETTINGS: [&str; 8] = [
    "task",
    "control_period",
    "joints",
    "config",
    "config_json",
    "max_episode_steps",
    "seed",
    "version",
];

/// The Reset and ResetWorld settings besides the per-episode options ([`EPISODE_OPTIONS`], for
/// the next sequence only): `seed` (re-seeds the world's generator, as `reset(seed=...)`) and
/// the options of `HexCPGEnv.reset` that give an exact episode, `episode_seed` and
/// `config_json`.
pub const RESET_ONLY_SETTINGS: [&str; 3] = ["seed", "episode_seed", "config_json"];

/// The default of `max_episode_steps`: `HexCPG-v0`'s registration (100 s at 0.5 s a step).
pub const DEFAULT_MAX_EPISODE_STEPS: u64 = 200;

/// A world's settings, checked.
#[derive(Debug, Clone)]
pub struct WorldSettings {
    task: String,
    base: Value,
    defaults: Map<String, Value>,
    exact: Option<EpisodeConfig>,
    max_episode_steps: u64,
    seed: Option<u64>,
    version: u32,
}

/// The JSON values of a settings map; an unknown name is an error listing the allowed ones.
fn values(
    settings: &HashMap<String, Tensor>,
    own: &[&str],
    what: &str,
) -> Result<Map<String, Value>, RpcError> {
    let allowed: Vec<&str> = own.iter().chain(EPISODE_OPTIONS.iter()).copied().collect();
    let mut names: Vec<&String> = settings.keys().collect();
    names.sort();
    let mut out = Map::new();
    for name in names {
        if !allowed.contains(&name.as_str()) {
            return Err(RpcError::invalid(format!(
                "unknown {what} setting {name:?}; allowed: {allowed:?}"
            )));
        }
        out.insert(name.clone(), tensor::setting_value(name, &settings[name])?);
    }
    Ok(out)
}

fn string<'a>(v: &'a Value, name: &str) -> Result<&'a str, RpcError> {
    v.as_str()
        .ok_or_else(|| RpcError::invalid(format!("{name} must be a string, got {v}")))
}

fn number(v: &Value, name: &str) -> Result<f64, RpcError> {
    v.as_f64()
        .ok_or_else(|| RpcError::invalid(format!("{name} must be a number, got {v}")))
}

/// An integer setting in `[lo, hi]`.
fn integer(v: &Value, name: &str, lo: u64, hi: u64) -> Result<u64, RpcError> {
    match v.as_u64() {
        Some(x) if (lo..=hi).contains(&x) => Ok(x),
        _ => Err(RpcError::invalid(format!(
            "{name} = {v} is out of range: allowed integers in [{lo}, {hi}]"
        ))),
    }
}

/// JSON text setting `name`, parsed.
fn json_text(v: &Value, name: &str) -> Result<Value, RpcError> {
    let text = string(v, name)?;
    serde_json::from_str(text)
        .map_err(|e| RpcError::invalid(format!("{name} must be JSON text: {e}")))
}

/// An exact `EpisodeConfig` from JSON text, validated.
fn exact_config(v: &Value, name: &str) -> Result<EpisodeConfig, RpcError> {
    let cfg: EpisodeConfig = serde_json::from_value(json_text(v, name)?)
        .map_err(|e| RpcError::invalid(format!("{name}: {e}")))?;
    cfg.validate()?;
    Ok(cfg)
}

/// A per-episode option as [`episode_config`] reads it (`robot` JSON text as its object).
fn option(name: &str, v: &Value) -> Result<Value, RpcError> {
    match (name, v) {
        ("robot", Value::String(s)) if s.trim_start().starts_with('{') => json_text(v, name),
        _ => Ok(v.clone()),
    }
}

impl WorldSettings {
    /// The settings of a CreateWorld request, checked by building one episode's configuration.
    pub fn parse(settings: &HashMap<String, Tensor>) -> Result<WorldSettings, RpcError> {
        let v = values(settings, &WORLD_ONLY_SETTINGS, "world")?;
        let task = match v.get("task") {
            Some(t) => string(t, "task")?.to_string(),
            None => "curvature".to_string(),
        };
        if !TASKS.contains(&task.as_str()) {
            return Err(RpcError::invalid(format!(
                "task must be one of {TASKS:?}, got {task:?}"
            )));
        }
        let control_period = match v.get("control_period") {
            Some(x) => number(x, "control_period")?,
            None => 0.5,
        };
        let joints = match v.get("joints") {
            Some(x) => string(x, "joints")?.to_string(),
            None => "impulse".to_string(),
        };
        let overrides = v
            .get("config")
            .map(|x| json_text(x, "config"))
            .transpose()?;
        let version = match v.get("version") {
            Some(x) => integer(x, "version", 0, (ENV_VERSIONS - 1) as u64)? as u32,
            None => 0,
        };
        let base = base_config(version, control_period, &joints, overrides.as_ref())?;
        let mut defaults = Map::new();
        for (k, d) in [
            ("curvature", Value::from(0.0)),
            ("path", Value::from("random")),
            ("terrain", Value::from("flat")),
            ("obstacle_height", Value::from(0.05)),
            ("density", Value::from(2.0)),
            ("robot", Value::from("standard")),
        ] {
            let x = match v.get(k) {
                Some(x) => option(k, x)?,
                None => d,
            };
            defaults.insert(k.to_string(), x);
        }
        let exact = v
            .get("config_json")
            .map(|x| exact_config(x, "config_json"))
            .transpose()?;
        let max_episode_steps = match v.get("max_episode_steps") {
            Some(x) => integer(x, "max_episode_steps", 1, u32::MAX as u64)?,
            None => DEFAULT_MAX_EPISODE_STEPS,
        };
        let seed = v
            .get("seed")
            .map(|x| integer(x, "seed", 0, u64::MAX))
            .transpose()?;
        let s = WorldSettings {
            task,
            base,
            defaults,
            exact,
            max_episode_steps,
            seed,
            version,
        };
        // Validate now (as the env's constructor does), with the random choices drawn once.
        s.episode(&Map::new(), &mut ChaCha8Rng::seed_from_u64(0), None)?;
        Ok(s)
    }

    /// The next episode's seed and configuration: the world's options with `over` (Reset
    /// options) on top, random choices drawn from `rng`, and the seed `episode_seed` or one
    /// drawn from `rng`.
    fn episode(
        &self,
        over: &Map<String, Value>,
        rng: &mut ChaCha8Rng,
        episode_seed: Option<u64>,
    ) -> Result<(u64, EpisodeConfig), RpcError> {
        // The episode seed is drawn first, in [0, 2^63) as the Python env draws it.
        let drawn = rng.next_u64() >> 1;
        let seed = episode_seed.unwrap_or(drawn);
        if let Some(cfg) = &self.exact {
            return Ok((seed, cfg.clone()));
        }
        let mut opts = self.defaults.clone();
        for (k, x) in over {
            opts.insert(k.clone(), option(k, x)?);
        }
        if opts["terrain"].as_str() == Some("random") {
            let t = TERRAINS[rng.random_range(0..TERRAINS.len())];
            opts.insert("terrain".into(), Value::from(t));
            if t == "obstacles" {
                let heights = paper_obstacle_heights();
                let h = heights[rng.random_range(0..heights.len())];
                opts.insert("obstacle_height".into(), Value::from(h));
            }
        }
        if self.task == "curvature" {
            match &opts["curvature"] {
                Value::String(s) if s == "random" => {
                    let c = PAPER_CURVATURES[rng.random_range(0..PAPER_CURVATURES.len())];
                    let sign = if rng.random::<f64>() < 0.5 { 1.0 } else { -1.0 };
                    opts.insert("curvature".into(), Value::from(c * sign));
                }
                Value::String(s) => {
                    return Err(RpcError::invalid(format!(
                        "curvature must be a number or 'random', got {s:?}"
                    )))
                }
                _ => {}
            }
        }
        let cfg = episode_config(&self.base, &self.task, &opts, seed)?;
        Ok((seed, cfg))
    }
}

/// Where a world's sequence stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// The next step begins a sequence (after JoinWorld, Reset, ResetWorld, or the end).
    Begin,
    /// A sequence is running.
    Running,
}

/// What the last step produced, for the `reward` and `info/...` observations.
struct Last {
    result: Option<StepResult>,
    params: CpgParams,
    observation: Observation,
}

/// A world: settings, generator, and the current episode.
pub struct World {
    settings: WorldSettings,
    rng: ChaCha8Rng,
    episode: Option<Episode>,
    phase: Phase,
    /// The next sequence's seed and configuration, from a Reset.
    pending: Option<(u64, EpisodeConfig)>,
    steps: u64,
    last: Option<Last>,
    episode_seed: u64,
}

impl World {
    /// A world with `settings`; its generator is seeded by the `seed` setting or `fallback_seed`.
    pub fn new(settings: WorldSettings, fallback_seed: u64) -> World {
        let rng = ChaCha8Rng::seed_from_u64(settings.seed.unwrap_or(fallback_seed));
        World {
            settings,
            rng,
            episode: None,
            phase: Phase::Begin,
            pending: None,
            steps: 0,
            last: None,
            episode_seed: 0,
        }
    }

    /// Reset or ResetWorld: checks the settings and makes the next Step begin a new sequence
    /// with them.
    pub fn reset(&mut self, settings: &HashMap<String, Tensor>) -> Result<(), RpcError> {
        let v = values(settings, &RESET_ONLY_SETTINGS, "reset")?;
        let seed = v
            .get("seed")
            .map(|x| integer(x, "seed", 0, u64::MAX))
            .transpose()?;
        let episode_seed = v
            .get("episode_seed")
            .map(|x| integer(x, "episode_seed", 0, u64::MAX))
            .transpose()?;
        let mut rng = match seed {
            Some(s) => ChaCha8Rng::seed_from_u64(s),
            None => self.rng.clone(),
        };
        let next = match v.get("config_json") {
            Some(x) => {
                let cfg = exact_config(x, "config_json")?;
                let drawn = rng.next_u64() >> 1;
                (episode_seed.unwrap_or(drawn), cfg)
            }
            None => {
                let over: Map<String, Value> = v
                    .into_iter()
                    .filter(|(k, _)| EPISODE_OPTIONS.contains(&k.as_str()))
                    .collect();
                self.settings.episode(&over, &mut rng, episode_seed)?
            }
        };
        // Only a valid reset changes the world.
        self.rng = rng;
        self.pending = Some(next);
        self.phase = Phase::Begin;
        Ok(())
    }

    /// The env version (the `version` setting, 0-3: `HexCPG-v<version>`).
    pub fn version(&self) -> u32 {
        self.settings.version
    }

    /// JoinWorld: the joining stream's first Step begins a new sequence.
    pub fn joined(&mut self) {
        self.phase = Phase::Begin;
    }

    /// One Step: begins a sequence (actions ignored) or applies the action for one control
    /// period; returns the state and the requested observations.
    pub fn step(
        &mut self,
        actions: &HashMap<u64, Tensor>,
        requested: &[u64],
    ) -> Result<StepResponse, RpcError> {
        let mut uids: Vec<u64> = Vec::with_capacity(requested.len());
        for &uid in requested {
            if !specs::is_observation(uid) {
                return Err(RpcError::invalid(format!(
                    "unknown observation uid {uid}; the observations are uids 1-{}",
                    specs::OBSERVATIONS.len()
                )));
            }
            if !uids.contains(&uid) {
                uids.push(uid);
            }
        }
        let state = match self.phase {
            Phase::Begin => self.begin()?,
            Phase::Running => self.advance(actions)?,
        };
        let mut out = StepResponse {
            state: state as i32,
            observations: HashMap::new(),
        };
        for uid in uids {
            out.observations.insert(uid, self.observation(uid));
        }
        Ok(out)
    }

    fn begin(&mut self) -> Result<EnvironmentStateType, RpcError> {
        let (seed, cfg) = match self.pending.take() {
            Some(p) => p,
            None => self.settings.episode(&Map::new(), &mut self.rng, None)?,
        };
        let (ep, _) = Episode::reset(seed, &cfg)?;
        self.last = Some(Last {
            result: None,
            params: *ep.params(),
            observation: ep.observe(),
        });
        self.episode = Some(ep);
        self.episode_seed = seed;
        self.steps = 0;
        self.phase = Phase::Running;
        Ok(EnvironmentStateType::Running)
    }

    fn advance(
        &mut self,
        actions: &HashMap<u64, Tensor>,
    ) -> Result<EnvironmentStateType, RpcError> {
        let ep = self
            .episode
            .as_mut()
            .expect("a running sequence has an episode");
        let mut params = *ep.params();
        for (&uid, t) in actions {
            if uid != ACTION {
                return Err(RpcError::invalid(format!(
                    "unknown action uid {uid}; the one action is uid {ACTION} (\"action\")"
                )));
            }
            let a = tensor::float_vector(t, 18, "action")?;
            if let Some(i) = a.iter().position(|x| !(-1.0..=1.0).contains(x)) {
                return Err(RpcError::invalid(format!(
                    "action[{i}] = {} is out of range: allowed [-1, 1]",
                    a[i]
                )));
            }
            params = action_to_cpg(&a)?;
        }
        let r = ep.step(&params)?;
        self.steps += 1;
        let state = if r.terminated {
            EnvironmentStateType::Terminated
        } else if self.steps >= self.settings.max_episode_steps {
            EnvironmentStateType::Interrupted
        } else {
            EnvironmentStateType::Running
        };
        if state != EnvironmentStateType::Running {
            self.phase = Phase::Begin;
        }
        self.last = Some(Last {
            observation: r.observation.clone(),
            result: Some(r),
            params,
        });
        Ok(state)
    }

    /// Observation `uid` after a step.
    fn observation(&self, uid: u64) -> Tensor {
        let last = self.last.as_ref().expect("a step leaves its results");
        let o = &last.observation;
        let info = last.result.as_ref().map(|r| &r.info);
        let pose = match info {
            Some(i) => i.pose,
            None => self
                .episode
                .as_ref()
                .map(|e| e.body_pose())
                .unwrap_or_default(),
        };
        match uid {
            1 if obs_version(self.settings.version) == 1 => {
                tensor::floats(o.to_vec_v1(), &[hexcpg_env::obs_layout::OBS_DIM_V1 as i32])
            }
            1 => tensor::floats(o.to_vec(), &[hexcpg_env::OBS_DIM as i32]),
            2 => tensor::double(last.result.as_ref().map_or(0.0, |r| r.reward)),
            3 => tensor::doubles(last.params.to_vec(), &[18]),
            4 => tensor::string(info.and_then(|i| i.fall_cause).map_or("", |c| c.as_str())),
            5 => tensor::boolean(info.is_some_and(|i| i.fell)),
            6 => tensor::boolean(info.is_some_and(|i| i.reached_goal)),
            7 => tensor::double(info.map_or(0.0, |i| i.progress)),
            8 => tensor::double(o.cross_track),
            9 => tensor::double(info.map_or(0.0, |i| i.reward_line_integral)),
            10 => tensor::doubles(
                vec![pose.x, pose.y, pose.z, pose.roll, pose.pitch, pose.yaw],
                &[6],
            ),
            11 => tensor::double(info.map_or_else(
                || self.episode.as_ref().map_or(0.0, |e| e.sim_time()),
                |i| i.sim_time,
            )),
            12 => tensor::uint64(info.map_or(0, |i| i.physics_steps)),
            13 => tensor::uint64(info.map_or(0, |i| i.ik_clamps)),
            14 => tensor::double(info.map_or(0.0, |i| i.max_joint_error)),
            15 => tensor::double(o.roughness),
            16 => tensor::double(o.curvature_cmd),
            17 => tensor::uint64(self.episode_seed),
            _ => unreachable!("uids are checked before the step"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensor::{floats, string, uint64};
    use tonic::Code;

    fn settings(pairs: &[(&str, Tensor)]) -> HashMap<String, Tensor> {
        pairs
            .iter()
            .map(|(k, t)| (k.to_string(), t.clone()))
            .collect()
    }

    /// A setting the world's task ignores is checked as if the task read it (design.md section
    /// 13): at CreateWorld and in a Reset, in-band INVALID_ARGUMENT naming it.
    #[test]
    fn a_setting_the_task_ignores_is_still_checked() {
        let cases = [
            (
                "curvature",
                "path",
                string("99"),
                "path = 99 is out of range",
            ),
            (
                "path",
                "curvature",
                tensor::double(1e9),
                "curvature = 1000000000 is out of range",
            ),
        ];
        for (task, key, bad, want) in cases {
            let e = WorldSettings::parse(&settings(&[
                ("task", string(task)),
                ("path", string("1")),
                (key, bad.clone()),
            ]))
            .unwrap_err();
            assert_eq!(e.code, Code::InvalidArgument);
            assert!(e.message.contains(want), "{task}/{key}: {}", e.message);
            let s =
                WorldSettings::parse(&settings(&[("task", string(task)), ("path", string("1"))]))
                    .unwrap();
            let mut w = World::new(s, 0);
            let e = w.reset(&settings(&[(key, bad)])).unwrap_err();
            assert_eq!(e.code, Code::InvalidArgument);
            assert!(
                e.message.contains(want),
                "reset {task}/{key}: {}",
                e.message
            );
            // A valid ignored value is accepted.
            let ok = if key == "path" {
                string("3")
            } else {
                tensor::double(1.5)
            };
            w.reset(&settings(&[(key, ok)])).unwrap();
        }
    }

    #[test]
    fn a_world_steps_the_in_process_episode_bit_for_bit() {
        let s = WorldSettings::parse(&settings(&[
            ("terrain", string("obstacles")),
            ("task", string("path")),
            ("path", tensor::double(2.0)),
        ]));
        // A float path index is not an evaluation path.
        assert!(s.is_err());
        let s = WorldSettings::parse(&settings(&[
            ("terrain", string("obstacles")),
            ("task", string("path")),
            ("path", string("2")),
        ]))
        .unwrap();
        let mut w = World::new(s, 0);
        w.reset(&settings(&[("episode_seed", uint64(11))])).unwrap();
        let first = w.step(&HashMap::new(), &[1]).unwrap();
        assert_eq!(first.state, EnvironmentStateType::Running as i32);
        // The world's default `version` 0: HexCPG-v0's physics.
        let base = base_config(0, 0.5, "impulse", None).unwrap();
        let mut opts = Map::new();
        for (k, v) in [
            ("terrain", Value::from("obstacles")),
            ("obstacle_height", Value::from(0.05)),
            ("density", Value::from(2.0)),
            ("robot", Value::from("standard")),
            ("path", Value::from("2")),
        ] {
            opts.insert(k.into(), v);
        }
        let cfg = episode_config(&base, "path", &opts, 11).unwrap();
        let (mut ep, _) = Episode::reset(11, &cfg).unwrap();
        assert_eq!(
            first.observations[&1],
            tensor::floats(ep.observe().to_vec(), &[29])
        );
        for i in 0..5 {
            let a = vec![(i as f32) * 0.1 - 0.2; 18];
            let r = w
                .step(
                    &HashMap::from([(ACTION, floats(a.clone(), &[18]))]),
                    &[1, 2],
                )
                .unwrap();
            let want = ep
                .step(&action_to_cpg(&a.iter().map(|&x| x as f64).collect::<Vec<_>>()).unwrap())
                .unwrap();
            assert_eq!(
                r.observations[&1],
                tensor::floats(want.observation.to_vec(), &[29])
            );
            assert_eq!(r.observations[&2], tensor::double(want.reward));
        }
    }

    #[test]
    fn sequences_end_interrupted_at_the_limit_and_a_bad_reset_changes_nothing() {
        let s = WorldSettings::parse(&settings(&[("max_episode_steps", uint64(2))])).unwrap();
        let mut w = World::new(s, 5);
        let st = |w: &mut World| w.step(&HashMap::new(), &[]).unwrap().state;
        assert_eq!(st(&mut w), EnvironmentStateType::Running as i32);
        assert_eq!(st(&mut w), EnvironmentStateType::Running as i32);
        assert_eq!(st(&mut w), EnvironmentStateType::Interrupted as i32);
        assert_eq!(st(&mut w), EnvironmentStateType::Running as i32);
        let e = w
            .reset(&settings(&[("terrain", string("lava"))]))
            .unwrap_err();
        assert!(e.message.contains("terrain"), "{e}");
        assert_eq!(w.phase, Phase::Running);
        let e = w.reset(&settings(&[("gravity", uint64(1))])).unwrap_err();
        assert!(
            e.message.contains("unknown reset setting \"gravity\""),
            "{e}"
        );
    }
}
