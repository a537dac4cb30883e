//! The sweep's tests.

use super::*;
use crate::control::TripodGait;
use crate::ga::GaConfig;

fn tiny() -> SweepConfig {
    SweepConfig {
        heights: vec![0.0],
        curvatures: vec![0.4],
        ga: GaConfig {
            population: 4,
            generations: 2,
            ..GaConfig::default()
        },
        fields: 1,
        seconds: 1.0,
        keep: 3,
        ..SweepConfig::default()
    }
}

#[test]
fn a_sweep_runs_to_a_dataset_with_mirrored_records() {
    let mut s = Sweep::new(tiny()).unwrap();
    while !s.is_done() {
        let jobs = s.ask();
        let out: Vec<Outcome> = jobs.iter().map(|j| run_job(j).unwrap()).collect();
        s.tell(&jobs, &out).unwrap();
    }
    let d = s.dataset().unwrap();
    assert_eq!(d.runs.len(), 1);
    assert_eq!(d.runs[0].best_fitness.len(), 2);
    assert_eq!(d.records.len(), 6, "3 kept + 3 mirrored");
    assert!(d.records.iter().any(|r| r.mirrored && r.curvature == -0.4));
    assert!(d.runs[0].tripod_fitness.is_finite());
    let text = d.to_json();
    assert_eq!(Dataset::from_json(&text).unwrap(), d);
}

#[test]
fn an_asymmetric_robot_runs_negative_curvatures() {
    let cfg = SweepConfig {
        robots: vec!["weak-leg".into()],
        curvatures: vec![0.0, 0.4],
        ..tiny()
    };
    let cs: Vec<f64> = cfg.runs().iter().map(|r| r.curvature).collect();
    assert_eq!(cs, vec![0.0, 0.4, -0.4]);
}

#[test]
fn checkpoints_refuse_corrupt_and_mismatched_files() {
    let s = Sweep::new(tiny()).unwrap();
    let text = s.checkpoint_json();
    assert_eq!(Sweep::from_checkpoint(&text, &tiny()).unwrap(), s);
    let e = Sweep::from_checkpoint(&text[..text.len() / 2], &tiny()).unwrap_err();
    assert!(e.contains("corrupt checkpoint"), "{e}");
    let other = SweepConfig { seed: 5, ..tiny() };
    let e = Sweep::from_checkpoint(&text, &other).unwrap_err();
    assert!(e.contains("different sweep") && e.contains("seed"), "{e}");
}

#[test]
fn bad_settings_name_the_field() {
    for (cfg, field) in [
        (
            SweepConfig {
                heights: vec![],
                ..tiny()
            },
            "heights",
        ),
        (
            SweepConfig {
                curvatures: vec![],
                ..tiny()
            },
            "curvatures",
        ),
        (
            SweepConfig {
                heights: vec![0.5],
                ..tiny()
            },
            "heights",
        ),
        (
            SweepConfig {
                fields: 0,
                ..tiny()
            },
            "fields",
        ),
        (SweepConfig { keep: 9, ..tiny() }, "keep"),
        (
            SweepConfig {
                robots: vec!["x".into()],
                ..tiny()
            },
            "robots",
        ),
        (
            SweepConfig {
                fall_penalty: -1.0,
                ..tiny()
            },
            "fall_penalty",
        ),
    ] {
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}

#[test]
fn a_fall_costs_the_penalty_and_only_a_fall() {
    let walked = Outcome {
        fitness: 3.0,
        realized_curvature: 0.1,
        roughness: 0.0,
        fell: false,
        stalled: false,
        physics_steps: 10,
        seconds: 1.0,
    };
    let fell = Outcome {
        fitness: 2.0,
        fell: true,
        ..walked
    };
    assert_eq!(rollout_fitness(&walked, 4.0), 3.0);
    assert_eq!(rollout_fitness(&fell, 4.0), -2.0);
    assert_eq!(rollout_fitness(&fell, 0.0), 2.0, "0 = the paper's fitness");
    let s = average(&[walked, fell], 4.0);
    assert_eq!(s.fitness, 0.5);
    assert_eq!(s.fell_fraction, 0.5);
}

#[test]
fn fresh_fields_change_with_the_generation_and_not_with_the_individual() {
    let spec = &tiny().runs()[0];
    let g = genome_of(&Gait::Tripod.default_params());
    let seeds = |cfg: &SweepConfig, gen: usize, ind: usize| -> Vec<u64> {
        cfg.fitness_jobs(spec, gen, Some(ind), g)
            .iter()
            .map(|j| j.field_seed)
            .collect()
    };
    let cfg = SweepConfig {
        fields: 3,
        fresh_fields: true,
        ..tiny()
    };
    assert_eq!(seeds(&cfg, 1, 0), seeds(&cfg, 1, 2));
    assert_ne!(seeds(&cfg, 0, 0), seeds(&cfg, 1, 0));
    let mut all: Vec<u64> = (0..4).flat_map(|gen| seeds(&cfg, gen, 0)).collect();
    all.sort();
    all.dedup();
    assert_eq!(all.len(), 12, "no field repeats across generations");
    let same = SweepConfig {
        fresh_fields: false,
        ..cfg.clone()
    };
    assert_eq!(seeds(&same, 0, 0), seeds(&same, 3, 0));
    assert_eq!(
        seeds(&same, 0, 0),
        seeds(&cfg, 0, 0),
        "generation 0 is the paper's"
    );
    // A sweep asks generation 1 on new fields, elites included.
    let mut s = Sweep::new(SweepConfig {
        fields: 1,
        fresh_fields: true,
        ..tiny()
    })
    .unwrap();
    let jobs = s.ask();
    let out: Vec<Outcome> = jobs.iter().map(|j| run_job(j).unwrap()).collect();
    s.tell(&jobs, &out).unwrap();
    let next = s.ask();
    assert!(next.iter().all(|j| j.field_seed != jobs[0].field_seed));
}

#[test]
fn a_stalled_rollout_ends_early_and_pays_the_fall_penalty() {
    let spec = &tiny().runs()[0];
    let g = genome_of(&Gait::Tripod.default_params());
    let cfg = SweepConfig {
        seconds: 4.0,
        stall_seconds: 1.0,
        ..tiny()
    };
    let walk = run_job(&cfg.fitness_jobs(spec, 0, Some(0), g)[0]).unwrap();
    assert!(
        !walk.stalled && !walk.fell,
        "the tripod walks on flat ground"
    );
    // No gait gains 10 m in 1 s: every rollout stalls after its first second.
    let strict = SweepConfig {
        stall_progress: 10.0,
        ..cfg.clone()
    };
    let stuck = run_job(&strict.fitness_jobs(spec, 0, Some(0), g)[0]).unwrap();
    assert!(stuck.stalled && !stuck.fell);
    assert!(stuck.physics_steps < walk.physics_steps);
    assert_eq!(rollout_fitness(&stuck, 4.0), stuck.fitness - 4.0);
    let s = score(&[walk, stuck], 4.0, 1.0);
    assert_eq!(s.stalled_fraction, 0.5);
    assert_eq!(s.fell_fraction, 0.0);
}

#[test]
fn the_risk_aware_score_is_the_mean_of_the_worst_rollouts() {
    let o = |fitness: f64| Outcome {
        fitness,
        realized_curvature: 0.0,
        roughness: 0.0,
        fell: false,
        stalled: false,
        physics_steps: 1,
        seconds: 1.0,
    };
    let outs = [o(3.0), o(1.0), o(4.0), o(2.0)];
    assert_eq!(score(&outs, 4.0, 1.0).fitness, 2.5);
    assert_eq!(score(&outs, 4.0, 0.5).fitness, 1.5);
    assert_eq!(score(&outs, 4.0, 0.25).fitness, 1.0);
    assert_eq!(
        score(&outs, 4.0, 0.3).fitness,
        1.5,
        "rounded up to 2 rollouts"
    );
    let e = SweepConfig {
        risk_fraction: 0.0,
        ..tiny()
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(e.contains("risk_fraction"), "{e}");
}

#[test]
fn files_without_the_fitness_levers_read_as_the_old_fitness() {
    let mut v = serde_json::to_value(SweepConfig {
        fresh_fields: true,
        evaluation_start: true,
        stall_seconds: 3.0,
        risk_fraction: 0.25,
        ..tiny()
    })
    .unwrap();
    for k in [
        "fresh_fields",
        "evaluation_start",
        "stall_seconds",
        "stall_progress",
        "risk_fraction",
    ] {
        v.as_object_mut().unwrap().remove(k);
    }
    let old: SweepConfig = serde_json::from_value(v).unwrap();
    assert_eq!(old, tiny());
}

#[test]
fn files_without_a_fall_penalty_read_as_the_papers_fitness() {
    let mut v = serde_json::to_value(tiny()).unwrap();
    v.as_object_mut().unwrap().remove("fall_penalty");
    let old: SweepConfig = serde_json::from_value(v).unwrap();
    assert_eq!(old.fall_penalty, 0.0);
    assert_eq!(SweepConfig::default().fall_penalty, DEFAULT_FALL_PENALTY);
}
fn run_to_end(cfg: SweepConfig) -> Sweep {
    let mut s = Sweep::new(cfg).unwrap();
    while !s.is_done() {
        let jobs = s.ask();
        let out: Vec<Outcome> = jobs.iter().map(|j| run_job(j).unwrap()).collect();
        s.tell(&jobs, &out).unwrap();
    }
    s
}

#[test]
fn the_survival_objective_scores_the_rollouts_exposure() {
    let cfg = SweepConfig {
        objective: Objective::Survival,
        ..tiny()
    };
    let s = run_to_end(cfg.clone());
    let d = s.dataset().unwrap();
    // The kept records' fitness is the survival score, in m over a 90 s horizon: the
    // progress rate (at most ~0.5 m/s) times 90 s times the survival probability.
    for r in d.records.iter().filter(|r| !r.mirrored) {
        assert!(r.fitness >= 0.0 && r.fitness < 0.6 * 90.0, "{}", r.fitness);
    }
    let o = run_job(&cfg.fitness_jobs(&cfg.runs()[0], 0, Some(0), s.runs[0].ga.evaluated[0])[0])
        .unwrap();
    assert!((o.seconds - 1.0).abs() < 1e-9, "1 s walked, {}", o.seconds);
    assert_eq!(
        cfg.scored(&[o]).fitness,
        Exposure::of(&[o]).survival(&cfg.survival)
    );
    assert_eq!(Objective::parse("survival").unwrap(), Objective::Survival);
    assert!(Objective::parse("speed")
        .unwrap_err()
        .to_string()
        .contains("objective"));
}

#[test]
fn pooled_scores_add_every_fresh_generation_and_rank_every_genome() {
    let cfg = SweepConfig {
        pooled: true,
        fresh_fields: true,
        ga: GaConfig {
            population: 4,
            generations: 3,
            elite: 2,
            ..GaConfig::default()
        },
        ..tiny()
    };
    let s = run_to_end(cfg.clone());
    let run = &s.runs[0];
    // Every genome evaluated is in the pool once, with one rollout per generation it was
    // in (the elites carry over, so some have more than one).
    let mut seen: Vec<Genome> = Vec::new();
    for p in &run.pool {
        assert!(!seen.contains(&p.genome));
        seen.push(p.genome);
        let gens = p.last_generation - p.first_generation + 1;
        assert!(p.exposure.rollouts >= 1 && p.exposure.rollouts as usize <= gens);
    }
    assert!(
        run.pool.iter().any(|p| p.exposure.rollouts > 1),
        "an elite was re-scored"
    );
    let ranked = s.ranked(run);
    assert_eq!(ranked.len(), run.pool.len());
    for w in ranked.windows(2) {
        assert!(w[0].1.fitness >= w[1].1.fitness);
    }
    let d = s.dataset().unwrap();
    assert_eq!(d.records[0].fitness, ranked[0].1.fitness);
    // Without fresh fields a genome is scored once.
    let same = run_to_end(SweepConfig {
        fresh_fields: false,
        ..cfg.clone()
    });
    assert!(same.runs[0].pool.iter().all(|p| p.exposure.rollouts == 1));
    let e = SweepConfig {
        risk_fraction: 0.5,
        ..cfg
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(e.contains("pooled"), "{e}");
}

#[test]
fn a_warm_start_begins_from_the_tripods_law_at_the_runs_curvature() {
    let gait = TripodGait {
        a0: 0.09,
        b: 0.04,
        h: 0.22,
    };
    let cfg = SweepConfig {
        warm_start: Some(gait),
        ..tiny()
    };
    let s = Sweep::new(cfg.clone()).unwrap();
    let want = genome_of(&TripodController::tuned(gait).params_for(0.4));
    assert_eq!(s.runs[0].ga.ask()[0], want);
    let e = SweepConfig {
        warm_start: Some(TripodGait { b: 1.0, ..gait }),
        ..cfg
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert!(e.contains("warm_start.b"), "{e}");
}

#[test]
fn seeds_are_the_splitmix64_of_before() {
    // The values of the former inline SplitMix64 (the shipped library's run and field seeds).
    assert_eq!(field_seed(0, 0), 0x74ff_c02e_2f7c_3983);
    assert_eq!(mix(7, 0x9a5e_0003), 0xfbf7_a3a8_fd50_8374);
}
