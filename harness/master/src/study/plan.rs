//! [`Plan`]: the rows of a study — a grid (full factorial or zipped) or Monte Carlo draws.

use super::{Dist, SplitMix64};
use std::fmt::Write as _;

/// Which rows a study has.
#[derive(Debug, Clone, PartialEq)]
pub enum Plan {
    /// Paths with their values: full factorial, or paired (`zip`).
    Grid {
        /// Parameter paths `instance.variable`, the last varying fastest.
        paths: Vec<String>,
        /// The values of each path, finite and non-empty.
        values: Vec<Vec<f64>>,
        /// Pair the i-th values of every path (all arrays one length) instead of the full factorial.
        zip: bool,
    },
    /// `n` samples of the distributions of `paths`, seeded.
    MonteCarlo {
        /// Parameter paths `instance.variable`, drawn in this order.
        paths: Vec<String>,
        /// One distribution per path.
        dists: Vec<Dist>,
        /// Number of rows, in `[1, MAX_RUNS]`.
        n: usize,
        /// Seed of the generator ([`DEFAULT_SEED`] unless given).
        seed: u64,
    },
}

impl Plan {
    pub(super) fn paths(&self) -> &[String] {
        match self {
            Plan::Grid { paths, .. } | Plan::MonteCarlo { paths, .. } => paths,
        }
    }
    pub(super) fn len(&self) -> usize {
        match self {
            Plan::Grid { values, zip: true, .. } => values.first().map_or(0, Vec::len),
            Plan::Grid { values, .. } => values.iter().map(Vec::len).product(),
            Plan::MonteCarlo { n, .. } => *n,
        }
    }
    /// The parameter values of row `i`.
    pub fn row(&self, i: usize) -> Vec<f64> {
        match self {
            Plan::Grid { values, zip: true, .. } => values.iter().map(|v| v[i]).collect(),
            Plan::Grid { values, .. } => {
                let mut r = i;
                let mut out = vec![0.0; values.len()];
                for (j, v) in values.iter().enumerate().rev() {
                    out[j] = v[r % v.len()];
                    r /= v.len();
                }
                out
            }
            Plan::MonteCarlo { dists, seed, .. } => {
                let mut g = SplitMix64::for_row(*seed, i as u64);
                dists.iter().map(|d| d.sample(&mut g)).collect()
            }
        }
    }
    pub(super) fn text(&self) -> String {
        let mut b = ryu::Buffer::new();
        match self {
            Plan::Grid { paths, values, zip } => {
                let mut s = format!("grid zip={zip}");
                for (p, v) in paths.iter().zip(values) {
                    let _ = write!(s, ";{p}=");
                    for x in v {
                        let _ = write!(s, "{},", b.format(*x));
                    }
                }
                s
            }
            Plan::MonteCarlo { paths, dists, n, seed } => {
                let mut s = format!("mc n={n} seed={seed}");
                for (p, d) in paths.iter().zip(dists) {
                    let _ = write!(s, ";{p}~{}", d.text());
                }
                s
            }
        }
    }
}
