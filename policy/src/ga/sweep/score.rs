//! What an individual's rollouts are worth: the per-rollout fitness, the means over the fields
//! and the worst-fraction score ([`Scored`]).

use serde::{Deserialize, Serialize};

use crate::ga::hazard::Exposure;

use super::*;

/// Per-individual means over the fields.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scored {
    /// Mean fitness (line integral minus the fall penalty).
    pub fitness: f64,
    /// Mean realized curvature.
    pub realized_curvature: f64,
    /// Mean roughness `E`.
    pub roughness: f64,
    /// Fraction of fields with a fall.
    pub fell_fraction: f64,
    /// Fraction of fields where the rollout stalled. Missing: 0.
    #[serde(default)]
    pub stalled_fraction: f64,
}

/// The fitness of one rollout: its line integral, minus `fall_penalty` if the robot fell or
/// stalled.
pub fn rollout_fitness(o: &Outcome, fall_penalty: f64) -> f64 {
    if o.fell || o.stalled {
        o.fitness - fall_penalty
    } else {
        o.fitness
    }
}

/// Per-individual means of the outcomes of one fitness evaluation (the fitness over all of
/// them: [`score`] with `risk_fraction` 1).
pub fn average(outcomes: &[Outcome], fall_penalty: f64) -> Scored {
    score(outcomes, fall_penalty, 1.0)
}

/// Per-individual figures of one fitness evaluation: the fitness is the mean of the worst
/// `ceil(risk_fraction * n)` rollout fitnesses ([`SweepConfig::risk_fraction`]; 1 = the mean
/// over all, summed in field order), the rest are means over all rollouts.
pub fn score(outcomes: &[Outcome], fall_penalty: f64, risk_fraction: f64) -> Scored {
    let n = outcomes.len().max(1) as f64;
    let fitness = if risk_fraction >= 1.0 {
        outcomes
            .iter()
            .map(|o| rollout_fitness(o, fall_penalty))
            .sum::<f64>()
            / n
    } else {
        let mut f: Vec<f64> = outcomes
            .iter()
            .map(|o| rollout_fitness(o, fall_penalty))
            .collect();
        f.sort_by(f64::total_cmp);
        let k = ((risk_fraction * f.len() as f64).ceil() as usize).clamp(1, f.len().max(1));
        f.iter().take(k).sum::<f64>() / k as f64
    };
    Scored {
        fitness,
        realized_curvature: outcomes.iter().map(|o| o.realized_curvature).sum::<f64>() / n,
        roughness: outcomes.iter().map(|o| o.roughness).sum::<f64>() / n,
        fell_fraction: outcomes.iter().filter(|o| o.fell).count() as f64 / n,
        stalled_fraction: outcomes.iter().filter(|o| o.stalled).count() as f64 / n,
    }
}

impl SweepConfig {
    /// The figures of one individual's rollouts of one generation, the fitness by the
    /// objective.
    pub fn scored(&self, outcomes: &[Outcome]) -> Scored {
        let mut s = score(outcomes, self.fall_penalty, self.risk_fraction);
        if self.objective == Objective::Survival {
            s.fitness = Exposure::of(outcomes).survival(&self.survival);
        }
        s
    }
}
