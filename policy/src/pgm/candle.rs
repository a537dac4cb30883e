//! The candle-nn graph of a factor's network: training runs on it, and it is the reference
//! that the plain forward pass is checked against.

use candle_core::{Device, Tensor, Var, D};
use candle_nn::{Linear, Module};

use super::Dense;

/// A candle error as the training's error message.
pub(super) fn candle_err(e: candle_core::Error) -> String {
    format!("training failed: {e}")
}

/// Candle modules of a factor's network.
pub(super) fn candle_layers(
    layers: &[Dense],
    dev: &Device,
) -> Result<(Vec<Linear>, Vec<Var>), String> {
    let mut lin = Vec::new();
    let mut vars = Vec::new();
    for d in layers {
        let w = Var::from_vec(d.weight.clone(), (d.outputs, d.inputs), dev).map_err(candle_err)?;
        let b = Var::from_vec(d.bias.clone(), d.outputs, dev).map_err(candle_err)?;
        lin.push(Linear::new(
            w.as_tensor().clone(),
            Some(b.as_tensor().clone()),
        ));
        vars.push(w);
        vars.push(b);
    }
    Ok((lin, vars))
}

/// Candle forward pass (logits) of a network: the training graph, also used to check the plain
/// forward pass.
pub fn candle_forward(layers: &[Linear], x: &Tensor) -> candle_core::Result<Tensor> {
    let mut h = x.clone();
    for (i, l) in layers.iter().enumerate() {
        h = l.forward(&h)?;
        if i + 1 < layers.len() {
            h = h.relu()?;
        }
    }
    Ok(h)
}

/// Candle log-softmax of a network's output for a batch of inputs (row-major `(n, width)`):
/// the reference for the plain forward pass.
pub fn candle_log_probs(
    layers: &[Dense],
    x: &[f32],
    width: usize,
) -> Result<Vec<Vec<f32>>, String> {
    let dev = Device::Cpu;
    let (lin, _) = candle_layers(layers, &dev)?;
    let xt = Tensor::from_vec(x.to_vec(), (x.len() / width, width), &dev).map_err(candle_err)?;
    let out = candle_forward(&lin, &xt).map_err(candle_err)?;
    candle_nn::ops::log_softmax(&out, D::Minus1)
        .and_then(|t| t.to_vec2::<f32>())
        .map_err(candle_err)
}

/// The current values of a network's candle variables as layers shaped like `template`.
pub(super) fn snapshot(vars: &[Var], template: &[Dense]) -> Result<Vec<Dense>, String> {
    let mut out = Vec::new();
    for (i, d) in template.iter().enumerate() {
        let w: Vec<f32> = vars[2 * i]
            .as_tensor()
            .flatten_all()
            .and_then(|t| t.to_vec1())
            .map_err(candle_err)?;
        let b: Vec<f32> = vars[2 * i + 1].as_tensor().to_vec1().map_err(candle_err)?;
        out.push(Dense {
            inputs: d.inputs,
            outputs: d.outputs,
            weight: w,
            bias: b,
        });
    }
    Ok(out)
}

/// Mean cross-entropy and accuracy of a network on a design matrix (candle forward).
pub(super) fn evaluate_split(
    lin: &[Linear],
    x: &Tensor,
    y: &Tensor,
    n: usize,
) -> Result<(f64, f64), String> {
    if n == 0 {
        return Ok((f64::NAN, f64::NAN));
    }
    let logits = candle_forward(lin, x).map_err(candle_err)?;
    let loss = candle_nn::loss::cross_entropy(&logits, y)
        .and_then(|l| l.to_scalar::<f32>())
        .map_err(candle_err)? as f64;
    let pred: Vec<u32> = logits
        .argmax(D::Minus1)
        .and_then(|t| t.to_vec1())
        .map_err(candle_err)?;
    let truth: Vec<u32> = y.to_vec1().map_err(candle_err)?;
    let hits = pred.iter().zip(&truth).filter(|(a, b)| a == b).count();
    Ok((loss, hits as f64 / n as f64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pgm::synthetic::shared_model as model;
    use crate::pgm::Context;
    use hexcpg_env::params::NUM_PGM_PARAMS;

    #[test]
    fn plain_forward_matches_candle() {
        let m = model();
        let ctx = m.normalisation.apply(&Context {
            roughness: 0.003,
            curvature: 0.7,
            model: [1.0, 0.0, 1.0, 0.0],
        });
        for f in &m.factors {
            let mut xs = Vec::new();
            let mut plain = Vec::new();
            let mut width = 0;
            for s in 0..5 {
                let bins: [usize; NUM_PGM_PARAMS] = std::array::from_fn(|i| (i * 3 + s * 2) % 9);
                let x = f.input(&ctx, &bins, &m.binnings);
                width = x.len();
                xs.extend_from_slice(&x);
                plain.push(f.log_probs(&ctx, &bins, &m.binnings));
            }
            let reference = candle_log_probs(&f.layers, &xs, width).unwrap();
            for (p, r) in plain.iter().zip(&reference) {
                for (a, b) in p.iter().zip(r) {
                    assert!((a - *b as f64).abs() < 1e-4, "{a} vs {b}");
                }
            }
        }
    }
}
