//! The factor graph's conditioning sets and one factor: `p(variable | context, parents)`, a
//! small ReLU network evaluated by a plain forward pass.

use hexcpg_env::params::NUM_PGM_PARAMS;
use serde::{Deserialize, Serialize};

use super::{Binning, CONTEXT_DIM};

/// Hidden layers per factor network.
pub const HIDDEN_LAYERS: usize = 3;
/// Units per hidden layer.
pub const HIDDEN_UNITS: usize = 30;

/// Index of each variable in the PGM vector order `a1, a2, b, h, k1..k5`.
pub mod var {
    /// `a1`: step length of the right legs.
    pub const A1: usize = 0;
    /// `a2`: step length of the left legs.
    pub const A2: usize = 1;
    /// `b`: step height.
    pub const B: usize = 2;
    /// `h`: body height.
    pub const H: usize = 3;
    /// `k1`; `k_i` is `K1 + i - 1`.
    pub const K1: usize = 4;
}

/// The parents of each variable's factor (indices in the PGM vector order), the paper's
/// conditioning sets.
pub fn parents(variable: usize) -> Vec<usize> {
    match variable {
        var::A1 | var::B => vec![],
        var::A2 | var::H => vec![var::A1, var::B],
        k if (var::K1..NUM_PGM_PARAMS).contains(&k) => {
            let mut p = vec![var::A1, var::A2, var::B, var::H];
            p.extend(var::K1..k);
            p
        }
        _ => panic!("variable index {variable} out of range"),
    }
}

/// One dense layer: `y = W x + b`, `W` row-major `(out, in)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dense {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Weights, row-major `(outputs, inputs)`.
    pub weight: Vec<f32>,
    /// Biases.
    pub bias: Vec<f32>,
}

/// One factor: `p(variable | context, parents)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factor {
    /// Variable index (PGM vector order).
    pub variable: usize,
    /// Parent variable indices, in input order.
    pub parents: Vec<usize>,
    /// The network: 3 hidden ReLU layers and a linear output layer of logits.
    pub layers: Vec<Dense>,
}

impl Factor {
    /// Network input for a normalised context and an assignment of bins (only the parents'
    /// entries of `bins` are read).
    pub fn input(
        &self,
        ctx: &[f32; CONTEXT_DIM],
        bins: &[usize; NUM_PGM_PARAMS],
        binnings: &[Binning; NUM_PGM_PARAMS],
    ) -> Vec<f32> {
        let mut x = Vec::with_capacity(CONTEXT_DIM + 2 * self.parents.len());
        x.extend_from_slice(ctx);
        for &p in &self.parents {
            binnings[p].encode(bins[p], &mut x);
        }
        x
    }

    /// Log-probabilities (natural log) of each bin of the variable: a plain forward pass.
    pub fn log_probs(
        &self,
        ctx: &[f32; CONTEXT_DIM],
        bins: &[usize; NUM_PGM_PARAMS],
        binnings: &[Binning; NUM_PGM_PARAMS],
    ) -> Vec<f64> {
        let x = self.input(ctx, bins, binnings);
        let logits = forward(&self.layers, &x);
        log_softmax(&logits)
    }
}

/// Plain forward pass: ReLU after every layer but the last.
fn forward(layers: &[Dense], x: &[f32]) -> Vec<f32> {
    let mut cur = x.to_vec();
    for (l, layer) in layers.iter().enumerate() {
        let mut next = layer.bias.clone();
        for (o, n) in next.iter_mut().enumerate() {
            let row = &layer.weight[o * layer.inputs..(o + 1) * layer.inputs];
            let mut s = 0.0f32;
            for (w, v) in row.iter().zip(&cur) {
                s += w * v;
            }
            *n += s;
        }
        if l + 1 < layers.len() {
            for v in &mut next {
                *v = v.max(0.0);
            }
        }
        cur = next;
    }
    cur
}

fn log_softmax(logits: &[f32]) -> Vec<f64> {
    let m = logits
        .iter()
        .fold(f64::NEG_INFINITY, |m, &v| m.max(v as f64));
    let lse = m + logits
        .iter()
        .map(|&v| (v as f64 - m).exp())
        .sum::<f64>()
        .ln();
    logits.iter().map(|&v| v as f64 - lse).collect()
}
