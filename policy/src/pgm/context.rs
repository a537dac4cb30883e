//! The PGM's evidence `C = (E, B, M)` and its normalisation into network inputs.

use serde::{Deserialize, Serialize};

/// Number of context inputs: `E`, `B` and the 4 features of `M`.
pub const CONTEXT_DIM: usize = 6;

/// The PGM's evidence about the situation: `C = (E, B, M)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Context {
    /// The terrain descriptor (m): the roughness `E`, or the obstacle ahead `H` for a model
    /// trained with [`super::TerrainDescriptor::ObstacleAhead`].
    pub roughness: f64,
    /// Desired curvature `B` (1/m, positive = left).
    pub curvature: f64,
    /// Robot model features `M`.
    pub model: [f64; 4],
}

impl Context {
    /// As the raw 6-vector `(E, B, M)`.
    pub fn to_array(&self) -> [f64; CONTEXT_DIM] {
        [
            self.roughness,
            self.curvature,
            self.model[0],
            self.model[1],
            self.model[2],
            self.model[3],
        ]
    }
}

/// Normalisation of the context inputs: values are clamped to the training data's range
/// (`min..max`, so the networks never extrapolate) and then standardised by the training mean
/// and standard deviation (a constant feature gets standard deviation 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalisation {
    /// Per-input mean.
    pub mean: [f64; CONTEXT_DIM],
    /// Per-input standard deviation.
    pub std: [f64; CONTEXT_DIM],
    /// Per-input minimum seen in training.
    pub min: [f64; CONTEXT_DIM],
    /// Per-input maximum seen in training.
    pub max: [f64; CONTEXT_DIM],
}

impl Normalisation {
    /// Fits the normalisation to the training rows.
    pub(super) fn fit(rows: &[[f64; CONTEXT_DIM]]) -> Normalisation {
        let n = rows.len().max(1) as f64;
        let mut mean = [0.0; CONTEXT_DIM];
        let mut std = [0.0; CONTEXT_DIM];
        let mut min = [f64::INFINITY; CONTEXT_DIM];
        let mut max = [f64::NEG_INFINITY; CONTEXT_DIM];
        for r in rows {
            for i in 0..CONTEXT_DIM {
                mean[i] += r[i] / n;
                min[i] = min[i].min(r[i]);
                max[i] = max[i].max(r[i]);
            }
        }
        for r in rows {
            for i in 0..CONTEXT_DIM {
                std[i] += (r[i] - mean[i]).powi(2) / n;
            }
        }
        for s in &mut std {
            *s = if *s > 1e-18 { s.sqrt() } else { 1.0 };
        }
        Normalisation {
            mean,
            std,
            min,
            max,
        }
    }

    /// The normalised network input of a context.
    pub fn apply(&self, c: &Context) -> [f32; CONTEXT_DIM] {
        let raw = c.to_array();
        std::array::from_fn(|i| {
            let v = raw[i].clamp(self.min[i], self.max[i]);
            ((v - self.mean[i]) / self.std[i]) as f32
        })
    }
}
