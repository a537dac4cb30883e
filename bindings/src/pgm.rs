//! The PGM's part of `hexcpg._core`: the PGM controller ([`PgmCore`], wrapped by
//! `hexcpg.PGMPolicy`) and the evaluation's episode list ([`evaluation_episodes`]), so Python
//! code replays exactly the episodes of `hexcpg evaluate`.

use hexcpg_env::params::{PgmParams, NUM_PGM_PARAMS};
use hexcpg_env::robot::RobotModel;
use hexcpg_env::OBS_DIM;
use hexcpg_policy::controller::PgmController;
use hexcpg_policy::evaluate::{self, EvalTerrain, PathSpec};
use hexcpg_policy::pgm::{Context, PgmModel};
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn verr(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A trained PGM and its controller step.
#[pyclass(module = "hexcpg._core")]
pub struct PgmCore {
    model: PgmModel,
}

fn context_of(row: &[f64]) -> Context {
    Context {
        roughness: row[1],
        curvature: row[0],
        model: [row[2], row[3], row[4], row[5]],
    }
}

#[pymethods]
impl PgmCore {
    /// Loads a model from JSON text; `None` loads the model embedded in this build.
    #[new]
    #[pyo3(signature = (model_json=None))]
    fn new(model_json: Option<&str>) -> PyResult<Self> {
        let model = match model_json {
            Some(t) => PgmModel::from_json(t).map_err(verr)?,
            None => hexcpg_policy::defaults::model().map_err(verr)?,
        };
        Ok(PgmCore { model })
    }

    /// One control period for a batch: `obs` of shape `(n, OBS_DIM)`, `state` of shape
    /// `(n, 9)` holding each row's parameters in force (`a1, a2, b, h, k1..k5`; a row of NaN =
    /// none, an episode start). Returns `(params18 (n, 18), new_state (n, 9), switched (n,))`.
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f64>,
        state: PyReadonlyArray2<'py, f64>,
        beam_width: usize,
        switch_margin: f64,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let (n, d) = (obs.shape()[0], obs.shape()[1]);
        if d != OBS_DIM {
            return Err(verr(format!(
                "observation must have {OBS_DIM} columns, got {d}"
            )));
        }
        if state.shape() != [n, NUM_PGM_PARAMS] {
            return Err(verr(format!(
                "state must have shape ({n}, {NUM_PGM_PARAMS}), got {:?}",
                state.shape()
            )));
        }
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
        let o = obs.as_array();
        let s = state.as_array();
        let mut rows = Vec::with_capacity(n);
        for i in 0..n {
            let row: Vec<f64> = o.row(i).to_vec();
            if let Some(j) = row.iter().position(|v| !v.is_finite()) {
                return Err(verr(format!("observation[{i}][{j}] is not finite")));
            }
            let st: Vec<f64> = s.row(i).to_vec();
            let current = if st.iter().all(|v| v.is_nan()) {
                None
            } else {
                Some(PgmParams::from_slice(&st).map_err(|e| verr(format!("state[{i}]: {e}")))?)
            };
            rows.push((row, current));
        }
        let model = &self.model;
        let out: Vec<(Vec<f64>, Vec<f64>, bool)> = py.detach(|| {
            rows.iter()
                .map(|(row, cur)| {
                    let d = PgmController::decide(
                        model,
                        &context_of(row),
                        cur.as_ref(),
                        beam_width,
                        switch_margin,
                    );
                    (d.params.expand().to_vec(), d.params.to_vec(), d.switched)
                })
                .collect()
        });
        let p18: Vec<Vec<f64>> = out.iter().map(|x| x.0.clone()).collect();
        let p9: Vec<Vec<f64>> = out.iter().map(|x| x.1.clone()).collect();
        let sw: Vec<bool> = out.iter().map(|x| x.2).collect();
        let mk = |v: &Vec<Vec<f64>>, w: usize| -> PyResult<Bound<'py, PyArray2<f64>>> {
            if v.is_empty() {
                Ok(PyArray2::zeros(py, [0, w], false))
            } else {
                PyArray2::from_vec2(py, v).map_err(|e| PyRuntimeError::new_err(e.to_string()))
            }
        };
        Ok((
            mk(&p18, 18)?,
            mk(&p9, NUM_PGM_PARAMS)?,
            PyArray1::from_vec(py, sw),
        ))
    }

    /// The beam search's top-`k` parameter sets for one context `(E, B, M)`:
    /// a list of `(params9, probability, log_prob)`, most probable first.
    fn distribution(
        &self,
        roughness: f64,
        curvature: f64,
        model: [f64; 4],
        k: usize,
    ) -> PyResult<Vec<(Vec<f64>, f64, f64)>> {
        if !(1..=1000).contains(&k) {
            return Err(verr(format!("k = {k} is out of range [1, 1000]")));
        }
        if !(roughness.is_finite() && curvature.is_finite() && model.iter().all(|v| v.is_finite()))
        {
            return Err(verr("roughness, curvature and model must be finite"));
        }
        let ctx = Context {
            roughness,
            curvature,
            model,
        };
        Ok(self
            .model
            .beam_search(&ctx, k)
            .into_iter()
            .map(|c| (c.params.to_vec(), c.probability, c.log_prob))
            .collect())
    }

    /// The training report as JSON text.
    fn report_json(&self) -> String {
        serde_json::to_string(&self.model.report).expect("report serialises")
    }
}

/// The episodes of `hexcpg evaluate` (terrains outer, paths, runs inner): a list of dicts
/// with `terrain`, `path`, `run`, `episode_seed`, `config_json` (the exact `EpisodeConfig`)
/// and `max_steps` (the time limit in control periods).
#[pyfunction]
#[pyo3(signature = (seed, paths, terrains, runs, robot="standard", param_ramp=evaluate::DEFAULT_PARAM_RAMP, roughness_radius=evaluate::DEFAULT_ROUGHNESS_RADIUS))]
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
    let specs =
        evaluate::evaluation_episodes(seed, &ps, &ts, runs, &robot, param_ramp, roughness_radius)
            .map_err(verr)?;
    specs
        .iter()
        .map(|s| {
            let d = PyDict::new(py);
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
