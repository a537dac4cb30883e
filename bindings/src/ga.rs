//! The GA's part of `hexcpg._core`: the ask/tell [`GeneticAlgorithm`], a batch evaluator
//! ([`score_genomes`]), and the sweep as ask/tell over rollout jobs ([`GaSweep`],
//! [`evaluate_jobs`]) so that `scripts/ga_ray.py` can run the rollouts on Ray and still produce
//! the dataset of `hexcpg ga`, byte for byte. Only conversion and error mapping live here; the
//! logic is in `hexcpg_policy::{ga, sweep, ga_driver}`.

use hexcpg_env::params::{PgmParams, NUM_PGM_PARAMS};
use hexcpg_policy::ga::driver;
use hexcpg_policy::ga::sweep::{Job, Outcome, Sweep, SweepConfig};
use hexcpg_policy::ga::{genome_of, Ga, GaConfig, Genome};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::{detach, verr};

fn genomes_of(a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Genome>> {
    let shape = a.shape();
    if shape[1] != NUM_PGM_PARAMS {
        return Err(PyValueError::new_err(format!(
            "genomes: expected shape (n, {NUM_PGM_PARAMS}) (a1, a2, b, h, k1..k5), got {shape:?}"
        )));
    }
    let arr = a.as_array();
    (0..shape[0])
        .map(|i| {
            let row: Vec<f64> = arr.row(i).to_vec();
            let p = PgmParams::from_slice(&row)
                .map_err(|e| PyValueError::new_err(format!("genomes[{i}]: {e}")))?;
            Ok(genome_of(&p))
        })
        .collect()
}

fn genome_matrix<'py>(py: Python<'py>, g: &[Genome]) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let rows: Vec<Vec<f64>> = g.iter().map(|x| x.to_vec()).collect();
    crate::matrix(py, &rows, NUM_PGM_PARAMS)
}

/// The real-valued GA over the 9 PGM parameters, ask/tell (see `hexcpg_policy::ga`).
#[pyclass(module = "hexcpg._core", name = "GeneticAlgorithm")]
pub struct GeneticAlgorithm {
    ga: Ga,
}

#[pymethods]
impl GeneticAlgorithm {
    /// A new GA; `config_json` is a JSON `GaConfig` (missing keys take their defaults).
    #[new]
    #[pyo3(signature = (config_json="{}", seed=0))]
    fn new(config_json: &str, seed: u64) -> PyResult<Self> {
        let cfg: GaConfig =
            serde_json::from_str(config_json).map_err(|e| verr(format!("config: {e}")))?;
        Ok(GeneticAlgorithm {
            ga: Ga::new(cfg, seed).map_err(verr)?,
        })
    }

    /// The population to evaluate, shape `(population, 9)`.
    fn ask<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        genome_matrix(py, self.ga.ask())
    }

    /// Takes one fitness per individual (higher is better) and advances a generation.
    fn tell(&mut self, fitness: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        let f = fitness.as_slice().map_err(verr)?.to_vec();
        self.ga.tell(&f).map_err(verr)
    }

    /// True once every generation has been told.
    #[getter]
    fn done(&self) -> bool {
        self.ga.is_done()
    }

    /// Generations told so far.
    #[getter]
    fn generation(&self) -> usize {
        self.ga.generation
    }

    /// `(best, mean)` fitness of every told generation, shape `(generations, 2)`.
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .ga
            .history
            .iter()
            .map(|h| vec![h.best, h.mean])
            .collect();
        crate::matrix(py, &rows, 2)
    }

    /// The last evaluated population, best first: `(genomes (n, 9), fitness (n,))`.
    fn ranked<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>)> {
        let r = self.ga.ranked();
        if r.is_empty() {
            return Err(PyValueError::new_err("ranked: nothing has been told yet"));
        }
        let g: Vec<Genome> = r.iter().map(|x| x.0).collect();
        let f: Vec<f64> = r.iter().map(|x| x.1).collect();
        Ok((genome_matrix(py, &g)?, f.into_pyarray(py)))
    }

    /// The whole state as JSON (a checkpoint).
    fn to_json(&self) -> String {
        serde_json::to_string(&self.ga).expect("a GA serialises")
    }

    /// Restores a GA from [`GeneticAlgorithm::to_json`] text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        let ga: Ga =
            serde_json::from_str(text).map_err(|e| verr(format!("corrupt GA state: {e}")))?;
        ga.config.validate().map_err(verr)?;
        Ok(GeneticAlgorithm { ga })
    }
}

/// Scores genomes (shape `(n, 9)`): the sweep's fitness, the mean over `fields` obstacle
/// fields of the given height of the line integral minus `fall_penalty` per fall, on a pool
/// of `threads` threads with the GIL released. Field `f` has the sweep's seed
/// `field_seed(seed, f)`.
#[pyfunction]
#[pyo3(signature = (genomes, curvature, obstacle_height=0.0, density=2.0, robot="standard", fields=1, seconds=6.0, seed=0, threads=0, fall_penalty=hexcpg_policy::ga::sweep::DEFAULT_FALL_PENALTY))]
#[allow(clippy::too_many_arguments)]
pub fn score_genomes<'py>(
    py: Python<'py>,
    genomes: PyReadonlyArray2<'py, f64>,
    curvature: f64,
    obstacle_height: f64,
    density: f64,
    robot: &str,
    fields: usize,
    seconds: f64,
    seed: u64,
    threads: usize,
    fall_penalty: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let g = genomes_of(&genomes)?;
    let scores = detach(py, || {
        driver::score_genomes(
            &g,
            obstacle_height,
            curvature,
            robot,
            fields,
            seconds,
            density,
            seed,
            fall_penalty,
            threads,
        )
    })?
    .map_err(PyValueError::new_err)?;
    Ok(scores.into_pyarray(py))
}

fn run_jobs(jobs: &[Job], threads: usize) -> PyResult<Vec<Outcome>> {
    let pool = hexcpg_env::batch::thread_pool(threads).map_err(verr)?;
    driver::evaluate_jobs(&pool, jobs, &|| {}).map_err(PyValueError::new_err)
}

/// Runs rollout jobs (a JSON list, as `GASweep.ask_jobs` gives) on `threads` threads with the
/// GIL released; returns the outcomes as a JSON list in the same order.
#[pyfunction]
#[pyo3(signature = (jobs_json, threads=0))]
pub fn evaluate_jobs(py: Python<'_>, jobs_json: &str, threads: usize) -> PyResult<String> {
    let jobs: Vec<Job> = serde_json::from_str(jobs_json).map_err(|e| verr(format!("jobs: {e}")))?;
    let out = detach(py, || run_jobs(&jobs, threads))??;
    Ok(serde_json::to_string(&out).expect("outcomes serialise"))
}

/// The sweep's default configuration as JSON (the paper's budget); `overrides_json` replaces
/// keys. The result is validated.
#[pyfunction]
#[pyo3(signature = (overrides_json="{}"))]
pub fn sweep_config(overrides_json: &str) -> PyResult<String> {
    let cfg: SweepConfig =
        serde_json::from_str(overrides_json).map_err(|e| verr(format!("sweep config: {e}")))?;
    cfg.validate().map_err(verr)?;
    Ok(serde_json::to_string(&cfg).expect("config serialises"))
}

/// `SweepConfig::default()` (the paper's budget, `hexcpg ga`'s defaults) as JSON.
#[pyfunction]
pub fn default_sweep_config_json() -> String {
    serde_json::to_string(&SweepConfig::default()).expect("config serialises")
}

/// The GA sweep as ask/tell over rollout jobs (see `hexcpg_policy::ga::sweep`).
#[pyclass(module = "hexcpg._core", name = "GASweep")]
pub struct GaSweep {
    sweep: Sweep,
}

#[pymethods]
impl GaSweep {
    /// A new sweep from a JSON `SweepConfig` (see [`sweep_config`]).
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let cfg: SweepConfig =
            serde_json::from_str(config_json).map_err(|e| verr(format!("sweep config: {e}")))?;
        Ok(GaSweep {
            sweep: Sweep::new(cfg).map_err(verr)?,
        })
    }

    /// Restores a sweep from checkpoint text; refuses a corrupt one or one made by another
    /// configuration.
    #[staticmethod]
    fn from_checkpoint(text: &str, config_json: &str) -> PyResult<Self> {
        let cfg: SweepConfig =
            serde_json::from_str(config_json).map_err(|e| verr(format!("sweep config: {e}")))?;
        cfg.validate().map_err(verr)?;
        Ok(GaSweep {
            sweep: Sweep::from_checkpoint(text, &cfg).map_err(PyValueError::new_err)?,
        })
    }

    /// The next generation's rollout jobs as a JSON list.
    fn ask_jobs(&self) -> String {
        serde_json::to_string(&self.sweep.ask()).expect("jobs serialise")
    }

    /// Takes the jobs and their outcomes (JSON lists, same order) and advances every GA.
    fn tell(&mut self, jobs_json: &str, outcomes_json: &str) -> PyResult<()> {
        let jobs: Vec<Job> =
            serde_json::from_str(jobs_json).map_err(|e| verr(format!("jobs: {e}")))?;
        let out: Vec<Outcome> =
            serde_json::from_str(outcomes_json).map_err(|e| verr(format!("outcomes: {e}")))?;
        self.sweep.tell(&jobs, &out).map_err(verr)
    }

    /// Generations told so far.
    #[getter]
    fn generation(&self) -> usize {
        self.sweep.generation()
    }

    /// True when the sweep has finished.
    #[getter]
    fn done(&self) -> bool {
        self.sweep.is_done()
    }

    /// Number of GA runs.
    #[getter]
    fn runs(&self) -> usize {
        self.sweep.runs.len()
    }

    /// Rollouts evaluated so far.
    #[getter]
    fn rollouts(&self) -> u64 {
        self.sweep.rollouts
    }

    /// Physics steps simulated so far.
    #[getter]
    fn physics_steps(&self) -> u64 {
        self.sweep.physics_steps
    }

    /// `(best, mean)` of the last generation, averaged over runs (None before the first).
    fn last_stats(&self) -> Option<(f64, f64)> {
        self.sweep.last_stats()
    }

    /// The checkpoint JSON (the same format as `hexcpg ga` writes).
    fn checkpoint_json(&self) -> String {
        self.sweep.checkpoint_json()
    }

    /// The dataset JSON of the finished sweep (byte-identical to `hexcpg ga --out`).
    fn dataset_json(&self) -> PyResult<String> {
        Ok(self.sweep.dataset().map_err(verr)?.to_json())
    }
}
