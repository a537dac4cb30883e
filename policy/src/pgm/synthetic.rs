//! Test data: a synthetic GA dataset with a known dependence on `E` and `B`, and a model
//! quickly trained on it. Built for this crate's tests and with the `synthetic` feature.

use hexcpg_env::params::{Gait, PgmParams, A_RANGE, B_RANGE, H_RANGE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{train, PgmModel, TrainConfig};
use crate::ga::dataset::{Dataset, Provenance, Record, DATASET_FORMAT, DATASET_VERSION};

/// `n` random records: `a1 - a2` grows with `B`, `b` and `h` grow with `E`, the phase
/// pattern is tripod on smooth ground and ripple on rough ground, plus noise.
pub fn dataset(n: usize, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut records = Vec::new();
    for i in 0..n {
        let e: f64 = rng.random_range(0.0..0.01);
        let c: f64 = [-1.0, -0.4, -0.2, 0.0, 0.2, 0.4, 1.0][rng.random_range(0..7)];
        let noise = |rng: &mut ChaCha8Rng, s: f64| rng.random_range(-s..s);
        let a0 = 0.08 + noise(&mut rng, 0.01);
        let d = 0.5 * c.clamp(-0.8, 0.8) * a0 + noise(&mut rng, 0.004);
        let gait = if e > 0.005 {
            Gait::Ripple
        } else {
            Gait::Tripod
        };
        let pgm = PgmParams {
            a1: (a0 + d).clamp(A_RANGE.0, A_RANGE.1),
            a2: (a0 - d).clamp(A_RANGE.0, A_RANGE.1),
            b: (0.04 + 6.0 * e + noise(&mut rng, 0.005)).clamp(B_RANGE.0, B_RANGE.1),
            h: (0.18 + 4.0 * e + noise(&mut rng, 0.01)).clamp(H_RANGE.0, H_RANGE.1),
            k: gait.k(),
        };
        records.push(Record {
            obstacle_height: e * 10.0,
            roughness: e,
            curvature: c,
            realized_curvature: c,
            robot: "standard".into(),
            model: [1.0, 0.0, 1.0, 0.0],
            pgm,
            cpg: pgm.expand().to_vec(),
            fitness: 1.0,
            fell_fraction: 0.0,
            mirrored: false,
            provenance: Provenance {
                run: 0,
                seed,
                generation: 0,
                rank: i,
            },
            validation: None,
            tripod: None,
            table_bin: None,
            table_play: None,
        });
    }
    Dataset {
        format: DATASET_FORMAT.into(),
        version: DATASET_VERSION,
        config: serde_json::json!({"synthetic": true}),
        runs: vec![],
        records,
    }
}

/// A quickly trained model on [`dataset`] (for tests).
pub fn model(epochs: usize) -> PgmModel {
    let ds = dataset(300, 7);
    let cfg = TrainConfig {
        epochs,
        ..Default::default()
    };
    train(&ds, &cfg, |_| {}).expect("synthetic training works")
}

/// [`model`] with 400 epochs, trained once per test binary and shared by the unit tests.
#[cfg(test)]
pub(crate) fn shared_model() -> &'static PgmModel {
    static M: std::sync::OnceLock<PgmModel> = std::sync::OnceLock::new();
    M.get_or_init(|| model(400))
}
