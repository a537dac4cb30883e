//! `hexcpg._core`: the pyo3 layer of the Python package.
//!
//! It only converts between Python/NumPy and the Rust types, maps errors
//! ([`hexcpg_env::ConfigError`] and the policy crate's messages) to `ValueError`, and releases
//! the GIL around every simulation call. All logic lives in `hexcpg-env` and `hexcpg-policy`,
//! where it is tested.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Mutex, MutexGuard};

mod controllers;
mod fit;
mod ga;
mod pgm;
mod render;
mod stats;

use hexcpg_env::batch::BatchEpisodes;
use hexcpg_env::obs_layout::{OBS_CURVATURE, OBS_MODEL, OBS_ROUGHNESS};
use hexcpg_env::obs_layout::{OBS_DIM_V1, OBS_OBSTACLE_AHEAD, OBS_OBSTACLE_AHEAD_NAME};
use hexcpg_env::params::{
    action_to_cpg, cpg_bounds, cpg_to_action, CpgParams, Gait, CPG_PARAM_NAMES, NUM_CPG_PARAMS,
    PGM_PARAM_NAMES,
};
use hexcpg_env::path::{evaluation_path, random_path, NUM_EVALUATION_PATHS};
use hexcpg_env::robot::{RobotModel, ROBOT_PRESETS};
use hexcpg_env::terrain::paper_obstacle_heights;
use hexcpg_env::{Episode, EpisodeConfig, Observation, StepResult, OBS_DIM, OBS_NAMES};
use hexcpg_policy::ga::sweep::PAPER_CURVATURES;
use numpy::{
    Element, IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

/// Runs `f` with the GIL released, turning a Rust panic in it (an internal bug, never a bad
/// input: those are errors) into a `RuntimeError` with the panic's message. pyo3 would raise
/// its `PanicException`, a `BaseException` that `except Exception` does not catch.
pub(crate) fn detach<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: FnOnce() -> T + Send,
    T: Send,
{
    py.detach(|| catch_unwind(AssertUnwindSafe(f)))
        .map_err(|payload| internal_error(payload.as_ref()))
}

/// The `RuntimeError` of a caught panic's payload.
fn internal_error(payload: &(dyn std::any::Any + Send)) -> PyErr {
    let msg = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string());
    PyRuntimeError::new_err(format!(
        "internal error in hexcpg (a bug, please report it): {msg}"
    ))
}

/// Locks an object's state; after a panic inside it (see [`detach`]) the state may be half
/// updated, so it is refused with a `RuntimeError` instead of used.
pub(crate) fn lock<T>(m: &Mutex<T>) -> PyResult<MutexGuard<'_, T>> {
    m.lock().map_err(|_| {
        PyRuntimeError::new_err(
            "this object is unusable after an internal error in an earlier call; make a new one",
        )
    })
}

/// Panics with `message` inside the Rust code on purpose, the way an internal bug would: the
/// tests check that it arrives as a `RuntimeError` carrying the message, never as an abort of
/// the interpreter.
#[pyfunction]
fn _panic_for_tests(py: Python<'_>, message: String) -> PyResult<()> {
    detach(py, move || -> () { panic!("{message}") })
}

/// A `ValueError` with the message of `e`.
pub(crate) fn verr(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Parses a JSON `EpisodeConfig`; the reset that receives it validates it.
fn parse_config(json: &str) -> PyResult<EpisodeConfig> {
    serde_json::from_str(json).map_err(|e| PyValueError::new_err(format!("config: {e}")))
}

/// Parses JSON `EpisodeConfig`s; the resets that receive them validate them.
fn parse_configs(jsons: &[String]) -> PyResult<Vec<EpisodeConfig>> {
    jsons.iter().map(|c| parse_config(c)).collect()
}

/// A batch of observations from Python: any 2-D array-like of numbers, the env's own float32
/// observations included, converted to float64 once, here (numpy's `AllowTypeChange`).
pub(crate) type Observations<'py> = numpy::PyArrayLike2<'py, f64, numpy::AllowTypeChange>;

/// The observations of an `(n, OBS_DIM)` (`HexCPG-v0`) or `(n, OBS_DIM_V1)` (`HexCPG-v1`)
/// array named `name`; `ValueError` names a bad row.
fn observations_of(a: &PyReadonlyArray2<'_, f64>, name: &str) -> PyResult<Vec<Observation>> {
    let shape = a.shape();
    if shape[1] != OBS_DIM && shape[1] != OBS_DIM_V1 {
        return Err(PyValueError::new_err(format!(
            "{name}: expected shape (n, {OBS_DIM}) (HexCPG-v0) or (n, {OBS_DIM_V1}) (HexCPG-v1), got {shape:?}"
        )));
    }
    a.as_array()
        .rows()
        .into_iter()
        .enumerate()
        .map(|(i, row)| {
            Observation::from_slice(&row.to_vec())
                .map_err(|e| PyValueError::new_err(format!("{name}[{i}]: {e}")))
        })
        .collect()
}

/// The CPG parameters of the rows `rows` of an `(n, 18)` array of actions in `[-1, 1]`.
fn params_of_actions(
    actions: &PyReadonlyArray2<'_, f64>,
    rows: impl Iterator<Item = usize>,
) -> PyResult<Vec<CpgParams>> {
    let a = actions.as_array();
    rows.map(|i| {
        action_to_cpg(&a.row(i).to_vec())
            .map_err(|e| PyValueError::new_err(format!("actions[{i}]: {e}")))
    })
    .collect()
}

/// Rows of width `width` as a 2-D array (`(0, width)` when there are none).
fn matrix<'py, T: Element + Copy>(
    py: Python<'py>,
    rows: &[Vec<T>],
    width: usize,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    if rows.is_empty() {
        return Ok(PyArray2::zeros(py, [0, width], false));
    }
    PyArray2::from_vec2(py, rows).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The actions in `[-1, 1]^18` of parameter sets, `(n, 18)` float32.
fn action_matrix<'py>(
    py: Python<'py>,
    params: &[CpgParams],
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let rows: Vec<Vec<f32>> = params
        .iter()
        .map(|p| cpg_to_action(p).iter().map(|&x| x as f32).collect())
        .collect();
    matrix(py, &rows, NUM_CPG_PARAMS)
}

/// A serialisable Rust value as the Python object of its JSON (dicts, lists, numbers).
pub(crate) fn to_python<'py>(
    py: Python<'py>,
    v: &impl serde::Serialize,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The observation vector's version: `HexCPG-v0`'s (29 entries) or `HexCPG-v1`'s (30, with the
/// obstacle ahead `H`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct ObsVersion(u32);

impl ObsVersion {
    /// Checks `version` (0 or 1); `ValueError` names it.
    fn new(version: u32) -> PyResult<ObsVersion> {
        if version > 1 {
            return Err(verr(format!(
                "observation version = {version} is out of range: allowed 0 (HexCPG-v0) or 1 (HexCPG-v1)"
            )));
        }
        Ok(ObsVersion(version))
    }

    /// Entries of the vector.
    fn dim(self) -> usize {
        if self.0 == 1 {
            OBS_DIM_V1
        } else {
            OBS_DIM
        }
    }

    /// The float32 vector of an observation.
    fn vec(self, o: &Observation) -> Vec<f32> {
        if self.0 == 1 {
            o.to_vec_v1()
        } else {
            o.to_vec()
        }
    }
}

fn obs_array<'py>(py: Python<'py>, o: &Observation, v: ObsVersion) -> Bound<'py, PyArray1<f32>> {
    v.vec(o).into_pyarray(py)
}

fn obs_matrix<'py>(
    py: Python<'py>,
    obs: &[Observation],
    v: ObsVersion,
) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let rows: Vec<Vec<f32>> = obs.iter().map(|o| v.vec(o)).collect();
    matrix(py, &rows, v.dim())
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
    d.set_item("obstacle_ahead", r.observation.obstacle_ahead)?;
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
pub(crate) struct EpisodeHandle {
    pub(crate) inner: Mutex<Episode>,
    version: ObsVersion,
}

#[pymethods]
impl EpisodeHandle {
    /// Resets an episode with `seed` and a JSON `EpisodeConfig`; its observations are
    /// `HexCPG-v<version>`'s (0 or 1).
    #[new]
    #[pyo3(signature = (seed, config_json, version=0))]
    fn new(py: Python<'_>, seed: u64, config_json: &str, version: u32) -> PyResult<Self> {
        let version = ObsVersion::new(version)?;
        let cfg = parse_config(config_json)?;
        let (ep, _) = detach(py, || Episode::reset(seed, &cfg))?.map_err(verr)?;
        Ok(EpisodeHandle {
            inner: Mutex::new(ep),
            version,
        })
    }

    /// The current observation (float32, length `OBS_DIM`, or `OBS_DIM_V1` for version 1).
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        // The lock is taken and released inside `detach`, so a thread waiting for it never
        // holds the GIL that the lock's owner needs back.
        let o = detach(py, || lock(&self.inner).map(|g| g.observe()))??;
        Ok(obs_array(py, &o, self.version))
    }

    /// Steps with an action in `[-1, 1]^18`; returns `(obs, reward, terminated, info)`.
    fn step_action<'py>(
        &self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, Bound<'py, PyDict>)> {
        let params = action_to_cpg(&action_slice(&action)?).map_err(verr)?;
        self.step_params_inner(py, params)
    }

    /// Steps with the 18 physical CPG parameters.
    fn step_params<'py>(
        &self,
        py: Python<'py>,
        params: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, Bound<'py, PyDict>)> {
        let params = CpgParams::from_slice(&action_slice(&params)?).map_err(verr)?;
        self.step_params_inner(py, params)
    }

    /// Obstacles as `(cx, cy, half_x, half_y, yaw, height)` rows.
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ep = lock(&self.inner)?;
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
        matrix(py, &rows, 6)
    }

    /// The desired path's points, shape `(n, 2)`.
    fn path_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ep = lock(&self.inner)?;
        let rows: Vec<Vec<f64>> = ep.path().points().iter().map(|p| vec![p.x, p.y]).collect();
        matrix(py, &rows, 2)
    }

    /// `[t, x, y, yaw]` at reset and after every step, shape `(n, 4)`.
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let ep = lock(&self.inner)?;
        let rows: Vec<Vec<f64>> = ep.trajectory().iter().map(|r| r.to_vec()).collect();
        matrix(py, &rows, 4)
    }

    /// The episode's complete `EpisodeConfig` as JSON text (every field, defaults filled in).
    fn config_json(&self) -> PyResult<String> {
        let ep = lock(&self.inner)?;
        serde_json::to_string(ep.config()).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Starts recording the robot every `1 / fps` s of simulated time (the first frame now), for
    /// `Renderer.render_recorded`; `fps` in (0, 1000].
    fn record_frames(&self, fps: f64) -> PyResult<()> {
        lock(&self.inner)?.record_frames(fps).map_err(verr)
    }

    /// Stops recording frames.
    fn stop_recording(&self) -> PyResult<()> {
        lock(&self.inner)?.stop_recording();
        Ok(())
    }

    /// Whole-episode summary as JSON text.
    fn summary_json(&self) -> PyResult<String> {
        let ep = lock(&self.inner)?;
        serde_json::to_string(&ep.summary()).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}

impl EpisodeHandle {
    fn step_params_inner<'py>(
        &self,
        py: Python<'py>,
        params: CpgParams,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, f64, bool, Bound<'py, PyDict>)> {
        let r = detach(py, || lock(&self.inner).map(|mut g| g.step(&params)))??.map_err(verr)?;
        Ok((
            obs_array(py, &r.observation, self.version),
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
    version: ObsVersion,
}

#[pymethods]
impl BatchHandle {
    /// One episode per `(seed, config_json)` on `threads` threads (0 = one per core); the
    /// observations are `HexCPG-v<version>`'s (0 or 1).
    #[new]
    #[pyo3(signature = (seeds, config_jsons, threads, version=0))]
    fn new(
        py: Python<'_>,
        seeds: Vec<u64>,
        config_jsons: Vec<String>,
        threads: usize,
        version: u32,
    ) -> PyResult<Self> {
        let version = ObsVersion::new(version)?;
        let cfgs = parse_configs(&config_jsons)?;
        let (b, obs) =
            detach(py, || BatchEpisodes::from_seeds(&seeds, &cfgs, threads))?.map_err(verr)?;
        Ok(BatchHandle {
            inner: Mutex::new(b),
            initial: Mutex::new(obs),
            version,
        })
    }

    /// Observations at construction, shape `(n, OBS_DIM)`.
    fn initial_observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        obs_matrix(py, &lock(&self.initial)?, self.version)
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
        let params = params_of_actions(&actions, 0..a.nrows())?;
        let rs = detach(py, || {
            lock(&self.inner).map(|mut g| g.step_indices(&indices, &params))
        })??
        .map_err(verr)?;
        let obs: Vec<Observation> = rs.iter().map(|r| r.observation.clone()).collect();
        let rewards: Vec<f64> = rs.iter().map(|r| r.reward).collect();
        let terms: Vec<bool> = rs.iter().map(|r| r.terminated).collect();
        let infos = rs
            .iter()
            .zip(&params)
            .map(|(r, p)| info_dict(py, r, p))
            .collect::<PyResult<Vec<_>>>()?;
        Ok((
            obs_matrix(py, &obs, self.version)?,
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
        let cfgs = parse_configs(&config_jsons)?;
        let obs = detach(py, || {
            lock(&self.inner).map(|mut g| g.reset_each(&indices, &seeds, &cfgs))
        })??
        .map_err(verr)?;
        obs_matrix(py, &obs, self.version)
    }

    /// Number of episodes.
    fn __len__(&self) -> PyResult<usize> {
        Ok(lock(&self.inner)?.len())
    }
}

/// Maps an action in `[-1, 1]^18` to the 18 physical CPG parameters (clipping finite values).
#[pyfunction]
fn action_to_params<'py>(
    py: Python<'py>,
    action: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    Ok(action_to_cpg(&action_slice(&action)?)
        .map_err(verr)?
        .to_vec()
        .into_pyarray(py))
}

/// Maps the 18 physical CPG parameters to an action in `[-1, 1]^18`.
#[pyfunction]
fn params_to_action<'py>(
    py: Python<'py>,
    params: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let p = CpgParams::from_slice(&action_slice(&params)?).map_err(verr)?;
    Ok(cpg_to_action(&p).to_vec().into_pyarray(py))
}

/// The 18 parameters of a named gait (`tripod`, `ripple`, `wave`) at its default step.
#[pyfunction]
fn gait_params<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<f64>>> {
    Ok(Gait::parse(name)
        .map_err(verr)?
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

/// Names of the observation entries of `HexCPG-v<version>` (0 or 1).
#[pyfunction]
#[pyo3(signature = (version=0))]
fn obs_names(version: u32) -> PyResult<Vec<&'static str>> {
    let mut names = OBS_NAMES.to_vec();
    if ObsVersion::new(version)?.dim() == OBS_DIM_V1 {
        names.push(OBS_OBSTACLE_AHEAD_NAME);
    }
    Ok(names)
}

/// Names of the 9 PGM parameters (`a1, a2, b, h, k1..k5`).
#[pyfunction]
fn pgm_param_names() -> Vec<&'static str> {
    PGM_PARAM_NAMES.to_vec()
}

/// The robot model preset `name` (one of `ROBOT_PRESETS`) as JSON text.
#[pyfunction]
fn robot_preset_json(name: &str) -> PyResult<String> {
    let m = RobotModel::preset(name).map_err(verr)?;
    serde_json::to_string(&m).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// The model features `M` (observation entries `OBS_MODEL`) of the robot preset `name`.
#[pyfunction]
fn robot_features(name: &str) -> PyResult<[f64; 4]> {
    Ok(RobotModel::preset(name).map_err(verr)?.features())
}

/// Waypoints of evaluation path `n` (1..=3).
#[pyfunction(name = "evaluation_path")]
fn py_evaluation_path(n: usize) -> PyResult<Vec<[f64; 2]>> {
    evaluation_path(n).map_err(verr)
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

/// The env's base configuration as JSON text: the default `EpisodeConfig` on env version
/// `version`'s physics (0 and 1 the 240 Hz `PhysicsConfig::V0`, 2 and 3 the default) with
/// `control_period` (s), `joints` and the overrides `config_json` (JSON text of an object of
/// `EpisodeConfig` fields, or `None`) merged in (`hexcpg_env::settings::base_config`);
/// `ValueError` names an unknown key by its dotted path.
#[pyfunction]
#[pyo3(signature = (control_period, joints, config_json=None, version=2))]
fn base_config(
    control_period: f64,
    joints: &str,
    config_json: Option<&str>,
    version: u32,
) -> PyResult<String> {
    let over: Option<serde_json::Value> = config_json
        .map(|t| serde_json::from_str(t).map_err(|e| PyValueError::new_err(format!("config: {e}"))))
        .transpose()?;
    let base = hexcpg_env::settings::base_config(version, control_period, joints, over.as_ref())
        .map_err(verr)?;
    Ok(base.to_string())
}

/// One episode's configuration as JSON text, validated: the base (from `base_config`) with
/// the per-episode options (JSON text of an object: `curvature`, `path`, `terrain`,
/// `obstacle_height`, `density`, `robot`, random choices already drawn) for `task`, and the
/// episode `seed` (`hexcpg_env::settings::episode_config`, the code the server uses too).
#[pyfunction]
fn episode_config(base_json: &str, task: &str, options_json: &str, seed: u64) -> PyResult<String> {
    let base: serde_json::Value = serde_json::from_str(base_json)
        .map_err(|e| PyValueError::new_err(format!("config: {e}")))?;
    let opts: serde_json::Value = serde_json::from_str(options_json)
        .map_err(|e| PyValueError::new_err(format!("options: {e}")))?;
    let opts = opts
        .as_object()
        .ok_or_else(|| PyValueError::new_err("options must be an object"))?;
    let cfg = hexcpg_env::settings::episode_config(&base, task, opts, seed).map_err(verr)?;
    serde_json::to_string(&cfg).map_err(|e| PyRuntimeError::new_err(e.to_string()))
}

/// Validates a JSON `EpisodeConfig`; raises `ValueError` naming the bad field.
#[pyfunction]
fn validate_config(config_json: &str) -> PyResult<()> {
    parse_config(config_json)?.validate().map_err(verr)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<EpisodeHandle>()?;
    m.add_class::<BatchHandle>()?;
    m.add_class::<render::RendererHandle>()?;
    m.add_function(wrap_pyfunction!(render::check_render, m)?)?;
    m.add_function(wrap_pyfunction!(stats::wilson, m)?)?;
    m.add_function(wrap_pyfunction!(stats::mcnemar, m)?)?;
    m.add_function(wrap_pyfunction!(stats::paired_mean_difference, m)?)?;
    m.add_function(wrap_pyfunction!(stats::paired_ratio_of_means, m)?)?;
    m.add_function(wrap_pyfunction!(stats::episode_totals, m)?)?;
    m.add_function(wrap_pyfunction!(stats::compare_episodes, m)?)?;
    m.add_function(wrap_pyfunction!(action_to_params, m)?)?;
    m.add_function(wrap_pyfunction!(params_to_action, m)?)?;
    m.add_function(wrap_pyfunction!(gait_params, m)?)?;
    m.add_function(wrap_pyfunction!(param_bounds, m)?)?;
    m.add_function(wrap_pyfunction!(param_names, m)?)?;
    m.add_function(wrap_pyfunction!(obs_names, m)?)?;
    m.add_function(wrap_pyfunction!(py_evaluation_path, m)?)?;
    m.add_function(wrap_pyfunction!(py_random_path, m)?)?;
    m.add_function(wrap_pyfunction!(default_config_json, m)?)?;
    m.add_function(wrap_pyfunction!(base_config, m)?)?;
    m.add_function(wrap_pyfunction!(episode_config, m)?)?;
    m.add_function(wrap_pyfunction!(validate_config, m)?)?;
    m.add_function(wrap_pyfunction!(pgm_param_names, m)?)?;
    m.add_function(wrap_pyfunction!(robot_preset_json, m)?)?;
    m.add_function(wrap_pyfunction!(robot_features, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_tests, m)?)?;
    pgm::register(m)?;
    controllers::register(m)?;
    m.add_class::<ga::GeneticAlgorithm>()?;
    m.add_class::<ga::GaSweep>()?;
    m.add_class::<fit::FitTable>()?;
    m.add_class::<fit::FitWorker>()?;
    m.add_function(wrap_pyfunction!(fit::fit_table_setup, m)?)?;
    m.add_function(wrap_pyfunction!(fit::parse_seeds, m)?)?;
    m.add_function(wrap_pyfunction!(ga::score_genomes, m)?)?;
    m.add_function(wrap_pyfunction!(ga::evaluate_jobs, m)?)?;
    m.add_function(wrap_pyfunction!(ga::sweep_config, m)?)?;
    m.add_function(wrap_pyfunction!(ga::default_sweep_config_json, m)?)?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("OBS_DIM_V1", OBS_DIM_V1)?;
    m.add("OBS_OBSTACLE_AHEAD", OBS_OBSTACLE_AHEAD)?;
    m.add("OBS_CURVATURE", OBS_CURVATURE)?;
    m.add("OBS_ROUGHNESS", OBS_ROUGHNESS)?;
    m.add("OBS_MODEL", (OBS_MODEL.start, OBS_MODEL.end))?;
    let py = m.py();
    m.add("ROBOT_PRESETS", PyTuple::new(py, ROBOT_PRESETS)?)?;
    m.add("GA_CURVATURES", PyTuple::new(py, PAPER_CURVATURES)?)?;
    m.add(
        "GA_OBSTACLE_HEIGHTS",
        PyTuple::new(py, paper_obstacle_heights())?,
    )?;
    m.add("NUM_EVALUATION_PATHS", NUM_EVALUATION_PATHS)?;
    m.add("OBS_BOUND", hexcpg_env::OBS_BOUND)?;
    m.add("MAX_THREADS", hexcpg_env::batch::MAX_THREADS)?;
    m.add("RENDER_SIDE_RANGE", hexcpg_env::render::RENDER_SIDE_RANGE)?;
    m.add("MAX_RENDER_FPS", hexcpg_env::render::MAX_RENDER_FPS)?;
    m.add(
        "CAMERAS",
        PyTuple::new(py, hexcpg_env::render::CameraKind::NAMES)?,
    )?;
    m.add("MAX_BATCH_EPISODES", hexcpg_env::batch::MAX_BATCH_EPISODES)?;
    m.add("MAX_WAYPOINTS", hexcpg_env::path::MAX_WAYPOINTS)?;
    m.add("MAX_PATH_LENGTH_M", hexcpg_env::path::MAX_PATH_LENGTH_M)?;
    m.add(
        "MAX_WAYPOINT_COORDINATE_M",
        hexcpg_env::path::MAX_WAYPOINT_COORDINATE_M,
    )?;
    Ok(())
}
