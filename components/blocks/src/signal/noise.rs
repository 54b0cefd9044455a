//! Gaussian noise (`Noise`): seeded, white, held per sample `Ts`.
//!
//! ```text
//! y(t_k) = mean + sd · z_k          t_k = t0 + k·Ts,  z_k ~ N(0, 1) independent
//! z_k    = sqrt(−2 ln u1) · cos(2π u2)                 (Box–Muller, cosine branch)
//! u1     = (⌊x_{2k} / 2^11⌋ + 1) · 2^−53 ∈ (0, 1]
//! u2     =  ⌊x_{2k+1} / 2^11⌋    · 2^−53 ∈ [0, 1)
//! x_i    = SplitMix64(start + (i + 1)·γ),  start = SplitMix64(seed + γ),  γ = 0x9E3779B97F4A7C15
//! SplitMix64(z): z ← (z ⊕ z≫30)·0xBF58476D1CE4E5B9; z ← (z ⊕ z≫27)·0x94D049BB133111EB; z ⊕ z≫31
//! ```
//!
//! (all integer arithmetic mod 2^64). `x_i` is the `i`-th output of the SplitMix64 generator
//! (G. Steele, D. Lea, C. Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014;
//! also `rand_xoshiro::SplitMix64`, with which rand seeds its xoshiro generators) started from
//! `start`, itself the first output of SplitMix64 from `seed`, so that neighbouring seeds start
//! at unrelated points of the 2^64 cycle.
//!
//! Why this small generator rather than a stateful one from a crate (e.g. xoshiro256++ with
//! `rand_distr`'s ziggurat): sample `k` is a pure function of `(seed, k)` — **counter-based** —
//! so the block's state is the one integer `k` (exact in an `f64` snapshot and an FMU state,
//! restored in O(1)); every sample takes exactly two 64-bit draws (a rejection method such as
//! the ziggurat takes a variable number, which would tie sample `k` to all draws before it);
//! and the code is six integer lines and three `libm` calls, which the no_std kernels take as
//! they are. The stream is checked bit for bit against `rand_xoshiro::SplitMix64` in the tests.
//!
//! Reproducibility: the same `seed` gives the same sequence in every run, instance, FMU and
//! master; on every platform too, because `ln`, `cos` and `sqrt` come from the pure-Rust `libm`
//! crate (no platform math library; `sqrt` is IEEE-exact anyway). Tails: `|z| ≤ sqrt(−2 ln 2^−53)
//! = 8.57`, a truncation with probability below 1e-16.
//!
//! Semantics (sampled block, `.sampled()`, `do_step` requires `h = Ts`): `initialize(t0)` sets
//! `k = 0` and writes `y(t0)`; `do_step(t, Ts)` sets `k ← k + 1` and writes `y(t + Ts)`; in a
//! system whose base step is a fraction of `Ts` the master holds `y` between samples (a
//! zero-order hold: the noise is white in discrete time, band-limited by the hold). `seed`
//! and `Ts` are fixed; `mean` and `sd` tunable (a retune rescales the same `z_k`).
//!
//! The arithmetic is [`NoiseParams`] (pure functions of `(seed, k)`, no allocation).
//!
//! Variables: `Ts` sample time (s), `mean`, `sd` (standard deviation, ≥ 0; unit of what it
//! drives), `seed` (integer in `[0, 2^31 − 1]`, an FMI `Integer`); output `y` (discrete).

use std::f64::consts::TAU;
use std::sync::LazyLock;
use torsion_core::{check_sample_step, restore_into, Block, BlockError, BlockSpec, VarSpec};

/// SplitMix64's increment `γ` (the odd integer nearest `2^64/φ`).
pub const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;
/// Largest seed: `2^31 − 1`, the largest FMI `Integer` (32-bit signed).
pub const SEED_MAX: u64 = i32::MAX as u64;
/// Largest sample index kept exactly in an `f64` snapshot (`2^53`).
pub const K_MAX: u64 = 1 << 53;

/// SplitMix64's output function of the state `z` (module documentation).
#[inline]
pub fn splitmix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Seed, level and scale of a noise sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseParams {
    /// The generator's start state, `SplitMix64(seed + γ)`.
    pub start: u64,
    /// Mean of the output.
    pub mean: f64,
    /// Standard deviation of the output (≥ 0).
    pub sd: f64,
}

impl NoiseParams {
    /// The parameters of `seed`.
    pub fn new(seed: u64, mean: f64, sd: f64) -> Self {
        NoiseParams { start: splitmix64(seed.wrapping_add(GAMMA)), mean, sd }
    }
    /// The generator's output `x_i`.
    #[inline]
    pub fn draw(&self, i: u64) -> u64 {
        splitmix64(self.start.wrapping_add(i.wrapping_add(1).wrapping_mul(GAMMA)))
    }
    /// The standard normal `z_k` of sample `k` (Box–Muller of `x_{2k}`, `x_{2k+1}`).
    #[inline]
    pub fn standard_normal(&self, k: u64) -> f64 {
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        let u1 = ((self.draw(2 * k) >> 11) + 1) as f64 * SCALE;
        let u2 = (self.draw(2 * k + 1) >> 11) as f64 * SCALE;
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(TAU * u2)
    }
    /// The output of sample `k`: `mean + sd · z_k`.
    #[inline]
    pub fn output(&self, k: u64) -> f64 {
        self.mean + self.sd * self.standard_normal(k)
    }
}

/// Seeded Gaussian noise sampled at `Ts`.
#[derive(Debug, Clone)]
pub struct Noise {
    ts: f64,
    p: NoiseParams,
    /// The sample index `k` of the current output.
    k: u64,
}

impl Default for Noise {
    fn default() -> Self {
        Self::new()
    }
}

impl Noise {
    value_refs! {
        /// Parameter `Ts`: sample time (s, > 0).
        TS = 0 => "Ts",
        /// Parameter `mean` (tunable): mean of the output.
        MEAN = 1 => "mean",
        /// Parameter `sd` (tunable): standard deviation of the output (≥ 0).
        SD = 2 => "sd",
        /// Parameter `seed` (integer in `[0, 2^31 − 1]`): selects the sequence.
        SEED = 3 => "seed",
        /// Output `y` (discrete): `mean + sd z_k`.
        Y = 4 => "y",
    }

    /// `Ts = 1 ms`, `mean = 0`, `sd = 1`, `seed = 1`.
    pub fn new() -> Self {
        Noise { ts: 1e-3, p: NoiseParams::new(1, 0.0, 1.0), k: 0 }
    }

    /// The sequence's parameters (after `configure`).
    pub fn params(&self) -> &NoiseParams {
        &self.p
    }
}

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Noise",
        "Gaussian white noise y = mean + sd z_k, held per sample Ts, reproducible from seed",
        vec![
            VarSpec::param("Ts", "s", 1e-3).positive().describe("sample time (a new value every Ts)"),
            VarSpec::tunable("mean", "", 0.0).describe("mean of the output"),
            VarSpec::tunable("sd", "", 1.0).non_negative().describe("standard deviation of the output"),
            VarSpec::param("seed", "1", 1.0)
                .integer()
                .range(0.0, SEED_MAX as f64)
                .describe("selects the sequence (same seed, same values)"),
            VarSpec::output("y", "").discrete().describe("mean + sd z_k, z_k standard normal (Box-Muller, SplitMix64)"),
        ],
    )
    .sampled()
});

impl Block for Noise {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.ts = v[Self::TS];
        self.p = NoiseParams::new(v[Self::SEED] as u64, v[Self::MEAN], v[Self::SD]);
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.k = 0;
        v[Self::Y] = self.p.output(0);
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[Self::Y] = self.p.output(self.k);
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        check_sample_step(h, self.ts)?;
        if self.k + 1 >= K_MAX {
            return Err(BlockError::out_of_range("sample index k", (self.k + 1) as f64, "[0, 2^53)"));
        }
        self.k += 1;
        v[Self::Y] = self.p.output(self.k);
        Ok(())
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.ts)
    }
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.push(self.k as f64);
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        let mut x = [0.0];
        restore_into(&mut x, s)?;
        if !((0.0..K_MAX as f64).contains(&x[0]) && x[0].fract() == 0.0) {
            return Err(BlockError::out_of_range("state: sample index k", x[0], "integer in [0, 2^53)"));
        }
        self.k = x[0] as u64;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_xoshiro::rand_core::{Rng, SeedableRng};
    use rand_xoshiro::SplitMix64;
    use torsion_core::Instance;

    /// The generator's draws are SplitMix64's stream exactly: `start` is the first output of
    /// `rand_xoshiro::SplitMix64` seeded with `seed`, and `x_0, x_1, …` the outputs of the one seeded
    /// with `start` (an implementation written independently of this file).
    #[test]
    fn noise_draws_are_the_splitmix64_stream_of_rand_xoshiro() {
        for seed in [0u64, 1, 2, 12345, SEED_MAX] {
            let p = NoiseParams::new(seed, 0.0, 1.0);
            let start = SplitMix64::seed_from_u64(seed).next_u64();
            assert_eq!(p.start, start, "seed {seed}");
            let mut g = SplitMix64::seed_from_u64(start);
            for i in 0..10_000 {
                assert_eq!(p.draw(i), g.next_u64(), "seed {seed}, draw {i}");
            }
        }
    }

    /// The normal draw is Box–Muller's formula: against the same formula with std's (glibc's) `ln`,
    /// `cos`, `sqrt` to a few ulp, for 10 000 samples.
    #[test]
    fn noise_normal_draw_is_box_muller_of_the_two_uniforms() {
        let p = NoiseParams::new(42, 0.0, 1.0);
        let scale = 2f64.powi(-53);
        for k in 0..10_000u64 {
            let u1 = ((p.draw(2 * k) >> 11) + 1) as f64 * scale;
            let u2 = (p.draw(2 * k + 1) >> 11) as f64 * scale;
            let want = (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos();
            let z = p.standard_normal(k);
            assert!((z - want).abs() <= 1e-14 * want.abs().max(1.0), "k = {k}: {z} vs {want}");
        }
    }

    /// Value stability of the sequences (what a recorded seed means): the first samples of seed 7, as
    /// `f64` bits. They were computed by this code; a failure means the generator or `libm` changed
    /// its results, so every recorded noise of a seed changed — a breaking change to document.
    #[test]
    fn noise_values_of_a_seed_are_pinned() {
        let p = NoiseParams::new(7, 0.0, 1.0);
        let got: Vec<u64> = (0..4).map(|k| p.standard_normal(k).to_bits()).collect();
        assert_eq!(got, PINNED_SEED_7, "{:?}", (0..4).map(|k| p.standard_normal(k)).collect::<Vec<_>>());
    }
    const PINNED_SEED_7: [u64; 4] =
        [13825620836405358395, 13829365930701732298, 4603576425543844714, 4599840865778035443];

    /// Standard normal CDF.
    fn phi(x: f64) -> f64 {
        0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
    }

    /// `N = 200 000` samples of each of three seeds through the instance (mean 1.5, sd 0.25), tested
    /// as an i.i.d. N(1.5, 0.25²) sequence. For a true i.i.d. normal sequence each bound below is
    /// exceeded with the probability in brackets, so by the union bound all 78 checks pass with
    /// probability ≥ 98 % (the seeds are fixed: the outcome is deterministic):
    /// - mean: `|m − μ| ≤ 3.89 σ/√N` (1e-4); variance: `|s²/σ² − 1| ≤ 3.89 √(2/(N − 1))` (1e-4);
    /// - normality: Kolmogorov–Smirnov `D ≤ 1.95/√N` (1e-3); Jarque–Bera
    ///   `N/6 (S² + (K − 3)²/4) ≤ 13.82` (χ²₂, 1e-3);
    /// - whiteness: every autocorrelation `|r_j| ≤ 3.89/√N`, `j = 1..=20` (1e-4 each); Ljung–Box
    ///   `Q = N (N + 2) Σ r_j²/(N − j) ≤ 45.31` (χ²₂₀, 1e-3); the cross-correlation of each pair of
    ///   seeds `≤ 3.89/√N` (1e-4).
    #[test]
    fn noise_is_normal_white_with_the_set_mean_and_deviation() {
        let (n, mu, sigma) = (200_000usize, 1.5, 0.25);
        let z4 = 3.89;
        let nf = n as f64;
        let sample = |seed: f64| {
            let mut i = Instance::new("noise", Box::new(Noise::new()));
            i.set("seed", seed).unwrap();
            i.set("mean", mu).unwrap();
            i.set("sd", sigma).unwrap();
            i.initialize(0.0).unwrap();
            let mut y = vec![i.get("y").unwrap()];
            for _ in 1..n {
                i.step(1e-3).unwrap();
                y.push(i.get("y").unwrap());
            }
            y
        };
        let mut series = Vec::new();
        for seed in [1.0, 2.0, 1e9] {
            let y = sample(seed);
            let m = y.iter().sum::<f64>() / nf;
            let d: Vec<f64> = y.iter().map(|x| x - m).collect();
            let s2 = d.iter().map(|x| x * x).sum::<f64>() / (nf - 1.0);
            assert!((m - mu).abs() <= z4 * sigma / nf.sqrt(), "seed {seed}: mean {m}");
            assert!((s2 / (sigma * sigma) - 1.0).abs() <= z4 * (2.0 / (nf - 1.0)).sqrt(), "seed {seed}: var {s2}");
            let m2 = d.iter().map(|x| x * x).sum::<f64>() / nf;
            let skew = d.iter().map(|x| x.powi(3)).sum::<f64>() / nf / m2.powf(1.5);
            let kurt = d.iter().map(|x| x.powi(4)).sum::<f64>() / nf / (m2 * m2);
            let jb = nf / 6.0 * (skew * skew + (kurt - 3.0).powi(2) / 4.0);
            assert!(jb <= 13.82, "seed {seed}: Jarque–Bera {jb} (skewness {skew}, kurtosis {kurt})");
            let mut u: Vec<f64> = y.iter().map(|x| (x - mu) / sigma).collect();
            u.sort_by(f64::total_cmp);
            let ks = u
                .iter()
                .enumerate()
                .map(|(i, &x)| {
                    let f = phi(x);
                    (f - i as f64 / nf).abs().max(((i + 1) as f64 / nf - f).abs())
                })
                .fold(0.0, f64::max);
            assert!(ks <= 1.95 / nf.sqrt(), "seed {seed}: Kolmogorov–Smirnov D = {ks}");
            let c0 = m2 * nf;
            let mut q = 0.0;
            for j in 1..=20 {
                let r = d.iter().zip(&d[j..]).map(|(a, b)| a * b).sum::<f64>() / c0;
                assert!(r.abs() <= z4 / nf.sqrt(), "seed {seed}: r_{j} = {r}");
                q += r * r / (nf - j as f64);
            }
            q *= nf * (nf + 2.0);
            assert!(q <= 45.31, "seed {seed}: Ljung–Box Q(20) = {q}");
            eprintln!(
                "seed {seed}: mean {m:.5}, sd {:.5}, JB {jb:.2}, KS {ks:.5} (bound {:.5}), Q(20) {q:.1}",
                s2.sqrt(),
                1.95 / nf.sqrt()
            );
            series.push(d);
        }
        let cross = |a: &[f64], b: &[f64]| {
            let ab: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
            ab / (a.iter().map(|x| x * x).sum::<f64>() * b.iter().map(|x| x * x).sum::<f64>()).sqrt()
        };
        for (i, j) in [(0, 1), (0, 2), (1, 2)] {
            let r = cross(&series[i], &series[j]);
            assert!(r.abs() <= z4 / nf.sqrt(), "seeds {i}, {j}: cross-correlation {r}");
        }
    }

    /// Same seed: the same values in two instances, after a snapshot/restore, and after a reset; another
    /// seed: other values. A retune of `mean`/`sd` rescales the same `z_k`.
    #[test]
    fn noise_seed_reproduces_the_sequence_and_snapshot_continues() {
        let run = |seed: f64, n: usize| {
            let mut i = Instance::new("noise", Box::new(Noise::new()));
            i.set("seed", seed).unwrap();
            i.set("Ts", 0.01).unwrap();
            i.initialize(0.0).unwrap();
            let mut y = vec![i.get("y").unwrap()];
            for _ in 1..n {
                i.step(0.01).unwrap();
                y.push(i.get("y").unwrap());
            }
            (i, y)
        };
        let (mut a, ya) = run(5.0, 300);
        let (_, yb) = run(5.0, 300);
        assert_eq!(ya, yb, "same seed, same sequence");
        let (_, yc) = run(6.0, 300);
        assert!(ya.iter().zip(&yc).all(|(p, q)| p != q), "seeds 5 and 6 share no value");
        let snap = a.snapshot().unwrap();
        let (mut b, _) = run(5.0, 1);
        b.restore(&snap).unwrap();
        for k in 0..50 {
            a.step(0.01).unwrap();
            b.step(0.01).unwrap();
            assert_eq!(a.get("y").unwrap().to_bits(), b.get("y").unwrap().to_bits(), "step {k}");
        }
        let z = a.get("y").unwrap();
        a.set("sd", 3.0).unwrap();
        a.set("mean", -2.0).unwrap();
        assert_eq!(a.get("y").unwrap(), -2.0 + 3.0 * z);
        a.reset();
        a.set("seed", 5.0).unwrap();
        a.set("Ts", 0.01).unwrap();
        a.initialize(0.0).unwrap();
        assert_eq!(a.get("y").unwrap(), ya[0], "a reset starts the sequence again");
        // sd = 0 is the constant mean
        let mut c = Instance::new("noise", Box::new(Noise::new()));
        c.set("sd", 0.0).unwrap();
        c.set("mean", 4.0).unwrap();
        c.initialize(0.0).unwrap();
        c.step(1e-3).unwrap();
        assert_eq!(c.get("y").unwrap(), 4.0);
    }

    #[test]
    fn noise_bad_parameters_name_block_variable_value_and_range() {
        for (var, x, range) in [
            ("sd", -0.1, "[0, inf)"),
            ("seed", -1.0, "integer in [0, 2147483647]"),
            ("seed", 2147483648.0, "integer in [0, 2147483647]"),
            ("seed", 1.5, "integer in [0, 2147483647]"),
            ("Ts", 0.0, "(0, inf)"),
            ("mean", f64::INFINITY, "finite real"),
        ] {
            let e = Instance::new("n1", Box::new(Noise::new())).set(var, x).unwrap_err().to_string();
            assert!(e.contains("'n1' (Noise)") && e.contains(&format!("{var} = ")) && e.contains(range), "{e}");
        }
        let mut i = Instance::new("n1", Box::new(Noise::new()));
        i.initialize(0.0).unwrap();
        let e = i.step(0.5e-3).unwrap_err().to_string();
        assert!(e.contains("(Noise)") && e.contains("sample time 0.001"), "{e}");
        let mut b = Noise::new();
        assert!(b.set_state(&[-1.0]).is_err() && b.set_state(&[0.5]).is_err() && b.set_state(&[1.0, 2.0]).is_err());
        assert!(b.set_state(&[12.0]).is_ok());
    }
}
