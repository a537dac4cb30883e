//! `hexcpg._core`: the pyo3 layer of the Python package.
//!
//! It only converts between Python/NumPy and the Rust types, maps [`ConfigError`] to
//! `ValueError`, and releases the GIL around every simulation call. All logic lives in
//! `hexcpg-env`, where it is tested.

use std::sync::Mutex;

mod ga;

mod pgm;

use hexcpg_env::batch::BatchEpisodes;
use hexcpg_env::params::{
    action_to_cpg, cpg_bounds, cpg_to_action, CpgParams, Gait, CPG_PARAM_NAMES,
};
use hexcpg_env::path::{evaluation_path, random_path, NUM_EVALUATION_PATHS};
use hexcpg_env::{
    ConfigError, Episode, EpisodeConfig, Observation, StepResult, OBS_DIM, OBS_NAMES,
};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn value_error(e: ConfigError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Parses a JSON `EpisodeConfig`; the reset that receives it validates it.
fn parse_config(json: &str) -> PyResult<EpisodeConfig> {
    serde_json::from_str(json).map_err(|e| PyValueError::new_err(format!("config: {e}")))
}

fn obs_array<'py>(py: Python<'py>, o: &Observation) -> Bound<'py, PyArray1<f32>> {
    o.to_vec().into_pyarray(py)
}

fn obs_matrix<'py>(py: Python<'py>, obs: &[Observation]) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let rows: Vec<Vec<f32>> = obs.iter().map(|o| o.to_vec()).collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

fn info_dict<'py>(
    py: Python<'py>,
    r: &StepResult,
    params: &CpgParams,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let i = &r.info;
    d.set_item("reward_line_integral", i.reward_line_integral)?;
    let pose = PyDict::new(py);
    pose.set_item("x", i.pose.x)?;
    pose.set_item("y", i.pose.y)?;
    pose.set_item("z", i.pose.z)?;
    pose.set_item("roll", i.pose.roll)?;
    pose.set_item("pitch", i.pose.pitch)?;
    pose.set_item("yaw", i.pose.yaw)?;
    d.set_item("pose", pose)?;
    d.set_item("ik_clamps", i.ik_clamps)?;
    d.set_item("fell", i.fell)?;
    d.set_item("fall_cause", i.fall_cause.map(|c| c.as_str()))?;
    d.set_item("reached_goal", i.reached_goal)?;
    d.set_item("progress", i.progress)?;
    d.set_item("sim_time", i.sim_time)?;
    d.set_item("physics_steps", i.physics_steps)?;
    d.set_item("max_joint_error", i.max_joint_error)?;
    d.set_item("cross_track", r.observation.cross_track)?;
    d.set_item("roughness", r.observation.roughness)?;
    d.set_item("curvature_cmd", r.observation.curvature_cmd)?;
    d.set_item("params", params.to_vec().into_pyarray(py))?;
    Ok(d)
}

fn action_slice(a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    Ok(a.as_slice()
        .map_err(|e| PyValueError::new_err(format!("action: {e}")))?
        .to_vec())
}

/// One episode of the simulator.
#[pyclass(module = "hexcpg._core")]
struct EpisodeHandle {
    inner: Mutex<Episode>,
}

#[pymethods]
impl EpisodeHandle {
    /// Resets an episode with `seed` and a JSON `EpisodeConfig`.
    #[new]
    fn new(py: Python<'_>, seed: u64, config_json: &str) -> PyResult<Self> {
        let cfg = parse_config(config_json)?;
        let (ep, _) = py
            .detach(|| Episode::reset(seed, &cfg))
            .map_err(value_error)?;
        Ok(EpisodeHandle {
            inner: Mutex::new(ep),
        })
    }

    /// The current observation (float32, length `OBS_DIM`).
    fn observe<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        // The lock is taken and released inside `detach`, so a thread waiting for it never
        // holds the GIL that the lock's owner needs back.
        let o = py.detach(|| self.inner.lock().unwrap().observe());
        obs_array(py, &o)
    }

    /// Steps with an action in `[-1, 1]^18`; returns `(obs, reward, terminated, info)`.
    fn step_action<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, Bound<'py, PyDict>)> {
        let params = action_to_cpg(&action_slice(&action)?).map_err(value_error)?;
        self.step_params_inner(py, params)
    }

    /// Steps with the 18 physical CPG parameters.
    fn step_params<'py>(
        &self,
        py: Python<'py>,
        params: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, Bound<'py, PyDict>)> {
        let params = CpgParams::from_slice(&action_slice(&params)?).map_err(value_error)?;
        self.step_params_inner(py, params)
    }

    /// Obstacles as `(cx, cy, half_x, half_y, yaw, height)` rows.
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ep = self.inner.lock().unwrap();
        let rows: Vec<Vec<f64>> = ep
            .terrain()
            .obstacles
            .iter()
            .map(|o| {
                vec![
                    o.center[0],
                    o.center[1],
                    o.half[0],
                    o.half[1],
                    o.yaw,
                    o.height,
                ]
            })
            .collect();
        if rows.is_empty() {
            return Ok(PyArray2::zeros(py, [0, 6], false));
        }
        PyArray2::from_vec2(py, &rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// The desired path's points, shape `(n, 2)`.
    fn path_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ep = self.inner.lock().unwrap();
        let rows: Vec<Vec<f64>> = ep.path().points().iter().map(|p| vec![p.x, p.y]).collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// `[t, x, y, yaw]` at reset and after every step, shape `(n, 4)`.
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ep = self.inner.lock().unwrap();
        let rows: Vec<Vec<f64>> = ep.trajectory().iter().map(|r| r.to_vec()).collect();
        PyArray2::from_vec2(py, &rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Whole-episode summary as JSON text.
    fn summary_json(&self) -> PyResult<String> {
        let ep = self.inner.lock().unwrap();
        serde_json::to_string(&ep.summary()).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}

impl EpisodeHandle {
    fn step_params_inner<'py>(
        &self,
        py: Python<'py>,
        params: CpgParams,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, Bound<'py, PyDict>)> {
        let r = py
            .detach(|| self.inner.lock().unwrap().step(&params))
            .map_err(value_error)?;
        Ok((
            obs_array(py, &r.observation),
            r.reward,
            r.terminated,
            info_dict(py, &r, &params)?,
        ))
    }
}

/// Many episodes stepped together on a Rust thread pool.
#[pyclass(module = "hexcpg._core")]
struct BatchHandle {
    inner: Mutex<BatchEpisodes>,
    initial: Mutex<Vec<Observation>>,
}

#[pymethods]
impl BatchHandle {
    /// One episode per `(seed, config_json)` on `threads` threads (0 = one per core).
    #[new]
    fn new(
        py: Python<'_>,
        seeds: Vec<u64>,
        config_jsons: Vec<String>,
        threads: usize,
    ) -> PyResult<Self> {
        let cfgs = config_jsons
            .iter()
            .map(|c| parse_config(c))
            .collect::<PyResult<Vec<_>>>()?;
        let (b, obs) = py
            .detach(|| BatchEpisodes::from_seeds(&seeds, &cfgs, threads))
            .map_err(value_error)?;
        Ok(BatchHandle {
            inner: Mutex::new(b),
            initial: Mutex::new(obs),
        })
    }

    /// Observations at construction, shape `(n, OBS_DIM)`.
    fn initial_observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        obs_matrix(py, &self.initial.lock().unwrap())
    }

    /// Steps the episodes at `indices`, each with its row of `actions` (`(k, 18)` in
    /// `[-1, 1]`); returns `(obs (k, OBS_DIM), rewards (k,), terminated (k,), infos)`.
    #[allow(clippy::type_complexity)]
    fn step_actions<'py>(
        &self,
        py: Python<'py>,
        indices: Vec<usize>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Vec<Bound<'py, PyDict>>,
    )> {
        let a = actions.as_array();
        if a.ncols() != 18 {
            return Err(PyValueError::new_err(format!(
                "actions: expected shape (n, 18), got (n, {})",
                a.ncols()
            )));
        }
        let params = a
            .rows()
            .into_iter()
            .enumerate()
            .map(|(i, row)| {
                action_to_cpg(&row.to_vec())
                    .map_err(|e| PyValueError::new_err(format!("actions[{i}]: {e}")))
            })
            .collect::<PyResult<Vec<_>>>()?;
        let rs = py
            .detach(|| self.inner.lock().unwrap().step_indices(&indices, &params))
            .map_err(value_error)?;
        if rs.is_empty() {
            let none: Vec<f64> = vec![];
            return Ok((
                PyArray2::zeros(py, [0, OBS_DIM], false),
                none.into_pyarray(py),
                Vec::<bool>::new().into_pyarray(py),
                vec![],
            ));
        }
        let obs: Vec<Observation> = rs.iter().map(|r| r.observation.clone()).collect();
        let rewards: Vec<f64> = rs.iter().map(|r| r.reward).collect();
        let terms: Vec<bool> = rs.iter().map(|r| r.terminated).collect();
        let infos = rs
            .iter()
            .zip(&params)
            .map(|(r, p)| info_dict(py, r, p))
            .collect::<PyResult<Vec<_>>>()?;
        Ok((
            obs_matrix(py, &obs)?,
            rewards.into_pyarray(py),
            terms.into_pyarray(py),
            infos,
        ))
    }

    /// Resets the episodes at `indices` with their seeds and configs; returns their observations.
    fn reset_each<'py>(
        &self,
        py: Python<'py>,
        indices: Vec<usize>,
        seeds: Vec<u64>,
        config_jsons: Vec<String>,
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let cfgs = config_jsons
            .iter()
            .map(|c| parse_config(c))
            .collect::<PyResult<Vec<_>>>()?;
        let obs = py
            .detach(|| {
                self.inner
                    .lock()
                    .unwrap()
                    .reset_each(&indices, &seeds, &cfgs)
            })
            .map_err(value_error)?;
        if obs.is_empty() {
            return Ok(PyArray2::zeros(py, [0, OBS_DIM], false));
        }
        obs_matrix(py, &obs)
    }

    /// Number of episodes.
    fn __len__(&self) -> usize {
        self.inner.lock().unwrap().len()
    }
}

/// Maps an action in `[-1, 1]^18` to the 18 physical CPG parameters (clipping finite values).
#[pyfunction]
fn action_to_params<'py>(
    py: Python<'py>,
    action: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    Ok(action_to_cpg(&action_slice(&action)?)
        .map_err(value_error)?
        .to_vec()
        .into_pyarray(py))
}

/// Maps the 18 physical CPG parameters to an action in `[-1, 1]^18`.
#[pyfunction]
fn params_to_action<'py>(
    py: Python<'py>,
    params: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let p = CpgParams::from_slice(&action_slice(&params)?).map_err(value_error)?;
    Ok(cpg_to_action(&p).to_vec().into_pyarray(py))
}

/// The 18 parameters of a named gait (`tripod`, `ripple`, `wave`) at its default step.
#[pyfunction]
fn gait_params<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
    Ok(Gait::parse(name)
        .map_err(value_error)?
        .default_params()
        .expand()
        .to_vec()
        .into_pyarray(py))
}

/// `(lower, upper)` bounds of the 18 parameters.
#[pyfunction]
fn param_bounds() -> Vec<(f64, f64)> {
    cpg_bounds().to_vec()
}

/// Names of the 18 parameters.
#[pyfunction]
fn param_names() -> Vec<&'static str> {
    CPG_PARAM_NAMES.to_vec()
}

/// Names of the observation entries.
#[pyfunction]
fn obs_names() -> Vec<&'static str> {
    OBS_NAMES.to_vec()
}

/// Waypoints of evaluation path `n` (1..=3).
#[pyfunction(name = "evaluation_path")]
fn py_evaluation_path(n: usize) -> PyResult<Vec<[f64; 2]>> {
    evaluation_path(n).map_err(value_error)
}

/// A seeded random training path.
#[pyfunction(name = "random_path")]
fn py_random_path(seed: u64) -> Vec<[f64; 2]> {
    random_path(seed)
}

/// The default `EpisodeConfig` as JSON text.
#[pyfunction]
fn default_config_json() -> String {
    serde_json::to_string(&EpisodeConfig::default()).expect("config serialises")
}

/// Validates a JSON `EpisodeConfig`; raises `ValueError` naming the bad field.
#[pyfunction]
fn validate_config(config_json: &str) -> PyResult<()> {
    parse_config(config_json)?.validate().map_err(value_error)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<EpisodeHandle>()?;
    m.add_class::<BatchHandle>()?;
    m.add_function(wrap_pyfunction!(action_to_params, m)?)?;
    m.add_function(wrap_pyfunction!(params_to_action, m)?)?;
    m.add_function(wrap_pyfunction!(gait_params, m)?)?;
    m.add_function(wrap_pyfunction!(param_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(param_names, m)?)?;
    m.add_function(wrap_pyfunction!(obs_names, m)?)?;
    m.add_function(wrap_pyfunction!(py_evaluation_path, m)?)?;
    m.add_function(wrap_pyfunction!(py_random_path, m)?)?;
    m.add_function(wrap_pyfunction!(default_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(validate_config, m)?)?;
    pgm::register(m)?;
    m.add_class::<ga::GeneticAlgorithm>()?;
    m.add_class::<ga::GaSweep>()?;
    m.add_function(wrap_pyfunction!(ga::score_genomes, m)?)?;
    m.add_function(wrap_pyfunction!(ga::evaluate_jobs, m)?)?;
    m.add_function(wrap_pyfunction!(ga::sweep_config, m)?)?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("NUM_EVALUATION_PATHS", NUM_EVALUATION_PATHS)?;
    Ok(())
}
