//! Runs a [`Sweep`] on a local rayon pool (`hexcpg ga`): progress reports, an atomic checkpoint
//! after every generation, `--resume`, and the dataset written atomically at the end.

use std::path::{Path, PathBuf};
use std::time::Instant;

use rayon::prelude::*;
use serde::Serialize;

use crate::ga::dataset::{probe_writable, write_atomic, Dataset};
use crate::ga::sweep::{average, run_job, Job, Outcome, RunSpec, Sweep, SweepConfig};
use crate::ga::{GaConfig, Genome};
use crate::progress::Progress;

/// File name of the checkpoint inside the checkpoint folder.
pub const CHECKPOINT_FILE: &str = "ga-checkpoint.json";

/// How a sweep is run.
#[derive(Debug, Clone)]
pub struct DriverOptions {
    /// Where the dataset goes.
    pub out: PathBuf,
    /// Folder of the checkpoint file (default: the dataset's folder).
    pub checkpoint_dir: Option<PathBuf>,
    /// Continue from the checkpoint.
    pub resume: bool,
    /// Threads of the rollout pool (0 = one per core).
    pub threads: usize,
}

/// Figures of a finished run (`hexcpg ga --json`).
#[derive(Debug, Clone, Serialize)]
pub struct DriverReport {
    /// The dataset file.
    pub out: String,
    /// GA runs in the sweep.
    pub runs: usize,
    /// Records written.
    pub records: usize,
    /// Rollouts evaluated by this process (a resumed run counts only its own).
    pub rollouts: u64,
    /// Physics steps simulated by this process.
    pub physics_steps: u64,
    /// Wall seconds of this process's evaluation.
    pub wall_seconds: f64,
    /// `rollouts / wall_seconds`.
    pub rollouts_per_s: f64,
    /// `physics_steps / wall_seconds`.
    pub physics_steps_per_s: f64,
    /// Threads used.
    pub threads: usize,
    /// Generation the run resumed from (0 for a fresh run).
    pub resumed_from_generation: usize,
}

/// The checkpoint path for these options.
pub fn checkpoint_path(opts: &DriverOptions) -> PathBuf {
    checkpoint_in(opts.checkpoint_dir.as_deref(), &opts.out, CHECKPOINT_FILE)
}

/// The checkpoint file `file` of a long run writing `out`: in `dir`, else in `out`'s folder
/// (`.` when it has none).
pub fn checkpoint_in(dir: Option<&Path>, out: &Path, file: &str) -> PathBuf {
    let dir = dir.map(Path::to_path_buf).unwrap_or_else(|| {
        out.parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."))
    });
    dir.join(file)
}

/// Evaluates jobs on a pool, in parallel; the outcomes come back in job order.
pub fn evaluate_jobs(
    pool: &rayon::ThreadPool,
    jobs: &[Job],
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<Outcome>, String> {
    pool.install(|| {
        jobs.par_iter()
            .map(|j| {
                let r = run_job(j).map_err(|e| e.to_string());
                on_done();
                r
            })
            .collect()
    })
}

/// Scores genomes as the sweep does: the mean fitness over the `fields` fields of one
/// (height, curvature, robot) triple, with `density`, `seconds`, `seed` and `fall_penalty` as
/// in [`SweepConfig`] (whose checks name a bad value), on a pool of `threads` threads.
#[allow(clippy::too_many_arguments)]
pub fn score_genomes(
    genomes: &[Genome],
    obstacle_height: f64,
    curvature: f64,
    robot: &str,
    fields: usize,
    seconds: f64,
    density: f64,
    seed: u64,
    fall_penalty: f64,
    threads: usize,
) -> Result<Vec<f64>, String> {
    let config = SweepConfig {
        heights: vec![obstacle_height],
        curvatures: vec![curvature],
        robots: vec![robot.to_string()],
        fields,
        seconds,
        density,
        keep: 1,
        ga: GaConfig {
            population: 2,
            generations: 1,
            elite: 0,
            ..GaConfig::default()
        },
        seed,
        fall_penalty,
        ..SweepConfig::default()
    };
    config.validate().map_err(|e| e.to_string())?;
    let run = RunSpec {
        index: 0,
        obstacle_height,
        curvature,
        robot: robot.to_string(),
        seed: 0,
    };
    let jobs: Vec<Job> = genomes
        .iter()
        .enumerate()
        .flat_map(|(i, g)| config.fitness_jobs(&run, 0, Some(i), *g))
        .collect();
    let pool = hexcpg_env::batch::thread_pool(threads).map_err(|e| e.to_string())?;
    let outcomes = evaluate_jobs(&pool, &jobs, &|| {})?;
    Ok(outcomes
        .chunks(fields)
        .map(|c| average(c, fall_penalty).fitness)
        .collect())
}

/// Runs (or resumes) the sweep and writes the dataset.
pub fn run(
    config: SweepConfig,
    opts: &DriverOptions,
    progress: &dyn Progress,
) -> Result<DriverReport, String> {
    config.validate().map_err(|e| e.to_string())?;
    probe_writable(&opts.out).map_err(|e| format!("--out: {e}"))?;
    let cp = checkpoint_path(opts);
    if let Some(dir) = cp.parent() {
        std::fs::create_dir_all(dir).map_err(|e| format!("--checkpoint {}: {e}", dir.display()))?;
    }
    probe_writable(&cp).map_err(|e| format!("--checkpoint: {e}"))?;
    let mut sweep = if opts.resume {
        let text = std::fs::read_to_string(&cp)
            .map_err(|e| format!("--resume: cannot read the checkpoint {}: {e}", cp.display()))?;
        Sweep::from_checkpoint(&text, &config).map_err(|e| format!("{}: {e}", cp.display()))?
    } else {
        if cp.exists() {
            return Err(format!(
                "a checkpoint already exists at {}: pass --resume to continue it, or delete it \
                 to start again",
                cp.display()
            ));
        }
        Sweep::new(config.clone()).map_err(|e| e.to_string())?
    };
    let resumed_from = sweep.generation();
    let pool = hexcpg_env::batch::thread_pool(opts.threads).map_err(|e| e.to_string())?;
    let total_gens = config.ga.generations;
    let remaining = (total_gens - sweep.generation()) * sweep.jobs_per_generation()
        + if sweep.generation() == 0 {
            sweep.runs.len() * config.fields
        } else {
            0
        };
    progress.start("ga", remaining as u64, "rollouts");
    let t0 = Instant::now();
    let (r0, s0) = (sweep.rollouts, sweep.physics_steps);
    while !sweep.is_done() {
        let g = sweep.generation();
        progress.label(&format!(
            "gen {}/{total_gens} ({} runs)",
            g + 1,
            sweep.runs.len()
        ));
        let jobs = sweep.ask();
        let outcomes = evaluate_jobs(&pool, &jobs, &|| progress.inc())?;
        sweep.tell(&jobs, &outcomes).map_err(|e| e.to_string())?;
        write_atomic(&cp, &sweep.checkpoint_json())?;
        let wall = t0.elapsed().as_secs_f64().max(1e-9);
        if let Some((best, mean)) = sweep.last_stats() {
            progress.message(&format!(
                "| best {best:.3} mean {mean:.3} (fitness, m, averaged over runs) | {:.1} rollouts/s",
                (sweep.rollouts - r0) as f64 / wall
            ));
        }
    }
    progress.finish();
    let wall = t0.elapsed().as_secs_f64().max(1e-9);
    let dataset: Dataset = sweep.dataset().map_err(|e| e.to_string())?;
    write_atomic(&opts.out, &dataset.to_json())?;
    // The dataset is safely written: the checkpoint has served its purpose.
    let _ = std::fs::remove_file(&cp);
    let rollouts = sweep.rollouts - r0;
    let steps = sweep.physics_steps - s0;
    Ok(DriverReport {
        out: opts.out.display().to_string(),
        runs: dataset.runs.len(),
        records: dataset.records.len(),
        rollouts,
        physics_steps: steps,
        wall_seconds: wall,
        rollouts_per_s: rollouts as f64 / wall,
        physics_steps_per_s: steps as f64 / wall,
        threads: pool.current_num_threads(),
        resumed_from_generation: resumed_from,
    })
}
