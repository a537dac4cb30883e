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

// The seed lists of the commands (`--seeds 1-4,7`), parsed and printed here so that the CLI
// and the scripts that drive the library (scripts/fit_table_ray.py) read them alike.

/// Parses a comma-separated list (items trimmed, empty items dropped) item by item; an empty
/// list or a bad item names the flag.
pub fn parse_list<T>(
    flag: &str,
    text: &str,
    parse: impl Fn(&str) -> Result<T, String>,
) -> Result<Vec<T>, String> {
    let items = list_items(text);
    if items.is_empty() {
        return Err(format!("{flag}: the list is empty"));
    }
    items
        .into_iter()
        .map(|s| parse(s).map_err(|e| format!("{flag}: {e}")))
        .collect()
}

/// Parses a comma-separated list of seeds, each a number or an inclusive range `A-B`
/// (`1-4,7` = 1, 2, 3, 4, 7); no seed twice, at most 10,000.
pub fn parse_seeds(flag: &str, text: &str) -> Result<Vec<u64>, String> {
    let ranges = parse_list(flag, text, |t| {
        let num = |x: &str| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| format!("{t:?} is not a seed (a number >= 0, or a range A-B)"))
        };
        match t.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (num(a)?, num(b)?);
                if a > b {
                    return Err(format!("{t:?}: the range's start is above its end"));
                }
                Ok(a..=b)
            }
            None => num(t).map(|a| a..=a),
        }
    })?;
    let mut seeds: Vec<u64> = Vec::new();
    for r in ranges {
        if seeds.len() as u64 + (r.end() - r.start()) >= 10_000 {
            return Err(format!("{flag}: more than 10000 seeds"));
        }
        for s in r {
            if seeds.contains(&s) {
                return Err(format!("{flag}: seed {s} is listed twice"));
            }
            seeds.push(s);
        }
    }
    Ok(seeds)
}

/// Seeds as the shortest text `parse_seeds` reads back (`100-107`, `1,3`).
pub fn seeds_text(seeds: &[u64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < seeds.len() {
        let mut j = i;
        while j + 1 < seeds.len() && seeds[j + 1] == seeds[j] + 1 {
            j += 1;
        }
        parts.push(if j > i + 1 {
            format!("{}-{}", seeds[i], seeds[j])
        } else if j == i + 1 {
            format!("{},{}", seeds[i], seeds[j])
        } else {
            seeds[i].to_string()
        });
        i = j + 1;
    }
    parts.join(",")
}

/// The items of a comma-separated list: trimmed, empty ones dropped.
pub fn list_items(text: &str) -> Vec<&str> {
    text.split(',')
        .map(str::trim)
        .filter(|t| !t.is_empty())
        .collect()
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
