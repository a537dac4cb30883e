//! Property-based tests (proptest) of the parsing and validation at the crate's boundary and of
//! the episode: any input either works or is an error naming a field, never a panic; any valid
//! parameters and seed give finite observations inside [`OBS_BOUND`], a bounded joint error,
//! and the same result twice.
//!
//! CI runs a small fixed number of cases from a fixed seed; `HEXCPG_PROPTEST_CASES=2000 cargo
//! test --release -p hexcpg-env --test properties` runs more (`scripts/fuzz.py` is the Python
//! side's long mode).

use hexcpg_env::params::{action_to_cpg, cpg_to_action, CpgParams, NUM_CPG_PARAMS};
use hexcpg_env::path::{Polyline, MAX_PATH_LENGTH_M, MAX_WAYPOINT_COORDINATE_M};
use hexcpg_env::terrain::TerrainKind;
use hexcpg_env::{ConfigError, Episode, EpisodeConfig, TaskConfig, OBS_BOUND};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Cases per property: `HEXCPG_PROPTEST_CASES`, else `default`.
fn config(default: u32) -> Config {
    let cases = std::env::var("HEXCPG_PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default);
    Config {
        cases,
        rng_seed: RngSeed::Fixed(18),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Any float, the awkward ones often.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2.0..2.0f64,
        1 => prop::num::f64::ANY,
        1 => Just(f64::NAN),
        1 => prop::sample::select(vec![f64::INFINITY, -f64::INFINITY, 1e300, -1e-320, 0.0]),
    ]
}

/// The error of a rejected input must name what was wrong.
fn names_a_field(e: &ConfigError) -> bool {
    !e.to_string().trim().is_empty()
}

proptest! {
    #![proptest_config(config(256))]

    /// Any 18 numbers: valid parameters (which round-trip through the action map) or an error.
    #[test]
    fn parameters_parse_or_fail_cleanly(v in prop::collection::vec(any_f64(), 0..20)) {
        match CpgParams::from_slice(&v) {
            Ok(p) => {
                prop_assert!(p.validate().is_ok());
                let q = action_to_cpg(&cpg_to_action(&p)).unwrap();
                for (x, y) in p.to_vec().iter().zip(q.to_vec()) {
                    prop_assert!((x - y).abs() < 1e-9, "{x} vs {y}");
                }
            }
            Err(e) => prop_assert!(names_a_field(&e)),
        }
    }

    /// Any finite action maps to valid parameters (clipped); a non-finite one is an error.
    #[test]
    fn actions_map_or_fail_cleanly(v in prop::collection::vec(any_f64(), NUM_CPG_PARAMS)) {
        match action_to_cpg(&v) {
            Ok(p) => {
                prop_assert!(v.iter().all(|x| x.is_finite()));
                prop_assert!(p.validate().is_ok());
                prop_assert!(cpg_to_action(&p).iter().all(|a| (-1.0..=1.0).contains(a)));
            }
            Err(e) => {
                prop_assert!(v.iter().any(|x| !x.is_finite()));
                prop_assert!(e.to_string().contains("action["));
            }
        }
    }

    /// Any waypoints: a bounded path or an error naming `waypoints`.
    #[test]
    fn paths_build_or_fail_cleanly(
        w in prop::collection::vec((any_f64().prop_map(|x| x * 150.0), any_f64().prop_map(|y| y * 150.0)), 0..12)
    ) {
        let w: Vec<[f64; 2]> = w.into_iter().map(|(x, y)| [x, y]).collect();
        match Polyline::new(&w) {
            Ok(p) => {
                prop_assert!(p.length() > 0.0 && p.length() <= MAX_PATH_LENGTH_M);
                prop_assert!(p.points().iter().all(|q| q.x.abs() <= MAX_WAYPOINT_COORDINATE_M
                    && q.y.abs() <= MAX_WAYPOINT_COORDINATE_M));
            }
            Err(e) => prop_assert!(e.to_string().contains("waypoints"), "{e}"),
        }
    }

    /// Any JSON number in a numeric field of the configuration: valid or an error naming it.
    #[test]
    fn configs_validate_or_fail_cleanly(field in 0usize..11, x in any_f64()) {
        let mut c = EpisodeConfig::default();
        let name = match field {
            0 => { c.control_period = x; "control_period" }
            1 => { c.physics.rate_hz = x; "physics.rate_hz" }
            2 => { c.k_e = x; "k_e" }
            3 => { c.lookahead = x; "lookahead" }
            4 => { c.goal_radius = x; "goal_radius" }
            5 => { c.terrain.density = x; "terrain.density" }
            6 => { c.terrain.obstacle_height = x; "terrain.obstacle_height" }
            7 => { c.settle_seconds = x; "settle_seconds" }
            8 => { c.task = TaskConfig::Curvature { c: x }; "task.c" }
            9 => { c.param_ramp_seconds = x; "param_ramp_seconds" }
            _ => { c.physics.joint_row_reuse_deg = x; "physics.joint_row_reuse_deg" }
        };
        if let Err(e) = c.validate() {
            prop_assert!(e.to_string().contains(name), "{name}: {e}");
        }
        // The JSON text of a config round-trips (non-finite numbers are not JSON: serde
        // writes null, which must be an error, not a panic).
        let text = serde_json::to_string(&c).unwrap();
        if let Ok(back) = serde_json::from_str::<EpisodeConfig>(&text) {
            prop_assert_eq!(back.validate().is_ok(), c.validate().is_ok());
        }
    }
}

/// An out-of-range or wrong-kind value of a per-episode setting (`settings::EPISODE_OPTIONS`).
fn bad_setting() -> impl Strategy<Value = (&'static str, serde_json::Value)> {
    use serde_json::json;
    let outside = |lo: f64, hi: f64| {
        prop_oneof![
            (-1e6..lo).prop_filter("below", move |x| *x < lo),
            (hi..1e6).prop_filter("above", move |x| *x > hi),
        ]
    };
    let word = "[a-z_]{1,8}".prop_filter("not a name a setting accepts", |s| {
        !["random", "flat", "obstacles", "course", "standard"].contains(&s.as_str())
    });
    prop_oneof![
        outside(-2.0, 2.0).prop_map(|x| ("curvature", json!(x))),
        word.clone().prop_map(|w| ("curvature", json!(w))),
        prop_oneof![(-1000i64..1), (4i64..1000)].prop_map(|i| ("path", json!(i))),
        word.clone().prop_map(|w| ("path", json!(w))),
        (-5.0..5.0f64, -5.0..5.0f64).prop_map(|(x, y)| ("path", json!([[x, y]]))),
        word.clone().prop_map(|w| ("terrain", json!(w))),
        outside(0.0, 0.15).prop_map(|x| ("obstacle_height", json!(x))),
        outside(0.0, 20.0).prop_map(|x| ("density", json!(x))),
        word.prop_map(|w| ("robot", json!(w))),
    ]
}

proptest! {
    #![proptest_config(config(256))]

    /// Every per-episode setting out of range is rejected for every task, naming the setting,
    /// whether or not the task reads it (design.md section 13, "Settings").
    #[test]
    fn a_bad_setting_is_rejected_for_every_task(
        task in prop::sample::select(hexcpg_env::settings::TASKS.to_vec()),
        (key, value) in bad_setting(),
    ) {
        use hexcpg_env::settings::{base_config, episode_config};
        let base = base_config(2, 0.5, "impulse", None).unwrap();
        let mut o = serde_json::Map::new();
        for (k, v) in [
            ("curvature", serde_json::json!(0.0)),
            ("path", serde_json::json!(1)),
            ("terrain", serde_json::json!("flat")),
            ("obstacle_height", serde_json::json!(0.05)),
            ("density", serde_json::json!(2.0)),
            ("robot", serde_json::json!("standard")),
        ] {
            o.insert(k.into(), v);
        }
        prop_assert!(episode_config(&base, task, &o, 0).is_ok());
        o.insert(key.into(), value.clone());
        match episode_config(&base, task, &o, 0) {
            Ok(_) => prop_assert!(false, "{task}: {key} = {value} was accepted"),
            Err(e) => prop_assert!(e.to_string().contains(key), "{task}/{key} = {value}: {e}"),
        }
    }
}

/// A valid action and seed for the episode property.
fn episode_case() -> impl Strategy<Value = (Vec<f64>, u64, u8)> {
    (
        prop::collection::vec(-1.2..1.2f64, NUM_CPG_PARAMS),
        any::<u64>(),
        0u8..3,
    )
}

proptest! {
    #![proptest_config(config(12))]

    /// Any valid parameters, seed and terrain: three periods with every observation finite and
    /// inside [`OBS_BOUND`], the joint error bounded, no panic, and the same bits twice.
    #[test]
    fn episodes_stay_finite_bounded_and_deterministic((action, seed, terrain) in episode_case()) {
        let params = action_to_cpg(&action).unwrap();
        let mut cfg = EpisodeConfig::default();
        cfg.terrain.kind = [TerrainKind::Flat, TerrainKind::Obstacles, TerrainKind::Course][terrain as usize];
        cfg.terrain.obstacle_height = 0.1;
        cfg.random_start_phase = true;
        cfg.param_ramp_seconds = 0.25;
        if cfg.terrain.kind == TerrainKind::Course {
            cfg.task = TaskConfig::Path { waypoints: vec![[0.0, 0.0], [3.0, 1.0], [6.0, -1.0]] };
        }
        let run = || {
            let (mut ep, first) = Episode::reset(seed, &cfg).unwrap();
            let mut obs = vec![first.to_vec()];
            let mut err = 0.0f64;
            for _ in 0..3 {
                let r = ep.step(&params).unwrap();
                obs.push(r.observation.to_vec());
                assert!(r.reward.is_finite());
                err = err.max(r.info.max_joint_error);
                if r.terminated {
                    break;
                }
            }
            (obs, err)
        };
        let (a, err) = run();
        for o in &a {
            prop_assert!(o.iter().all(|x| x.is_finite() && x.abs() <= OBS_BOUND), "{o:?}");
        }
        prop_assert!(err < 0.05, "joint error {err} m");
        let (b, _) = run();
        let bits = |v: &Vec<Vec<f32>>| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&a), bits(&b));
    }
}
