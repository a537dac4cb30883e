//! The environment's settings: the keywords of `HexCPG-v0` turned into an [`EpisodeConfig`].
//!
//! One implementation for every front end: the Python env (`hexcpg.HexCPGEnv`, through
//! `_core.base_config` and `_core.episode_config`) and the dm_env_rpc server (`hexcpg serve`'s
//! CreateWorld and Reset settings) build each episode's configuration here, so both accept the
//! same values and reject a bad one with the same message, which names the setting and what is
//! allowed.
//!
//! Two steps, as the env does them:
//!
//! 1. [`base_config`]: once per env (world), the default [`EpisodeConfig`] on the env
//!    version's physics ([`version_physics`]) with the env's `control_period`, `joints` and the
//!    `config` overrides merged in (an unknown key is an error naming its dotted path).
//! 2. [`episode_config`]: once per episode, the per-episode options (`curvature`, `path`,
//!    `terrain`, `obstacle_height`, `density`, `robot`) applied to the base, with the random
//!    choices already drawn by the caller (the Python env draws them from Gymnasium's
//!    `np_random`, the server from its world's generator), then validated. Every option
//!    given is checked, also one the task does not read (`path` on a curvature task,
//!    `curvature` on a path): such an option is checked as if the task read it and, when
//!    valid, ignored (`check_ignored`), so a mistyped value is never silently dropped.
//!
//! Values arrive as JSON ([`serde_json::Value`]) because both front ends hold loosely typed
//! values (Python objects, dm_env_rpc tensors); a value of the wrong kind is an error, never a
//! guess.

use serde_json::{Map, Value};

use crate::config::{EpisodeConfig, PhysicsConfig};
use crate::error::ConfigError;
use crate::path::{evaluation_path, random_path, Polyline, NUM_EVALUATION_PATHS};
use crate::robot::{RobotModel, ROBOT_PRESETS};

/// The env's tasks (`task=`): hold a commanded curvature, or follow a path.
pub const TASKS: [&str; 2] = ["curvature", "path"];

/// The terrains an episode can have (`terrain=`, besides `"random"`, which draws one of them).
pub const TERRAINS: [&str; 3] = ["flat", "obstacles", "course"];

/// The per-episode options [`episode_config`] reads (each also a `reset(options=...)` key of
/// the Python env and a Reset setting of the server).
pub const EPISODE_OPTIONS: [&str; 6] = [
    "curvature",
    "path",
    "terrain",
    "obstacle_height",
    "density",
    "robot",
];

/// The env versions, `HexCPG-v0` to `-v3`: `0..ENV_VERSIONS`.
pub const ENV_VERSIONS: u32 = 4;

/// The physics of env version `version` (`HexCPG-v<version>`): [`PhysicsConfig::V0`] (240 Hz,
/// 1 x 4 PGS passes) for 0 and 1, the default (120 Hz, 2 x 4) for 2 and 3.
///
/// | version | physics | observation |
/// |---|---|---|
/// | 0 | [`PhysicsConfig::V0`] | 29 entries |
/// | 1 | [`PhysicsConfig::V0`] | 30 (the obstacle ahead `H` appended) |
/// | 2 | [`PhysicsConfig::default`] | 29 |
/// | 3 | [`PhysicsConfig::default`] | 30 |
pub fn version_physics(version: u32) -> Result<PhysicsConfig, ConfigError> {
    match version {
        0 | 1 => Ok(PhysicsConfig::V0),
        2 | 3 => Ok(PhysicsConfig::default()),
        _ => Err(ConfigError::invalid(
            "version",
            format!("must be 0 to {}, got {version}", ENV_VERSIONS - 1),
        )),
    }
}

/// The observation's layout of env version `version` (valid per [`version_physics`]): 0 for
/// versions 0 and 2 (29 entries), 1 for 1 and 3 (the obstacle ahead `H` appended).
pub fn obs_version(version: u32) -> u32 {
    version % 2
}

/// Merges `over` into `base` recursively (objects into objects, anything else replaced);
/// `at` is the dotted name of `base` for the message of an unknown key.
pub fn merge(base: &mut Value, over: &Value, at: &str) -> Result<(), ConfigError> {
    let Some(over) = over.as_object() else {
        return Err(ConfigError::invalid(
            at,
            format!("must be an object (dict), got {}", kind(over)),
        ));
    };
    let Some(base_map) = base.as_object_mut() else {
        return Err(ConfigError::invalid(at, "is not an object"));
    };
    for (k, v) in over {
        let Some(slot) = base_map.get_mut(k) else {
            let mut allowed: Vec<&String> = base_map.keys().collect();
            allowed.sort();
            return Err(ConfigError::invalid(
                at,
                format!("unknown key {k:?}; allowed: {allowed:?}"),
            ));
        };
        if v.is_object() && slot.is_object() {
            merge(slot, v, &format!("{at}.{k}"))?;
        } else {
            *slot = v.clone();
        }
    }
    Ok(())
}

/// The env's base configuration: the default [`EpisodeConfig`] on env version `version`'s
/// physics ([`version_physics`]) with `control_period` (s), `joints` (`"impulse"` or
/// `"multibody"`) and the overrides `config` (an object of `EpisodeConfig` fields, merged by
/// [`merge`]) applied. Validated by [`episode_config`].
pub fn base_config(
    version: u32,
    control_period: f64,
    joints: &str,
    config: Option<&Value>,
) -> Result<Value, ConfigError> {
    if !["impulse", "multibody"].contains(&joints) {
        return Err(ConfigError::invalid(
            "joints",
            format!("must be 'impulse' or 'multibody', got {joints:?}"),
        ));
    }
    let physics = version_physics(version)?;
    let mut base = serde_json::to_value(EpisodeConfig {
        physics,
        ..Default::default()
    })
    .expect("config serialises");
    base["control_period"] = number(control_period, "control_period")?;
    base["physics"]["joints"] = Value::from(joints);
    if let Some(over) = config {
        merge(&mut base, over, "config")?;
    }
    Ok(base)
}

/// The configuration of one episode: `base` (from [`base_config`]) with the per-episode
/// `options` (keys of [`EPISODE_OPTIONS`], random choices already drawn) for `task`, and the
/// episode's `seed` (a `path` of `"random"` is the seeded random path of `seed`). Validated.
///
/// | option | value |
/// |---|---|
/// | `curvature` | number, 1/m (task `"curvature"`) |
/// | `path` | 1 to 3 (an evaluation path; an int or its digit string), `"random"`, or 2+ `[x, y]` waypoints (m) (task `"path"`) |
/// | `terrain` | one of [`TERRAINS`] |
/// | `obstacle_height` | number, m |
/// | `density` | number, obstacles per m^2 |
/// | `robot` | a preset name ([`ROBOT_PRESETS`]) or an object of `RobotModel` fields over the standard robot |
pub fn episode_config(
    base: &Value,
    task: &str,
    options: &Map<String, Value>,
    seed: u64,
) -> Result<EpisodeConfig, ConfigError> {
    if let Some(k) = options
        .keys()
        .find(|k| !EPISODE_OPTIONS.contains(&k.as_str()))
    {
        return Err(ConfigError::invalid(
            k,
            format!("unknown option; allowed: {EPISODE_OPTIONS:?}"),
        ));
    }
    let get = |k: &str| {
        options
            .get(k)
            .ok_or_else(|| ConfigError::invalid(k, "missing"))
    };
    let mut cfg = base.clone();
    let terrain = get("terrain")?;
    match terrain.as_str() {
        Some(t) if TERRAINS.contains(&t) => cfg["terrain"]["kind"] = Value::from(t),
        _ => {
            return Err(ConfigError::invalid(
                "terrain",
                format!("must be one of {TERRAINS:?} or 'random', got {terrain}"),
            ))
        }
    }
    cfg["terrain"]["obstacle_height"] = real(get("obstacle_height")?, "obstacle_height")?;
    cfg["terrain"]["density"] = real(get("density")?, "density")?;
    cfg["robot"] = robot(get("robot")?)?;
    check_ignored(task, options)?;
    cfg["task"] = match task {
        "curvature" => {
            serde_json::json!({"kind": "curvature", "c": curvature(get("curvature")?)?})
        }
        "path" => serde_json::json!({"kind": "path", "waypoints": path(get("path")?, seed)?}),
        _ => {
            return Err(ConfigError::invalid(
                "task",
                format!("must be one of {TASKS:?}, got {task:?}"),
            ))
        }
    };
    let cfg: EpisodeConfig =
        serde_json::from_value(cfg).map_err(|e| ConfigError::invalid("config", e.to_string()))?;
    cfg.validate()?;
    Ok(cfg)
}

/// The largest commanded curvature's magnitude (1/m), as [`TaskConfig::Curvature`]'s `c`.
///
/// [`TaskConfig::Curvature`]: crate::config::TaskConfig::Curvature
pub const MAX_CURVATURE: f64 = 2.0;

/// A `curvature` option's value: a number in `[-MAX_CURVATURE, MAX_CURVATURE]` 1/m.
fn curvature(v: &Value) -> Result<Value, ConfigError> {
    let c = real(v, "curvature")?;
    let x = c.as_f64().expect("a number");
    ConfigError::check_range("curvature", x, -MAX_CURVATURE, MAX_CURVATURE)?;
    Ok(c)
}

/// The rule for the options a task does not read (`curvature` on a path, `path` on a
/// curvature task): each one given is type- and range-checked as if the task read it (an
/// ignored `curvature` may also be `"random"`, which is then never drawn), and, when valid,
/// accepted and ignored. So a value the other task would reject is rejected here too, with
/// the same message, and a valid one never changes the episode.
fn check_ignored(task: &str, options: &Map<String, Value>) -> Result<(), ConfigError> {
    if task != "curvature" {
        if let Some(c) = options.get("curvature") {
            if c.as_str() != Some("random") {
                curvature(c)?;
            }
        }
    }
    if task != "path" {
        if let Some(p) = options.get("path") {
            if p.as_str() != Some("random") {
                let wp: Vec<[f64; 2]> = serde_json::from_value(path(p, 0)?)
                    .map_err(|e| ConfigError::invalid("path", e.to_string()))?;
                Polyline::new(&wp).map_err(|e| e.within("path"))?;
            }
        }
    }
    Ok(())
}

/// The robot model of a preset name or of an object of fields over the standard robot.
fn robot(v: &Value) -> Result<Value, ConfigError> {
    let mut standard = serde_json::to_value(RobotModel::standard()).expect("robot serialises");
    match v {
        Value::String(name) => {
            let m = RobotModel::preset(name).map_err(|_| {
                ConfigError::invalid(
                    "robot",
                    format!("must be one of {ROBOT_PRESETS:?} or a dict, got {name:?}"),
                )
            })?;
            Ok(serde_json::to_value(m).expect("robot serialises"))
        }
        Value::Object(_) => {
            merge(&mut standard, v, "robot")?;
            Ok(standard)
        }
        _ => Err(ConfigError::invalid(
            "robot",
            format!(
                "must be a preset name {ROBOT_PRESETS:?} or a dict, got {}",
                kind(v)
            ),
        )),
    }
}

/// The waypoints of a `path` option.
fn path(v: &Value, seed: u64) -> Result<Value, ConfigError> {
    let n = match v {
        Value::String(s) if s == "random" => return Ok(Value::from(random_path_json(seed))),
        Value::String(s) if !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) => {
            s.parse::<u64>().ok()
        }
        Value::Number(x) if x.is_u64() || x.is_i64() => {
            // A negative number is out of range as given (its value in the message).
            if let Some(i) = x.as_i64().filter(|i| *i < 0) {
                return Err(ConfigError::OutOfRange {
                    field: "path".into(),
                    value: i as f64,
                    allowed: format!("[1, {NUM_EVALUATION_PATHS}]"),
                });
            }
            x.as_u64()
        }
        Value::Array(rows) => return waypoints(rows),
        _ => {
            return Err(ConfigError::invalid(
                "path",
                format!(
                    "must be 1..{NUM_EVALUATION_PATHS}, 'random' or a list of [x, y] waypoints, got {v}"
                ),
            ))
        }
    };
    let n = n.unwrap_or(0);
    if n == 0 || n > NUM_EVALUATION_PATHS as u64 {
        return Err(ConfigError::OutOfRange {
            field: "path".into(),
            value: n as f64,
            allowed: format!("[1, {NUM_EVALUATION_PATHS}]"),
        });
    }
    let wp = evaluation_path(n as usize)?;
    Ok(serde_json::to_value(wp).expect("waypoints serialise"))
}

fn random_path_json(seed: u64) -> Vec<Value> {
    random_path(seed)
        .into_iter()
        .map(|p| Value::from(p.to_vec()))
        .collect()
}

/// Waypoints given as rows `[x, y]` of numbers.
fn waypoints(rows: &[Value]) -> Result<Value, ConfigError> {
    let bad = |i: usize| {
        ConfigError::invalid(
            "path",
            format!("waypoints must have shape (n, 2) of numbers; row {i} is not [x, y]"),
        )
    };
    let mut out = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        let r = r.as_array().ok_or_else(|| bad(i))?;
        if r.len() != 2 {
            return Err(bad(i));
        }
        let x = r[0].as_f64().ok_or_else(|| bad(i))?;
        let y = r[1].as_f64().ok_or_else(|| bad(i))?;
        out.push(Value::from(vec![x, y]));
    }
    Ok(Value::Array(out))
}

/// A real number option (finite; its range is checked by [`EpisodeConfig::validate`]).
fn real(v: &Value, field: &str) -> Result<Value, ConfigError> {
    match v.as_f64() {
        Some(x) => number(x, field),
        None => Err(ConfigError::invalid(
            field,
            format!("must be a number, got {}", kind(v)),
        )),
    }
}

fn number(x: f64, field: &str) -> Result<Value, ConfigError> {
    serde_json::Number::from_f64(x)
        .map(Value::Number)
        .ok_or(ConfigError::NotFinite {
            field: field.to_string(),
            value: x,
        })
}

/// The kind of a JSON value, for messages.
fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "None",
        Value::Bool(_) => "a bool",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "a list",
        Value::Object(_) => "a dict",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TaskConfig;
    use serde_json::json;

    fn opts(v: Value) -> Map<String, Value> {
        v.as_object().unwrap().clone()
    }

    fn defaults() -> Map<String, Value> {
        opts(
            json!({"curvature": 0.0, "path": "random", "terrain": "flat",
                    "obstacle_height": 0.05, "density": 2.0, "robot": "standard"}),
        )
    }

    #[test]
    fn defaults_give_the_default_config() {
        let base = base_config(2, 0.5, "impulse", None).unwrap();
        let cfg = episode_config(&base, "curvature", &defaults(), 1).unwrap();
        assert_eq!(cfg, EpisodeConfig::default());
    }

    #[test]
    fn versions_0_and_1_keep_the_240_hz_physics_and_2_and_3_take_the_default() {
        for v in 0..ENV_VERSIONS {
            let base = base_config(v, 0.5, "impulse", None).unwrap();
            let cfg = episode_config(&base, "curvature", &defaults(), 1).unwrap();
            let want = if v < 2 {
                PhysicsConfig::V0
            } else {
                PhysicsConfig::default()
            };
            assert_eq!(cfg.physics, want, "version {v}");
            assert_eq!(obs_version(v), v % 2);
        }
        assert_eq!(PhysicsConfig::V0.rate_hz, 240.0);
        assert_eq!(PhysicsConfig::V0.pgs_iterations, 4);
        assert_ne!(PhysicsConfig::V0, PhysicsConfig::default());
        // A config override still wins over the version's physics.
        let over = json!({"physics": {"rate_hz": 120.0}});
        let base = base_config(0, 0.5, "impulse", Some(&over)).unwrap();
        assert_eq!(base["physics"]["rate_hz"], json!(120.0));
        assert_eq!(base["physics"]["pgs_iterations"], json!(4));
        let e = base_config(4, 0.5, "impulse", None)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("version: must be 0 to 3"), "{e}");
    }

    #[test]
    fn every_option_lands_in_its_field() {
        let base = base_config(2, 0.25, "multibody", Some(&json!({"k_e": 2.0}))).unwrap();
        let mut o = defaults();
        o.insert("terrain".into(), json!("obstacles"));
        o.insert("obstacle_height".into(), json!(0.1));
        o.insert("density".into(), json!(3.0));
        o.insert("robot".into(), json!("weak-leg"));
        o.insert("path".into(), json!("2"));
        let cfg = episode_config(&base, "path", &o, 7).unwrap();
        assert_eq!(cfg.control_period, 0.25);
        assert_eq!(cfg.k_e, 2.0);
        assert_eq!(cfg.terrain.obstacle_height, 0.1);
        assert_eq!(cfg.terrain.density, 3.0);
        assert_eq!(cfg.robot, RobotModel::weak_leg());
        let want = evaluation_path(2).unwrap();
        assert_eq!(cfg.task, TaskConfig::Path { waypoints: want });
        o.insert("path".into(), json!("random"));
        let cfg = episode_config(&base, "path", &o, 7).unwrap();
        assert_eq!(
            cfg.task,
            TaskConfig::Path {
                waypoints: random_path(7)
            }
        );
    }

    #[test]
    fn a_valid_ignored_option_changes_nothing() {
        let base = base_config(2, 0.5, "impulse", None).unwrap();
        let mut o = defaults();
        o.insert("path".into(), json!(2));
        let path = episode_config(&base, "path", &o, 3).unwrap();
        for c in [json!(1.5), json!("random"), json!(-2.0)] {
            o.insert("curvature".into(), c);
            assert_eq!(episode_config(&base, "path", &o, 3).unwrap(), path);
        }
        let curv = episode_config(&base, "curvature", &defaults(), 3).unwrap();
        for p in [json!(3), json!("1"), json!([[0.0, 0.0], [4.0, 1.0]])] {
            let mut o = defaults();
            o.insert("path".into(), p);
            assert_eq!(episode_config(&base, "curvature", &o, 3).unwrap(), curv);
        }
    }

    #[test]
    fn bad_values_name_the_setting() {
        let base = base_config(2, 0.5, "impulse", None).unwrap();
        let cases = [
            ("terrain", json!("lava"), "terrain: must be one of"),
            ("path", json!(4), "path = 4 is out of range"),
            ("path", json!([[0.0, 0.0], [1.0]]), "row 1"),
            ("robot", json!("tall"), "robot: must be one of"),
            ("robot", json!({"wings": 2}), "robot: unknown key \"wings\""),
            ("density", json!("many"), "density: must be a number"),
            ("density", json!(99.0), "terrain.density"),
        ];
        for (k, v, want) in cases {
            let mut o = defaults();
            o.insert(k.into(), v);
            let task = if k == "path" { "path" } else { "curvature" };
            let e = episode_config(&base, task, &o, 0).unwrap_err().to_string();
            assert!(e.contains(want), "{k}: {e:?} lacks {want:?}");
        }
        let e = base_config(2, 0.5, "impulse", Some(&json!({"physics": {"warp": 1}}))).unwrap_err();
        assert!(
            e.to_string().starts_with("config.physics: unknown key"),
            "{e}"
        );
        assert!(base_config(2, 0.5, "soft", None).is_err());
        // An option the task ignores is checked as if it read it, and then ignored.
        let ignored = [
            ("curvature", "path", json!(99), "path = 99 is out of range"),
            ("curvature", "path", json!(-3), "path = -3 is out of range"),
            ("curvature", "path", json!([[0.0, 0.0]]), "path.waypoints"),
            ("curvature", "path", json!("nine"), "path: must be 1..3"),
            (
                "path",
                "curvature",
                json!(1e9),
                "curvature = 1000000000 is out of range",
            ),
            (
                "path",
                "curvature",
                json!("left"),
                "curvature: must be a number",
            ),
            (
                "curvature",
                "curvature",
                json!(7.0),
                "curvature = 7 is out of range",
            ),
        ];
        for (task, k, v, want) in ignored {
            let mut o = defaults();
            o.insert("path".into(), json!(2));
            o.insert(k.into(), v);
            let e = episode_config(&base, task, &o, 0).unwrap_err().to_string();
            assert!(e.contains(want), "{task}/{k}: {e:?} lacks {want:?}");
        }
        let mut o = defaults();
        o.insert("gravity".into(), json!(1.0));
        assert!(episode_config(&base, "curvature", &o, 0)
            .unwrap_err()
            .to_string()
            .contains("gravity"));
    }
}
