//! The table fit of `hexcpg fit-table` (issue 35) as ask/tell over episode jobs: [`FitTable`]
//! (the fit's state machine) and [`FitWorker`] (a split's episodes, run on threads with the GIL
//! released), so that `scripts/fit_table_ray.py` runs the episodes on Ray and still writes the
//! table of `hexcpg fit-table`, byte for byte. Only conversion and error mapping live here; the
//! logic is `hexcpg_policy::studies::fit_table`.

use hexcpg_policy::control::Bins;
use hexcpg_policy::eval::EpisodeSpec;
use hexcpg_policy::studies::fit_table::{
    run_jobs, split_specs, EpisodeScore, FitConfig, FitJob, FitSettings, TableFit,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::{detach, verr};

fn config_of(config_json: &str) -> PyResult<FitConfig> {
    let c: FitConfig =
        serde_json::from_str(config_json).map_err(|e| verr(format!("fit config: {e}")))?;
    c.validate().map_err(verr)?;
    Ok(c)
}

/// `hexcpg fit-table`'s flags, parsed (a JSON object of `FitSettings`: conditions, tuned_tripod,
/// fit_seeds, confirm_seeds, runs, paths, robot, population, generations, sigma, sweeps, alpha,
/// seed, out), checked as the CLI checks them: JSON `{"config", "command",
/// "fitting_episodes", "confirming_episodes"}`. A bad setting raises `ValueError` naming its
/// flag.
#[pyfunction]
pub fn fit_table_setup(py: Python<'_>, settings_json: &str) -> PyResult<String> {
    let s: FitSettings = serde_json::from_str(settings_json)
        .map_err(|e| verr(format!("fit-table settings: {e}")))?;
    let setup = detach(py, || s.setup())?.map_err(PyValueError::new_err)?;
    Ok(serde_json::json!({
        "config": setup.config,
        "command": setup.command,
        "fitting_episodes": setup.fitting.len(),
        "confirming_episodes": setup.confirming.len(),
    })
    .to_string())
}

/// A seed list as the CLI reads it (`1-4,7`); a bad one raises `ValueError` naming `flag`.
#[pyfunction]
pub fn parse_seeds(flag: &str, text: &str) -> PyResult<Vec<u64>> {
    hexcpg_policy::eval::protocol::parse_seeds(flag, text).map_err(PyValueError::new_err)
}

/// The fit as ask/tell (see `hexcpg_policy::studies::fit_table::TableFit`).
#[pyclass(module = "hexcpg._core", name = "FitTable")]
pub struct FitTable {
    fit: TableFit,
}

#[pymethods]
impl FitTable {
    /// A new fit of a JSON `FitConfig` (`fit_table_setup(...)["config"]`) over its two splits'
    /// episode counts.
    #[new]
    fn new(
        config_json: &str,
        fitting_episodes: usize,
        confirming_episodes: usize,
    ) -> PyResult<Self> {
        let c = config_of(config_json)?;
        Ok(FitTable {
            fit: TableFit::new(c, fitting_episodes, confirming_episodes).map_err(verr)?,
        })
    }

    /// Restores a fit from checkpoint text (the format `hexcpg fit-table` writes); refuses a
    /// corrupt one or one of another fit.
    #[staticmethod]
    fn from_checkpoint(
        text: &str,
        config_json: &str,
        fitting_episodes: usize,
        confirming_episodes: usize,
    ) -> PyResult<Self> {
        let c = config_of(config_json)?;
        Ok(FitTable {
            fit: TableFit::from_checkpoint(text, &c, fitting_episodes, confirming_episodes)
                .map_err(PyValueError::new_err)?,
        })
    }

    /// The next batch's episode jobs as a JSON list (empty when no episode needs simulating:
    /// tell an empty list then).
    fn ask_jobs(&mut self) -> String {
        serde_json::to_string(&self.fit.ask()).expect("jobs serialise")
    }

    /// Takes the last batch's scores (a JSON list, in job order) and moves on.
    fn tell(&mut self, scores_json: &str) -> PyResult<()> {
        let s: Vec<EpisodeScore> =
            serde_json::from_str(scores_json).map_err(|e| verr(format!("scores: {e}")))?;
        self.fit.tell(&s).map_err(PyValueError::new_err)
    }

    /// True when the fit is over.
    #[getter]
    fn done(&self) -> bool {
        self.fit.is_done()
    }

    /// Batches told so far.
    #[getter]
    fn batches(&self) -> usize {
        self.fit.batches()
    }

    /// What the next batch is (a progress label).
    fn describe(&self) -> String {
        self.fit.describe()
    }

    /// `(start successes, successes now, changed bins)`: the first two `[fitting, confirming]`.
    fn outcome(&self) -> ([usize; 2], [usize; 2], Vec<usize>) {
        self.fit.outcome()
    }

    /// The log so far (JSON list, one entry per bin and sweep).
    fn log_json(&self) -> String {
        serde_json::to_string(self.fit.log()).expect("log serialises")
    }

    /// The checkpoint JSON (the same format as `hexcpg fit-table` writes).
    fn checkpoint_json(&self) -> String {
        self.fit.checkpoint_json()
    }

    /// The finished fit's table dataset JSON (byte-identical to `hexcpg fit-table --out` for
    /// the same command).
    fn dataset_json(&self, command: &str) -> PyResult<String> {
        self.fit
            .finished_dataset_json(command)
            .map_err(PyValueError::new_err)
    }
}

/// A fit's episodes (both splits, rebuilt from its config), to run its jobs.
#[pyclass(module = "hexcpg._core", name = "FitWorker")]
pub struct FitWorker {
    bins: Bins,
    fitting: Vec<EpisodeSpec>,
    confirming: Vec<EpisodeSpec>,
}

#[pymethods]
impl FitWorker {
    /// The episodes of a JSON `FitConfig`.
    #[new]
    fn new(py: Python<'_>, config_json: &str) -> PyResult<Self> {
        let c = config_of(config_json)?;
        let (fitting, confirming) = detach(py, || split_specs(&c))?.map_err(verr)?;
        Ok(FitWorker {
            bins: c.bins,
            fitting,
            confirming,
        })
    }

    /// Runs jobs (a JSON list, as `FitTable.ask_jobs` gives) on `threads` threads with the GIL
    /// released; their scores as a JSON list in the same order.
    #[pyo3(signature = (jobs_json, threads=0))]
    fn run(&self, py: Python<'_>, jobs_json: &str, threads: usize) -> PyResult<String> {
        let jobs: Vec<FitJob> =
            serde_json::from_str(jobs_json).map_err(|e| verr(format!("jobs: {e}")))?;
        let pool = hexcpg_env::batch::thread_pool(threads).map_err(verr)?;
        let scores = detach(py, || {
            run_jobs(
                &pool,
                &jobs,
                &self.bins,
                &self.fitting,
                &self.confirming,
                &|| {},
            )
        })?
        .map_err(PyValueError::new_err)?;
        Ok(serde_json::to_string(&scores).expect("scores serialise"))
    }
}
