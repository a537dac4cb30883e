//! A real-valued genetic algorithm over the paper's 9 PGM parameters, with an ask/tell
//! interface (as pycma or evosax) so that any evaluator can drive it: local threads, a Ray
//! cluster, a test.
//!
//! Genome: `[a1, a2, b, h, k1, k2, k3, k4, k5]` (the order of [`PgmParams::to_vec`]), bounded
//! by [`pgm_bounds`]. One generation:
//! 1. **elitism**: the `elite` best individuals pass unchanged;
//! 2. **tournament selection**: each parent is the best of `tournament` individuals drawn
//!    uniformly with replacement;
//! 3. **SBX crossover** (simulated binary crossover, distribution index `sbx_eta`), applied to a
//!    pair of parents with probability `crossover_prob`, each gene with probability 1/2;
//! 4. **Gaussian mutation**: each gene with probability `mutation_prob` gets noise of standard
//!    deviation `mutation_sigma` times its range. Step lengths, step height and body height are
//!    clamped to their bounds; the phase offsets `k` wrap modulo `2 pi` (they are angles).
//!
//! The first population holds the tripod, ripple and wave gaits and uniform random genomes.
//! Generation `g` draws all its random numbers from a ChaCha8 stream seeded by `(seed, g)`, so
//! the whole state is the population, its scores and the history: it serialises to a
//! checkpoint and a resumed GA continues bit for bit.

use hexcpg_env::params::{pgm_bounds, wrap_2pi, Gait, PgmParams, NUM_PGM_PARAMS};
use hexcpg_env::ConfigError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// A genome: the 9 PGM parameters in [`PgmParams::to_vec`] order.
pub type Genome = [f64; NUM_PGM_PARAMS];

/// Index of the first phase offset `k1` in a [`Genome`].
const K_START: usize = 4;

/// GA settings. Defaults: the paper's budget (100 individuals, 200 generations) and the
/// operators documented in the module.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaConfig {
    /// Individuals per generation, at least 2.
    pub population: usize,
    /// Generations (evaluations of a population), at least 1.
    pub generations: usize,
    /// Individuals copied unchanged into the next generation, below `population`.
    pub elite: usize,
    /// Tournament size, at least 1.
    pub tournament: usize,
    /// Probability that a pair of parents is crossed, in `[0, 1]`.
    pub crossover_prob: f64,
    /// SBX distribution index `eta` (larger: children closer to the parents), in `[0.1, 100]`.
    pub sbx_eta: f64,
    /// Probability that a gene is mutated, in `[0, 1]`.
    pub mutation_prob: f64,
    /// Mutation standard deviation as a fraction of the gene's range, in `[0, 1]`.
    pub mutation_sigma: f64,
}

impl Default for GaConfig {
    fn default() -> Self {
        GaConfig {
            population: 100,
            generations: 200,
            elite: 2,
            tournament: 3,
            crossover_prob: 0.9,
            sbx_eta: 15.0,
            mutation_prob: 0.2,
            mutation_sigma: 0.1,
        }
    }
}

impl GaConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.population < 2 {
            return Err(ConfigError::invalid(
                "population",
                format!("{} is too small: need at least 2", self.population),
            ));
        }
        if self.generations < 1 {
            return Err(ConfigError::invalid(
                "generations",
                "need at least 1 generation",
            ));
        }
        if self.elite >= self.population {
            return Err(ConfigError::invalid(
                "elite",
                format!(
                    "{} must be below the population ({})",
                    self.elite, self.population
                ),
            ));
        }
        if self.tournament < 1 {
            return Err(ConfigError::invalid("tournament", "need at least 1"));
        }
        ConfigError::check_range("crossover_prob", self.crossover_prob, 0.0, 1.0)?;
        ConfigError::check_range("sbx_eta", self.sbx_eta, 0.1, 100.0)?;
        ConfigError::check_range("mutation_prob", self.mutation_prob, 0.0, 1.0)?;
        ConfigError::check_range("mutation_sigma", self.mutation_sigma, 0.0, 1.0)
    }
}

/// Best and mean fitness of one evaluated generation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GenerationStats {
    /// Best fitness.
    pub best: f64,
    /// Mean fitness.
    pub mean: f64,
}

/// The GA's whole state (serialisable: this is what a checkpoint holds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ga {
    /// Settings.
    pub config: GaConfig,
    /// Seed of the random streams.
    pub seed: u64,
    /// Generations told so far.
    pub generation: usize,
    /// The population to evaluate next (after the last generation: the last one evaluated).
    pub population: Vec<Genome>,
    /// The last evaluated population (empty before the first `tell`).
    pub evaluated: Vec<Genome>,
    /// Fitness of `evaluated`.
    pub scores: Vec<f64>,
    /// One entry per evaluated generation.
    pub history: Vec<GenerationStats>,
}

/// The genome of a PGM parameter set.
pub fn genome_of(p: &PgmParams) -> Genome {
    let v = p.to_vec();
    let mut g = [0.0; NUM_PGM_PARAMS];
    g.copy_from_slice(&v);
    g
}

/// The PGM parameter set of a genome (phases wrapped into `[0, 2 pi)`).
pub fn params_of(g: &Genome) -> PgmParams {
    let mut v = g.to_vec();
    for k in v.iter_mut().skip(K_START) {
        *k = wrap_2pi(*k);
    }
    PgmParams::from_slice(&v).expect("a GA genome is always within bounds")
}

fn repair(g: &mut Genome) {
    let bounds = pgm_bounds();
    for (i, x) in g.iter_mut().enumerate() {
        if i >= K_START {
            *x = wrap_2pi(*x);
        } else {
            *x = x.clamp(bounds[i].0, bounds[i].1);
        }
    }
}

fn stream(seed: u64, generation: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(generation as u64 + 1);
    rng
}

impl Ga {
    /// A new GA: validates the settings and draws the first population (tripod, ripple and
    /// wave first, then uniform random genomes).
    pub fn new(config: GaConfig, seed: u64) -> Result<Ga, ConfigError> {
        Ga::seeded(config, seed, None)
    }

    /// A new GA whose first population starts from `warm` when given (the warm start): `warm`
    /// itself, then mutants of it (the GA's mutation operator, each with at least one gene
    /// changed) up to half the population, then the tripod, ripple and wave gaits and uniform
    /// random genomes as in [`Ga::new`].
    pub fn seeded(config: GaConfig, seed: u64, warm: Option<Genome>) -> Result<Ga, ConfigError> {
        config.validate()?;
        let mut rng = stream(seed, 0);
        let bounds = pgm_bounds();
        let mut population = Vec::with_capacity(config.population);
        if let Some(mut base) = warm {
            repair(&mut base);
            population.push(base);
            let sigma = config.mutation_sigma.max(0.02);
            let p = config.mutation_prob.max(1.0 / NUM_PGM_PARAMS as f64);
            while population.len() < config.population / 2 {
                let mut g = base;
                while g == base {
                    for (i, x) in g.iter_mut().enumerate() {
                        if rng.random::<f64>() < p {
                            let z: f64 = StandardNormal.sample(&mut rng);
                            *x += z * sigma * (bounds[i].1 - bounds[i].0);
                        }
                    }
                    repair(&mut g);
                }
                population.push(g);
            }
        }
        for gait in [Gait::Tripod, Gait::Ripple, Gait::Wave] {
            if population.len() < config.population {
                population.push(genome_of(&gait.default_params()));
            }
        }
        while population.len() < config.population {
            let mut g = [0.0; NUM_PGM_PARAMS];
            for (i, x) in g.iter_mut().enumerate() {
                let (lo, hi) = bounds[i];
                *x = lo + (hi - lo) * rng.random::<f64>();
            }
            repair(&mut g);
            population.push(g);
        }
        Ok(Ga {
            config,
            seed,
            generation: 0,
            population,
            evaluated: Vec::new(),
            scores: Vec::new(),
            history: Vec::new(),
        })
    }

    /// True once all generations have been told.
    pub fn is_done(&self) -> bool {
        self.generation >= self.config.generations
    }

    /// The population to evaluate now.
    pub fn ask(&self) -> &[Genome] {
        &self.population
    }

    /// Takes the fitness of every individual of [`Ga::ask`]'s population (higher is better)
    /// and advances one generation. After the last generation the population is kept with its
    /// scores (see [`Ga::ranked`]).
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), ConfigError> {
        if self.is_done() {
            return Err(ConfigError::invalid(
                "tell",
                format!(
                    "the GA has finished its {} generations",
                    self.config.generations
                ),
            ));
        }
        if fitness.len() != self.population.len() {
            return Err(ConfigError::invalid(
                "fitness",
                format!(
                    "expected {} values (one per individual), got {}",
                    self.population.len(),
                    fitness.len()
                ),
            ));
        }
        for (i, f) in fitness.iter().enumerate() {
            if !f.is_finite() {
                return Err(ConfigError::NotFinite {
                    field: format!("fitness[{i}]"),
                    value: *f,
                });
            }
        }
        let best = fitness.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mean = fitness.iter().sum::<f64>() / fitness.len() as f64;
        self.history.push(GenerationStats { best, mean });
        self.scores = fitness.to_vec();
        self.evaluated = self.population.clone();
        self.generation += 1;
        if self.is_done() {
            return Ok(());
        }
        self.population = self.breed();
        Ok(())
    }

    /// Indices of the last evaluated population, best first (ties: lower index first).
    pub fn ranking(&self) -> Vec<usize> {
        let mut idx: Vec<usize> = (0..self.scores.len()).collect();
        idx.sort_by(|&a, &b| self.scores[b].total_cmp(&self.scores[a]).then(a.cmp(&b)));
        idx
    }

    /// The last evaluated population with its scores, best first.
    pub fn ranked(&self) -> Vec<(Genome, f64)> {
        self.ranking()
            .into_iter()
            .map(|i| (self.evaluated[i], self.scores[i]))
            .collect()
    }

    fn tournament(&self, rng: &mut ChaCha8Rng) -> usize {
        let n = self.scores.len();
        let mut best = rng.random_range(0..n);
        for _ in 1..self.config.tournament {
            let j = rng.random_range(0..n);
            if self.scores[j] > self.scores[best]
                || (self.scores[j] == self.scores[best] && j < best)
            {
                best = j;
            }
        }
        best
    }

    fn breed(&self) -> Vec<Genome> {
        let c = &self.config;
        let mut rng = stream(self.seed, self.generation);
        let bounds = pgm_bounds();
        let mut next: Vec<Genome> = self
            .ranking()
            .into_iter()
            .take(c.elite)
            .map(|i| self.evaluated[i])
            .collect();
        while next.len() < c.population {
            let p1 = self.evaluated[self.tournament(&mut rng)];
            let p2 = self.evaluated[self.tournament(&mut rng)];
            let (mut c1, mut c2) = (p1, p2);
            if rng.random::<f64>() < c.crossover_prob {
                for i in 0..NUM_PGM_PARAMS {
                    if rng.random::<f64>() < 0.5 {
                        let u: f64 = rng.random();
                        let beta = if u <= 0.5 {
                            (2.0 * u).powf(1.0 / (c.sbx_eta + 1.0))
                        } else {
                            (1.0 / (2.0 * (1.0 - u))).powf(1.0 / (c.sbx_eta + 1.0))
                        };
                        let (x1, x2) = (p1[i], p2[i]);
                        c1[i] = 0.5 * ((1.0 + beta) * x1 + (1.0 - beta) * x2);
                        c2[i] = 0.5 * ((1.0 - beta) * x1 + (1.0 + beta) * x2);
                    }
                }
            }
            for child in [&mut c1, &mut c2] {
                for (i, x) in child.iter_mut().enumerate() {
                    if rng.random::<f64>() < c.mutation_prob {
                        let z: f64 = StandardNormal.sample(&mut rng);
                        *x += z * c.mutation_sigma * (bounds[i].1 - bounds[i].0);
                    }
                }
                repair(child);
            }
            next.push(c1);
            if next.len() < c.population {
                next.push(c2);
            }
        }
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(g: &Genome) -> f64 {
        // A smooth test objective with its optimum inside the bounds.
        let target = [0.1, 0.05, 0.06, 0.2];
        -(0..4).map(|i| (g[i] - target[i]).powi(2)).sum::<f64>()
    }

    #[test]
    fn ask_tell_improves_a_simple_objective_and_is_reproducible() {
        let cfg = GaConfig {
            population: 20,
            generations: 30,
            ..GaConfig::default()
        };
        let run = || {
            let mut ga = Ga::new(cfg.clone(), 7).unwrap();
            while !ga.is_done() {
                let f: Vec<f64> = ga.ask().iter().map(sphere).collect();
                ga.tell(&f).unwrap();
            }
            ga
        };
        let a = run();
        let b = run();
        assert_eq!(a, b);
        let first = a.history[0].best;
        let last = a.history.last().unwrap().best;
        assert!(last > first, "best {first} -> {last}");
        assert!(last > -1e-4, "best {last}");
        // Elitism: the best never gets worse.
        for w in a.history.windows(2) {
            assert!(w[1].best >= w[0].best);
        }
    }

    #[test]
    fn genomes_stay_in_bounds_and_phases_wrap() {
        let cfg = GaConfig {
            population: 30,
            generations: 5,
            mutation_prob: 1.0,
            mutation_sigma: 1.0,
            ..GaConfig::default()
        };
        let mut ga = Ga::new(cfg, 3).unwrap();
        let bounds = pgm_bounds();
        while !ga.is_done() {
            for g in ga.ask() {
                for (i, x) in g.iter().enumerate() {
                    assert!(*x >= bounds[i].0 && *x <= bounds[i].1, "gene {i} = {x}");
                    if i >= K_START {
                        assert!(*x < 2.0 * std::f64::consts::PI);
                    }
                }
                params_of(g).validate().unwrap();
            }
            let f: Vec<f64> = ga.ask().iter().map(sphere).collect();
            ga.tell(&f).unwrap();
        }
    }

    #[test]
    fn a_resumed_ga_continues_bit_for_bit() {
        let cfg = GaConfig {
            population: 10,
            generations: 6,
            ..GaConfig::default()
        };
        let mut a = Ga::new(cfg.clone(), 11).unwrap();
        let mut b = Ga::new(cfg, 11).unwrap();
        for step in 0..6 {
            if step == 3 {
                let text = serde_json::to_string(&b).unwrap();
                b = serde_json::from_str(&text).unwrap();
            }
            let fa: Vec<f64> = a.ask().iter().map(sphere).collect();
            let fb: Vec<f64> = b.ask().iter().map(sphere).collect();
            a.tell(&fa).unwrap();
            b.tell(&fb).unwrap();
        }
        assert_eq!(a, b);
    }

    #[test]
    fn bad_settings_and_tells_are_errors() {
        let e = Ga::new(
            GaConfig {
                population: 1,
                ..GaConfig::default()
            },
            0,
        )
        .unwrap_err();
        assert!(e.to_string().contains("population"), "{e}");
        let mut ga = Ga::new(
            GaConfig {
                population: 4,
                generations: 1,
                ..GaConfig::default()
            },
            0,
        )
        .unwrap();
        assert!(ga
            .tell(&[1.0, 2.0])
            .unwrap_err()
            .to_string()
            .contains("fitness"));
        assert!(ga.tell(&[1.0, f64::NAN, 0.0, 0.0]).is_err());
        ga.tell(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert!(ga.tell(&[1.0, 2.0, 3.0, 4.0]).is_err());
        assert_eq!(ga.ranked()[0].1, 4.0);
    }
    #[test]
    fn a_warm_start_holds_the_gait_and_its_mutants() {
        let base = genome_of(&Gait::Tripod.default_params());
        let config = GaConfig {
            population: 8,
            generations: 1,
            ..GaConfig::default()
        };
        let ga = Ga::seeded(config.clone(), 3, Some(base)).unwrap();
        assert_eq!(ga.population.len(), 8);
        assert_eq!(ga.population[0], base);
        for g in &ga.population[1..4] {
            assert_ne!(*g, base);
            let changed = (0..NUM_PGM_PARAMS).filter(|&i| g[i] != base[i]).count();
            assert!(
                (1..NUM_PGM_PARAMS).contains(&changed),
                "{changed} genes changed"
            );
        }
        assert_eq!(ga, Ga::seeded(config.clone(), 3, Some(base)).unwrap());
        assert_eq!(
            Ga::seeded(config.clone(), 3, None).unwrap(),
            Ga::new(config, 3).unwrap()
        );
    }
}
