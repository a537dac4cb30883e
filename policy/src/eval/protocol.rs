//! The seed split of the comparison protocol (docs/protocol.md section 1) as constants, so that
//! the commands that choose (`hexcpg tune-tripod`) can refuse the seeds that judge.

use std::ops::RangeInclusive;

/// The paper's tables' seed (`hexcpg evaluate`'s default): reported, never chosen on.
pub const PAPER_SEED: u64 = 0;
/// The seeds any choice may use.
pub const SELECTION_SEED_RANGE: RangeInclusive<u64> = 1..=99;
/// The default selection set: these seeds x [`SELECTION_RUNS`] runs x paths 1-3 on the course.
pub const SELECTION_SEEDS: [u64; 4] = [1, 2, 3, 4];
/// Runs per (seed, terrain, path) of the default selection set.
pub const SELECTION_RUNS: usize = 50;
/// The fewest course episodes a choice may be made on.
pub const MIN_SELECTION_COURSE_EPISODES: usize = 600;
/// The held-out seeds: the final report only.
pub const HELD_OUT_SEEDS: RangeInclusive<u64> = 100..=107;
/// Runs per (seed, terrain, path) of the held-out set.
pub const HELD_OUT_RUNS: usize = 30;

/// Every seed in [`SELECTION_SEED_RANGE`]; the error names `flag` and says why.
pub fn check_selection_seeds(flag: &str, seeds: &[u64]) -> Result<(), String> {
    for &s in seeds {
        if !SELECTION_SEED_RANGE.contains(&s) {
            let why = if HELD_OUT_SEEDS.contains(&s) {
                "held out for the final report"
            } else if s == PAPER_SEED {
                "the paper's tables' seed, never chosen on"
            } else {
                "outside the selection seeds"
            };
            return Err(format!(
                "{flag}: seed {s} is {why}; allowed: {}-{} (docs/protocol.md)",
                SELECTION_SEED_RANGE.start(),
                SELECTION_SEED_RANGE.end()
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::{episode_seed, EvalTerrain};

    /// No selection episode (seeds 1-99, runs 0-99, both terrains, paths 1-3) is a held-out
    /// episode or one of the paper's tables, and they are all distinct.
    #[test]
    fn selection_and_held_out_episodes_never_overlap() {
        let terrains = [EvalTerrain::Flat, EvalTerrain::Nonflat];
        let set = |seeds: RangeInclusive<u64>, runs: usize| {
            let mut v = Vec::new();
            for s in seeds {
                for t in terrains {
                    for p in 1..=3 {
                        for r in 0..runs {
                            v.push(episode_seed(s, t, p, r));
                        }
                    }
                }
            }
            v
        };
        let mut selection = set(SELECTION_SEED_RANGE, 100);
        let n = selection.len();
        selection.sort_unstable();
        selection.dedup();
        assert_eq!(selection.len(), n, "selection episodes are distinct");
        for e in set(HELD_OUT_SEEDS, HELD_OUT_RUNS)
            .into_iter()
            .chain(set(PAPER_SEED..=PAPER_SEED, 10))
        {
            assert!(selection.binary_search(&e).is_err(), "episode seed {e}");
        }
        assert!(SELECTION_SEEDS
            .iter()
            .all(|s| SELECTION_SEED_RANGE.contains(s)));
        assert!(SELECTION_SEEDS.len() * SELECTION_RUNS * 3 >= MIN_SELECTION_COURSE_EPISODES);
        assert!(HELD_OUT_SEEDS.clone().count() * HELD_OUT_RUNS * 3 == 720);
    }

    #[test]
    fn held_out_and_paper_seeds_are_refused() {
        assert!(check_selection_seeds("--seeds", &[1, 2, 99]).is_ok());
        let e = check_selection_seeds("--seeds", &[3, 104]).unwrap_err();
        assert!(e.starts_with("--seeds: seed 104 is held out"), "{e}");
        let e = check_selection_seeds("--seeds", &[0]).unwrap_err();
        assert!(e.contains("paper"), "{e}");
        assert!(check_selection_seeds("--seeds", &[500]).is_err());
    }
}
