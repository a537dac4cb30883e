//! The renderer: converts to and from NumPy; the drawing is `hexcpg_env::render`.

use std::sync::Mutex;

use hexcpg_env::render::{check_fps, CameraKind, RenderConfig, Renderer};
use numpy::{IntoPyArray, PyArray3, PyArray4, PyArrayMethods};
use pyo3::prelude::*;

use crate::{detach, lock, verr, EpisodeHandle};

/// Draws RGB frames of episodes (software rasteriser, no display needed).
#[pyclass(module = "hexcpg._core")]
pub(crate) struct RendererHandle {
    inner: Mutex<Renderer>,
}

#[pymethods]
impl RendererHandle {
    /// A renderer of `width` x `height` pixels (each in [16, 4096]) with camera `chase`,
    /// `side` or `top`.
    #[new]
    fn new(width: usize, height: usize, camera: &str) -> PyResult<Self> {
        let r = Renderer::new(render_config(width, height, camera)?).map_err(verr)?;
        Ok(RendererHandle {
            inner: Mutex::new(r),
        })
    }

    /// The episode now, `(height, width, 3)` uint8.
    fn render<'py>(
        &self,
        py: Python<'py>,
        episode: &EpisodeHandle,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let (h, w, data) = detach(py, || -> PyResult<_> {
            let ep = lock(&episode.inner)?;
            let mut r = lock(&self.inner)?;
            let snap = ep.snapshot();
            let c = *r.config();
            Ok((c.height, c.width, r.render(&ep, &snap).to_vec()))
        })??;
        data.into_pyarray(py).reshape([h, w, 3])
    }

    /// The frames the episode recorded since the last call (`EpisodeHandle.record_frames`),
    /// `(n, height, width, 3)` uint8; `n` is 0 when it records none.
    fn render_recorded<'py>(
        &self,
        py: Python<'py>,
        episode: &EpisodeHandle,
    ) -> PyResult<Bound<'py, PyArray4<u8>>> {
        let (n, h, w, data) = detach(py, || -> PyResult<_> {
            let mut ep = lock(&episode.inner)?;
            let mut r = lock(&self.inner)?;
            let frames = ep.take_frames();
            let c = *r.config();
            let mut data = Vec::with_capacity(frames.len() * c.width * c.height * 3);
            for f in &frames {
                data.extend_from_slice(r.render(&ep, f));
            }
            Ok((frames.len(), c.height, c.width, data))
        })??;
        data.into_pyarray(py).reshape([n, h, w, 3])
    }
}

/// Checks rendering arguments without drawing anything: `width`, `height` (pixels), `camera`
/// and `render_fps`; the `ValueError` names the field and its range.
#[pyfunction]
pub(crate) fn check_render(
    width: usize,
    height: usize,
    camera: &str,
    render_fps: f64,
) -> PyResult<()> {
    render_config(width, height, camera)?
        .validate()
        .map_err(verr)?;
    check_fps(render_fps).map_err(verr)
}

/// The configuration of the arguments (the camera name parsed; sizes checked by its users).
fn render_config(width: usize, height: usize, camera: &str) -> PyResult<RenderConfig> {
    Ok(RenderConfig {
        width,
        height,
        camera: CameraKind::parse(camera).map_err(verr)?,
    })
}
