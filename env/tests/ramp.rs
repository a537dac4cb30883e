//! The closed loop's episode options: the parameter ramp and the random start phase (both off
//! by default, so the GA's episodes are unchanged).

use hexcpg_env::episode::{blend_params, start_phase_for_seed};
use hexcpg_env::params::Gait;
use hexcpg_env::{Episode, EpisodeConfig};
use std::f64::consts::PI;

#[test]
fn both_options_are_off_by_default() {
    let c = EpisodeConfig::default();
    assert_eq!(c.param_ramp_seconds, 0.0);
    assert!(!c.random_start_phase);
    // A config JSON without these keys still parses (serde defaults).
    let old: EpisodeConfig = serde_json::from_str(r#"{"control_period": 0.5}"#).unwrap();
    assert_eq!(old, c);
    let mut bad = c.clone();
    bad.param_ramp_seconds = -1.0;
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("param_ramp_seconds"));
}

#[test]
fn blend_goes_along_the_shorter_arc() {
    let from = Gait::Tripod.default_params().expand();
    let mut to = Gait::Tripod.default_params();
    to.a1 = 0.12;
    to.k = [0.1, PI, PI, PI, 6.2];
    let to = to.expand();
    assert_eq!(blend_params(&from, &to, 1.0), to);
    assert_eq!(blend_params(&from, &to, 0.0), from);
    let half = blend_params(&from, &to, 0.5);
    assert!((half.a[0] - 0.10).abs() < 1e-12);
    // pi -> 0.1 and pi -> 6.2: the shorter arcs pass through pi/2-ish and 3pi/2-ish.
    assert!(
        (half.k[0] - (PI + 0.1) / 2.0).abs() < 1e-12,
        "{}",
        half.k[0]
    );
    assert!(
        (half.k[4] - (PI + 6.2) / 2.0).abs() < 1e-12,
        "{}",
        half.k[4]
    );
    half.validate().unwrap();
    // Across the 0 / 2 pi seam.
    let mut a = Gait::Tripod.default_params();
    a.k = [6.0; 5];
    let mut b = a;
    b.k = [0.2; 5];
    let m = blend_params(&a.expand(), &b.expand(), 0.5);
    let expect = (6.0 + (0.2 + 2.0 * PI - 6.0) / 2.0) % (2.0 * PI);
    assert!((m.k[0] - expect).abs() < 1e-12, "{} vs {expect}", m.k[0]);
}

#[test]
fn the_ramp_changes_only_later_periods_and_the_start_phase_changes_runs() {
    let tripod = Gait::Tripod.default_params().expand();
    let mut turn = Gait::Tripod.default_params();
    turn.a1 = 0.12;
    turn.a2 = 0.04;
    let turn = turn.expand();
    let run = |cfg: &EpisodeConfig, seed: u64| {
        let (mut ep, _) = Episode::reset(seed, cfg).unwrap();
        let r1 = ep.step(&tripod).unwrap().info.pose;
        let r2 = ep.step(&turn).unwrap().info.pose;
        (r1, r2, *ep.params())
    };
    let plain = EpisodeConfig::default();
    let ramped = EpisodeConfig {
        param_ramp_seconds: 0.25,
        ..Default::default()
    };
    let (p1, p2, pp) = run(&plain, 0);
    let (q1, q2, qp) = run(&ramped, 0);
    assert_eq!(
        p1, q1,
        "the first period ramps from the settled tripod: tripod -> tripod is no change"
    );
    assert_ne!(p2, q2, "the ramp changes the second period");
    assert_eq!(pp, turn);
    assert_eq!(
        qp, turn,
        "a ramp shorter than the period ends on the new parameters"
    );
    // A non-tripod first step: without a ramp the feet jump onto its cycles, with one they blend.
    let first = |cfg: &EpisodeConfig| {
        let (mut ep, _) = Episode::reset(0, cfg).unwrap();
        ep.step(&turn).unwrap().info.pose
    };
    assert_ne!(first(&plain), first(&ramped));
    // Same seed, same run; the random start phase makes flat runs differ by seed.
    let rnd = EpisodeConfig {
        random_start_phase: true,
        ..Default::default()
    };
    assert_eq!(run(&rnd, 3).1, run(&rnd, 3).1);
    assert_ne!(run(&rnd, 3).1, run(&rnd, 4).1);
    assert_eq!(
        run(&plain, 3).1,
        run(&plain, 4).1,
        "flat ground without it: seeds agree"
    );
    let s = start_phase_for_seed(7);
    assert!((0.0..2.0 * PI).contains(&s));
    assert_eq!(s, start_phase_for_seed(7));
}
