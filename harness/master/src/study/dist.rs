//! Distributions of a Monte Carlo study and the seeded generator behind them.
//!
//! The generator is SplitMix64 (Steele, Lea, Flood 2014; the seeding generator of
//! `xoshiro`): state `s += 0x9E3779B97F4A7C15`, output = the `mix64` finalizer of `s`.
//! Row `i` of a study with seed `seed` starts from the state `mix64(seed ^ mix64(i + C))`
//! (`C = 0x632BE59BD9B4E019`), and draws its parameters in the order of the study's
//! paths, so a row's sample depends only on `(seed, i)` — never on the thread that
//! runs it, the other rows or the shard.
//!
//! - uniform `[lo, hi]`: `lo + (hi − lo)·u`, `u = (x >> 11)·2⁻⁵³ ∈ [0, 1)`;
//! - normal `(mean, sd)`: Box–Muller, `z = √(−2 ln u₁)·cos(2π u₂)` with `u₁ ∈ (0, 1]`
//!   (two draws per value, the sine branch discarded);
//! - lognormal `(mu, sigma)`: `exp(mu + sigma·z)` (the parameters of the underlying normal).

use super::errors::shown;
use super::{DistProblem, StudyError};

/// A distribution of one parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dist {
    /// Uniform on `[lo, hi]`.
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end, `≥ lo`.
        hi: f64,
    },
    /// Normal.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation, `≥ 0`.
        sd: f64,
    },
    /// Lognormal: `exp` of a normal.
    LogNormal {
        /// Mean of the underlying normal.
        mu: f64,
        /// Standard deviation of the underlying normal, `≥ 0`.
        sigma: f64,
    },
}

/// Standard deviations from the mean a normal draw can reach: the Box–Muller radius
/// `√(−2 ln u)` with `u ≥ 2⁻⁵³` is at most 8.57.
const MAX_SIGMAS: f64 = 9.0;

impl Dist {
    /// A checked distribution: finite parameters, `lo ≤ hi`, `sd ≥ 0`, `sigma ≥ 0`;
    /// `path` names the parameter in the error.
    pub fn new(kind: &str, a: f64, b: f64, path: &str) -> Result<Dist, StudyError> {
        let bad = |why: DistProblem| Err(StudyError::Dist { path: path.to_string(), why });
        if !(a.is_finite() && b.is_finite()) {
            return bad(DistProblem::NotFinite { kind: shown(kind), a, b });
        }
        match kind {
            "uniform" if a > b => bad(DistProblem::UniformOrder { lo: a, hi: b }),
            "uniform" if !(b - a).is_finite() => bad(DistProblem::UniformWidth { lo: a, hi: b }),
            "uniform" => Ok(Dist::Uniform { lo: a, hi: b }),
            "normal" if b < 0.0 => bad(DistProblem::NegativeSpread { kind: "normal", name: "sd", a, b }),
            "normal" if !(a.abs() + MAX_SIGMAS * b).is_finite() => {
                bad(DistProblem::NormalOverflow { mean: a, sd: b, sigmas: MAX_SIGMAS })
            }
            "lognormal" if (a + MAX_SIGMAS * b).exp().is_infinite() => {
                bad(DistProblem::LogNormalOverflow { mu: a, sigma: b, sigmas: MAX_SIGMAS })
            }
            "normal" => Ok(Dist::Normal { mean: a, sd: b }),
            "lognormal" if b < 0.0 => bad(DistProblem::NegativeSpread { kind: "lognormal", name: "sigma", a, b }),
            "lognormal" => Ok(Dist::LogNormal { mu: a, sigma: b }),
            other => bad(DistProblem::UnknownKind { kind: shown(other) }),
        }
    }

    /// One value drawn from `g`.
    pub fn sample(&self, g: &mut SplitMix64) -> f64 {
        match *self {
            Dist::Uniform { lo, hi } => lo + (hi - lo) * g.unit(),
            Dist::Normal { mean, sd } => mean + sd * g.normal(),
            Dist::LogNormal { mu, sigma } => (mu + sigma * g.normal()).exp(),
        }
    }

    /// Canonical text (for the study fingerprint).
    pub fn text(&self) -> String {
        let mut b = ryu::Buffer::new();
        let mut f = |x: f64| b.format(x).to_string();
        match *self {
            Dist::Uniform { lo, hi } => format!("uniform({},{})", f(lo), f(hi)),
            Dist::Normal { mean, sd } => format!("normal({},{})", f(mean), f(sd)),
            Dist::LogNormal { mu, sigma } => format!("lognormal({},{})", f(mu), f(sigma)),
        }
    }
}

/// The `mix64` finalizer of SplitMix64.
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// SplitMix64 (module doc).
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// The generator of row `i` of a study with `seed` (module doc).
    pub fn for_row(seed: u64, i: u64) -> Self {
        SplitMix64(mix64(seed ^ mix64(i.wrapping_add(0x632B_E59B_D9B4_E019))))
    }
    /// Next output: advance the state by `0x9E3779B97F4A7C15`, then `mix64` it.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix64(self.0)
    }
    /// Uniform in `[0, 1)` (53 bits).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Standard normal (Box–Muller, module doc).
    pub fn normal(&mut self) -> f64 {
        let u1 = ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64);
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_the_reference_sequence() {
        // reference: the C code of Vigna's splitmix64.c with x = 1234567
        let mut g = SplitMix64(1234567);
        let got: Vec<u64> = (0..3).map(|_| g.next_u64()).collect();
        assert_eq!(got, [6457827717110365317, 3203168211198807973, 9817491932198370423]);
    }

    #[test]
    fn samples_have_the_distributions_moments() {
        let n = 200_000u64;
        let moments = |d: Dist| {
            let xs: Vec<f64> = (0..n).map(|i| d.sample(&mut SplitMix64::for_row(7, i))).collect();
            let m = xs.iter().sum::<f64>() / n as f64;
            let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / n as f64;
            (m, v.sqrt(), xs)
        };
        let (m, s, xs) = moments(Dist::Uniform { lo: 2.0, hi: 4.0 });
        assert!((m - 3.0).abs() < 0.01 && (s - 2.0 / 12f64.sqrt()).abs() < 0.01, "{m} {s}");
        assert!(xs.iter().all(|&x| (2.0..4.0).contains(&x)));
        let (m, s, _) = moments(Dist::Normal { mean: -1.0, sd: 0.5 });
        assert!((m + 1.0).abs() < 0.01 && (s - 0.5).abs() < 0.01, "{m} {s}");
        let (m, _, xs) = moments(Dist::LogNormal { mu: 0.1, sigma: 0.2 });
        assert!((m - (0.1f64 + 0.02).exp()).abs() < 0.01, "{m}");
        let mut sorted = xs;
        sorted.sort_by(f64::total_cmp);
        assert!((sorted[n as usize / 2] - 0.1f64.exp()).abs() < 0.01, "median");
    }

    #[test]
    fn bad_parameters_name_the_path_and_the_rule() {
        let e = Dist::new("normal", 1.0, -0.1, "plant.Jl").unwrap_err().to_string();
        assert!(e.contains("plant.Jl") && e.contains("sd >= 0"), "{e}");
        let e = Dist::new("uniform", 2.0, 1.0, "gear.alpha").unwrap_err().to_string();
        assert!(e.contains("gear.alpha") && e.contains("lo <= hi"), "{e}");
        assert!(Dist::new("cauchy", 0.0, 1.0, "x.y").unwrap_err().to_string().contains("unknown distribution"));
        assert!(Dist::new("uniform", 0.0, f64::NAN, "x.y").is_err());
    }
}
