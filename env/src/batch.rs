//! Many episodes stepped together on a rayon thread pool.
//!
//! Episode `i` of a batch reset with `seed` uses the seed `seed + i`, so it equals a single
//! [`Episode`] reset with that seed: the batch only changes where the work runs, never its
//! result.

use rayon::prelude::*;

use crate::config::EpisodeConfig;
use crate::episode::{Episode, Observation, StepResult};
use crate::error::ConfigError;
use crate::params::CpgParams;
use crate::path::Polyline;

/// A batch of episodes with its own thread pool.
pub struct BatchEpisodes {
    episodes: Vec<Episode>,
    pool: rayon::ThreadPool,
}

/// Most threads a pool may have: more than any machine this runs on has cores, few enough that
/// a mistyped count cannot exhaust the system's threads.
pub const MAX_THREADS: usize = 256;

/// Most episodes one batch may hold (each is a whole physics world, about a megabyte).
pub const MAX_BATCH_EPISODES: usize = 10_000;

/// Builds a rayon pool with `threads` threads (0 = one per core), at most [`MAX_THREADS`].
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, ConfigError> {
    if threads > MAX_THREADS {
        return Err(ConfigError::invalid(
            "threads",
            format!("{threads} is out of range [0, {MAX_THREADS}] (0 = one per core)"),
        ));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| ConfigError::invalid("threads", format!("cannot start a thread pool: {e}")))
}

impl BatchEpisodes {
    /// Resets `n` episodes with seeds `seed + i` on a pool of `threads` threads.
    pub fn reset(
        n: usize,
        seed: u64,
        config: &EpisodeConfig,
        threads: usize,
    ) -> Result<(BatchEpisodes, Vec<Observation>), ConfigError> {
        let seeds: Vec<u64> = (0..n).map(|i| seed.wrapping_add(i as u64)).collect();
        BatchEpisodes::from_seeds(&seeds, &vec![config.clone(); n], threads)
    }

    /// Number of episodes.
    pub fn len(&self) -> usize {
        self.episodes.len()
    }

    /// Always false: a batch holds at least one episode.
    pub fn is_empty(&self) -> bool {
        self.episodes.is_empty()
    }

    /// The episodes.
    pub fn episodes(&self) -> &[Episode] {
        &self.episodes
    }

    /// Steps every episode with its own parameters, in parallel. All parameters are validated
    /// first, so a bad entry changes no episode.
    pub fn step(&mut self, params: &[CpgParams]) -> Result<Vec<StepResult>, ConfigError> {
        if params.len() != self.episodes.len() {
            return Err(ConfigError::invalid(
                "params",
                format!(
                    "expected {} parameter sets, got {}",
                    self.episodes.len(),
                    params.len()
                ),
            ));
        }
        let all: Vec<usize> = (0..self.episodes.len()).collect();
        self.step_indices(&all, params)
    }

    /// Steps only the episodes at `indices` (distinct, in range), each with its parameters, in
    /// parallel; the others are left as they are.
    pub fn step_indices(
        &mut self,
        indices: &[usize],
        params: &[CpgParams],
    ) -> Result<Vec<StepResult>, ConfigError> {
        if indices.len() != params.len() {
            return Err(ConfigError::invalid(
                "params",
                "one parameter set per index",
            ));
        }
        let mut seen = vec![false; self.episodes.len()];
        for (&i, p) in indices.iter().zip(params) {
            if i >= self.episodes.len() || seen[i] {
                return Err(ConfigError::invalid(
                    "index",
                    format!("{i}: out of range 0..{} or repeated", self.episodes.len()),
                ));
            }
            seen[i] = true;
            p.validate()
                .map_err(|e| ConfigError::invalid(&format!("params[{i}]"), e.to_string()))?;
            if self.episodes[i].is_terminated() {
                return Err(ConfigError::invalid(
                    &format!("params[{i}]"),
                    "episode has terminated; reset it first",
                ));
            }
        }
        // Episode `i` always runs on pool thread `i % threads` (rayon `broadcast`), so it keeps
        // its core from one control period to the next; with `par_iter_mut` it could hop
        // between cores, which is slower (`cargo run --release -p hexcpg-env --example
        // batch_sync` compares the two).
        let threads = self.pool.current_num_threads().max(1);
        let mut buckets: Vec<Vec<(usize, &mut Episode, &CpgParams)>> =
            (0..threads).map(|_| Vec::new()).collect();
        let mut slot: Vec<Option<&CpgParams>> = vec![None; self.episodes.len()];
        for (&i, p) in indices.iter().zip(params) {
            slot[i] = Some(p);
        }
        for (i, (ep, p)) in self.episodes.iter_mut().zip(slot).enumerate() {
            if let Some(p) = p {
                buckets[i % threads].push((i, ep, p));
            }
        }
        let buckets: Vec<std::sync::Mutex<Vec<(usize, &mut Episode, &CpgParams)>>> =
            buckets.into_iter().map(std::sync::Mutex::new).collect();
        let per_thread: Vec<Vec<(usize, StepResult)>> = self.pool.broadcast(|ctx| {
            let mut bucket = buckets[ctx.index()].lock().expect("bucket lock");
            bucket
                .iter_mut()
                .map(|(i, ep, p)| (*i, ep.advance(p)))
                .collect()
        });
        let mut out: Vec<(usize, StepResult)> = Vec::with_capacity(indices.len());
        for r in per_thread {
            out.extend(r);
        }
        // Return in the order of `indices`.
        let order: std::collections::HashMap<usize, usize> =
            indices.iter().enumerate().map(|(k, &i)| (i, k)).collect();
        out.sort_by_key(|(i, _)| order[i]);
        Ok(out.into_iter().map(|(_, r)| r).collect())
    }

    /// Resets the episodes at `indices` with their own seeds and configurations, in parallel.
    /// Everything is validated first, so an error changes no episode.
    pub fn reset_each(
        &mut self,
        indices: &[usize],
        seeds: &[u64],
        configs: &[EpisodeConfig],
    ) -> Result<Vec<Observation>, ConfigError> {
        if indices.len() != seeds.len() || indices.len() != configs.len() {
            return Err(ConfigError::invalid(
                "reset",
                "indices, seeds and configs must have the same length",
            ));
        }
        let mut paths = Vec::with_capacity(configs.len());
        for (&i, c) in indices.iter().zip(configs) {
            if i >= self.episodes.len() {
                return Err(ConfigError::invalid(
                    "index",
                    format!("{i} is out of range 0..{}", self.episodes.len()),
                ));
            }
            paths.push(c.validated_path()?);
        }
        let fresh = self.pool.install(|| start_all(seeds, configs, paths));
        let mut out = Vec::with_capacity(indices.len());
        for (&i, (ep, obs)) in indices.iter().zip(fresh) {
            self.episodes[i] = ep;
            out.push(obs);
        }
        Ok(out)
    }

    /// Builds a batch from per-episode seeds and configurations on a pool of `threads` threads.
    pub fn from_seeds(
        seeds: &[u64],
        configs: &[EpisodeConfig],
        threads: usize,
    ) -> Result<(BatchEpisodes, Vec<Observation>), ConfigError> {
        if seeds.is_empty() || seeds.len() != configs.len() || seeds.len() > MAX_BATCH_EPISODES {
            return Err(ConfigError::invalid(
                "num_envs",
                format!(
                    "need 1 to {MAX_BATCH_EPISODES} episodes and one config per seed, got {} \
                     seeds and {} configs",
                    seeds.len(),
                    configs.len()
                ),
            ));
        }
        let paths = configs
            .iter()
            .map(EpisodeConfig::validated_path)
            .collect::<Result<Vec<_>, _>>()?;
        let pool = thread_pool(threads)?;
        let (episodes, obs) = pool
            .install(|| start_all(seeds, configs, paths))
            .into_iter()
            .unzip();
        Ok((BatchEpisodes { episodes, pool }, obs))
    }

    /// Runs a closure on every episode in parallel on this batch's pool.
    pub fn par_map<T: Send>(&mut self, f: impl Fn(&mut Episode) -> T + Sync + Send) -> Vec<T> {
        let episodes = &mut self.episodes;
        self.pool
            .install(|| episodes.par_iter_mut().map(f).collect())
    }
}

/// Starts one episode per seed, configuration and the path its validation returned, in
/// parallel on the current pool.
fn start_all(
    seeds: &[u64],
    configs: &[EpisodeConfig],
    paths: Vec<Polyline>,
) -> Vec<(Episode, Observation)> {
    seeds
        .par_iter()
        .zip(configs.par_iter())
        .zip(paths.into_par_iter())
        .map(|((&s, c), path)| Episode::start(s, c, path))
        .collect()
}
