//! Steps 2 tripod episodes for `PERIODS` control periods in four ways and prints the speed-up
//! of each over stepping them one after the other:
//! - serial;
//! - rayon `par_iter_mut` over the episodes, once per control period;
//! - [`BatchEpisodes::step`] (rayon `broadcast`, episode `i` pinned to pool thread `i`);
//! - whole episodes per thread (one dispatch for all periods: the upper bound).
//!
//! `cargo run --release -p hexcpg-env --example batch_sync [repeats]`

use std::time::Instant;

use hexcpg_env::batch::{thread_pool, BatchEpisodes};
use hexcpg_env::params::Gait;
use hexcpg_env::{Episode, EpisodeConfig};
use rayon::prelude::*;

const PERIODS: usize = 40;

fn fresh(cfg: &EpisodeConfig) -> Vec<Episode> {
    (0..2).map(|i| Episode::reset(i, cfg).unwrap().0).collect()
}

fn main() {
    let repeats: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let cfg = EpisodeConfig::default();
    let p = Gait::Tripod.default_params().expand();
    let pool = thread_pool(2).unwrap();
    let mut best = [f64::INFINITY; 4];
    for _ in 0..repeats {
        // Interleaved, so a slow spell of the machine hits every way alike.
        let mut eps = fresh(&cfg);
        let t = Instant::now();
        for _ in 0..PERIODS {
            for e in eps.iter_mut() {
                e.step(&p).unwrap();
            }
        }
        best[0] = best[0].min(t.elapsed().as_secs_f64());

        let mut eps = fresh(&cfg);
        let t = Instant::now();
        for _ in 0..PERIODS {
            pool.install(|| {
                eps.par_iter_mut().for_each(|e| {
                    e.step(&p).unwrap();
                })
            });
        }
        best[1] = best[1].min(t.elapsed().as_secs_f64());

        let (mut batch, _) = BatchEpisodes::reset(2, 0, &cfg, 2).unwrap();
        let t = Instant::now();
        for _ in 0..PERIODS {
            batch.step(&[p, p]).unwrap();
        }
        best[2] = best[2].min(t.elapsed().as_secs_f64());

        let mut eps = fresh(&cfg);
        let t = Instant::now();
        pool.install(|| {
            eps.par_iter_mut().for_each(|e| {
                for _ in 0..PERIODS {
                    e.step(&p).unwrap();
                }
            })
        });
        best[3] = best[3].min(t.elapsed().as_secs_f64());
    }
    let names = [
        "serial",
        "par_iter_mut per period",
        "BatchEpisodes::step (broadcast, pinned)",
        "whole episodes per thread",
    ];
    for (n, t) in names.iter().zip(best) {
        println!(
            "{n:42} {:7.1} env steps/s  {:.2}x serial",
            2.0 * PERIODS as f64 / t,
            best[0] / t
        );
    }
}
