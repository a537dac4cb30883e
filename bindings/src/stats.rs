//! The comparison statistics of `hexcpg evaluate` (`hexcpg_policy::eval::stats`), for the Python
//! benchmark scripts: converts only.

use hexcpg_policy::eval::stats::{self, Z95};
use pyo3::prelude::*;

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
