//! Running the evaluation: one controller through one episode ([`run_episode`]), the
//! controllers of an evaluation ([`ControllerKind`], [`ControllerFactory`]), every episode in
//! parallel ([`evaluate`], [`run_jobs`]) and the per-(terrain, path, controller) rows
//! ([`aggregate`]). The episodes are independent and collected in order, so the report does
//! not depend on the thread count.

use super::*;

/// What one controller did in one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// Terrain.
    pub terrain: EvalTerrain,
    /// Path id.
    pub path: usize,
    /// Controller name.
    pub controller: String,
    /// The evaluation seed of the episode.
    #[serde(default)]
    pub seed: u64,
    /// Run index.
    pub run: usize,
    /// Episode seed.
    pub episode_seed: u64,
    /// Reached the path's end.
    pub success: bool,
    /// Fell.
    pub fell: bool,
    /// Neither: the time limit ended it.
    pub timed_out: bool,
    /// Simulated time of the run (s).
    pub time_s: f64,
    /// Mean of the 1 Hz cross-track samples (m).
    pub mean_cross_track_m: f64,
    /// Largest 1 Hz cross-track sample (m).
    pub max_cross_track_m: f64,
    /// Fraction of the path's length covered (arc length of the closest point / length).
    pub progress: f64,
    /// Control periods whose phase pattern differed from the previous one.
    pub phase_switches: usize,
    /// Mean roughness `E` seen.
    pub mean_roughness: f64,
    /// Body `[t, x, y]` at 1 Hz (mm resolution).
    pub trajectory: Vec<[f64; 3]>,
}

/// Runs one controller through one episode.
pub fn run_episode(
    spec: &EpisodeSpec,
    controller: &mut dyn Controller,
) -> Result<EpisodeResult, ConfigError> {
    run_episode_with(spec, controller, |_, _| {})
}

/// [`run_episode`], calling `on_period(observation, decision)` at every control period with
/// the observation the controller acted on and the parameters it chose.
pub fn run_episode_with(
    spec: &EpisodeSpec,
    controller: &mut dyn Controller,
    on_period: impl FnMut(&Observation, &PgmParams),
) -> Result<EpisodeResult, ConfigError> {
    run_episode_observed(spec, controller, on_period, |_| Ok(()))
}

/// [`run_episode_with`], and `on_episode` sees the episode after the reset and after every
/// step (to film it: recording frames does not change the simulation); an error from it ends
/// the episode with that error.
pub fn run_episode_observed(
    spec: &EpisodeSpec,
    controller: &mut dyn Controller,
    mut on_period: impl FnMut(&Observation, &PgmParams),
    mut on_episode: impl FnMut(&mut Episode) -> Result<(), ConfigError>,
) -> Result<EpisodeResult, ConfigError> {
    let (mut ep, mut obs) = Episode::reset(spec.episode_seed, &spec.config)?;
    on_episode(&mut ep)?;
    controller.reset();
    let path = Polyline::new(&spec.config.task_waypoints())?;
    let per_sample = periods_per_sample(spec.config.control_period);
    let mut meter = EpisodeMeter::new(&spec.config)?;
    let mut switches = 0;
    let mut last_k: Option<[f64; 5]> = None;
    let mut done = false;
    while meter.steps() < spec.max_steps && !done {
        let pgm = controller.act_pgm(&obs);
        on_period(&obs, &pgm);
        if let Some(k) = last_k {
            if k != pgm.k {
                switches += 1;
            }
        }
        last_k = Some(pgm.k);
        let r = ep.step(&pgm.expand())?;
        on_episode(&mut ep)?;
        meter.record(&obs, &r);
        obs = r.observation;
        done = r.terminated;
    }
    let m = meter.finish(&ep);
    let pose = ep.body_pose();
    let round = |x: f64| (x * 1000.0).round() / 1000.0;
    let trajectory = ep
        .trajectory()
        .iter()
        .enumerate()
        .filter(|(i, _)| i % per_sample == 0 || *i + 1 == ep.trajectory().len())
        .map(|(_, t)| [round(t[0]), round(t[1]), round(t[2])])
        .collect();
    let progress = path.project(V2::new(pose.x, pose.y)).s / path.length();
    Ok(EpisodeResult {
        terrain: spec.terrain,
        path: spec.path,
        controller: controller.name().to_string(),
        seed: spec.seed,
        run: spec.run,
        episode_seed: spec.episode_seed,
        success: m.success,
        fell: m.fell,
        timed_out: super::report::timed_out(m.success, m.fell),
        time_s: m.sim_time,
        mean_cross_track_m: m.mean_cross_track,
        max_cross_track_m: m.max_cross_track,
        progress: if m.success { 1.0 } else { progress.min(1.0) },
        phase_switches: switches,
        mean_roughness: m.mean_roughness,
        trajectory,
    })
}

/// Helper to read a path task's waypoints.
trait TaskWaypoints {
    fn task_waypoints(&self) -> Vec<[f64; 2]>;
}

impl TaskWaypoints for EpisodeConfig {
    fn task_waypoints(&self) -> Vec<[f64; 2]> {
        match &self.task {
            TaskConfig::Path { waypoints } => waypoints.clone(),
            TaskConfig::Curvature { .. } => vec![],
        }
    }
}

/// Which controller to evaluate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// The PGM controller.
    Pgm,
    /// The fixed-tripod baseline.
    Tripod,
    /// The fixed tripod with the base gait `hexcpg tune-tripod` chose.
    #[serde(rename = "tuned-tripod")]
    TunedTripod,
    /// The GA-dataset lookup.
    Oracle,
}

impl ControllerKind {
    /// Every kind, in the default table order.
    pub const ALL: [ControllerKind; 4] = [
        ControllerKind::Pgm,
        ControllerKind::Tripod,
        ControllerKind::TunedTripod,
        ControllerKind::Oracle,
    ];

    /// Parses `pgm`, `tripod`, `tuned-tripod` or `oracle`.
    pub fn parse(s: &str) -> Result<ControllerKind, ConfigError> {
        let s = s.trim();
        ControllerKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                ConfigError::invalid(
                    "controllers",
                    format!("unknown controller {s:?}; allowed: pgm, tripod, tuned-tripod, oracle"),
                )
            })
    }

    /// `pgm`, `tripod`, `tuned-tripod` or `oracle`.
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Pgm => "pgm",
            ControllerKind::Tripod => "tripod",
            ControllerKind::TunedTripod => "tuned-tripod",
            ControllerKind::Oracle => "oracle",
        }
    }

    /// The controller the evaluation runs for this kind: the PGM controller of `model` (beam
    /// width `beam_width`, switch margin `switch_margin`, stuck rule `stuck`, decoding the
    /// records of `library` when given), the tripod, the tripod with the base gait
    /// `tuned_tripod`, or a copy of `oracle`.
    #[allow(clippy::too_many_arguments)]
    pub fn controller<'a>(
        self,
        model: Option<&'a PgmModel>,
        oracle: Option<&OracleController<'a>>,
        tuned_tripod: Option<&TripodGait>,
        beam_width: usize,
        switch_margin: f64,
        stuck: Option<StuckEvidence>,
        library: Option<&'a [[usize; hexcpg_env::params::NUM_PGM_PARAMS]]>,
    ) -> Result<Box<dyn Controller + 'a>, String> {
        Ok(match self {
            ControllerKind::Pgm => Box::new(
                PgmController::new(
                    model.ok_or("the pgm controller needs a model (--model)")?,
                    beam_width,
                    switch_margin,
                )
                .with_stuck(stuck)
                .with_library(library),
            ),
            ControllerKind::Tripod => Box::new(TripodController::default()),
            ControllerKind::TunedTripod => Box::new(TripodController::tuned(
                *tuned_tripod
                    .ok_or("the tuned-tripod controller needs its gait (--tuned-tripod)")?,
            )),
            ControllerKind::Oracle => Box::new(
                oracle
                    .ok_or("the oracle controller needs a GA dataset (--dataset)")?
                    .clone(),
            ),
        })
    }
}

/// Evaluation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalSettings {
    /// Seed of [`episode_seed`] (the first of `seeds`).
    pub seed: u64,
    /// Every seed whose episodes the evaluation ran, in order (`[seed]` for one).
    #[serde(default)]
    pub seeds: Vec<u64>,
    /// Runs per (terrain, path).
    pub runs: usize,
    /// Controllers, in table order.
    pub controllers: Vec<ControllerKind>,
    /// Beam width `K` of the PGM controller.
    pub beam_width: usize,
    /// Switch margin (nats) of the PGM controller.
    pub switch_margin: f64,
    /// Parameter ramp (s) of the episodes.
    pub param_ramp: f64,
    /// Radius (m) of the episodes' roughness estimate `E`.
    pub roughness_radius: f64,
    /// Robot model preset name.
    pub robot: String,
    /// The tuned tripod's base gait (when `controllers` has `tuned-tripod`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tuned_tripod: Option<TripodGait>,
    /// The PGM controller's stuck rule (absent: off, the paper's controller).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pgm_stuck: Option<StuckEvidence>,
    /// The secondary failure rule of docs/protocol.md: only a tilt is a fall, body contact
    /// does not end the episode (absent: false, the main rule).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub tilt_only_falls: bool,
    /// The PGM controller decodes whole records of the dataset's library (the most probable
    /// of the records its training kept, [`PgmController::decide_in_library`]) instead of
    /// beam search (absent: false, the paper's controller).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub pgm_records: bool,
}

/// One row of the report: a controller on a (terrain, path).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// `flat` or `nonflat`.
    pub terrain: EvalTerrain,
    /// Path id (1..=3; 0 for a user path).
    pub path: usize,
    /// Path name.
    pub path_name: String,
    /// Controller name.
    pub controller: String,
    /// Runs.
    pub runs: usize,
    /// Runs that reached the path's end.
    pub successes: usize,
    /// Runs that fell.
    pub falls: usize,
    /// Runs stopped by the time limit.
    pub timeouts: usize,
    /// Mean cross-track error over all runs (m).
    pub mean_cross_track_m: f64,
    /// Same without the run with the largest error (all runs when there is only one).
    pub mean_cross_track_worst_removed_m: f64,
    /// Over the successful runs only; `null` when none succeeded.
    pub mean_cross_track_success_m: Option<f64>,
    /// Mean time to the goal of the successful runs (s); `null` when none succeeded.
    pub mean_time_to_goal_s: Option<f64>,
    /// Mean fraction of the path covered.
    pub mean_progress: f64,
    /// Mean phase-pattern switches per run.
    pub mean_phase_switches: f64,
}

/// The evaluation report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Settings.
    pub settings: EvalSettings,
    /// Time limit per path id (s).
    pub time_limits_s: Vec<(usize, f64)>,
    /// One row per (terrain, path, controller).
    pub results: Vec<Row>,
    /// Every episode (with 1 Hz trajectories).
    pub episodes: Vec<EpisodeResult>,
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Aggregates episodes into a row.
pub fn aggregate(eps: &[&EpisodeResult], path_name: &str) -> Row {
    let errs: Vec<f64> = eps.iter().map(|e| e.mean_cross_track_m).collect();
    let mut sorted = errs.clone();
    sorted.sort_by(f64::total_cmp);
    let worst_removed = if sorted.len() > 1 {
        mean(&sorted[..sorted.len() - 1])
    } else {
        mean(&sorted)
    };
    let succ: Vec<&&EpisodeResult> = eps.iter().filter(|e| e.success).collect();
    let succ_err: Vec<f64> = succ.iter().map(|e| e.mean_cross_track_m).collect();
    let succ_t: Vec<f64> = succ.iter().map(|e| e.time_s).collect();
    Row {
        terrain: eps[0].terrain,
        path: eps[0].path,
        path_name: path_name.to_string(),
        controller: eps[0].controller.clone(),
        runs: eps.len(),
        successes: succ.len(),
        falls: eps.iter().filter(|e| e.fell).count(),
        timeouts: eps.iter().filter(|e| e.timed_out).count(),
        mean_cross_track_m: mean(&errs),
        mean_cross_track_worst_removed_m: worst_removed,
        mean_cross_track_success_m: (!succ.is_empty()).then(|| mean(&succ_err)),
        mean_time_to_goal_s: (!succ.is_empty()).then(|| mean(&succ_t)),
        mean_progress: mean(&eps.iter().map(|e| e.progress).collect::<Vec<_>>()),
        mean_phase_switches: mean(
            &eps.iter()
                .map(|e| e.phase_switches as f64)
                .collect::<Vec<_>>(),
        ),
    }
}

/// A rayon pool of `threads` threads (0 = rayon's default: one per core).
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    hexcpg_env::batch::thread_pool(threads).map_err(|e| e.to_string())
}

/// Runs each job `(episode index into specs, what make turns into a controller)` on `pool`,
/// ticking `progress` once per episode; the results in job order (the same for any thread
/// count).
pub fn run_jobs<'a, J: Sync>(
    specs: &[EpisodeSpec],
    jobs: &[(usize, J)],
    make: impl Fn(&J) -> Box<dyn Controller + 'a> + Sync,
    pool: &rayon::ThreadPool,
    progress: &dyn Progress,
) -> Result<Vec<EpisodeResult>, String> {
    pool.install(|| {
        jobs.par_iter()
            .map(|(i, j)| {
                let mut c = make(j);
                let r = run_episode(&specs[*i], c.as_mut());
                progress.inc();
                r.map_err(|e| e.to_string())
            })
            .collect()
    })
}

/// Makes the controllers of an evaluation's settings (the oracle built once from the dataset).
pub struct ControllerFactory<'a> {
    settings: &'a EvalSettings,
    model: Option<&'a PgmModel>,
    oracle: Option<OracleController<'a>>,
    /// The library of record decoding (with `settings.pgm_records`).
    library: Option<Vec<[usize; hexcpg_env::params::NUM_PGM_PARAMS]>>,
}

impl<'a> ControllerFactory<'a> {
    /// A factory for `settings`' controllers; the oracle is built from `dataset` when given,
    /// on the model's terrain descriptor (the PGM's evidence; `E` without a model).
    pub fn new(
        settings: &'a EvalSettings,
        model: Option<&'a PgmModel>,
        dataset: Option<&'a Dataset>,
    ) -> Result<Self, String> {
        let descriptor = model.map_or(Default::default(), |m| m.report.config.descriptor);
        let oracle = match dataset {
            Some(d) => Some(OracleController::with_descriptor(d, descriptor)?),
            None => None,
        };
        let library = match (settings.pgm_records, model, dataset) {
            (false, _, _) | (true, None, _) => None,
            (true, Some(m), Some(d)) => {
                let lib = PgmController::library_of(m, d);
                if lib.is_empty() {
                    return Err("--pgm-records: no record of the dataset passes the model's max_fell_fraction".into());
                }
                Some(lib)
            }
            (true, Some(_), None) => {
                return Err(
                    "--pgm-records needs the GA dataset of the model's library (--dataset)".into(),
                )
            }
        };
        Ok(ControllerFactory {
            settings,
            model,
            oracle,
            library,
        })
    }

    /// A fresh controller of `kind`.
    pub fn make(&self, kind: ControllerKind) -> Result<Box<dyn Controller + '_>, String> {
        let s = self.settings;
        kind.controller(
            self.model,
            self.oracle.as_ref(),
            s.tuned_tripod.as_ref(),
            s.beam_width,
            s.switch_margin,
            s.pgm_stuck,
            self.library.as_deref(),
        )
    }
}

/// Runs the evaluation on a pool of `threads` threads (0 = rayon's default), reporting each
/// episode to `progress`.
pub fn evaluate(
    specs: &[EpisodeSpec],
    settings: &EvalSettings,
    model: Option<&PgmModel>,
    dataset: Option<&Dataset>,
    threads: usize,
    progress: &dyn Progress,
) -> Result<EvalReport, String> {
    let factory = ControllerFactory::new(settings, model, dataset)?;
    let controller = |kind: ControllerKind| factory.make(kind);
    for &c in &settings.controllers {
        controller(c)?;
    }
    let jobs: Vec<(usize, ControllerKind)> = specs
        .iter()
        .enumerate()
        .flat_map(|(i, _)| settings.controllers.iter().map(move |&c| (i, c)))
        .collect();
    progress.start("evaluate", jobs.len() as u64, "episodes");
    let results = run_jobs(
        specs,
        &jobs,
        |&kind| controller(kind).expect("checked"),
        &thread_pool(threads)?,
        progress,
    );
    progress.finish();
    let episodes = results?;
    let mut rows = Vec::new();
    let mut seen: Vec<(EvalTerrain, usize)> = Vec::new();
    let mut limits = Vec::new();
    for s in specs {
        if !seen.contains(&(s.terrain, s.path)) {
            seen.push((s.terrain, s.path));
        }
        if !limits.iter().any(|(p, _)| *p == s.path) {
            limits.push((s.path, s.max_steps as f64 * s.config.control_period));
        }
    }
    for (t, p) in &seen {
        let name = specs
            .iter()
            .find(|s| s.terrain == *t && s.path == *p)
            .map(|s| s.path_name.clone())
            .unwrap_or_default();
        for c in &settings.controllers {
            let eps: Vec<&EpisodeResult> = episodes
                .iter()
                .filter(|e| e.terrain == *t && e.path == *p && e.controller == c.name())
                .collect();
            if !eps.is_empty() {
                rows.push(aggregate(&eps, &name));
            }
        }
    }
    Ok(EvalReport {
        settings: settings.clone(),
        time_limits_s: limits,
        results: rows,
        episodes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;

    #[test]
    fn episode_seeds_are_distinct_and_pure() {
        let mut all = Vec::new();
        for t in [EvalTerrain::Flat, EvalTerrain::Nonflat] {
            for p in 1..=3 {
                for r in 0..10 {
                    all.push(episode_seed(0, t, p, r));
                }
            }
        }
        let n = all.len();
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), n);
        assert_eq!(
            episode_seed(5, EvalTerrain::Flat, 2, 3),
            episode_seed(5, EvalTerrain::Flat, 2, 3)
        );
        assert_ne!(
            episode_seed(5, EvalTerrain::Flat, 2, 3),
            episode_seed(6, EvalTerrain::Flat, 2, 3)
        );
    }

    #[test]
    fn path_files_are_checked() {
        assert!(PathSpec::from_json(r#"{"waypoints": [[0,0],[1,0]]}"#, "x").is_ok());
        let e = PathSpec::from_json(r#"{"waypoints": [[0,0]]}"#, "x").unwrap_err();
        assert!(e.contains("2"), "{e}");
        let e = PathSpec::from_json(r#"{"waypoints": [[0,0],[1,null]]}"#, "x").unwrap_err();
        assert!(e.contains("waypoints[1][1]"), "{e}");
        let e = PathSpec::from_json(r#"{"waypoints": [[0,0],[1,NaN]]}"#, "x").unwrap_err();
        assert!(e.contains("not a valid path file"), "{e}");
        assert!(PathSpec::from_json(r#"{"points": []}"#, "x").is_err());
    }

    #[test]
    fn the_report_does_not_depend_on_the_thread_count() {
        let paths =
            vec![
                PathSpec::from_json(r#"{"waypoints": [[0,0],[1.5,0],[2.5,0.5]]}"#, "short")
                    .unwrap(),
            ];
        let specs = evaluation_episodes(
            &[3],
            &paths,
            &[EvalTerrain::Flat, EvalTerrain::Nonflat],
            2,
            &RobotModel::standard(),
            DEFAULT_PARAM_RAMP,
            DEFAULT_ROUGHNESS_RADIUS,
        )
        .unwrap();
        let settings = EvalSettings {
            seed: 3,
            seeds: vec![3],
            runs: 2,
            controllers: vec![ControllerKind::Tripod],
            beam_width: 10,
            switch_margin: 3.0,
            param_ramp: DEFAULT_PARAM_RAMP,
            roughness_radius: DEFAULT_ROUGHNESS_RADIUS,
            robot: "standard".into(),
            tuned_tripod: None,
            pgm_stuck: None,
            tilt_only_falls: false,
            pgm_records: false,
        };
        let a = evaluate(&specs, &settings, None, None, 1, &Silent).unwrap();
        let b = evaluate(&specs, &settings, None, None, 2, &Silent).unwrap();
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap()
        );
        assert_eq!(a.results.len(), 2);
        // Random start phases: the two flat runs differ.
        let flat: Vec<_> = a
            .episodes
            .iter()
            .filter(|e| e.terrain == EvalTerrain::Flat)
            .collect();
        assert_ne!(flat[0].trajectory, flat[1].trajectory);
        assert!(a.tables().contains("Table III"));
        assert!(evaluate(
            &specs,
            &EvalSettings {
                controllers: vec![ControllerKind::Pgm],
                ..settings
            },
            None,
            None,
            1,
            &Silent
        )
        .is_err());
    }
}
