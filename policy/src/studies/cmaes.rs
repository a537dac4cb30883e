//! A small CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial", 2016: the default
//! weights, learning rates and step-size control), the proposals of `hexcpg fit-table`.
//!
//! Written here rather than taken from the `cmaes` crate: that crate is not in this project's
//! offline dependency set (it would bring its own linear algebra), and the fit needs only an
//! ask/tell loop over a few dimensions whose every draw is a pure function of the seed
//! (ChaCha8, as the GA's), so that a resumed fit can replay it bit for bit. The search space is
//! the unit box: [`CmaEs::ask`] clamps each candidate into `[0, 1]^n`, and the update uses the
//! clamped candidates (the repair that keeps the mean inside the box).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The strategy's state: mean, step size, covariance and its paths.
#[derive(Debug, Clone)]
pub struct CmaEs {
    n: usize,
    lambda: usize,
    weights: Vec<f64>,
    mueff: f64,
    cc: f64,
    cs: f64,
    c1: f64,
    cmu: f64,
    damps: f64,
    chi_n: f64,
    mean: Vec<f64>,
    sigma: f64,
    cov: Vec<Vec<f64>>,
    pc: Vec<f64>,
    ps: Vec<f64>,
    /// Eigenvectors of `cov` (columns) and the square roots of its eigenvalues.
    basis: Vec<Vec<f64>>,
    scale: Vec<f64>,
    generation: usize,
    last: Vec<Vec<f64>>,
    rng: ChaCha8Rng,
}

impl CmaEs {
    /// A strategy of population `lambda` (>= 2) around `mean` (in the unit box) with step size
    /// `sigma` and the identity covariance, its draws seeded by `seed`.
    pub fn new(mean: Vec<f64>, sigma: f64, lambda: usize, seed: u64) -> CmaEs {
        assert!(lambda >= 2 && !mean.is_empty() && sigma > 0.0);
        let n = mean.len();
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu)
            .map(|i| (mu as f64 + 0.5).ln() - ((i + 1) as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        let damps = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        let identity: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
            .collect();
        CmaEs {
            n,
            lambda,
            weights,
            mueff,
            cc,
            cs,
            c1,
            cmu,
            damps,
            chi_n,
            mean,
            sigma,
            cov: identity.clone(),
            pc: vec![0.0; n],
            ps: vec![0.0; n],
            basis: identity,
            scale: vec![1.0; n],
            generation: 0,
            last: Vec::new(),
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// The current mean.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The current step size.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// The next generation's `lambda` candidates, each clamped into the unit box.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let n = self.n;
        self.last = (0..self.lambda)
            .map(|_| {
                let z: Vec<f64> = (0..n)
                    .map(|_| StandardNormal.sample(&mut self.rng))
                    .collect();
                (0..n)
                    .map(|i| {
                        let y: f64 = (0..n)
                            .map(|j| self.basis[i][j] * self.scale[j] * z[j])
                            .sum();
                        (self.mean[i] + self.sigma * y).clamp(0.0, 1.0)
                    })
                    .collect()
            })
            .collect();
        self.last.clone()
    }

    /// Updates the strategy from the last [`ask`](Self::ask)'s candidates ranked best first:
    /// `order[0]` is the index of the best.
    pub fn tell(&mut self, order: &[usize]) {
        assert_eq!(order.len(), self.lambda, "one rank per candidate");
        let n = self.n;
        let old = self.mean.clone();
        let ys: Vec<Vec<f64>> = order[..self.weights.len()]
            .iter()
            .map(|&k| {
                (0..n)
                    .map(|i| (self.last[k][i] - old[i]) / self.sigma)
                    .collect()
            })
            .collect();
        let yw: Vec<f64> = (0..n)
            .map(|i| self.weights.iter().zip(&ys).map(|(w, y)| w * y[i]).sum())
            .collect();
        for i in 0..n {
            self.mean[i] = old[i] + self.sigma * yw[i];
        }
        // C^(-1/2) y_w = B D^(-1) B^T y_w.
        let bt: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| self.basis[i][j] * yw[i]).sum::<f64>() / self.scale[j])
            .collect();
        let inv_sqrt: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| self.basis[i][j] * bt[j]).sum())
            .collect();
        let a = (self.cs * (2.0 - self.cs) * self.mueff).sqrt();
        for i in 0..n {
            self.ps[i] = (1.0 - self.cs) * self.ps[i] + a * inv_sqrt[i];
        }
        let ps_norm = self.ps.iter().map(|x| x * x).sum::<f64>().sqrt();
        let g = (self.generation + 1) as i32;
        let hsig = ps_norm / (1.0 - (1.0 - self.cs).powi(2 * g)).sqrt() / self.chi_n
            < 1.4 + 2.0 / (n as f64 + 1.0);
        let hs = if hsig { 1.0 } else { 0.0 };
        let b = (self.cc * (2.0 - self.cc) * self.mueff).sqrt();
        for i in 0..n {
            self.pc[i] = (1.0 - self.cc) * self.pc[i] + hs * b * yw[i];
        }
        let keep = 1.0 - self.c1 - self.cmu;
        let fix = (1.0 - hs) * self.cc * (2.0 - self.cc);
        for i in 0..n {
            for j in 0..n {
                let rank_mu: f64 = self
                    .weights
                    .iter()
                    .zip(&ys)
                    .map(|(w, y)| w * y[i] * y[j])
                    .sum();
                self.cov[i][j] = keep * self.cov[i][j]
                    + self.c1 * (self.pc[i] * self.pc[j] + fix * self.cov[i][j])
                    + self.cmu * rank_mu;
            }
        }
        self.sigma *= ((self.cs / self.damps) * (ps_norm / self.chi_n - 1.0)).exp();
        self.generation += 1;
        let (basis, values) = jacobi_eigen(&self.cov);
        self.basis = basis;
        self.scale = values.iter().map(|v| v.max(1e-20).sqrt()).collect();
    }
}

/// The eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations: the eigenvectors
/// as columns and the eigenvalues (a fixed sequence of operations: the same bits every run).
pub fn jacobi_eigen(m: &[Vec<f64>]) -> (Vec<Vec<f64>>, Vec<f64>) {
    let n = m.len();
    let mut a: Vec<Vec<f64>> = m.to_vec();
    let mut v: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect();
    for _ in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off < 1e-30 {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    let values = (0..n).map(|i| a[i][i]).collect();
    (v, values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_diagonalises_a_symmetric_matrix() {
        let m = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, 0.2],
            vec![0.5, 0.2, 1.0],
        ];
        let (v, d) = jacobi_eigen(&m);
        for k in 0..3 {
            for i in 0..3 {
                let mv: f64 = (0..3).map(|j| m[i][j] * v[j][k]).sum();
                assert!((mv - d[k] * v[i][k]).abs() < 1e-12);
            }
        }
        assert!((d.iter().sum::<f64>() - 8.0).abs() < 1e-12, "the trace");
    }

    /// On a sphere in the unit box the strategy closes in on the optimum; the same seed gives
    /// the same candidates.
    #[test]
    fn it_minimises_a_sphere_and_is_a_function_of_its_seed() {
        let target = [0.3, 0.7, 0.5, 0.2];
        let f = |x: &[f64]| {
            x.iter()
                .zip(&target)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
        };
        let mut es = CmaEs::new(vec![0.5; 4], 0.15, 8, 7);
        let start = f(es.mean());
        for _ in 0..60 {
            let xs = es.ask();
            assert!(xs.iter().flatten().all(|x| (0.0..=1.0).contains(x)));
            let mut order: Vec<usize> = (0..xs.len()).collect();
            order.sort_by(|&a, &b| f(&xs[a]).total_cmp(&f(&xs[b])));
            es.tell(&order);
        }
        assert!(f(es.mean()) < start * 1e-3, "{} vs {start}", f(es.mean()));
        let mut a = CmaEs::new(vec![0.5; 4], 0.15, 8, 3);
        let mut b = CmaEs::new(vec![0.5; 4], 0.15, 8, 3);
        let (xa, xb) = (a.ask(), b.ask());
        assert_eq!(xa, xb);
        a.tell(&[1, 0, 2, 3, 4, 5, 6, 7]);
        b.tell(&[1, 0, 2, 3, 4, 5, 6, 7]);
        assert_eq!(a.ask(), b.ask());
        assert_ne!(CmaEs::new(vec![0.5; 4], 0.15, 8, 4).ask(), xa);
        // A population of 2 (one parent) works too.
        let mut two = CmaEs::new(vec![0.5; 3], 0.15, 2, 1);
        let _ = two.ask();
        two.tell(&[1, 0]);
        assert!(two.sigma() > 0.0);
    }
}
