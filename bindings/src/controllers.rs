//! The evaluation's controllers and measures in `hexcpg._core`: the tripod baselines (`tripod`,
//! `tuned-tripod`) and the oracle over batches of observations (wrapped by
//! `hexcpg.benchmarking`), the tuned tripod's file, the evaluation's
//! controllers with its runner on one episode and their decisions along given observations
//! ([`EvalController`]), and the batch runner with the evaluation's measures
//! ([`MeteredBatch`]). Only conversion and error mapping live here; the logic is in
//! `hexcpg_policy::{controller, evaluate, metrics}`.

use std::sync::Mutex;

use hexcpg_env::params::{CpgParams, PgmParams};
use hexcpg_env::{EpisodeConfig, OBS_DIM};
use hexcpg_policy::control::{
    self, decide_sequence, Controller, OracleController, TripodController, TripodGait,
};
use hexcpg_policy::eval::metrics::MeteredBatch as Batch;
use hexcpg_policy::eval::{self, ControllerKind, EpisodeSpec, EvalTerrain};
use hexcpg_policy::ga::dataset::Dataset;
use hexcpg_policy::pgm::PgmModel;
use hexcpg_policy::studies::tune::TuneFile;
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};

use crate::Observations;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{
    action_matrix, detach, lock, matrix, observations_of, params_of_actions, parse_config,
    parse_configs, to_python, verr,
};

/// The tripod baseline's actions for a batch of observations `(n, OBS_DIM)`: `(n, 18)`
/// float32 in `[-1, 1]`.
#[pyfunction]
pub fn tripod_actions<'py>(
    py: Python<'py>,
    observations: Observations<'py>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    tripod_batch(py, TripodController::default(), &observations)
}

fn tripod_batch<'py>(
    py: Python<'py>,
    mut tripod: TripodController,
    observations: &PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let obs = observations_of(observations, "observations")?;
    let params: Vec<CpgParams> = obs.iter().map(|o| tripod.act(o)).collect();
    action_matrix(py, &params)
}

/// The tuned tripod's file (`hexcpg tune-tripod --out`) from JSON text; `None`: the one
/// embedded in this build.
fn load_tuned(text: Option<&str>) -> PyResult<TuneFile> {
    match text {
        Some(t) => TuneFile::from_json(t).map_err(verr),
        None => hexcpg_policy::defaults::tuned_tripod().map_err(verr),
    }
}

/// The tuned-tripod file as a dict (JSON text; `None`: the embedded
/// `policy/data/tuned_tripod.json`): `winner` (`a0`, `b`, `h`), the grid, the selection and
/// every point's outcome.
#[pyfunction]
#[pyo3(signature = (tuned_tripod_json=None))]
pub fn tuned_tripod<'py>(
    py: Python<'py>,
    tuned_tripod_json: Option<&str>,
) -> PyResult<Bound<'py, PyAny>> {
    to_python(py, &load_tuned(tuned_tripod_json)?)
}

/// A tripod baseline of the evaluation, `tripod` or `tuned-tripod` (the base gait of a
/// tuned-tripod file's JSON text; `None`: the embedded one), over batches of observations.
#[pyclass(module = "hexcpg._core")]
pub struct TripodCore {
    tripod: TripodController,
}

#[pymethods]
impl TripodCore {
    #[new]
    #[pyo3(signature = (controller="tripod", tuned_tripod_json=None))]
    fn new(controller: &str, tuned_tripod_json: Option<&str>) -> PyResult<Self> {
        let tripod = match ControllerKind::parse(controller).map_err(verr)? {
            ControllerKind::Tripod if tuned_tripod_json.is_none() => TripodController::default(),
            ControllerKind::Tripod => {
                return Err(verr(
                    "tuned_tripod_json: only the tuned-tripod controller reads a file",
                ))
            }
            ControllerKind::TunedTripod => {
                TripodController::tuned(load_tuned(tuned_tripod_json)?.winner)
            }
            _ => {
                return Err(verr(format!(
                    "controller: {controller:?} is not a tripod; allowed: tripod, tuned-tripod"
                )))
            }
        };
        Ok(TripodCore { tripod })
    }

    /// The actions for a batch of observations `(n, OBS_DIM)`: `(n, 18)` float32 in `[-1, 1]`.
    fn act<'py>(
        &self,
        py: Python<'py>,
        observations: Observations<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        tripod_batch(py, self.tripod, &observations)
    }

    /// The base gait: a dict with `a0`, `b`, `h` (m).
    #[getter]
    fn gait<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_python(py, &self.tripod.gait)
    }

    /// `tripod` or `tuned-tripod`.
    #[getter]
    fn name(&self) -> &'static str {
        self.tripod.name()
    }
}

/// The oracle over a GA dataset (`None`: the dataset embedded in this build).
#[pyclass(module = "hexcpg._core")]
pub struct OracleCore {
    dataset: Dataset,
}

#[pymethods]
impl OracleCore {
    /// Loads a GA dataset from JSON text; `None` loads the embedded one.
    #[new]
    #[pyo3(signature = (dataset_json=None))]
    fn new(dataset_json: Option<&str>) -> PyResult<Self> {
        let dataset = load_dataset(dataset_json)?;
        OracleController::new(&dataset).map_err(verr)?;
        Ok(OracleCore { dataset })
    }

    /// The oracle's actions for a batch of observations `(n, OBS_DIM)`: `(n, 18)` float32.
    fn act<'py>(
        &self,
        py: Python<'py>,
        observations: Observations<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let obs = observations_of(&observations, "observations")?;
        let params = detach(py, || {
            let mut oracle = OracleController::new(&self.dataset).expect("checked at construction");
            obs.iter().map(|o| oracle.act(o)).collect::<Vec<_>>()
        })?;
        action_matrix(py, &params)
    }

    /// Number of records.
    fn __len__(&self) -> usize {
        self.dataset.records.len()
    }
}

fn load_dataset(text: Option<&str>) -> PyResult<Dataset> {
    match text {
        Some(t) => Dataset::from_json(t).map_err(verr),
        None => hexcpg_policy::defaults::dataset().map_err(verr),
    }
}

pub(crate) fn load_model(text: Option<&str>) -> PyResult<PgmModel> {
    match text {
        Some(t) => PgmModel::from_json(t).map_err(verr),
        None => hexcpg_policy::defaults::model().map_err(verr),
    }
}

fn spec_of(episode: &Bound<'_, PyDict>) -> PyResult<EpisodeSpec> {
    let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
        episode.get_item(k)?.ok_or_else(|| {
            verr(format!(
                "episode: missing key {k:?} (a row of evaluation_episodes)"
            ))
        })
    };
    let terrain: String = get("terrain")?.extract()?;
    let path: usize = get("path")?.extract()?;
    let config: EpisodeConfig = parse_config(&get("config_json")?.extract::<String>()?)?;
    let seed: u64 = match episode.get_item("seed")? {
        Some(s) => s.extract()?,
        None => 0,
    };
    Ok(EpisodeSpec {
        seed,
        terrain: EvalTerrain::parse(&terrain).map_err(verr)?,
        path,
        path_name: path.to_string(),
        run: get("run")?.extract()?,
        episode_seed: get("episode_seed")?.extract()?,
        config,
        max_steps: get("max_steps")?.extract()?,
    })
}

pub(crate) fn check_beam(beam_width: usize, switch_margin: f64) -> PyResult<()> {
    if !(1..=1000).contains(&beam_width) {
        return Err(verr(format!(
            "beam_width = {beam_width} is out of range [1, 1000]"
        )));
    }
    if !(switch_margin.is_finite() && switch_margin >= 0.0) {
        return Err(verr(format!(
            "switch_margin = {switch_margin} must be finite and >= 0"
        )));
    }
    Ok(())
}

/// A controller of the evaluation (`pgm`, `tripod`, `tuned-tripod` or `oracle`) as
/// `hexcpg evaluate` builds it: the PGM controller of a model (JSON text; `None`: the embedded
/// one) with a beam width and switch margin, the tripod, the tuned tripod of a tuned-tripod
/// file (`None`: the embedded one), or the oracle of a GA dataset (`None`: the embedded one).
#[pyclass(module = "hexcpg._core")]
pub struct EvalController {
    kind: ControllerKind,
    model: Option<PgmModel>,
    dataset: Option<Dataset>,
    tuned: Option<TripodGait>,
    beam_width: usize,
    switch_margin: f64,
}

impl EvalController {
    /// Runs `f` on the controller the evaluation builds for these inputs.
    fn with_controller<T>(&self, f: impl FnOnce(&mut dyn Controller) -> T) -> PyResult<T> {
        let oracle = self
            .dataset
            .as_ref()
            .map(OracleController::new)
            .transpose()
            .map_err(verr)?;
        let mut c = self
            .kind
            .controller(
                self.model.as_ref(),
                oracle.as_ref(),
                self.tuned.as_ref(),
                self.beam_width,
                self.switch_margin,
                None,
                None,
            )
            .map_err(verr)?;
        Ok(f(c.as_mut()))
    }
}

#[pymethods]
impl EvalController {
    #[new]
    #[pyo3(signature = (controller, model_json=None, dataset_json=None, beam_width=control::DEFAULT_BEAM_WIDTH, switch_margin=control::DEFAULT_SWITCH_MARGIN, tuned_tripod_json=None))]
    fn new(
        controller: &str,
        model_json: Option<&str>,
        dataset_json: Option<&str>,
        beam_width: usize,
        switch_margin: f64,
        tuned_tripod_json: Option<&str>,
    ) -> PyResult<Self> {
        check_beam(beam_width, switch_margin)?;
        let kind = ControllerKind::parse(controller).map_err(verr)?;
        Ok(EvalController {
            kind,
            model: (kind == ControllerKind::Pgm)
                .then(|| load_model(model_json))
                .transpose()?,
            dataset: (kind == ControllerKind::Oracle)
                .then(|| load_dataset(dataset_json))
                .transpose()?,
            tuned: (kind == ControllerKind::TunedTripod)
                .then(|| load_tuned(tuned_tripod_json).map(|f| f.winner))
                .transpose()?,
            beam_width,
            switch_margin,
        })
    }

    /// The evaluation's runner (`hexcpg evaluate`'s `run_episode`) on one episode (a row of
    /// `evaluation_episodes`). Returns a dict: `result` (the episode's row of
    /// `hexcpg evaluate --out`'s `results.json`), `observations` `(T, OBS_DIM)` (float64, the
    /// observations acted on) and `params` `(T, 18)` (the decisions).
    fn run_episode<'py>(
        &self,
        py: Python<'py>,
        episode: &Bound<'py, PyDict>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let spec = spec_of(episode)?;
        let (result, trace) = detach(py, || {
            self.with_controller(|c| {
                let mut trace: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
                let r = eval::run_episode_with(&spec, c, |o, p| {
                    trace.push((o.to_f64_vec(), p.expand().to_vec()))
                });
                (r, trace)
            })
        })??;
        let result = result.map_err(verr)?;
        let d = PyDict::new(py);
        d.set_item("result", to_python(py, &result)?)?;
        let (obs, params): (Vec<Vec<f64>>, Vec<Vec<f64>>) = trace.into_iter().unzip();
        d.set_item("observations", matrix(py, &obs, OBS_DIM)?)?;
        d.set_item("params", matrix(py, &params, 18)?)?;
        Ok(d)
    }

    /// The decisions (18 CPG parameters each, `(T, 18)`) that the controller takes along one
    /// episode's observations `(T, OBS_DIM)`, in order from a reset.
    fn decisions<'py>(
        &self,
        py: Python<'py>,
        observations: Observations<'py>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let obs = observations_of(&observations, "observations")?;
        let decisions: Vec<PgmParams> =
            detach(py, || self.with_controller(|c| decide_sequence(c, &obs)))??;
        let rows: Vec<Vec<f64>> = decisions.iter().map(|p| p.expand().to_vec()).collect();
        matrix(py, &rows, 18)
    }
}

/// Episodes stepped together, each until it terminates or reaches its step limit, with the
/// evaluation's measures (`hexcpg_policy::eval::metrics`): the runner of `hexcpg.benchmarking`.
#[pyclass(module = "hexcpg._core")]
pub struct MeteredBatch {
    inner: Mutex<Batch>,
}

#[pymethods]
impl MeteredBatch {
    /// Episode `i`: seed `seeds[i]`, JSON `EpisodeConfig` `config_jsons[i]`, at most
    /// `max_steps[i]` control periods; `threads` threads (0 = one per core).
    #[new]
    fn new(
        py: Python<'_>,
        seeds: Vec<u64>,
        config_jsons: Vec<String>,
        max_steps: Vec<usize>,
        threads: usize,
    ) -> PyResult<Self> {
        let cfgs = parse_configs(&config_jsons)?;
        let b = detach(py, || Batch::new(&seeds, &cfgs, &max_steps, threads))?.map_err(verr)?;
        Ok(MeteredBatch {
            inner: Mutex::new(b),
        })
    }

    /// Every episode's latest observation, `(n, OBS_DIM)` float32 (an ended one keeps its last).
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let rows: Vec<Vec<f32>> = self
            .inner
            .lock()
            .unwrap()
            .observations()
            .iter()
            .map(|o| o.to_vec())
            .collect();
        matrix(py, &rows, OBS_DIM)
    }

    /// Which episodes are still running, `(n,)` bool.
    fn live<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        Ok(PyArray1::from_vec(py, lock(&self.inner)?.live().to_vec()))
    }

    /// One control period of every running episode with its row of `actions` (`(n, 18)` in
    /// `[-1, 1]`; the rows of ended episodes are ignored). Returns `(observations, live)`.
    #[allow(clippy::type_complexity)]
    fn step_actions<'py>(
        &self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray2<f32>>, Bound<'py, PyArray1<bool>>)> {
        let (n, live) = {
            let b = lock(&self.inner)?;
            (b.len(), b.live_indices())
        };
        if actions.shape() != [n, 18] {
            return Err(verr(format!(
                "actions: expected shape ({n}, 18), got {:?}",
                actions.shape()
            )));
        }
        let params = params_of_actions(&actions, live.into_iter())?;
        detach(py, || lock(&self.inner).map(|mut g| g.step_live(&params)))??.map_err(verr)?;
        Ok((self.observations(py)?, self.live(py)?))
    }

    /// Every episode's measures: dicts with `success`, `fell`, `steps`, `sim_time`,
    /// `time_to_goal` (`None` unless successful), `mean_cross_track`, `max_cross_track`,
    /// `return` and `mean_roughness`.
    fn results<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        let r = detach(py, || lock(&self.inner).map(|g| g.results()))??;
        r.iter().map(|m| to_python(py, m)).collect()
    }

    /// Number of episodes.
    fn __len__(&self) -> PyResult<usize> {
        Ok(lock(&self.inner)?.len())
    }
}

/// Registers this module's items in `hexcpg._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(tripod_actions, m)?)?;
    m.add_function(wrap_pyfunction!(tuned_tripod, m)?)?;
    m.add_class::<TripodCore>()?;
    m.add_class::<OracleCore>()?;
    m.add_class::<EvalController>()?;
    m.add_class::<MeteredBatch>()?;
    m.add("TRIPOD_STEERING_GAIN", control::TRIPOD_STEERING_GAIN)?;
    m.add("DEFAULT_BEAM_WIDTH", control::DEFAULT_BEAM_WIDTH)?;
    m.add("DEFAULT_SWITCH_MARGIN", control::DEFAULT_SWITCH_MARGIN)?;
    Ok(())
}
