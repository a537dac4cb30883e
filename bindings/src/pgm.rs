//! The PGM's part of `hexcpg._core`: the PGM controller ([`PgmCore`], wrapped by
//! `hexcpg.PGMPolicy`) and the evaluation's episode list ([`evaluation_episodes`]), so Python
//! code replays exactly the episodes of `hexcpg evaluate`.

use hexcpg_env::obs_layout::{OBS_DIM_V1, OBS_OBSTACLE_AHEAD};
use hexcpg_env::params::{CpgParams, PgmParams, NUM_PGM_PARAMS};
use hexcpg_env::robot::RobotModel;
use hexcpg_env::Observation;
use hexcpg_policy::control::{Decision, PgmController};
use hexcpg_policy::eval::{self, EvalTerrain, PathSpec};
use hexcpg_policy::pgm::{PgmModel, TerrainDescriptor};
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};

use crate::Observations;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::controllers::{check_beam, load_model};
use crate::{action_matrix, detach, matrix, observations_of, verr};

/// One parameter set of the beam search: `(params9, probability, log_prob)`.
type Candidate = (Vec<f64>, f64, f64);

/// A trained PGM and its controller step.
#[pyclass(module = "hexcpg._core")]
pub struct PgmCore {
    model: PgmModel,
}

impl PgmCore {
    /// The observations of `obs` (`HexCPG-v0` or `v1` rows); a model that reads the obstacle
    /// ahead `H` needs `v1`'s, and `ValueError` says so.
    fn observations(&self, obs: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Observation>> {
        if self.model.report.config.descriptor == TerrainDescriptor::ObstacleAhead
            && obs.shape()[1] != OBS_DIM_V1
        {
            return Err(verr(format!(
                "observation: this model reads the obstacle ahead H (entry {OBS_OBSTACLE_AHEAD} of HexCPG-v1's observation): expected shape (n, {OBS_DIM_V1}), got {:?}",
                obs.shape()
            )));
        }
        observations_of(obs, "observation")
    }
}

#[pymethods]
impl PgmCore {
    /// Loads a model from JSON text; `None` loads the model embedded in this build.
    #[new]
    #[pyo3(signature = (model_json=None))]
    fn new(model_json: Option<&str>) -> PyResult<Self> {
        Ok(PgmCore {
            model: load_model(model_json)?,
        })
    }

    /// One control period for a batch: `obs` of shape `(n, OBS_DIM)`, `state` of shape
    /// `(n, 9)` holding each row's parameters in force (`a1, a2, b, h, k1..k5`; a row of NaN =
    /// none, an episode start). Returns `(actions (n, 18) float32 in [-1, 1], new_state (n, 9),
    /// switched (n,))`.
    #[allow(clippy::type_complexity)]
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: Observations<'py>,
        state: PyReadonlyArray2<'py, f64>,
        beam_width: usize,
        switch_margin: f64,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let rows = self.observations(&obs)?;
        let n = rows.len();
        if state.shape() != [n, NUM_PGM_PARAMS] {
            return Err(verr(format!(
                "state must have shape ({n}, {NUM_PGM_PARAMS}), got {:?}",
                state.shape()
            )));
        }
        check_beam(beam_width, switch_margin)?;
        let current = state
            .as_array()
            .rows()
            .into_iter()
            .enumerate()
            .map(|(i, st)| {
                let st = st.to_vec();
                if st.iter().all(|v| v.is_nan()) {
                    Ok(None)
                } else {
                    PgmParams::from_slice(&st)
                        .map(Some)
                        .map_err(|e| verr(format!("state[{i}]: {e}")))
                }
            })
            .collect::<PyResult<Vec<_>>>()?;
        let model = &self.model;
        let decisions: Vec<Decision> = detach(py, || {
            rows.iter()
                .zip(&current)
                .map(|(o, cur)| {
                    PgmController::decide(
                        model,
                        &model.context_of(o),
                        cur.as_ref(),
                        beam_width,
                        switch_margin,
                    )
                })
                .collect()
        })?;
        let params: Vec<CpgParams> = decisions.iter().map(|d| d.params.expand()).collect();
        let p9: Vec<Vec<f64>> = decisions.iter().map(|d| d.params.to_vec()).collect();
        let sw: Vec<bool> = decisions.iter().map(|d| d.switched).collect();
        Ok((
            action_matrix(py, &params)?,
            matrix(py, &p9, NUM_PGM_PARAMS)?,
            PyArray1::from_vec(py, sw),
        ))
    }

    /// The beam search's top-`k` parameter sets for each observation of `(n, OBS_DIM)`: per
    /// row a list of `(params9, probability, log_prob)`, most probable first.
    fn distribution(
        &self,
        py: Python<'_>,
        obs: Observations<'_>,
        k: usize,
    ) -> PyResult<Vec<Vec<Candidate>>> {
        if !(1..=1000).contains(&k) {
            return Err(verr(format!("k = {k} is out of range [1, 1000]")));
        }
        let rows = self.observations(&obs)?;
        let model = &self.model;
        detach(py, || {
            rows.iter()
                .map(|o| {
                    model
                        .beam_search(&model.context_of(o), k)
                        .into_iter()
                        .map(|c| (c.params.to_vec(), c.probability, c.log_prob))
                        .collect()
                })
                .collect()
        })
    }

    /// The training report as JSON text.
    fn report_json(&self) -> String {
        serde_json::to_string(&self.model.report).expect("report serialises")
    }
}

/// The episodes of `hexcpg evaluate` (terrains outer, paths, runs inner): a list of dicts
/// with `seed`, `terrain`, `path`, `run`, `episode_seed`, `config_json` (the exact `EpisodeConfig`)
/// and `max_steps` (the time limit in control periods).
#[pyfunction]
#[pyo3(signature = (seed, paths, terrains, runs, robot="standard", param_ramp=eval::DEFAULT_PARAM_RAMP, roughness_radius=eval::DEFAULT_ROUGHNESS_RADIUS))]
pub fn evaluation_episodes<'py>(
    py: Python<'py>,
    seed: u64,
    paths: Vec<usize>,
    terrains: Vec<String>,
    runs: usize,
    robot: &str,
    param_ramp: f64,
    roughness_radius: f64,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    let ps: Vec<PathSpec> = paths
        .iter()
        .map(|&p| PathSpec::evaluation(p).map_err(verr))
        .collect::<PyResult<_>>()?;
    let ts: Vec<EvalTerrain> = terrains
        .iter()
        .map(|t| EvalTerrain::parse(t).map_err(verr))
        .collect::<PyResult<_>>()?;
    let robot = RobotModel::preset(robot).map_err(verr)?;
    let specs = eval::evaluation_episodes(
        &[seed],
        &ps,
        &ts,
        runs,
        &robot,
        param_ramp,
        roughness_radius,
    )
    .map_err(verr)?;
    specs
        .iter()
        .map(|s| {
            let d = PyDict::new(py);
            d.set_item("seed", s.seed)?;
            d.set_item("terrain", s.terrain.name())?;
            d.set_item("path", s.path)?;
            d.set_item("run", s.run)?;
            d.set_item("episode_seed", s.episode_seed)?;
            d.set_item(
                "config_json",
                serde_json::to_string(&s.config)
                    .map_err(|e| PyRuntimeError::new_err(e.to_string()))?,
            )?;
            d.set_item("max_steps", s.max_steps)?;
            Ok(d)
        })
        .collect()
}

/// Registers this module's items in `hexcpg._core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PgmCore>()?;
    m.add_function(wrap_pyfunction!(evaluation_episodes, m)?)?;
    Ok(())
}
