//! Episode-level tests: walking, turning, climbing, determinism, batching, errors.

use hexcpg_env::batch::BatchEpisodes;
use hexcpg_env::params::{CpgParams, Gait, PgmParams};
use hexcpg_env::robot::ROBOT_GROUP;
use hexcpg_env::sensing::{HeightMap, HeightMapConfig, RayScene};
use hexcpg_env::terrain::{BoxObstacle, Terrain, TerrainConfig};
use hexcpg_env::walking::{walking_checks, walking_rates};
use hexcpg_env::{rollout, ConfigError, Episode, EpisodeConfig, PhysicsConfig, TaskConfig};
use rapier3d::prelude::*;

fn tripod() -> CpgParams {
    Gait::Tripod.default_params().expand()
}

/// The walking checks (`hexcpg_env::walking`) at the default physics: the tripod walks straight
/// on flat ground, every gait walks forward, unequal step lengths turn the robot, the
/// high-stepping tripod climbs obstacle fields, and the battery's worst joint error is within
/// the bound.
#[test]
fn walking_checks_pass_at_the_default_physics() {
    let r = walking_checks(&PhysicsConfig::default()).unwrap();
    for c in &r.checks {
        assert!(c.passed, "{}: {:?}", c.name, c.detail);
    }
    assert!(r.passed);
    assert_eq!(r.runs.len(), 18);
    // 20 s at the default rate.
    assert_eq!(
        r.runs[0].physics_steps,
        (20.0 * PhysicsConfig::default().rate_hz) as u64
    );
    assert!(r.worst_joint_error_mm > 0.0);
    // The same report on one thread as on the default pool.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| walking_checks(&PhysicsConfig::default()).unwrap());
    assert_eq!(one, r);
}

/// The checks can fail: a solver far too weak for these joints (60 Hz, one iteration of one PGS
/// pass, no stabilization) breaks the joint-error bound.
#[test]
fn walking_checks_fail_with_a_too_weak_solver() {
    let weak = PhysicsConfig {
        rate_hz: 60.0,
        solver_iterations: 1,
        pgs_iterations: 1,
        stabilization_iterations: 0,
        ..Default::default()
    };
    let r = walking_checks(&weak).unwrap();
    assert!(!r.passed);
    assert!(
        !r.check("joint_error_bound").passed,
        "{:?}",
        r.check("joint_error_bound")
    );
    let bad = PhysicsConfig {
        rate_hz: 10.0,
        ..Default::default()
    };
    let e = walking_checks(&bad).unwrap_err().to_string();
    assert!(e.starts_with("physics.rate_hz"), "{e}");
}

/// The battery as replicates: replicate 0 is the fixed battery, replicate 1 starts from its
/// seed's phase on other seeds (so its runs differ), each check's passes are the count of its
/// replicates that passed, and a count outside [1, 1000] is refused naming the field.
#[test]
fn walking_rates_count_each_checks_passes_over_the_replicates() {
    let physics = PhysicsConfig::default();
    let r = walking_rates(&physics, 2).unwrap();
    assert_eq!(r.reports.len(), 2);
    assert_eq!(r.reports[0], walking_checks(&physics).unwrap());
    assert_ne!(r.reports[1].runs[0].x_m, r.reports[0].runs[0].x_m);
    assert_eq!(r.reports[1].runs[0].seed, 4);
    for (i, c) in r.checks.iter().enumerate() {
        let on: Vec<bool> = r.reports.iter().map(|x| x.checks[i].passed).collect();
        assert_eq!(c.passed_on, on, "{}", c.name);
        assert_eq!(c.passes, on.iter().filter(|p| **p).count() as u64);
    }
    for (rep, worst) in r.reports.iter().zip(&r.worst_joint_error_mm) {
        assert_eq!(rep.worst_joint_error_mm, *worst);
        let failed: Vec<&String> = rep.checks.iter().flat_map(|c| &c.failed).collect();
        assert_eq!(failed.is_empty(), rep.passed, "{failed:?}");
    }
    let e = walking_rates(&physics, 0).unwrap_err().to_string();
    assert!(e.starts_with("replicates"), "{e}");
}

/// The impulse joints' row reuse (`physics.joint_row_reuse_deg`): 0, the default, rebuilds
/// every joint's rows every step (the battery's runs bit for bit); at 4 degrees the
/// trajectories change, the tripod still walks straight on flat ground and every run's joints
/// hold within the bound, at `HexCPG-v0`'s 240 Hz where it was measured (the other checks are
/// chaotic in the setting: docs/experiments.md).
#[test]
fn joint_row_reuse_is_off_by_default_and_holds_the_joints_at_4_degrees() {
    let base = walking_checks(&PhysicsConfig::V0).unwrap();
    let off = PhysicsConfig {
        joint_row_reuse_deg: 0.0,
        ..PhysicsConfig::V0
    };
    assert_eq!(walking_checks(&off).unwrap().runs, base.runs);
    let on = PhysicsConfig {
        joint_row_reuse_deg: 4.0,
        ..PhysicsConfig::V0
    };
    let r = walking_checks(&on).unwrap();
    assert_ne!(r.runs, base.runs, "the kept rows change the trajectories");
    for name in ["tripod_walks_straight_on_flat_ground", "joint_error_bound"] {
        assert!(r.check(name).passed, "{name}: {:?}", r.check(name).detail);
    }
}

/// The joint error is sampled at 60 Hz or more at every rate: every 4th step at 240 Hz (as
/// before), every 2nd at 120 Hz, every step at 80 Hz and below 120 Hz.
#[test]
fn joint_error_is_sampled_at_60_hz_or_more_at_every_rate() {
    use hexcpg_env::episode::{joint_error_every, JOINT_ERROR_SAMPLE_HZ};
    for (rate, every) in [
        (240.0, 4),
        (200.0, 3),
        (160.0, 2),
        (120.0, 2),
        (80.0, 1),
        (60.0, 1),
    ] {
        assert_eq!(joint_error_every(rate), every, "{rate} Hz");
        assert!(rate / every as f64 >= JOINT_ERROR_SAMPLE_HZ);
        assert!(rate / (every + 1) as f64 <= JOINT_ERROR_SAMPLE_HZ);
    }
}

#[test]
fn same_seed_gives_bit_identical_episodes() {
    let cfg = EpisodeConfig {
        terrain: TerrainConfig::obstacles(0.05, 2.0),
        ..Default::default()
    };
    let run = |seed| {
        let (mut ep, o0) = Episode::reset(seed, &cfg).unwrap();
        let mut obs = vec![o0.to_vec()];
        let mut rewards = vec![];
        for i in 0..12 {
            let p = PgmParams {
                a1: 0.06 + 0.005 * i as f64,
                b: 0.1,
                ..Gait::Tripod.default_params()
            }
            .expand();
            let r = ep.step(&p).unwrap();
            obs.push(r.observation.to_vec());
            rewards.push(r.reward.to_bits());
            if r.terminated {
                break;
            }
        }
        (obs, rewards, ep.trajectory().to_vec())
    };
    let a = run(7);
    let b = run(7);
    assert_eq!(
        a.0.iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>(),
        b.0.iter()
            .flatten()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    );
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
    let c = run(8);
    assert_ne!(a.2, c.2, "another seed gives another field and trajectory");
}

#[test]
fn batched_episodes_equal_single_ones() {
    let cfg = EpisodeConfig {
        terrain: TerrainConfig::obstacles(0.025, 2.0),
        ..Default::default()
    };
    let params: Vec<CpgParams> = (0..3)
        .map(|i| {
            PgmParams {
                a1: 0.05 + 0.02 * i as f64,
                ..Gait::Tripod.default_params()
            }
            .expand()
        })
        .collect();
    let (mut batch, obs0) = BatchEpisodes::reset(3, 40, &cfg, 2).unwrap();
    let mut batch_obs = vec![obs0.iter().map(|o| o.to_vec()).collect::<Vec<_>>()];
    for _ in 0..6 {
        let r = batch.step(&params).unwrap();
        batch_obs.push(r.iter().map(|x| x.observation.to_vec()).collect());
    }
    for i in 0..3 {
        let (mut ep, o) = Episode::reset(40 + i as u64, &cfg).unwrap();
        assert_eq!(o.to_vec(), batch_obs[0][i]);
        for (t, row) in batch_obs.iter().enumerate().skip(1) {
            let r = ep.step(&params[i]).unwrap();
            assert_eq!(r.observation.to_vec(), row[i], "episode {i} step {t}");
        }
    }
}

#[test]
fn batch_resets_check_every_config_before_starting_any_episode() {
    let path = EpisodeConfig {
        task: TaskConfig::Path {
            waypoints: vec![[0.0, 0.0], [3.0, 0.0], [3.0, 3.0]],
        },
        ..Default::default()
    };
    let mut bad = path.clone();
    bad.task = TaskConfig::Path {
        waypoints: vec![[0.0, 0.0], [f64::NAN, 1.0]],
    };
    let e = BatchEpisodes::from_seeds(&[1, 2], &[path.clone(), bad.clone()], 1)
        .err()
        .unwrap();
    assert!(e.to_string().starts_with("task.waypoints[1]"), "{e}");
    let (mut batch, obs) =
        BatchEpisodes::from_seeds(&[1, 2], &[path.clone(), EpisodeConfig::default()], 1).unwrap();
    let (_, single) = Episode::reset(1, &path).unwrap();
    assert_eq!(obs[0], single);
    let before = batch.episodes()[1].summary();
    let e = batch
        .reset_each(&[0, 1], &[3, 4], &[path.clone(), bad])
        .unwrap_err();
    assert!(e.to_string().starts_with("task.waypoints[1]"), "{e}");
    assert_eq!(batch.episodes()[0].seed(), 1, "an error changes no episode");
    assert_eq!(batch.episodes()[1].summary(), before);
    let obs = batch
        .reset_each(&[1], &[5], std::slice::from_ref(&path))
        .unwrap();
    assert_eq!(obs[0], Episode::reset(5, &path).unwrap().1);
}

#[test]
fn bad_configuration_and_input_are_errors_not_panics() {
    let mut cfg = EpisodeConfig::default();
    cfg.control_period = 0.0;
    assert!(
        matches!(Episode::reset(0, &cfg), Err(ConfigError::OutOfRange { ref field, .. }) if field == "control_period")
    );
    let mut cfg = EpisodeConfig::default();
    cfg.terrain.density = 100.0;
    assert!(Episode::reset(0, &cfg)
        .err()
        .unwrap()
        .to_string()
        .contains("terrain.density"));
    let mut cfg = EpisodeConfig::default();
    cfg.task = TaskConfig::Path {
        waypoints: vec![[0.0, 0.0]],
    };
    assert!(Episode::reset(0, &cfg)
        .err()
        .unwrap()
        .to_string()
        .contains("task.waypoints"));
    cfg.task = TaskConfig::Curvature { c: f64::NAN };
    assert!(Episode::reset(0, &cfg).is_err());
    let mut cfg = EpisodeConfig::default();
    cfg.robot.degraded_leg = Some(9);
    assert!(Episode::reset(0, &cfg)
        .err()
        .unwrap()
        .to_string()
        .contains("robot.degraded_leg"));
    // Unknown keys in a JSON config are rejected by serde.
    assert!(serde_json::from_str::<EpisodeConfig>(r#"{"control_perod": 0.5}"#).is_err());

    // A bad step leaves the episode usable and unchanged.
    let (mut ep, _) = Episode::reset(0, &EpisodeConfig::default()).unwrap();
    let mut bad = tripod();
    bad.a[2] = f64::NAN;
    assert!(ep.step(&bad).is_err());
    bad.a[2] = 0.5;
    assert!(ep.step(&bad).unwrap_err().to_string().contains("a2 = 0.5"));
    assert_eq!(ep.sim_time(), 0.0);
    assert!(ep.step(&tripod()).is_ok());
}

#[test]
fn path_task_reaches_the_end_and_terminates() {
    let cfg = EpisodeConfig {
        task: TaskConfig::Path {
            waypoints: vec![[0.0, 0.0], [2.0, 0.0]],
        },
        ..Default::default()
    };
    let (mut ep, _) = Episode::reset(0, &cfg).unwrap();
    let mut done = false;
    let mut total = 0.0;
    for _ in 0..40 {
        let r = ep.step(&tripod()).unwrap();
        total += r.reward;
        if r.terminated {
            assert!(r.info.reached_goal && !r.info.fell);
            done = true;
            break;
        }
    }
    assert!(done, "did not reach the end of a 2 m path");
    assert!(total > 1.2, "line integral {total}");
    assert!(
        ep.step(&tripod()).is_err(),
        "stepping a terminated episode is an error"
    );
}

#[test]
fn height_map_sees_boxes_and_roughness_follows() {
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let terrain = Terrain {
        obstacles: vec![BoxObstacle {
            center: [0.3, 0.0],
            half: [0.1, 0.1],
            yaw: 0.0,
            height: 0.05,
        }],
        friction: 1.0,
    };
    terrain.insert(&mut bodies, &mut colliders);
    // A robot-group ball above the box must not occlude the sensor rays.
    colliders.insert(
        ColliderBuilder::ball(0.2)
            .translation(Vector::new(0.3, 0.0, 0.5))
            .collision_groups(InteractionGroups::new(
                ROBOT_GROUP,
                Group::ALL,
                InteractionTestMode::And,
            ))
            .build(),
    );
    let mut world = PhysicsWorld::new();
    std::mem::swap(&mut world.bodies, &mut bodies);
    std::mem::swap(&mut world.colliders, &mut colliders);
    world.step();
    let scene = RayScene::of(&world);
    let cfg = HeightMapConfig::default();
    let hm = HeightMap::measure(&cfg, [0.0, 0.0], scene);
    assert_eq!(hm.n, 21);
    let at = |x: f64, y: f64| {
        let ix = ((x / cfg.cell).round() as i64 + 10) as usize;
        let iy = ((y / cfg.cell).round() as i64 + 10) as usize;
        hm.heights[iy * hm.n + ix].unwrap()
    };
    assert!((at(0.3, 0.0) - 0.05).abs() < 1e-4);
    assert!(at(-0.3, 0.0).abs() < 1e-4);
    assert!((terrain.height_at(0.3, 0.05) - 0.05).abs() < 1e-12);
    // E: mean over the cells within 0.5 m; the box covers 25 of them at 0.05 m.
    let e = hm.roughness([0.0, 0.0], 0.5);
    let inside = (0..hm.n * hm.n)
        .filter(|k| {
            let (ix, iy) = ((k % hm.n) as f64 - 10.0, (k / hm.n) as f64 - 10.0);
            (ix * ix + iy * iy) * cfg.cell * cfg.cell <= 0.25
        })
        .count();
    assert!((e - 25.0 * 0.05 / inside as f64).abs() < 1e-3, "E = {e}");
    assert_eq!(hm.roughness([5.0, 5.0], 0.5), 0.0);
    // An observation casts only the rays within the radius, for the same E bit for bit.
    for (center, radius) in [([0.0, 0.0], 0.5), ([0.12, -0.07], 0.3), ([0.2, 0.1], 1.0)] {
        let cfg = HeightMapConfig {
            roughness_radius: radius,
            ..cfg
        };
        let map = HeightMap::measure(&cfg, center, scene);
        let e = HeightMap::roughness_at(&cfg, center, scene);
        assert_eq!(e, map.roughness(center, radius));
    }
    // H: the box (x 0.2..0.4) is ahead when facing +x, behind when facing -x, beside when
    // facing +y (0.3 m to the right, inside the 0.4 m half width) and out of a 0.1 m wide
    // footprint facing +y.
    let h = |center: [f64; 2], yaw: f64, cfg: &HeightMapConfig| {
        HeightMap::obstacle_ahead_at(cfg, center, yaw, scene)
    };
    assert!((h([0.0, 0.0], 0.0, &cfg) - 0.05).abs() < 1e-4);
    assert_eq!(h([0.0, 0.0], std::f64::consts::PI, &cfg), 0.0);
    assert!((h([0.0, 0.0], std::f64::consts::FRAC_PI_2, &cfg) - 0.05).abs() < 1e-4);
    let narrow = HeightMapConfig {
        ahead_half_width: 0.1,
        ..cfg
    };
    assert_eq!(h([0.0, 0.0], std::f64::consts::FRAC_PI_2, &narrow), 0.0);
    // Beyond the footprint's length: 1.5 m behind the box's far edge sees nothing.
    assert_eq!(h([-1.2, 0.0], 0.0, &cfg), 0.0);
    assert!((h([-0.7, 0.0], 0.0, &cfg) - 0.05).abs() < 1e-4);
}

#[test]
fn roughness_is_zero_on_flat_ground_and_positive_on_obstacles() {
    let (_, o) = Episode::reset(0, &EpisodeConfig::default()).unwrap();
    assert_eq!(o.roughness, 0.0);
    let cfg = EpisodeConfig {
        terrain: TerrainConfig::obstacles(0.05, 2.0),
        ..Default::default()
    };
    let mut e = 0.0;
    for seed in 0..5 {
        let (mut ep, _) = Episode::reset(seed, &cfg).unwrap();
        for _ in 0..10 {
            e += ep.step(&tripod()).unwrap().observation.roughness;
        }
    }
    assert!(e > 0.0);
}

#[test]
fn the_obstacle_ahead_is_zero_on_flat_ground_and_the_field_height_on_obstacles() {
    let (_, o) = Episode::reset(0, &EpisodeConfig::default()).unwrap();
    assert_eq!(o.obstacle_ahead, 0.0);
    let cfg = EpisodeConfig {
        terrain: TerrainConfig::obstacles(0.05, 2.0),
        ..Default::default()
    };
    let (mut seen, mut n) = (0, 0);
    for seed in 0..5 {
        let (mut ep, _) = Episode::reset(seed, &cfg).unwrap();
        for _ in 0..10 {
            let h = ep.step(&tripod()).unwrap().observation.obstacle_ahead;
            // Either free ground ahead or a box of the field's one height (an f32 ray hit).
            assert!(h == 0.0 || (h - 0.05).abs() < 1e-4, "H = {h}");
            seen += usize::from(h > 0.0);
            n += 1;
        }
    }
    // At 2 boxes per m^2 a box is in the 1 m x 0.8 m footprint most of the time.
    assert!(seen * 2 > n, "H > 0 in {seen} of {n} periods");
}

#[test]
fn a_fall_reports_its_cause() {
    let ep = rollout(0, &EpisodeConfig::default(), &tripod(), 3.0).unwrap();
    let s = ep.summary();
    assert!(!s.fell);
    assert_eq!(s.fall_cause, None);

    // A 5 deg tilt limit is crossed on 0.05 m boxes long before the body touches one.
    let cfg = EpisodeConfig {
        terrain: TerrainConfig::obstacles(0.05, 2.0),
        fall_tilt_deg: 5.0,
        ..Default::default()
    };
    let s = rollout(0, &cfg, &tripod(), 20.0).unwrap().summary();
    assert!(s.fell);
    assert_eq!(s.fall_cause, Some(hexcpg_env::FallCause::Tilt));

    // A high-stepping tripod grounds its body on 0.10 m boxes within 25 s.
    let high = PgmParams {
        b: 0.09,
        ..Gait::Tripod.default_params()
    }
    .expand();
    let cfg = EpisodeConfig {
        terrain: TerrainConfig::obstacles(0.1, 2.0),
        ..Default::default()
    };
    let (mut ep, _) = Episode::reset(1000, &cfg).unwrap();
    let mut last = None;
    for _ in 0..50 {
        let r = ep.step(&high).unwrap();
        last = Some(r.info.clone());
        if r.terminated {
            break;
        }
    }
    let s = ep.summary();
    assert!(s.fell);
    assert_eq!(s.fall_cause, Some(hexcpg_env::FallCause::BodyContact));
    let info = last.unwrap();
    assert!(info.fell);
    assert_eq!(info.fall_cause, s.fall_cause);
    // The secondary failure rule: the same episode goes on past the body's contact.
    let tilt_only = EpisodeConfig {
        body_contact_falls: false,
        ..cfg
    };
    let (mut ep, _) = Episode::reset(1000, &tilt_only).unwrap();
    let mut periods = 0;
    for _ in 0..50 {
        periods += 1;
        if ep.step(&high).unwrap().terminated {
            break;
        }
    }
    let t = ep.summary();
    assert_ne!(t.fall_cause, Some(hexcpg_env::FallCause::BodyContact));
    assert!(
        t.physics_steps > s.physics_steps,
        "{} vs {}",
        t.physics_steps,
        s.physics_steps
    );
    assert!(periods > 1);
}
