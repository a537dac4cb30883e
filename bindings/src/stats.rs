//! The comparison statistics of `hexcpg evaluate` (`hexcpg_policy::eval::stats`), for the Python
//! benchmark scripts: converts only.

use hexcpg_policy::eval::stats::{self, Z95};
use hexcpg_policy::eval::{report, EvalTerrain};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use pyo3::exceptions::PyValueError;

/// The Wilson 95 % score interval `[lo, hi]` of `successes` out of `n`.
#[pyfunction]
pub(crate) fn wilson(successes: usize, n: usize) -> PyResult<(f64, f64)> {
    if successes > n {
        return Err(PyValueError::new_err(format!(
            "successes must be at most n, got {successes} > {n}"
        )));
    }
    let [lo, hi] = stats::wilson(successes, n, Z95);
    Ok((lo, hi))
}

/// McNemar's exact two-sided test of `b` (only the first succeeded) against `c` (only the
/// second): `(p, mid_p)`.
#[pyfunction]
pub(crate) fn mcnemar(b: u64, c: u64) -> (f64, f64) {
    let m = stats::mcnemar(b, c);
    (m.p, m.mid_p)
}

fn paired_args(a: &[f64], b: &[f64]) -> PyResult<()> {
    if a.len() != b.len() {
        return Err(PyValueError::new_err(format!(
            "a and b must pair up, got {} and {} values",
            a.len(),
            b.len()
        )));
    }
    Ok(())
}

/// The mean of the paired differences `a - b` with its 95 % t interval: `(value, lo, hi)`.
#[pyfunction]
pub(crate) fn paired_mean_difference(a: Vec<f64>, b: Vec<f64>) -> PyResult<(f64, f64, f64)> {
    paired_args(&a, &b)?;
    let e = stats::paired_mean_difference(&a, &b);
    Ok((e.value, e.ci95[0], e.ci95[1]))
}

/// The ratio of the means of paired `a` and `b` with its 95 % delta-method interval:
/// `(value, lo, hi)`.
#[pyfunction]
pub(crate) fn paired_ratio_of_means(a: Vec<f64>, b: Vec<f64>) -> PyResult<(f64, f64, f64)> {
    paired_args(&a, &b)?;
    let e = stats::paired_ratio_of_means(&a, &b);
    Ok((e.value, e.ci95[0], e.ci95[1]))
}

/// One episode as the totals and the comparison read it:
/// `(path, episode_seed, success, fell, mean_cross_track_m)`.
type EpisodeTuple = (usize, u64, bool, bool, f64);

fn outcomes(episodes: Vec<EpisodeTuple>) -> Vec<report::Outcome> {
    episodes
        .into_iter()
        .map(
            |(path, episode_seed, success, fell, mean_cross_track_m)| report::Outcome {
                path,
                episode_seed,
                success,
                fell,
                mean_cross_track_m,
            },
        )
        .collect()
}

/// One controller's totals on `terrain` (`hexcpg evaluate --json`'s `totals` entry): `episodes`
/// are `(path, episode_seed, success, fell, mean_cross_track_m)` tuples, at least one.
#[pyfunction]
pub(crate) fn episode_totals<'py>(
    py: Python<'py>,
    terrain: &str,
    controller: &str,
    episodes: Vec<EpisodeTuple>,
) -> PyResult<Bound<'py, PyAny>> {
    let t = EvalTerrain::parse(terrain).map_err(crate::verr)?;
    if episodes.is_empty() {
        return Err(PyValueError::new_err(
            "episodes must hold at least one episode, got 0",
        ));
    }
    crate::to_python(py, &report::total(t, controller, &outcomes(episodes)))
}

/// An [`stats::Estimate`] as `{"value", "ci95"}` (NaN kept: JSON would turn it into null).
fn estimate<'py>(py: Python<'py>, e: &stats::Estimate) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("value", e.value)?;
    d.set_item("ci95", e.ci95.to_vec())?;
    Ok(d)
}

/// `first` against `second` on the episodes both ran (paired by path and episode seed), with
/// the keys of `hexcpg evaluate --json`'s `comparisons` entry (every difference first - second),
/// plus `success_difference`, the paired success-rate difference first - second.
#[pyfunction]
pub(crate) fn compare_episodes<'py>(
    py: Python<'py>,
    terrain: &str,
    first: &str,
    first_episodes: Vec<EpisodeTuple>,
    second: &str,
    second_episodes: Vec<EpisodeTuple>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = EvalTerrain::parse(terrain).map_err(crate::verr)?;
    let pairs = report::pair(&outcomes(first_episodes), &outcomes(second_episodes));
    let c = report::compare(t, first, second, &pairs);
    let d = PyDict::new(py);
    d.set_item("terrain", t.name())?;
    d.set_item("first", &c.first)?;
    d.set_item("second", &c.second)?;
    d.set_item("episodes", c.episodes)?;
    d.set_item("successes", c.successes.to_vec())?;
    d.set_item("success_ci95", c.success_ci95.map(|x| x.to_vec()).to_vec())?;
    d.set_item("falls", c.falls.to_vec())?;
    d.set_item("timeouts", c.timeouts.to_vec())?;
    d.set_item("first_only", c.first_only)?;
    d.set_item("second_only", c.second_only)?;
    d.set_item("mcnemar_p", c.mcnemar_p)?;
    d.set_item("mcnemar_mid_p", c.mcnemar_mid_p)?;
    d.set_item("mean_cross_track_m", c.mean_cross_track_m.to_vec())?;
    d.set_item(
        "cross_track_difference_m",
        estimate(py, &c.cross_track_difference_m)?,
    )?;
    d.set_item("cross_track_ratio", estimate(py, &c.cross_track_ratio)?)?;
    d.set_item(
        "success_difference",
        estimate(py, &report::success_difference(&pairs))?,
    )?;
    Ok(d)
}
