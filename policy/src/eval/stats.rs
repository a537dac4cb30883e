//! The statistics of the comparison protocol (docs/protocol.md section 4): McNemar's exact test
//! on two controllers' discordant episodes, the Wilson interval of a success proportion, and
//! paired intervals for the mean and the ratio of two controllers' cross-track errors.
//! Closed forms and a Student t quantile, no dependency; the tests hold them to reference
//! values computed with mpmath.

use serde::{Deserialize, Serialize};

/// The standard normal's 0.975 quantile: the `z` of two-sided 95 % intervals.
pub const Z95: f64 = 1.959_963_984_540_054;

/// McNemar's exact test on `b` and `c`, the episodes only the first, and only the second,
/// controller succeeded in.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct McNemar {
    /// Two-sided exact p: `min(1, 2 P(X <= min(b, c)))`, `X ~ Binomial(b + c, 1/2)`; 1 when
    /// `b + c = 0`.
    pub p: f64,
    /// Mid-p: `p - P(X = min(b, c))` (1 when `b = c`).
    pub mid_p: f64,
}

/// McNemar's exact (conditional binomial) test of `b` against `c`.
pub fn mcnemar(b: u64, c: u64) -> McNemar {
    let n = b + c;
    if b == c {
        // Both exactly 1 by symmetry (also when b + c = 0).
        return McNemar { p: 1.0, mid_p: 1.0 };
    }
    let (cdf, at_k) = half_binomial_cdf(n, b.min(c));
    McNemar {
        p: (2.0 * cdf).min(1.0),
        mid_p: (2.0 * cdf - at_k).min(1.0),
    }
}

/// `(P(X <= k), P(X = k))` for `X ~ Binomial(n, 1/2)`, `k <= n`. The log of each term is
/// built up by the ratio `C(n, i) / C(n, i - 1)` and the sum taken in log space, so that no
/// term underflows for thousands of episodes.
fn half_binomial_cdf(n: u64, k: u64) -> (f64, f64) {
    let mut log_pmf = Vec::with_capacity(k as usize + 1);
    let mut lp = -(n as f64) * std::f64::consts::LN_2;
    log_pmf.push(lp);
    for i in 1..=k {
        lp += ((n - i + 1) as f64).ln() - (i as f64).ln();
        log_pmf.push(lp);
    }
    let top = log_pmf.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let cdf = top.exp() * log_pmf.iter().map(|l| (l - top).exp()).sum::<f64>();
    (cdf.min(1.0), log_pmf[k as usize].exp())
}

/// The exact one-sided McNemar p that the second controller is better: `P(X >= c)`,
/// `X ~ Binomial(b + c, 1/2)`, with `b` the episodes only the first succeeded in and `c`
/// those only the second did (= `P(X <= b)` by symmetry); 1 when `b + c = 0`.
pub fn mcnemar_one_sided(b: u64, c: u64) -> f64 {
    if b + c == 0 {
        return 1.0;
    }
    half_binomial_cdf(b + c, b).0
}

/// The Wilson score interval `[lo, hi]` of `successes` of `n` for the normal quantile `z`
/// ([`Z95`] for 95 %); `[0, 1]` when `n = 0`.
pub fn wilson(successes: usize, n: usize, z: f64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (s, n) = (successes as f64, n as f64);
    let p = s / n;
    let z2 = z * z;
    let d = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / d;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / d;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// A paired estimate and its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The point estimate.
    pub value: f64,
    /// The 95 % interval `[lo, hi]` (`[NaN, NaN]` for fewer than 2 pairs).
    pub ci95: [f64; 2],
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let v = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

/// The mean of the paired differences `a[i] - b[i]` with its 95 % t interval
/// `mean +- t(0.975, n - 1) sd / sqrt(n)`.
pub fn paired_mean_difference(a: &[f64], b: &[f64]) -> Estimate {
    assert_eq!(a.len(), b.len(), "paired samples");
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let n = d.len();
    if n < 2 {
        let value = d.first().copied().unwrap_or(f64::NAN);
        return Estimate {
            value,
            ci95: [f64::NAN; 2],
        };
    }
    let (m, sd) = mean_sd(&d);
    let h = student_t_quantile(0.975, (n - 1) as f64) * sd / (n as f64).sqrt();
    Estimate {
        value: m,
        ci95: [m - h, m + h],
    }
}

/// The ratio of the means `mean(a) / mean(b)` of paired samples with its 95 % delta-method
/// interval: `R +- t(0.975, n - 1) sd(a - R b) / (sqrt(n) mean(b))` (the pairing enters
/// through `a - R b`).
pub fn paired_ratio_of_means(a: &[f64], b: &[f64]) -> Estimate {
    assert_eq!(a.len(), b.len(), "paired samples");
    let n = a.len();
    let mb = b.iter().sum::<f64>() / n as f64;
    let r = a.iter().sum::<f64>() / b.iter().sum::<f64>();
    if n < 2 {
        return Estimate {
            value: r,
            ci95: [f64::NAN; 2],
        };
    }
    let u: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - r * y).collect();
    let (_, su) = mean_sd(&u);
    let h = student_t_quantile(0.975, (n - 1) as f64) * su / ((n as f64).sqrt() * mb.abs());
    Estimate {
        value: r,
        ci95: [r - h, r + h],
    }
}

/// `ln Gamma(x)` for `x > 0` (Lanczos, g = 7, 9 terms; relative error about 1e-15).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut s = G[0];
    for (i, g) in G.iter().enumerate().skip(1) {
        s += g / (x + i as f64);
    }
    let t = x + 7.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + s.ln()
}

/// The regularized incomplete beta function `I_x(a, b)` (continued fraction, modified Lentz).
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - incomplete_beta(1.0 - x, b, a);
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp() / a;
    const TINY: f64 = 1e-300;
    let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
    d = 1.0 / if d.abs() < TINY { TINY } else { d };
    let mut f = d;
    for m in 1..500 {
        let m = m as f64;
        for num in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + num * d;
            d = 1.0 / if d.abs() < TINY { TINY } else { d };
            c = 1.0 + num / c;
            c = if c.abs() < TINY { TINY } else { c };
            f *= c * d;
        }
        if (c * d - 1.0).abs() < 1e-16 {
            break;
        }
    }
    front * f
}

/// Student's t distribution function with `df` degrees of freedom at `t`.
fn student_t_cdf(t: f64, df: f64) -> f64 {
    let tail = 0.5 * incomplete_beta(df / (df + t * t), df / 2.0, 0.5);
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The `p` quantile (0.5 <= p < 1) of Student's t with `df > 0` degrees of freedom, by
/// bisection on the distribution function.
pub fn student_t_quantile(p: f64, df: f64) -> f64 {
    assert!((0.5..1.0).contains(&p) && df > 0.0, "p in [0.5, 1), df > 0");
    let mut hi = 2.0;
    while student_t_cdf(hi, df) < p {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if student_t_cdf(mid, df) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// `P(X <= k)` for `X ~ Poisson(mu)`, summed in log space so no term underflows.
pub fn poisson_cdf(k: u64, mu: f64) -> f64 {
    if mu <= 0.0 {
        return 1.0;
    }
    let mut lp = -mu;
    let mut terms = Vec::with_capacity(k as usize + 1);
    terms.push(lp);
    for i in 1..=k {
        lp += mu.ln() - (i as f64).ln();
        terms.push(lp);
    }
    let top = terms.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    (top.exp() * terms.iter().map(|l| (l - top).exp()).sum::<f64>()).min(1.0)
}

/// The exact (Garwood) two-sided `1 - alpha` interval `[lo, hi]` of a Poisson mean from `k`
/// observed events: `lo` solves `P(X >= k; lo) = alpha / 2` (0 when `k = 0`) and `hi` solves
/// `P(X <= k; hi) = alpha / 2`, each by bisection to a relative 1e-12.
pub fn poisson_interval(k: u64, alpha: f64) -> [f64; 2] {
    let half = alpha / 2.0;
    // P(X <= k; mu) falls from 1 to 0 as mu grows: bisect mu where it crosses `target`.
    let solve = |k: u64, target: f64| {
        let (mut lo, mut hi) = (0.0_f64, 10.0 + 4.0 * k as f64);
        while poisson_cdf(k, hi) > target {
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if poisson_cdf(k, mid) > target {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-12 * hi.max(1e-300) {
                break;
            }
        }
        0.5 * (lo + hi)
    };
    let lo = if k == 0 {
        0.0
    } else {
        solve(k - 1, 1.0 - half)
    };
    [lo, solve(k, half)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) {
        assert!((a - b).abs() <= tol * b.abs().max(1e-300), "{a} vs {b}");
    }

    /// Reference values: exact sums in rational arithmetic (Python's `fractions`).
    #[test]
    fn one_sided_mcnemar_is_the_upper_binomial_tail() {
        // P(X >= c), X ~ Bin(b + c, 1/2): (b, c) = (0, 4): 1/16; (1, 5): 7/64; (2, 2): 11/16.
        close(mcnemar_one_sided(0, 4), 1.0 / 16.0, 1e-15);
        close(mcnemar_one_sided(1, 5), 7.0 / 64.0, 1e-15);
        close(mcnemar_one_sided(2, 2), 11.0 / 16.0, 1e-15);
        close(mcnemar_one_sided(5, 1), 63.0 / 64.0, 1e-15);
        assert_eq!(mcnemar_one_sided(0, 0), 1.0);
        // Half the two-sided p when c > b.
        close(mcnemar_one_sided(2, 10), mcnemar(2, 10).p / 2.0, 1e-15);
    }

    #[test]
    fn mcnemar_matches_the_exact_binomial_sums() {
        for (b, c, p, mid) in [
            (10, 2, 0.03857421875, 0.0224609375),
            (0, 6, 0.03125, 0.015625),
            (3, 0, 0.25, 0.125),
            (1, 0, 1.0, 0.5),
            (5, 5, 1.0, 1.0),
            (0, 0, 1.0, 1.0),
            (25, 10, 0.0166738478001207, 0.0113309841835871),
            (40, 60, 0.0568879336409808, 0.0460440669293428),
            (300, 340, 0.123101130721968, 0.114058238636637),
        ] {
            let m = mcnemar(b, c);
            close(m.p, p, 1e-12);
            close(m.mid_p, mid, 1e-12);
            assert_eq!(m, mcnemar(c, b), "symmetric");
        }
        // Thousands of discordant episodes: no underflow.
        let m = mcnemar(1500, 1500);
        assert_eq!((m.p, m.mid_p), (1.0, 1.0));
        assert!(mcnemar(1400, 1600).p > 0.0 && mcnemar(1400, 1600).p < 1e-3);
    }

    /// Reference values: the closed form in mpmath at 30 digits.
    #[test]
    fn wilson_matches_reference_values() {
        for (s, n, lo, hi) in [
            (8, 10, 0.490162471536642, 0.943317848545625),
            (0, 10, 0.0, 0.277532799862889),
            (10, 10, 0.722467200137111, 1.0),
            (264, 360, 0.685364229457191, 0.776375343994752),
            (1, 1, 0.206549314377237, 1.0),
            (600, 720, 0.804357353864079, 0.858771283147169),
        ] {
            let [a, b] = wilson(s, n, Z95);
            assert!(
                (a - lo).abs() < 1e-12 && (b - hi).abs() < 1e-12,
                "{s}/{n}: {a} {b}"
            );
        }
        assert_eq!(wilson(0, 0, Z95), [0.0, 1.0]);
    }

    /// Reference values: mpmath's regularized incomplete beta, root-found at 30 digits.
    #[test]
    fn student_t_quantiles_match_reference_values() {
        for (df, q) in [
            (1.0, 12.706204736174705),
            (2.0, 4.302_652_729_749_464),
            (5.0, 2.5705818356363155),
            (9.0, 2.2621571627982055),
            (29.0, 2.0452296421327043),
            (100.0, 1.9839715185235523),
            (719.0, 1.963_268_854_870_709),
        ] {
            close(student_t_quantile(0.975, df), q, 1e-10);
        }
        close(student_t_quantile(0.975, 1e7), Z95, 1e-6);
        close(student_t_quantile(0.5, 3.0) + 1.0, 1.0, 1e-12);
    }

    /// Reference values: the formulas in mpmath at 30 digits.
    #[test]
    fn paired_intervals_match_reference_values() {
        let a = [0.1, 0.2, 0.3, 0.4, 0.25];
        let b = [0.12, 0.15, 0.35, 0.30, 0.2];
        let d = paired_mean_difference(&a, &b);
        close(d.value, 0.026, 1e-12);
        close(d.ci95[0], -0.048_809_611_872_408_14, 1e-10);
        close(d.ci95[1], 0.10080961187240817, 1e-10);
        let r = paired_ratio_of_means(&a, &b);
        close(r.value, 1.1160714285714286, 1e-12);
        close(r.ci95[0], 0.772_219_809_109_941_6, 1e-10);
        close(r.ci95[1], 1.4599230480329157, 1e-10);
        // Equal samples: a zero-width interval at 0 (difference) and 1 (ratio).
        let e = paired_mean_difference(&a, &a);
        assert_eq!((e.value, e.ci95), (0.0, [0.0, 0.0]));
        assert_eq!(paired_ratio_of_means(&a, &a).value, 1.0);
        // One pair: a value, no interval.
        let one = paired_mean_difference(&[0.3], &[0.1]);
        assert!((one.value - 0.2).abs() < 1e-15 && one.ci95[0].is_nan());
    }
    #[test]
    fn the_poisson_interval_matches_reference_values() {
        // Garwood's exact 95 % limits: closed forms for k = 0 and 1 (-ln 0.025, -ln 0.975, and
        // the root of e^-mu (1 + mu) = 0.025), the published chi-square table values for 10.
        for (k, lo, hi, tol) in [
            (0u64, 0.0, 3.688_879_454_113_936, 1e-9),
            (1, 0.025_317_807_984_289_9, 5.571_643_390_938_9, 1e-9),
            (10, 4.7954, 18.3904, 1e-4),
        ] {
            let [l, h] = poisson_interval(k, 0.05);
            assert!((l - lo).abs() < tol, "k {k}: lo {l} vs {lo}");
            assert!((h - hi).abs() < tol, "k {k}: hi {h} vs {hi}");
        }
        // e^-2 (1 + 2 + 2 + 4/3)
        assert!((poisson_cdf(3, 2.0) - 19.0 / 3.0 * (-2.0f64).exp()).abs() < 1e-12);
    }
}
