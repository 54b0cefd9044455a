//! Incremental (quadrature) encoder, sampled at `Ts`.
//!
//! At each sample instant `t_k = t0 + k·Ts` the counter value and the speed by
//! difference quotient are
//!
//! ```text
//! counts_k = floor(φ(t_k) · ppr / 2π)                       [1]
//! phi_meas = counts_k · 2π / ppr                            [rad]
//! w        = (counts_k − counts_{k−1}) · 2π / (ppr · Ts)    [rad/s]
//! ```
//!
//! - `ppr` is the number of counts per revolution, counted **×1** (one count per
//!   pulse). The 000 bench's encoders have 8000 pulses/rev (000 Sec. IV); with
//!   `Ts = 1 ms` the speed resolution is `2π/(8000·0.001) = 0.7854 rad/s`, the
//!   "coarse quantization ±0.7854 rad/s" of 000 Sec. IV. For ×4 quadrature
//!   decoding of an `N`-line disc set `ppr = 4N`.
//! - `floor`, not `round`: a counter changes its value when an edge is passed,
//!   so the reading is the number of edges passed since the zero angle; for a
//!   negative angle it is negative and rounded toward −∞ (`φ` just below 0 reads
//!   −1). Hence `phi_meas ≤ φ < phi_meas + 2π/ppr`: a mean bias of half a count
//!   in angle, none in speed.
//! - Round-off at an edge: an argument `φ·ppr/2π` within `1e-9·max(1, |·|)` of
//!   an integer is taken as that integer, so `φ = k·2π/ppr` reads exactly `k`.
//! - Sign convention: `φ` and `w` positive in the common positive direction.
//!
//! Output timing: the structural argument `latch` (`create("Encoder", args)`,
//! `Arg::Num`, 0 or 1, default 0) selects one of two variable tables, because
//! the direct-feedthrough set is part of the (static) spec:
//!
//! ```text
//! latch = 0 (feedthrough):  y(t_k)     = E(counts_k, counts_{k−1})     outputs depend on phi
//! latch = 1 (latched):      y(t_{k+1}) = E(counts_k, counts_{k−1})     outputs depend on state only
//!                           y(t_0)     = E(counts_0, counts_0)          (w = 0)
//! ```
//!
//! with `E` the triple `(counts, phi_meas, w)` of \[1\]. The latched outputs are
//! the feedthrough outputs delayed by exactly one sample `Ts` (the first value
//! is repeated), i.e. a speed measurement whose result is available at the next
//! sample — as in a controller that reads the counter at `t_k` and publishes the
//! speed with the next output update.
//!
//! Stale input (the default, `latch = 0`): a sample is the angle a `do_step`
//! consumes. An `evaluate` that sees exactly (bit for bit) the angle the last
//! `do_step` consumed has no new sample — its input has not been updated since
//! the step, as under Jacobi coupling (torsion's `Coupling::Jacobi`, libcosim's
//! fixed-step algorithm, any FMI master that reads outputs right after `DoStep`)
//! — and outputs the reading of the latest sample, `E(counts_k, counts_{k−1})`.
//! So one definition holds in every master: **the outputs are the reading of the
//! latest sample the encoder has**; in a sequential (Gauss–Seidel) master that
//! is the sample of the current instant (no delay, the loop of 000 Fig. 13), under
//! Jacobi coupling the previous one (one sample late, exactly the latched
//! outputs, the delay Jacobi adds to every feedthrough block). Before the first
//! `do_step` every angle is a new sample. The one case where the rule differs
//! from the plain formula \[1\]: a sequential master that presents, at the next
//! instant, an angle bit-identical to the last one after the count had changed
//! (the shaft moved one count or more in the previous sample period and not by
//! one ulp in this one) reads the previous speed instead of 0.
//! `latch = 1` keeps the one-sample delay in every master.
//!
//! Semantics (sampled block, `.sampled()`, `do_step` requires `h = Ts`):
//! `latch = 0`: all three outputs are direct feedthrough from `phi` and discrete.
//! `evaluate` computes them from the input present at the sample instant and the
//! stored previous count (idempotent); `do_step(t, Ts)` commits the count of
//! `φ(t)` as the previous count for the next sample. `latch = 1`: `do_step(t, Ts)`
//! shifts `counts_{k−1} ← counts_k`, `counts_k ← count(φ(t))`; `evaluate` writes
//! `E(counts_k, counts_{k−1})` from these two stored counts only; `do_step` writes
//! them too (the `Block` contract for outputs that depend on the state only). In both modes
//! `initialize` takes the previous count(s) from the initial input (an initial
//! unknown may depend on inputs), so the first speed reading is 0. The count of
//! the last angle counted is cached (a pure cache keyed by the bits of `φ`): at a
//! sample instant `evaluate` and `do_step` see the same held `φ`, so `count` runs
//! once per sample.
//! Counts are stored as `f64` (exact below 2^53); `get_integer` returns `i32`,
//! which covers ±268 435 revolutions at `ppr = 8000`.
//!
//! Variables: `Ts` sample time (s); `ppr` counts per revolution (1);
//! input `phi` shaft angle (rad, must be connected); outputs `counts` (1),
//! `w` measured speed (rad/s), `phi_meas` measured angle (rad).

use crate::registry::{num_arg, Args};
use std::sync::LazyLock;
use torsion_core::{check_sample_step, restore_into, Block, BlockError, BlockSpec, VarSpec};
use torsion_kernels::{encoder as kernel, StdMath};

/// Incremental encoder with difference-quotient speed.
#[derive(Debug, Clone, Default)]
pub struct Encoder {
    /// `Ts`, `ppr` of the kernel [`torsion_kernels::encoder`], which counts and reads.
    p: kernel::Params,
    /// Feedthrough: `counts_{k−1}`, the count committed at the previous sample
    /// instant. Latched: `counts_k`, the count sampled by the last `do_step`.
    prev: f64,
    /// `counts_{k−1}` of the latched mode; feedthrough: the count committed one `do_step`
    /// before `prev` (the reading of a stale sample, module doc "Output timing").
    prev2: f64,
    /// Feedthrough only: the angle the last `do_step` sampled (`None` before the first step).
    /// An `evaluate` that sees exactly this angle has no new sample (module doc).
    stepped: Option<f64>,
    /// Output timing: `false` feedthrough (`latch = 0`), `true` latched (`latch = 1`).
    latch: bool,
    /// `(φ bits, count(φ))` of the last angle counted: a pure cache of [`Encoder::count`] for the
    /// current `ppr`, not state. At a sample instant `evaluate` and `do_step` see the same held `φ`,
    /// so the count (two libm calls, `round` and `floor`) is computed once per sample; any other
    /// `φ` (e.g. a `do_step` after an input change without `evaluate`) is counted afresh.
    /// Starts as `(bits of 0.0, 0.0)`, a true pair (`count(0) = 0` for every `ppr`).
    cached: (u64, f64),
}

impl Encoder {
    value_refs! {
        /// Parameter `Ts`: sample time (s, > 0).
        TS = 0 => "Ts",
        /// Parameter `ppr` (integer ≥ 1): counts per revolution, counted ×1.
        PPR = 1 => "ppr",
        /// Input `phi`: shaft angle φ (rad); must be connected.
        PHI = 2 => "phi",
        /// Output `counts` (integer, discrete): counter value `floor(φ ppr/2π)`.
        COUNTS = 3 => "counts",
        /// Output `w` (discrete): speed `(counts_k − counts_{k−1}) 2π/(ppr Ts)` (rad/s).
        W = 4 => "w",
        /// Output `phi_meas` (discrete): measured angle `counts 2π/ppr` (rad).
        PHI_MEAS = 5 => "phi_meas",
    }

    /// Feedthrough encoder (`latch = 0`).
    pub fn new() -> Self {
        Encoder {
            p: kernel::Params { ts: 1e-3, ppr: 8000.0 },
            prev: 0.0,
            prev2: 0.0,
            stepped: None,
            latch: false,
            cached: (0, 0.0),
        }
    }

    /// Latched encoder (`latch = 1`): outputs of the previous sample, no feedthrough.
    pub fn latched() -> Self {
        Encoder { latch: true, ..Self::new() }
    }

    /// From structural arguments: `latch` = 0 (default) or 1.
    pub fn from_args(args: &Args) -> Result<Box<dyn Block>, BlockError> {
        match num_arg(args, "latch", 0.0)? {
            0.0 => Ok(Box::new(Self::new())),
            1.0 => Ok(Box::new(Self::latched())),
            x => Err(BlockError::out_of_range("latch", x, "0 (feedthrough) or 1 (latched)")),
        }
    }

    /// Whether the outputs are latched at `do_step` (`latch = 1`).
    pub fn is_latched(&self) -> bool {
        self.latch
    }

    /// Counter value for angle `phi`: `floor(phi·ppr/2π)` with edge snapping.
    pub fn count(phi: f64, ppr: f64) -> f64 {
        kernel::count::<StdMath>(phi, ppr)
    }

    /// [`Encoder::count`] of `phi` for the configured `ppr`, through the cache.
    #[inline]
    fn counted(&mut self, phi: f64) -> f64 {
        if phi.to_bits() != self.cached.0 {
            self.cached = (phi.to_bits(), Self::count(phi, self.p.ppr));
        }
        self.cached.1
    }

    #[inline]
    fn write(&mut self, v: &mut [f64]) {
        let phi = v[Self::PHI];
        let stale = self.stepped.is_some_and(|p| p.to_bits() == phi.to_bits());
        let (c, c1) = if self.latch || stale { (self.prev, self.prev2) } else { (self.counted(phi), self.prev) };
        let r = kernel::reading(&self.p, c, c1);
        v[Self::COUNTS] = r.counts;
        v[Self::PHI_MEAS] = r.phi_meas;
        v[Self::W] = r.w;
    }
}

/// The variable table; `latch` removes the outputs' dependency on `phi`.
fn spec_for(latch: bool) -> BlockSpec {
    let ft: &[usize] = if latch { &[] } else { &[Encoder::PHI] };
    BlockSpec::new(
        "Encoder",
        if latch {
            "incremental encoder sampled at Ts, latched (latch=1): outputs of the previous sample, no feedthrough"
        } else {
            "incremental encoder sampled at Ts: counts, measured angle, difference-quotient speed"
        },
        vec![
            VarSpec::param("Ts", "s", 1e-3).positive().describe("sample time"),
            VarSpec::param("ppr", "1", 8000.0)
                .integer()
                .range(1.0, 1e9)
                .describe("counts per revolution, counted x1 (one count per pulse)"),
            VarSpec::input("phi", "rad", 0.0).no_start().describe("shaft angle"),
            VarSpec::output("counts", "1")
                .integer()
                .discrete()
                .feedthrough(ft)
                .describe("counter value floor(phi ppr / 2 pi)"),
            VarSpec::output("w", "rad/s")
                .discrete()
                .feedthrough(ft)
                .describe("speed (counts_k - counts_{k-1}) 2 pi / (ppr Ts)"),
            VarSpec::output("phi_meas", "rad").discrete().feedthrough(ft).describe("measured angle counts 2 pi / ppr"),
        ],
    )
    .sampled()
}

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| spec_for(false));
static SPEC_LATCHED: LazyLock<BlockSpec> = LazyLock::new(|| spec_for(true));

impl Block for Encoder {
    fn spec(&self) -> &BlockSpec {
        if self.latch {
            &SPEC_LATCHED
        } else {
            &SPEC
        }
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.p = kernel::Params { ts: v[Self::TS], ppr: v[Self::PPR] };
        self.cached = (0, 0.0);
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.prev = self.counted(v[Self::PHI]);
        self.prev2 = self.prev;
        self.stepped = None;
        self.write(v);
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.write(v);
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        check_sample_step(h, self.p.ts)?;
        self.prev2 = self.prev;
        self.prev = self.counted(v[Self::PHI]);
        if !self.latch {
            self.stepped = Some(v[Self::PHI]);
        }
        if self.latch {
            self.write(v);
        }
        Ok(())
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.p.ts)
    }
    fn tolerates_stale_input(&self) -> bool {
        true
    }
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.push(self.prev);
        out.push(self.prev2);
        if !self.latch {
            out.push(if self.stepped.is_some() { 1.0 } else { 0.0 });
            out.push(self.stepped.unwrap_or(0.0));
        }
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        if self.latch {
            let mut x = [0.0; 2];
            restore_into(&mut x, s)?;
            (self.prev, self.prev2) = (x[0], x[1]);
        } else {
            let mut x = [0.0; 4];
            restore_into(&mut x, s)?;
            (self.prev, self.prev2) = (x[0], x[1]);
            self.stepped = (x[2] != 0.0).then_some(x[3]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{PI, TAU};
    use torsion_core::{Error, Instance};

    fn inst() -> Instance {
        Instance::new("enc", Box::new(Encoder::new()))
    }

    #[test]
    fn encoder_counts_for_known_angles_use_floor_also_for_negative_angles() {
        let mut i = inst();
        i.set("phi", 0.0).unwrap();
        i.initialize(0.0).unwrap();
        let q = TAU / 8000.0;
        // (angle, expected count): half a revolution = 4000 counts; mid-count angles floor down,
        // negative angles floor toward -inf.
        let cases = [
            (0.0, 0.0),
            (PI, 4000.0),
            (-PI, -4000.0),
            (12.5 * q, 12.0),
            (12.999 * q, 12.0),
            (-0.5 * q, -1.0),
            (-12.5 * q, -13.0),
            (3.0 * TAU + 0.25 * q, 24000.0),
        ];
        for (phi, c) in cases {
            i.set("phi", phi).unwrap();
            assert_eq!(i.get("counts").unwrap(), c, "phi = {phi}");
            let pm = i.get("phi_meas").unwrap();
            assert!(pm <= phi + 1e-12 && phi < pm + q, "phi_meas = {pm} brackets phi = {phi}");
        }
        // exact edges k 2 pi / ppr read exactly k (snapping against round-off)
        for k in -50..=50 {
            i.set("phi", k as f64 * q).unwrap();
            let mut c = [0i32];
            i.get_integer(&[Encoder::COUNTS as u32], &mut c).unwrap();
            assert_eq!(c[0], k, "edge {k}");
        }
    }

    #[test]
    fn encoder_first_sample_speed_is_zero() {
        let mut i = inst();
        i.set("phi", 1.234).unwrap();
        i.initialize(0.0).unwrap();
        assert_eq!(i.get("w").unwrap(), 0.0);
        assert_eq!(i.get("counts").unwrap(), (1.234 * 8000.0 / TAU).floor());
        // evaluate is idempotent: repeated reads at the same instant agree
        i.set("phi", 1.3).unwrap();
        let w1 = i.get("w").unwrap();
        i.set("phi", 1.3).unwrap();
        assert_eq!(i.get("w").unwrap(), w1);
    }

    /// 000 Sec. IV: 8000 pulses/rev at 1 ms sampling give a speed quantum of 0.7854 rad/s
    /// (= π/4; the literal is the paper's printed number).
    #[test]
    #[allow(clippy::approx_constant)]
    fn encoder_speed_resolution_is_0_7854_and_constant_speed_averages_exactly() {
        let quantum = TAU / (8000.0 * 1e-3);
        assert!((quantum - 0.7854).abs() < 5e-5, "paper's printed resolution, {quantum}");
        for speed in [10.0, -10.0] {
            let mut i = inst();
            i.set("phi", 0.0).unwrap();
            i.initialize(0.0).unwrap();
            assert_eq!(i.sample_time(), Some(1e-3));
            let n = 2000;
            let (mut sum, mut lo, mut hi) = (0.0, 0, 0);
            let low = (speed / quantum).floor();
            for k in 1..=n {
                i.step(1e-3).unwrap();
                i.set("phi", speed * k as f64 * 1e-3).unwrap();
                let w = i.get("w").unwrap();
                let m = w / quantum;
                assert!((m - m.round()).abs() < 1e-9, "reading {w} is a multiple of the quantum");
                if m.round() == low {
                    lo += 1;
                } else if m.round() == low + 1.0 {
                    hi += 1;
                } else {
                    panic!("reading {w} is not one of the two neighbours of {speed}");
                }
                sum += w;
            }
            assert!(lo > 0 && hi > 0, "readings alternate: {lo} low, {hi} high");
            let mean = sum / n as f64;
            // the sum telescopes to the count difference: error below one quantum over n samples
            assert!((mean - speed).abs() <= quantum / n as f64 + 1e-12, "mean {mean} vs {speed}");
        }
    }

    #[test]
    fn encoder_rejects_wrong_step_and_bad_parameters() {
        let mut i = inst();
        i.set("phi", 0.0).unwrap();
        i.initialize(0.0).unwrap();
        let e = i.step(2e-3).unwrap_err();
        assert!(matches!(e, Error::Block { .. }), "{e}");
        assert!(e.to_string().contains("sample time 0.001"), "{e}");

        let mut i = inst();
        let e = i.set("ppr", 0.0).unwrap_err().to_string();
        assert!(e.contains("ppr = 0") && e.contains("integer in [1, 1000000000]"), "{e}");
        let e = i.set("ppr", 100.5).unwrap_err().to_string();
        assert!(e.contains("ppr = 100.5") && e.contains("integer"), "{e}");
        let e = i.set("Ts", 0.0).unwrap_err().to_string();
        assert!(e.contains("Ts = 0") && e.contains("(0, inf)"), "{e}");
        let e = i.set("Ts", -1e-3).unwrap_err().to_string();
        assert!(e.contains("Ts = -0.001"), "{e}");
        assert!(!SPEC.vars[Encoder::PHI].has_start, "phi must be connected");
    }

    #[test]
    fn encoder_other_sample_time_and_snapshot_continue_identically() {
        let mut a = inst();
        a.set("Ts", 0.01).unwrap();
        a.set("ppr", 1000.0).unwrap();
        a.set("phi", 0.0).unwrap();
        a.initialize(0.0).unwrap();
        a.step(0.01).unwrap();
        a.set("phi", 0.05).unwrap();
        let snap = a.snapshot().unwrap();
        a.step(0.01).unwrap();
        a.set("phi", 0.1).unwrap();
        let w_a = a.get("w").unwrap();
        // counts 7 -> 15: (15 - 7) 2 pi / (1000 0.01)
        assert_eq!(a.get("counts").unwrap(), 15.0);
        assert!((w_a - 8.0 * TAU / 10.0).abs() < 1e-12, "{w_a}");
        let mut b = inst();
        b.restore(&snap).unwrap();
        b.step(0.01).unwrap();
        b.set("phi", 0.1).unwrap();
        assert_eq!(b.get("w").unwrap(), w_a);
    }

    fn inst_latched() -> Instance {
        Instance::new("enc", Box::new(Encoder::latched()))
    }

    /// Angle samples φ(t_k) with speed changes and sign reversals (rad).
    fn angle(k: usize) -> f64 {
        let t = k as f64 * 1e-3;
        3.0 * (7.0 * t).sin() + 0.8 * t + 0.01 * (53.0 * t).cos()
    }

    /// Drive an encoder with `angle(k)` at `t_k` and read (counts, phi_meas, w) there.
    fn run(mut i: Instance, n: usize) -> Vec<[f64; 3]> {
        i.set("phi", angle(0)).unwrap();
        i.initialize(0.0).unwrap();
        let mut out = Vec::new();
        for k in 0..n {
            if k > 0 {
                i.step(1e-3).unwrap();
                i.set("phi", angle(k)).unwrap();
            }
            out.push([i.get("counts").unwrap(), i.get("phi_meas").unwrap(), i.get("w").unwrap()]);
        }
        out
    }

    /// Module doc, "Stale input": driven like a Jacobi master (outputs read right after
    /// `do_step`, before the new angle is set), the default encoder gives the latched outputs.
    #[test]
    fn encoder_default_under_stale_input_reads_the_latest_sample() {
        let n = 2000;
        let la = run(inst_latched(), n);
        let mut i = inst();
        i.set("phi", angle(0)).unwrap();
        i.initialize(0.0).unwrap();
        let mut out = vec![[i.get("counts").unwrap(), i.get("phi_meas").unwrap(), i.get("w").unwrap()]];
        for k in 1..n {
            // at t_{k-1} the angle of t_{k-1} was set; step, then read before the new angle arrives
            i.step(1e-3).unwrap();
            out.push([i.get("counts").unwrap(), i.get("phi_meas").unwrap(), i.get("w").unwrap()]);
            i.set("phi", angle(k)).unwrap();
        }
        for k in 0..n {
            assert_eq!(out[k], la[k], "sample {k}");
        }
        // and the Gauss–Seidel pattern (new angle set before reading) is the plain formula
        let ft = run(inst(), n);
        assert!(ft.iter().zip(&la).skip(1).any(|(a, b)| a != b), "stale reading differs from the fresh one");
    }

    /// Module doc, "Output timing": y_latched(t_{k+1}) = y_feedthrough(t_k), y_latched(t_0) = y_feedthrough(t_0).
    #[test]
    fn encoder_latched_outputs_are_the_feedthrough_outputs_delayed_by_one_sample() {
        let n = 3000;
        let ft = run(inst(), n);
        let la = run(inst_latched(), n);
        assert_eq!(la[0], ft[0], "first sample: counts of the initial angle, speed 0");
        assert_eq!(ft[0][2], 0.0);
        for k in 1..n {
            assert_eq!(la[k], ft[k - 1], "sample {k}: latched = feedthrough one sample earlier");
        }
        // the sequence is not trivial: the speed takes many values of both signs
        let ws: Vec<f64> = ft.iter().map(|y| y[2]).collect();
        assert!(ws.iter().any(|&w| w > 15.0) && ws.iter().any(|&w| w < -15.0), "speeds of both signs");
        assert!(ws.windows(2).filter(|p| p[0] != p[1]).count() > n / 4, "speed changes often");
    }

    #[test]
    fn encoder_latched_outputs_depend_on_state_only() {
        let spec = Encoder::latched().spec().clone();
        assert_eq!(spec.validate(), Ok(()));
        assert!(!spec.has_feedthrough(), "latched: no output depends on phi");
        assert!(!spec.variable_step, "still sampled");
        for o in [Encoder::COUNTS, Encoder::W, Encoder::PHI_MEAS] {
            assert!(spec.vars[o].depends_on.is_empty(), "{}", spec.vars[o].name);
            assert_eq!(spec.vars[o].name, SPEC.vars[o].name, "same layout as the feedthrough table");
            assert_eq!(SPEC.vars[o].depends_on, vec![Encoder::PHI as u32], "feedthrough table");
        }
        // changing the input at the current instant does not change the outputs
        let mut i = inst_latched();
        i.set("phi", 0.0).unwrap();
        i.initialize(0.0).unwrap();
        i.step(1e-3).unwrap();
        i.set("phi", 0.01).unwrap();
        let w = i.get("w").unwrap();
        i.set("phi", 5.0).unwrap();
        assert_eq!(i.get("w").unwrap(), w);
        assert_eq!(i.get("counts").unwrap(), 0.0, "counts of phi(t_0) = 0 until the next step");
        // the speed of the sample t_1 (0.01 rad in 1 ms: 12 counts) appears at t_2
        i.set("phi", 0.01).unwrap();
        i.step(1e-3).unwrap();
        assert_eq!(i.get("counts").unwrap(), 12.0);
        assert!((i.get("w").unwrap() - 12.0 * TAU / 8.0).abs() < 1e-12);
        // Block contract: state-only outputs are written by do_step itself (no evaluate after it)
        let mut b = Encoder::latched();
        let mut v = SPEC_LATCHED.start_values();
        b.configure(&v).unwrap();
        b.initialize(0.0, &mut v).unwrap();
        v[Encoder::PHI] = 0.01;
        b.do_step(0.0, 1e-3, &mut v).unwrap();
        assert_eq!((v[Encoder::COUNTS], v[Encoder::W]), (12.0, 12.0 * TAU / 8.0));
    }

    #[test]
    fn encoder_latch_argument_selects_the_mode_and_rejects_other_values() {
        use crate::registry::{create, Arg, Args};
        let mut a = Args::new();
        assert!(create("Encoder", &a).unwrap().spec().has_feedthrough(), "default: feedthrough");
        a.insert("latch".into(), Arg::Num(0.0));
        assert!(create("Encoder", &a).unwrap().spec().has_feedthrough());
        a.insert("latch".into(), Arg::Num(1.0));
        assert!(!create("Encoder", &a).unwrap().spec().has_feedthrough());
        a.insert("latch".into(), Arg::Num(2.0));
        let e = create("Encoder", &a).err().expect("rejected").to_string();
        assert!(e.contains("Encoder") && e.contains("latch = 2") && e.contains("0 (feedthrough) or 1"), "{e}");
        a.insert("latch".into(), Arg::Text("yes".into()));
        let e = create("Encoder", &a).err().expect("rejected").to_string();
        assert!(e.contains("latch") && e.contains("number"), "{e}");
    }

    #[test]
    fn encoder_latched_snapshot_continues_identically() {
        let mut a = inst_latched();
        a.set("phi", 0.0).unwrap();
        a.initialize(0.0).unwrap();
        for k in 1..=5 {
            a.set("phi", angle(k)).unwrap();
            a.step(1e-3).unwrap();
        }
        let snap = a.snapshot().unwrap();
        let mut b = inst_latched();
        b.restore(&snap).unwrap();
        for k in 6..=9 {
            a.set("phi", angle(k)).unwrap();
            a.step(1e-3).unwrap();
            b.set("phi", angle(k)).unwrap();
            b.step(1e-3).unwrap();
            assert_eq!(a.get("w").unwrap(), b.get("w").unwrap(), "step {k}");
            assert_eq!(a.get("counts").unwrap(), b.get("counts").unwrap(), "step {k}");
        }
        assert_ne!(a.get("w").unwrap(), 0.0);
        // a feedthrough snapshot (four values) does not fit the latched state (two counts)
        let mut f = inst();
        f.set("phi", 0.0).unwrap();
        f.initialize(0.0).unwrap();
        assert!(b.restore(&f.snapshot().unwrap()).is_err());
    }

    /// The count cache is invisible: driven with the angle changing before or after `evaluate`,
    /// with `evaluate` called 0, 1 or 2 times per sample (FMI `DoStep` without `GetReal`, repeated
    /// reads), both modes give exactly the formulas [1] of the module doc evaluated with
    /// [`Encoder::count`] directly; in particular `do_step` commits the count of the angle present at
    /// the step, not of the last evaluated one.
    #[test]
    fn encoder_count_cache_never_changes_a_result() {
        let (ts, ppr) = (1e-3, 8000.0);
        let e = |c: f64, c1: f64| [c, c * TAU / ppr, (c - c1) * TAU / (ppr * ts)];
        for latched in [false, true] {
            let mut b = if latched { Encoder::latched() } else { Encoder::new() };
            let mut v = b.spec().start_values();
            v[Encoder::PHI] = angle(0);
            b.configure(&v).unwrap();
            b.initialize(0.0, &mut v).unwrap();
            // reference: the counts committed by do_step (feedthrough: counts_{k-1}; latched: k, k-1)
            let mut prev = Encoder::count(angle(0), ppr);
            let mut st = Vec::new();
            for k in 1..600 {
                let evals = k % 3;
                for _ in 0..evals {
                    b.evaluate(0.0, &mut v).unwrap();
                }
                // the angle moves after the evaluations in every other sample: do_step sees a new one
                if k % 2 == 0 {
                    v[Encoder::PHI] = angle(k) + 0.3;
                }
                let prev2 = prev;
                prev = Encoder::count(v[Encoder::PHI], ppr);
                b.do_step(0.0, ts, &mut v).unwrap();
                st.clear();
                b.state(&mut st).unwrap();
                assert_eq!(st[0], prev, "latched = {latched}, sample {k}: committed count");
                v[Encoder::PHI] = angle(k);
                for _ in 0..2 {
                    b.evaluate(0.0, &mut v).unwrap();
                    let want = if latched { e(prev, prev2) } else { e(Encoder::count(angle(k), ppr), prev) };
                    let got = [v[Encoder::COUNTS], v[Encoder::PHI_MEAS], v[Encoder::W]];
                    assert_eq!(got, want, "latched = {latched}, sample {k}");
                }
            }
        }
    }
}
