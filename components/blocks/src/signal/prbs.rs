//! Pseudo-random binary sequence (`Prbs`): a maximum-length LFSR sequence, sampled at `Ts`.
//!
//! A Fibonacci linear feedback shift register of `n` bits `r_{n−1} … r_0` (an integer
//! `reg`, bit `i` = `r_i`) with the feedback taps `t_1 = n > t_2 > … ` of [`TAPS`]:
//!
//! ```text
//! bit_j      = r_{n−1}                                    (the register's top bit)
//! feedback   = r_{t_1 − 1} ⊕ r_{t_2 − 1} ⊕ …               (XOR of the tapped bits)
//! reg_{j+1}  = ((reg_j << 1) | feedback) mod 2^n           (shift toward the top)
//! y(t_k)     = offset + amplitude · (2·bit_{⌊k / bit_samples⌋} − 1)   t_k = t0 + k·Ts
//! ```
//!
//! - The feedback polynomial `1 + x^{t_2} + … + x^n` is primitive for every `n` in
//!   [`N_MIN`]`..=`[`N_MAX`], so from any non-zero register the sequence has the maximal period
//!   `2^n − 1` bits: `(2^n − 1)·bit_samples` samples. In one period there are `2^{n−1}` ones
//!   (`y = offset + amplitude`) and `2^{n−1} − 1` zeros (`y = offset − amplitude`), so the
//!   mean is `offset + amplitude/(2^n − 1)`, and the periodic autocorrelation of `2·bit − 1`
//!   is two-valued: `2^n − 1` at lag 0, `−1` at every other lag (a flat spectrum up to about
//!   `1/(2·bit_samples·Ts)`, the reason PRBS is the excitation of identification experiments).
//! - `seed` is the register at `t0` (integer in `[1, min(2^n − 1, 2^31 − 1)]`: zero is the one
//!   state that never leaves itself and is rejected, and the bound `2^31 − 1` keeps the seed an
//!   FMI `Integer`, a 32-bit signed number, so for `n = 32` it sets the low 31 bits): the first `n` bits of the sequence are the seed's
//!   binary digits from bit `n − 1` down to bit 0, e.g. `n = 4`, `seed = 0b1011` starts
//!   `1, 0, 1, 1`. Different seeds of one `n` give shifts of one and the same sequence.
//! - Bit time: each bit is held for `bit_samples` samples (integer ≥ 1), the register shifts
//!   at the samples `k = bit_samples, 2·bit_samples, …`. The state is the register and the
//!   number of samples the current bit has been held (`0 .. bit_samples − 1`).
//!
//! Table of taps: P. Alfke, "Efficient Shift Registers, LFSR Counters, and Long Pseudo-Random
//! Sequence Generators", Xilinx application note XAPP 052 (1996), Table 3 ("taps for maximum-length
//! LFSR counters", `n = 3 … 168`); `n = 2` is `x² + x + 1`, the only primitive polynomial of
//! degree 2. The tests prove each entry primitive independently of the table (`x^{2^n−1} ≡ 1` and
//! `x^{(2^n−1)/q} ≢ 1 mod p(x)` for every prime `q | 2^n − 1`) and check period, balance and
//! autocorrelation of the sequences the block outputs.
//!
//! Semantics (sampled block, `.sampled()`, `do_step` requires `h = Ts`): `initialize(t0)` loads
//! the seed and writes `y(t0)`; `do_step(t, Ts)` advances one sample and writes `y(t + Ts)`;
//! `evaluate` writes `y` of the current sample (state only, no inputs). `n`, `bit_samples`,
//! `seed`, `Ts` are fixed; `amplitude` and `offset` are tunable (a retune rescales the output
//! from the current sample on; the sequence goes on).
//!
//! The arithmetic is [`PrbsParams`] / [`PrbsState`]: integer operations only, no allocation.
//!
//! Variables: `n` register length (1, integer in `[2, 32]`), `bit_samples` (1, integer ≥ 1),
//! `Ts` sample time (s), `amplitude`, `offset` (unit of what it drives), `seed` (1); output `y`
//! (discrete).

use std::sync::LazyLock;
use torsion_core::{check_sample_step, restore_into, Block, BlockError, BlockSpec, VarSpec};

/// Smallest register length with a table entry.
pub const N_MIN: u32 = 2;
/// Largest register length with a table entry.
pub const N_MAX: u32 = 32;
/// Largest seed: `2^31 − 1`, the largest FMI `Integer` (32-bit signed).
pub const SEED_MAX: u64 = i32::MAX as u64;

/// Feedback taps of the maximum-length register of length `n` at `TAPS[n − N_MIN]`: bit numbers
/// `1 ..= n` (bit `t` is `r_{t−1}`), the first one `n`. XAPP 052 Table 3 (module documentation);
/// `n = 2` is `x² + x + 1`.
pub const TAPS: [&[u32]; (N_MAX - N_MIN + 1) as usize] = [
    &[2, 1],
    &[3, 2],
    &[4, 3],
    &[5, 3],
    &[6, 5],
    &[7, 6],
    &[8, 6, 5, 4],
    &[9, 5],
    &[10, 7],
    &[11, 9],
    &[12, 6, 4, 1],
    &[13, 4, 3, 1],
    &[14, 5, 3, 1],
    &[15, 14],
    &[16, 15, 13, 4],
    &[17, 14],
    &[18, 11],
    &[19, 6, 2, 1],
    &[20, 17],
    &[21, 19],
    &[22, 21],
    &[23, 18],
    &[24, 23, 22, 17],
    &[25, 22],
    &[26, 6, 2, 1],
    &[27, 5, 2, 1],
    &[28, 25],
    &[29, 27],
    &[30, 6, 4, 1],
    &[31, 28],
    &[32, 22, 2, 1],
];

/// The taps of length `n` as a mask of register bits (`t` → bit `t − 1`); `None` outside the table.
pub fn tap_mask(n: u32) -> Option<u64> {
    let taps = TAPS.get(n.checked_sub(N_MIN)? as usize)?;
    Some(taps.iter().fold(0u64, |m, &t| m | 1u64 << (t - 1)))
}

/// The register-length dependent data of a sequence: length, taps, bit time, output levels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrbsParams {
    /// Register length `n` (bits).
    pub n: u32,
    /// Tap mask ([`tap_mask`]).
    pub taps: u64,
    /// Samples per bit (≥ 1).
    pub bit_samples: u64,
    /// Output is `offset ± amplitude`.
    pub amplitude: f64,
    /// Output mean level (without the `amplitude/(2^n − 1)` of the extra one).
    pub offset: f64,
}

/// The state of a sequence: the register and how long its current bit has been held.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PrbsState {
    /// The register, in `[1, 2^n − 1]`.
    pub reg: u64,
    /// Samples the current bit has been output so far, minus one (`0 .. bit_samples − 1`).
    pub held: u64,
}

impl PrbsParams {
    /// `2^n − 1`: the largest register value and the period in bits.
    pub fn period_bits(&self) -> u64 {
        (1u64 << self.n) - 1
    }
    /// The state at `t0` for a register `seed` (caller checks `1 ≤ seed ≤ 2^n − 1`).
    pub fn start(&self, seed: u64) -> PrbsState {
        PrbsState { reg: seed, held: 0 }
    }
    /// The current bit: the register's top bit.
    #[inline]
    pub fn bit(&self, s: &PrbsState) -> bool {
        (s.reg >> (self.n - 1)) & 1 == 1
    }
    /// The output of the current sample, `offset ± amplitude`.
    #[inline]
    pub fn output(&self, s: &PrbsState) -> f64 {
        if self.bit(s) {
            self.offset + self.amplitude
        } else {
            self.offset - self.amplitude
        }
    }
    /// One register shift: the XOR of the tapped bits enters at the bottom.
    #[inline]
    pub fn shift(&self, reg: u64) -> u64 {
        let feedback = (reg & self.taps).count_ones() as u64 & 1;
        ((reg << 1) | feedback) & self.period_bits()
    }
    /// Advance one sample: the register shifts after `bit_samples` samples of a bit.
    #[inline]
    pub fn step(&self, s: &mut PrbsState) {
        s.held += 1;
        if s.held >= self.bit_samples {
            s.held = 0;
            s.reg = self.shift(s.reg);
        }
    }
}

/// Maximum-length PRBS source sampled at `Ts`.
#[derive(Debug, Clone)]
pub struct Prbs {
    ts: f64,
    seed: u64,
    p: PrbsParams,
    s: PrbsState,
}

impl Default for Prbs {
    fn default() -> Self {
        Self::new()
    }
}

impl Prbs {
    value_refs! {
        /// Parameter `n` (integer in `[2, 32]`): register length; period `2^n − 1` bits.
        N = 0 => "n",
        /// Parameter `bit_samples` (integer ≥ 1): samples per bit; the bit time is `bit_samples·Ts`.
        BIT_SAMPLES = 1 => "bit_samples",
        /// Parameter `Ts`: sample time (s, > 0).
        TS = 2 => "Ts",
        /// Parameter `amplitude` (tunable): the output is `offset ± amplitude`.
        AMPLITUDE = 3 => "amplitude",
        /// Parameter `offset` (tunable): level the output switches about.
        OFFSET = 4 => "offset",
        /// Parameter `seed` (integer in `[1, min(2^n − 1, 2^31 − 1)]`): the register at `t0`.
        SEED = 5 => "seed",
        /// Output `y` (discrete): `offset + amplitude` for a one, `offset − amplitude` for a zero.
        Y = 6 => "y",
    }

    /// `n = 10` (period 1023 bits), one sample per bit, `Ts = 1 ms`, `±1`, `seed = 1`.
    pub fn new() -> Self {
        let p = PrbsParams { n: 10, taps: tap_mask(10).unwrap(), bit_samples: 1, amplitude: 1.0, offset: 0.0 };
        Prbs { ts: 1e-3, seed: 1, p, s: p.start(1) }
    }

    /// The sequence's parameters (after `configure`).
    pub fn params(&self) -> &PrbsParams {
        &self.p
    }
}

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Prbs",
        "maximum-length PRBS (LFSR of n bits), each bit held bit_samples samples of Ts, y = offset +- amplitude",
        vec![
            VarSpec::param("n", "1", 10.0)
                .integer()
                .range(N_MIN as f64, N_MAX as f64)
                .describe("register length; period 2^n - 1 bits"),
            VarSpec::param("bit_samples", "1", 1.0)
                .integer()
                .range(1.0, 1e9)
                .describe("samples per bit (bit time bit_samples Ts)"),
            VarSpec::param("Ts", "s", 1e-3).positive().describe("sample time"),
            VarSpec::tunable("amplitude", "", 1.0).describe("output is offset +- amplitude"),
            VarSpec::tunable("offset", "", 0.0).describe("level the output switches about"),
            VarSpec::param("seed", "1", 1.0)
                .integer()
                .range(1.0, SEED_MAX as f64)
                .describe("register at t0, integer in [1, min(2^n - 1, 2^31 - 1)]"),
            VarSpec::output("y", "").discrete().describe("offset + amplitude for a one, offset - amplitude for a zero"),
        ],
    )
    .sampled()
});

impl Block for Prbs {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        let n = v[Self::N] as u32;
        let taps = tap_mask(n)
            .ok_or_else(|| BlockError::out_of_range("n", v[Self::N], format!("integer in [{N_MIN}, {N_MAX}]")))?;
        let p = PrbsParams {
            n,
            taps,
            bit_samples: v[Self::BIT_SAMPLES] as u64,
            amplitude: v[Self::AMPLITUDE],
            offset: v[Self::OFFSET],
        };
        let seed = v[Self::SEED];
        let max = p.period_bits().min(SEED_MAX);
        if !(1.0..=max as f64).contains(&seed) {
            return Err(BlockError::out_of_range(
                "seed",
                seed,
                format!("integer in [1, {max}] (a non-zero state of the n = {n} bit register)"),
            ));
        }
        self.ts = v[Self::TS];
        self.seed = seed as u64;
        self.p = p;
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.s = self.p.start(self.seed);
        v[Self::Y] = self.p.output(&self.s);
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[Self::Y] = self.p.output(&self.s);
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        check_sample_step(h, self.ts)?;
        self.p.step(&mut self.s);
        v[Self::Y] = self.p.output(&self.s);
        Ok(())
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.ts)
    }
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.push(self.s.reg as f64);
        out.push(self.s.held as f64);
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        let mut x = [0.0; 2];
        restore_into(&mut x, s)?;
        let (reg, held) = (x[0], x[1]);
        let max = self.p.period_bits() as f64;
        if !((1.0..=max).contains(&reg) && reg.fract() == 0.0) {
            return Err(BlockError::out_of_range("state: register", reg, format!("integer in [1, {max}]")));
        }
        if !((0.0..self.p.bit_samples as f64).contains(&held) && held.fract() == 0.0) {
            let allowed = format!("integer in [0, {}]", self.p.bit_samples - 1);
            return Err(BlockError::out_of_range("state: samples held", held, allowed));
        }
        self.s = PrbsState { reg: reg as u64, held: held as u64 };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use torsion_core::Instance;

    /// `a·b mod p` over GF(2), polynomials as bit masks, `p` of degree `n ≤ 32`.
    fn mul_mod(mut a: u64, mut b: u64, p: u64, n: u32) -> u64 {
        let mut r = 0;
        while b != 0 {
            if b & 1 == 1 {
                r ^= a;
            }
            b >>= 1;
            a <<= 1;
            if (a >> n) & 1 == 1 {
                a ^= p;
            }
        }
        r
    }

    /// `x^e mod p` over GF(2).
    fn x_pow_mod(mut e: u64, p: u64, n: u32) -> u64 {
        let (mut r, mut x) = (1u64, 2u64);
        while e != 0 {
            if e & 1 == 1 {
                r = mul_mod(r, x, p, n);
            }
            x = mul_mod(x, x, p, n);
            e >>= 1;
        }
        r
    }

    /// The distinct prime factors of `m` by trial division.
    #[allow(clippy::manual_is_multiple_of)] // u64::is_multiple_of needs Rust 1.87 (workspace: 1.85)
    fn prime_factors(mut m: u64) -> Vec<u64> {
        let mut f = Vec::new();
        let mut d = 2;
        while d * d <= m {
            if m % d == 0 {
                f.push(d);
                while m % d == 0 {
                    m /= d;
                }
            }
            d += 1;
        }
        if m > 1 {
            f.push(m);
        }
        f
    }

    /// Algebraic proof, independent of any simulation: the polynomial `1 + Σ x^{t_i}` of every
    /// table entry is primitive over GF(2) — the order of `x` modulo it is exactly `2^n − 1`
    /// (`x^{2^n−1} = 1`, `x^{(2^n−1)/q} ≠ 1` for each prime `q`), which is the condition for an
    /// LFSR with these taps to have the maximal period (and so does its reciprocal polynomial,
    /// whichever of the two the shift direction realizes).
    #[test]
    fn prbs_every_tap_set_of_the_table_is_a_primitive_polynomial() {
        assert_eq!(TAPS.len(), (N_MAX - N_MIN + 1) as usize);
        for n in N_MIN..=N_MAX {
            let taps = TAPS[(n - N_MIN) as usize];
            assert_eq!(taps[0], n, "n = {n}: the first tap is the register length");
            assert!(taps.windows(2).all(|w| w[0] > w[1]) && taps.iter().all(|&t| t >= 1), "n = {n}: {taps:?}");
            let p = taps.iter().fold(1u64, |m, &t| m | 1 << t);
            let order = (1u64 << n) - 1;
            assert_eq!(x_pow_mod(order, p, n), 1, "n = {n}: x^(2^n - 1) = 1 mod p");
            for q in prime_factors(order) {
                assert_ne!(x_pow_mod(order / q, p, n), 1, "n = {n}: x^((2^n - 1)/{q}) = 1, p is not primitive");
            }
        }
        // the test can fail: x^4 + x^2 + 1 = (x^2 + x + 1)^2 is not primitive (order 6)
        assert_ne!(x_pow_mod(3, 0b10101, 4), 1);
        assert_eq!(x_pow_mod(6, 0b10101, 4), 1, "x^6 = 1: order 6 < 15");
    }

    fn params(n: u32) -> PrbsParams {
        PrbsParams { n, taps: tap_mask(n).unwrap(), bit_samples: 1, amplitude: 1.0, offset: 0.0 }
    }

    /// Run a whole period of the block's own arithmetic from seed 1: the register comes back to the
    /// seed after exactly `2^n − 1` shifts and not before (every non-zero state is visited once),
    /// with `2^{n−1}` ones and `2^{n−1} − 1` zeros. `n ≤ n_max` (the longest period for the default
    /// test run is `2^24 − 1`; `cargo test -p torsion-blocks --lib -- --ignored prbs` runs all n, ~30 s of CPU).
    fn check_periods(n_max: u32) {
        for n in N_MIN..=n_max {
            let p = params(n);
            let mut s = p.start(1);
            let (mut len, mut ones) = (0u64, 0u64);
            loop {
                ones += p.bit(&s) as u64;
                p.step(&mut s);
                len += 1;
                if s.reg == 1 || len > p.period_bits() {
                    break;
                }
            }
            assert_eq!(len, p.period_bits(), "n = {n}: period");
            assert_eq!(ones, 1 << (n - 1), "n = {n}: ones in a period");
            assert_eq!(len - ones, (1 << (n - 1)) - 1, "n = {n}: zeros in a period");
        }
    }

    #[test]
    fn prbs_period_is_2_pow_n_minus_1_with_balanced_ones_and_zeros() {
        check_periods(24);
    }

    #[test]
    #[ignore = "2^33 register shifts, about 30 s of CPU: cargo test -p torsion-blocks --lib -- --ignored prbs"]
    fn prbs_period_and_balance_for_every_n_up_to_32() {
        check_periods(N_MAX);
    }

    /// The periodic autocorrelation of `±1 = 2·bit − 1` over one period is `2^n − 1` at lag 0 and
    /// exactly −1 at every other lag `1 ..= 2^n − 2` (all lags, bit-packed: agreements minus
    /// disagreements), for every `n ≤ 16`; for larger `n` the primitive test above implies it.
    #[test]
    fn prbs_autocorrelation_is_two_valued_at_every_lag() {
        for n in N_MIN..=16 {
            let p = params(n);
            let len = p.period_bits() as usize;
            let mut s = p.start(1);
            // two periods packed in u64 words, so that a lag is a shifted window
            let mut bits = vec![0u64; (2 * len).div_ceil(64) + 1];
            for k in 0..2 * len {
                if p.bit(&s) {
                    bits[k / 64] |= 1 << (k % 64);
                }
                p.step(&mut s);
            }
            let word = |start: usize, w: usize| {
                let (i, o) = ((start + 64 * w) / 64, (start + 64 * w) % 64);
                if o == 0 {
                    bits[i]
                } else {
                    (bits[i] >> o) | (bits[i + 1] << (64 - o))
                }
            };
            for lag in 0..len {
                let mut disagree = 0u32;
                for w in 0..len.div_ceil(64) {
                    let valid = if 64 * (w + 1) <= len { u64::MAX } else { (1u64 << (len - 64 * w)) - 1 };
                    disagree += ((word(0, w) ^ word(lag, w)) & valid).count_ones();
                }
                let r = len as i64 - 2 * disagree as i64;
                assert_eq!(r, if lag == 0 { len as i64 } else { -1 }, "n = {n}, lag {lag}");
            }
        }
    }

    fn inst(n: f64, bit_samples: f64, seed: f64) -> Instance {
        let mut i = Instance::new("prbs", Box::new(Prbs::new()));
        i.set("n", n).unwrap();
        i.set("bit_samples", bit_samples).unwrap();
        i.set("seed", seed).unwrap();
        i.set("amplitude", 0.5).unwrap();
        i.set("offset", 2.0).unwrap();
        i
    }

    fn run(mut i: Instance, samples: usize) -> Vec<f64> {
        i.initialize(0.0).unwrap();
        let mut y = vec![i.get("y").unwrap()];
        for _ in 1..samples {
            i.step(1e-3).unwrap();
            y.push(i.get("y").unwrap());
        }
        y
    }

    /// Through the instance: levels `offset ± amplitude`, the seed's digits first, each bit held
    /// `bit_samples` samples, the smallest period `(2^n − 1)·bit_samples` samples.
    #[test]
    fn prbs_block_holds_each_bit_and_repeats_after_the_period() {
        let one = run(inst(5.0, 1.0, 0b10110 as f64), 31 * 2);
        assert_eq!(&one[..5], &[2.5, 1.5, 2.5, 2.5, 1.5], "the seed's digits 1 0 1 1 0, top bit first");
        assert!(one.iter().all(|&y| y == 2.5 || y == 1.5));
        assert_eq!(one[..31], one[31..], "period 31");
        for m in [2usize, 3, 7] {
            let y = run(inst(5.0, m as f64, 0b10110 as f64), 31 * m * 2 + 5);
            for (k, yk) in y.iter().enumerate() {
                assert_eq!(*yk, one[(k / m) % 31], "bit_samples = {m}, sample {k}");
            }
            // the smallest period in samples is 31 m: no shorter shift reproduces the sequence
            let period = (1..=31 * m).find(|&d| (0..31 * m).all(|k| y[k] == y[k + d])).unwrap();
            assert_eq!(period, 31 * m, "bit_samples = {m}");
        }
        // seeds of one n give shifts of one sequence
        let other = run(inst(5.0, 1.0, 3.0), 31);
        let shift = (0..31).find(|&d| (0..31).all(|k| other[k] == one[(k + d) % 31]));
        assert!(shift.is_some(), "seed 3 runs the same sequence, shifted");
    }

    #[test]
    fn prbs_bad_parameters_name_block_variable_value_and_range() {
        let mut i = Instance::new("exc", Box::new(Prbs::new()));
        let e = i.set("seed", 0.0).unwrap_err().to_string();
        assert!(
            e.contains("'exc' (Prbs)") && e.contains("seed = 0") && e.contains("integer in [1, 2147483647]"),
            "{e}"
        );
        i.set("n", 4.0).unwrap();
        i.set("seed", 16.0).unwrap();
        let e = i.initialize(0.0).unwrap_err().to_string();
        assert!(e.contains("(Prbs)") && e.contains("seed = 16") && e.contains("integer in [1, 15]"), "{e}");
        assert!(e.contains("n = 4 bit register"), "{e}");
        for (var, x, range) in [
            ("n", 1.0, "integer in [2, 32]"),
            ("n", 33.0, "integer in [2, 32]"),
            ("n", 7.5, "integer in [2, 32]"),
            ("bit_samples", 0.0, "integer in [1, 1000000000]"),
            ("Ts", 0.0, "(0, inf)"),
            ("amplitude", f64::NAN, "finite real"),
        ] {
            let e = Instance::new("exc", Box::new(Prbs::new())).set(var, x).unwrap_err().to_string();
            assert!(e.contains("(Prbs)") && e.contains(&format!("{var} = ")) && e.contains(range), "{e}");
        }
        // a sampled block: the step must be Ts
        let mut i = Instance::new("exc", Box::new(Prbs::new()));
        i.initialize(0.0).unwrap();
        let e = i.step(2e-3).unwrap_err().to_string();
        assert!(e.contains("(Prbs)") && e.contains("sample time 0.001"), "{e}");
    }

    #[test]
    fn prbs_snapshot_continues_identically_and_retune_rescales() {
        let mut a = inst(7.0, 3.0, 77.0);
        a.initialize(0.0).unwrap();
        for _ in 0..50 {
            a.step(1e-3).unwrap();
        }
        let snap = a.snapshot().unwrap();
        let mut b = inst(7.0, 3.0, 77.0);
        b.restore(&snap).unwrap();
        for k in 0..400 {
            a.step(1e-3).unwrap();
            b.step(1e-3).unwrap();
            assert_eq!(a.get("y").unwrap(), b.get("y").unwrap(), "step {k}");
        }
        // a retune of the levels keeps the sequence
        let bit = a.get("y").unwrap() > 2.0;
        a.set("amplitude", 3.0).unwrap();
        assert_eq!(a.get("y").unwrap(), if bit { 5.0 } else { -1.0 });
        // a state that does not fit the register is refused
        let mut st = Vec::new();
        Prbs::new().state(&mut st).unwrap();
        let mut c = Prbs::new();
        let v = SPEC.start_values();
        c.configure(&v).unwrap();
        assert!(c.set_state(&[0.0, 0.0]).is_err(), "register 0");
        assert!(c.set_state(&[1024.0, 0.0]).is_err(), "register beyond 2^10 - 1");
        assert!(c.set_state(&[5.0, 1.0]).is_err(), "held 1 with bit_samples 1");
        assert!(c.set_state(&st).is_ok());
    }
}
