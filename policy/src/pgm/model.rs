//! The trained PGM (binning, normalisation, one network per factor, training report), its
//! JSON file format, and beam-search inference.

use std::path::Path;

use hexcpg_env::params::{PgmParams, NUM_PGM_PARAMS};
use serde::{Deserialize, Serialize};

use super::{
    parents, var, Binning, Context, Factor, Normalisation, TrainingReport, CONTEXT_DIM,
    HIDDEN_LAYERS,
};

/// Value of [`PgmModel::format`].
pub const MODEL_FORMAT: &str = "hexcpg-pgm-model";
/// Current [`PgmModel::version`].
pub const MODEL_VERSION: u32 = 1;

/// One full assignment found by beam search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// The 9 parameters (bin centres).
    pub params: PgmParams,
    /// Bin index of each variable (PGM vector order).
    pub bins: [usize; NUM_PGM_PARAMS],
    /// Sum of the factors' log-probabilities (nats).
    pub log_prob: f64,
    /// Probability normalised over the returned candidates.
    pub probability: f64,
}

/// Clamped variables for [`PgmModel::beam_search_with_evidence`]: `Some(bin)` fixes a variable.
pub type Evidence = [Option<usize>; NUM_PGM_PARAMS];

/// The trained PGM: binning, input normalisation, one network per factor, training report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PgmModel {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// [`MODEL_VERSION`].
    pub version: u32,
    /// Binning of each variable (PGM vector order).
    pub binnings: [Binning; NUM_PGM_PARAMS],
    /// Context normalisation.
    pub normalisation: Normalisation,
    /// Factors, PGM vector order (`a1, a2, b, h, k1..k5`).
    pub factors: Vec<Factor>,
    /// How it was trained and how well it does on held-out data.
    pub report: TrainingReport,
}

/// Stage order of the beam search: `(a1, b) -> (a2, h) -> k1 -> ... -> k5`.
pub const BEAM_STAGES: [&[usize]; 7] = [
    &[var::A1, var::B],
    &[var::A2, var::H],
    &[var::K1],
    &[var::K1 + 1],
    &[var::K1 + 2],
    &[var::K1 + 3],
    &[var::K1 + 4],
];

impl PgmModel {
    /// The model's context of an observation: its terrain descriptor
    /// ([`super::TrainConfig::descriptor`]), the commanded curvature `B` and the robot model `M`.
    pub fn context_of(&self, obs: &hexcpg_env::Observation) -> Context {
        Context {
            roughness: self.report.config.descriptor.of(obs),
            curvature: obs.curvature_cmd,
            model: obs.model,
        }
    }

    /// Parses a model from JSON; any problem is "not a valid PGM model file: ...".
    pub fn from_json(text: &str) -> Result<PgmModel, String> {
        let m: PgmModel =
            serde_json::from_str(text).map_err(|e| format!("not a valid PGM model file: {e}"))?;
        m.check()
            .map_err(|e| format!("not a valid PGM model file: {e}"))?;
        Ok(m)
    }

    /// Reads a model file.
    pub fn load(path: &Path) -> Result<PgmModel, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read model {}: {e}", path.display()))?;
        PgmModel::from_json(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// The model as compact JSON (f32 weights round-trip exactly).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a model always serialises")
    }

    /// Checks the shapes and values a file may get wrong.
    pub(super) fn check(&self) -> Result<(), String> {
        if self.format != MODEL_FORMAT {
            return Err(format!(
                "format is {:?}, expected {MODEL_FORMAT:?}",
                self.format
            ));
        }
        if self.version != MODEL_VERSION {
            return Err(format!(
                "version {} (expected {MODEL_VERSION})",
                self.version
            ));
        }
        if self.factors.len() != NUM_PGM_PARAMS {
            return Err(format!(
                "{} factors, expected {NUM_PGM_PARAMS}",
                self.factors.len()
            ));
        }
        for (i, b) in self.binnings.iter().enumerate() {
            if b.bins < 2 || b.bins > 1000 || !(b.hi > b.lo) {
                return Err(format!("binnings[{i}] is degenerate"));
            }
        }
        for (i, f) in self.factors.iter().enumerate() {
            if f.variable != i || f.parents != parents(i) {
                return Err(format!("factors[{i}] has the wrong variable or parents"));
            }
            let mut width = CONTEXT_DIM
                + f.parents
                    .iter()
                    .map(|&p| self.binnings[p].input_width())
                    .sum::<usize>();
            if f.layers.len() != HIDDEN_LAYERS + 1 {
                return Err(format!("factors[{i}] has {} layers", f.layers.len()));
            }
            for (l, d) in f.layers.iter().enumerate() {
                if d.inputs != width
                    || d.weight.len() != d.inputs * d.outputs
                    || d.bias.len() != d.outputs
                    || d.weight.iter().chain(&d.bias).any(|v| !v.is_finite())
                {
                    return Err(format!("factors[{i}].layers[{l}] has bad shape or values"));
                }
                width = d.outputs;
            }
            if width != self.binnings[i].bins {
                return Err(format!(
                    "factors[{i}] outputs {width} bins, expected {}",
                    self.binnings[i].bins
                ));
            }
        }
        for v in self.normalisation.std {
            if !(v.is_finite() && v > 0.0) {
                return Err("normalisation.std must be positive".into());
            }
        }
        Ok(())
    }

    /// The parameters of a full assignment of bins.
    pub fn params_of(&self, bins: &[usize; NUM_PGM_PARAMS]) -> PgmParams {
        let v: Vec<f64> = (0..NUM_PGM_PARAMS)
            .map(|i| self.binnings[i].centre(bins[i]))
            .collect();
        PgmParams {
            a1: v[0],
            a2: v[1],
            b: v[2],
            h: v[3],
            k: [v[4], v[5], v[6], v[7], v[8]],
        }
    }

    /// The bins of a parameter set.
    pub fn bins_of(&self, p: &PgmParams) -> [usize; NUM_PGM_PARAMS] {
        let v = p.to_vec();
        std::array::from_fn(|i| self.binnings[i].index(v[i]))
    }

    /// Log-probabilities of the variable `variable`'s bins given the context and the parents'
    /// bins in `bins`.
    pub fn factor_log_probs(
        &self,
        variable: usize,
        ctx: &Context,
        bins: &[usize; NUM_PGM_PARAMS],
    ) -> Vec<f64> {
        let c = self.normalisation.apply(ctx);
        self.factors[variable].log_probs(&c, bins, &self.binnings)
    }

    /// Joint log-probability of a full assignment (sum over the 9 factors).
    pub fn log_prob(&self, ctx: &Context, bins: &[usize; NUM_PGM_PARAMS]) -> f64 {
        let c = self.normalisation.apply(ctx);
        (0..NUM_PGM_PARAMS)
            .map(|v| self.factors[v].log_probs(&c, bins, &self.binnings)[bins[v]])
            .sum()
    }

    /// Joint log-probability of each full assignment of `assignments` (each as
    /// [`PgmModel::log_prob`] would give it, bit for bit), evaluating each factor once per
    /// distinct set of its parents' bins: what decoding a library of records costs.
    pub fn log_probs_of(&self, ctx: &Context, assignments: &[[usize; NUM_PGM_PARAMS]]) -> Vec<f64> {
        let c = self.normalisation.apply(ctx);
        let mut cache: std::collections::HashMap<(usize, Vec<usize>), Vec<f64>> =
            std::collections::HashMap::new();
        assignments
            .iter()
            .map(|bins| {
                (0..NUM_PGM_PARAMS)
                    .map(|v| {
                        let f = &self.factors[v];
                        let key = (v, f.parents.iter().map(|&p| bins[p]).collect());
                        cache
                            .entry(key)
                            .or_insert_with(|| f.log_probs(&c, bins, &self.binnings))[bins[v]]
                    })
                    .sum()
            })
            .collect()
    }

    /// Beam search with beam width `k` (at least 1): the `k` most probable parameter sets
    /// found, sorted by decreasing probability, probabilities normalised over them.
    pub fn beam_search(&self, ctx: &Context, k: usize) -> Vec<Candidate> {
        self.beam_search_with_evidence(ctx, k, &[None; NUM_PGM_PARAMS])
    }

    /// Beam search with some variables clamped to the given bins (their factors still score
    /// them). Out-of-range evidence bins are clamped to the last bin.
    pub fn beam_search_with_evidence(
        &self,
        ctx: &Context,
        k: usize,
        evidence: &Evidence,
    ) -> Vec<Candidate> {
        let k = k.max(1);
        let c = self.normalisation.apply(ctx);
        // (score, bins)
        let mut beams: Vec<(f64, [usize; NUM_PGM_PARAMS])> = vec![(0.0, [0; NUM_PGM_PARAMS])];
        for stage in BEAM_STAGES {
            let mut next: Vec<(f64, [usize; NUM_PGM_PARAMS])> = Vec::new();
            for (score, bins) in &beams {
                // Every variable of a stage depends only on earlier stages' variables.
                let lps: Vec<Vec<f64>> = stage
                    .iter()
                    .map(|&v| self.factors[v].log_probs(&c, bins, &self.binnings))
                    .collect();
                let choices: Vec<Vec<usize>> = stage
                    .iter()
                    .map(|&v| match evidence[v] {
                        Some(b) => vec![b.min(self.binnings[v].bins - 1)],
                        None => (0..self.binnings[v].bins).collect(),
                    })
                    .collect();
                // Cartesian product over the stage's (one or two) variables.
                let mut idx = vec![0usize; stage.len()];
                loop {
                    let mut nb = *bins;
                    let mut s = *score;
                    for (j, &v) in stage.iter().enumerate() {
                        let b = choices[j][idx[j]];
                        nb[v] = b;
                        s += lps[j][b];
                    }
                    next.push((s, nb));
                    let mut j = 0;
                    while j < stage.len() {
                        idx[j] += 1;
                        if idx[j] < choices[j].len() {
                            break;
                        }
                        idx[j] = 0;
                        j += 1;
                    }
                    if j == stage.len() {
                        break;
                    }
                }
            }
            next.sort_by(|x, y| y.0.total_cmp(&x.0).then_with(|| x.1.cmp(&y.1)));
            next.truncate(k);
            beams = next;
        }
        let max = beams[0].0;
        let z: f64 = beams.iter().map(|(s, _)| (s - max).exp()).sum();
        beams
            .into_iter()
            .map(|(s, bins)| Candidate {
                params: self.params_of(&bins),
                bins,
                log_prob: s,
                probability: (s - max).exp() / z,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pgm::synthetic::shared_model as model;

    #[test]
    fn beam_search_returns_k_sorted_sets_that_sum_to_one() {
        let m = model();
        let ctx = Context {
            roughness: 0.004,
            curvature: 0.3,
            model: [1.0, 0.0, 1.0, 0.0],
        };
        for k in [1, 3, 10] {
            let out = m.beam_search(&ctx, k);
            assert_eq!(out.len(), k);
            let s: f64 = out.iter().map(|c| c.probability).sum();
            assert!((s - 1.0).abs() < 1e-12, "{s}");
            for w in out.windows(2) {
                assert!(w[0].probability >= w[1].probability);
                assert!(w[0].log_prob >= w[1].log_prob);
            }
            for c in &out {
                c.params.validate().unwrap();
                assert!((m.log_prob(&ctx, &c.bins) - c.log_prob).abs() < 1e-9);
                assert_eq!(m.bins_of(&c.params), c.bins);
            }
            // Distinct assignments.
            for i in 0..out.len() {
                for j in 0..i {
                    assert_ne!(out[i].bins, out[j].bins);
                }
            }
        }
        // Beam width 1 is greedy; a wider beam never finds a worse best set.
        let g = m.beam_search(&ctx, 1)[0].log_prob;
        let w = m.beam_search(&ctx, 10)[0].log_prob;
        assert!(w >= g - 1e-12);
    }
    #[test]
    fn evidence_clamps_variables() {
        let m = model();
        let ctx = Context {
            roughness: 0.001,
            curvature: 0.0,
            model: [1.0, 0.0, 1.0, 0.0],
        };
        let ripple = m.bins_of(&hexcpg_env::Gait::Ripple.default_params());
        let mut ev: Evidence = [None; NUM_PGM_PARAMS];
        for i in var::K1..NUM_PGM_PARAMS {
            ev[i] = Some(ripple[i]);
        }
        let out = m.beam_search_with_evidence(&ctx, 4, &ev);
        for c in &out {
            assert_eq!(&c.bins[var::K1..], &ripple[var::K1..]);
        }
        let free = m.beam_search(&ctx, 4)[0].log_prob;
        assert!(out[0].log_prob <= free + 1e-12);
    }
    #[test]
    fn each_factor_sees_only_its_conditioning_variables() {
        let m = model();
        let ctx = Context {
            roughness: 0.006,
            curvature: -0.4,
            model: [1.0, 0.0, 1.0, 0.0],
        };
        let base = [3, 9, 4, 5, 6, 6, 4, 8, 8];
        for v in 0..NUM_PGM_PARAMS {
            let ps = parents(v);
            let ref_lp = m.factor_log_probs(v, &ctx, &base);
            for other in 0..NUM_PGM_PARAMS {
                let mut bins = base;
                bins[other] = (base[other] + 5) % m.binnings[other].bins;
                let lp = m.factor_log_probs(v, &ctx, &bins);
                if ps.contains(&other) {
                    assert_ne!(lp, ref_lp, "factor {v} ignores its parent {other}");
                } else {
                    assert_eq!(lp, ref_lp, "factor {v} moved with non-parent {other}");
                }
            }
            // The context always matters.
            let lp = m.factor_log_probs(
                v,
                &Context {
                    roughness: 0.001,
                    ..ctx
                },
                &base,
            );
            assert_ne!(lp, ref_lp, "factor {v} ignores E");
        }
    }
    #[test]
    fn model_json_round_trips_and_bad_files_are_named() {
        let m = model();
        let back = PgmModel::from_json(&m.to_json()).unwrap();
        assert!(&back == m, "the model changed in a JSON round trip");
        for bad in ["", "{}", "not json", "{\"format\":\"x\"}"] {
            let e = PgmModel::from_json(bad).unwrap_err();
            assert!(e.starts_with("not a valid PGM model file"), "{e}");
        }
        let mut broken = m.clone();
        broken.factors[4].parents = vec![0];
        let e = PgmModel::from_json(&broken.to_json()).unwrap_err();
        assert!(e.contains("parents"), "{e}");
    }
}
