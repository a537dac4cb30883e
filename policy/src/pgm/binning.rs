//! The bins of each PGM variable: a factor's output is a categorical distribution over them,
//! and a parent enters a network as the centre of its bin.

use std::f64::consts::PI;

use hexcpg_env::params::{A_RANGE, B_RANGE, H_RANGE, NUM_PGM_PARAMS};
use serde::{Deserialize, Serialize};

/// Discretisation of one parameter's range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Binning {
    /// Lower end of the range.
    pub lo: f64,
    /// Upper end of the range.
    pub hi: f64,
    /// Number of bins.
    pub bins: usize,
    /// Circular (a phase on `[0, 2 pi)`): bin `j` is centred on `2 pi j / bins`. Otherwise the
    /// range is cut into `bins` equal cells and bin `j` is the centre of cell `j`.
    pub circular: bool,
}

impl Binning {
    /// Equal cells over `range`.
    pub fn linear(range: (f64, f64), bins: usize) -> Binning {
        Binning {
            lo: range.0,
            hi: range.1,
            bins,
            circular: false,
        }
    }

    /// `bins` bins centred on the multiples of `2 pi / bins`.
    pub fn circular(bins: usize) -> Binning {
        Binning {
            lo: 0.0,
            hi: 2.0 * PI,
            bins,
            circular: true,
        }
    }

    /// The bin holding `x` (values outside the range go to the end bins).
    pub fn index(&self, x: f64) -> usize {
        if self.circular {
            let w = 2.0 * PI / self.bins as f64;
            ((x / w).round().rem_euclid(self.bins as f64) as usize) % self.bins
        } else {
            let w = (self.hi - self.lo) / self.bins as f64;
            (((x - self.lo) / w).floor().max(0.0) as usize).min(self.bins - 1)
        }
    }

    /// The value of bin `j` (its centre).
    pub fn centre(&self, j: usize) -> f64 {
        if self.circular {
            2.0 * PI * j as f64 / self.bins as f64
        } else {
            let w = (self.hi - self.lo) / self.bins as f64;
            self.lo + (j as f64 + 0.5) * w
        }
    }

    /// Width of the network input that encodes this variable as a parent (1 or 2).
    pub fn input_width(&self) -> usize {
        if self.circular {
            2
        } else {
            1
        }
    }

    /// Appends the parent encoding of bin `j`: `[-1, 1]` affinely, or `(cos, sin)`.
    pub(super) fn encode(&self, j: usize, out: &mut Vec<f32>) {
        let c = self.centre(j);
        if self.circular {
            out.push(c.cos() as f32);
            out.push(c.sin() as f32);
        } else {
            out.push((2.0 * (c - self.lo) / (self.hi - self.lo) - 1.0) as f32);
        }
    }
}

/// The default binning of each variable (PGM vector order): 14 bins for `a1`, `a2`, 11 for
/// `b`, 9 for `h`, 12 for each phase.
pub fn default_binnings() -> [Binning; NUM_PGM_PARAMS] {
    let k = Binning::circular(12);
    [
        Binning::linear(A_RANGE, 14),
        Binning::linear(A_RANGE, 14),
        Binning::linear(B_RANGE, 11),
        Binning::linear(H_RANGE, 9),
        k,
        k,
        k,
        k,
        k,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_bins_hold_every_gait_phase_as_a_centre() {
        let b = Binning::circular(12);
        for g in [
            hexcpg_env::Gait::Tripod,
            hexcpg_env::Gait::Ripple,
            hexcpg_env::Gait::Wave,
        ] {
            for k in g.k() {
                let j = b.index(k);
                assert!((b.centre(j) - k).abs() < 1e-12, "{k} -> {}", b.centre(j));
            }
        }
        let a = Binning::linear(A_RANGE, 14);
        assert_eq!(a.index(A_RANGE.0), 0);
        assert_eq!(a.index(A_RANGE.1), 13);
        assert_eq!(a.index(a.centre(5)), 5);
        assert_eq!(b.index(2.0 * PI - 1e-9), 0);
    }
}
