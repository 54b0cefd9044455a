//! Swept sine (`Chirp`): a linear or logarithmic frequency sweep `f0 → f1` over `duration`.
//!
//! With `τ = t − t_start` and `T = duration`, during the sweep (`0 ≤ τ ≤ T`):
//!
//! ```text
//! y = offset + amplitude · sin φ(τ)
//! linear (sweep = 0):       f(τ) = f0 + (f1 − f0) τ/T
//!                           φ(τ) = 2π (f0 τ + (f1 − f0) τ²/(2T))
//! logarithmic (sweep = 1):  f(τ) = f0 (f1/f0)^(τ/T)
//!                           φ(τ) = 2π f0 T/ln(f1/f0) · ((f1/f0)^(τ/T) − 1)
//! ```
//!
//! `φ` is the analytic integral of `2π f`, `φ(0) = 0`, so the output starts at `offset` with a
//! rising zero crossing and the instantaneous frequency `φ'/2π` is exactly `f` (output `f`, Hz).
//! Frequencies in Hz, `f1 < f0` sweeps down. The logarithmic sweep needs `f0 > 0` and `f1 > 0`; it
//! spends equal time per octave (`f(T/2) = √(f0 f1)`), the linear one equal time per hertz. The
//! log phase is evaluated as `expm1(τ/T · ln(f1/f0))` (accurate for small `τ`), and `f0 = f1`
//! gives the sine `2π f0 τ` in both sweeps.
//!
//! Before the start (`τ < 0`): `y = offset`, `f = 0`. After the sweep (`τ > T`), by `after`:
//!
//! | `after` | `y`, `f` for `τ > T` |
//! |---|---|
//! | 0 (stop, default) | `offset`, `0`: the sweep ends at `τ = T` (a jump to `offset` unless `sin φ(T) = 0`; `φ(T) = π (f0 + f1) T` linear, `2π (f1 − f0) T/ln(f1/f0)` log) |
//! | 1 (hold) | the sine at `f1` with continuous phase: `φ = φ(T) + 2π f1 (τ − T)`, `f = f1` |
//! | 2 (repeat) | the sweep again from `f0`, period `T`: `τ ← τ − T ⌊τ/T⌋` (a phase jump at each restart unless `φ(T)` is a multiple of 2π) |
//!
//! Sampling: a source like `Sine` (`sources.rs`): the output is a function of time, written at
//! `t0` by `initialize`, at `t` by `evaluate`, at `t + h` by `do_step`, for any step `h`; it is
//! evaluated at communication points only, so the step must resolve the highest frequency
//! (`h < 1/(2 max(f0, f1))`, in practice `h ≤ 1/(20 max(f0, f1))`), else the sampled output aliases.
//! A repeat restart within `1e-12·max(1, T)` of a communication point counts as at that point.
//!
//! All parameters are tunable (no state: a retune changes `f` from the next evaluation on).
//! The arithmetic is [`ChirpParams::output`] (`libm` functions, no allocation).
//!
//! Variables: `f0`, `f1` (Hz, ≥ 0; > 0 for the log sweep), `duration` (s, > 0), `amplitude`,
//! `offset`, `t_start` (s), `sweep` (0 linear, 1 logarithmic), `after` (0 stop, 1 hold, 2 repeat);
//! outputs `y` and `f` (Hz).

use std::f64::consts::TAU;
use std::sync::LazyLock;
use torsion_core::{restore_into, Block, BlockError, BlockSpec, VarSpec};

/// What the chirp does after the sweep (`after`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum After {
    /// 0: output `offset`, frequency 0.
    Stop,
    /// 1: continue at `f1` with continuous phase.
    Hold,
    /// 2: sweep again, period `duration`.
    Repeat,
}

/// Relative tolerance of a repeat restart against round-off of `t` (as `Step`'s).
pub const RESTART_TOL: f64 = 1e-12;

/// The sweep's parameters with the derived constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChirpParams {
    /// Start frequency (Hz).
    pub f0: f64,
    /// End frequency (Hz).
    pub f1: f64,
    /// Sweep duration `T` (s).
    pub duration: f64,
    /// Amplitude of the sine.
    pub amplitude: f64,
    /// Output level before, after (stop) and about which it oscillates.
    pub offset: f64,
    /// Start time (s).
    pub t_start: f64,
    /// Logarithmic sweep (else linear).
    pub log: bool,
    /// Behaviour after the sweep.
    pub after: After,
    /// `ln(f1/f0)` of the log sweep (0 for the linear one or `f0 = f1`).
    pub ln_ratio: f64,
    /// `φ(T)`, the phase at the end of the sweep (rad).
    pub phase_end: f64,
}

impl ChirpParams {
    /// Parameters with the derived constants (caller checks `duration > 0`, and `f0, f1 > 0` for `log`).
    pub fn new(f0: f64, f1: f64, duration: f64, log: bool) -> Self {
        let ln_ratio = if log { libm::log(f1 / f0) } else { 0.0 };
        let mut p = ChirpParams {
            f0,
            f1,
            duration,
            amplitude: 1.0,
            offset: 0.0,
            t_start: 0.0,
            log,
            after: After::Stop,
            ln_ratio,
            phase_end: 0.0,
        };
        p.phase_end = p.phase(duration);
        p
    }

    /// `φ(τ)` of the sweep, `0 ≤ τ ≤ T` (rad).
    #[inline]
    pub fn phase(&self, tau: f64) -> f64 {
        if self.log && self.ln_ratio != 0.0 {
            TAU * self.f0 * self.duration / self.ln_ratio * libm::expm1(self.ln_ratio * tau / self.duration)
        } else {
            TAU * tau * (self.f0 + 0.5 * (self.f1 - self.f0) * tau / self.duration)
        }
    }

    /// `f(τ)` of the sweep, `0 ≤ τ ≤ T` (Hz).
    #[inline]
    pub fn freq(&self, tau: f64) -> f64 {
        if self.log {
            self.f0 * libm::exp(self.ln_ratio * tau / self.duration)
        } else {
            self.f0 + (self.f1 - self.f0) * tau / self.duration
        }
    }

    /// `(y, f)` at time `t` (module documentation).
    #[inline]
    pub fn output(&self, t: f64) -> (f64, f64) {
        let tau = t - self.t_start;
        let big_t = self.duration;
        if tau < 0.0 || (tau > big_t && self.after == After::Stop) {
            return (self.offset, 0.0);
        }
        let (phase, f) = match self.after {
            After::Stop => (self.phase(tau), self.freq(tau)),
            After::Hold if tau <= big_t => (self.phase(tau), self.freq(tau)),
            After::Hold => (self.phase_end + TAU * self.f1 * (tau - big_t), self.f1),
            After::Repeat => {
                let c = tau / big_t;
                let mut j = libm::floor(c);
                if c - j > 1.0 - RESTART_TOL * big_t.max(1.0) / big_t {
                    j += 1.0;
                }
                let r = (tau - j * big_t).max(0.0);
                (self.phase(r), self.freq(r))
            }
        };
        (self.offset + self.amplitude * libm::sin(phase), f)
    }
}

/// Linear or logarithmic swept sine.
#[derive(Debug, Clone)]
pub struct Chirp {
    p: ChirpParams,
}

impl Default for Chirp {
    fn default() -> Self {
        Self::new()
    }
}

impl Chirp {
    value_refs! {
        /// Parameter `f0` (tunable): frequency at the start of the sweep (Hz, ≥ 0; > 0 for `sweep = 1`).
        F0 = 0 => "f0",
        /// Parameter `f1` (tunable): frequency at the end of the sweep (Hz, ≥ 0; > 0 for `sweep = 1`).
        F1 = 1 => "f1",
        /// Parameter `duration` (tunable): sweep time `T` (s, > 0).
        DURATION = 2 => "duration",
        /// Parameter `amplitude` (tunable): amplitude of the sine.
        AMPLITUDE = 3 => "amplitude",
        /// Parameter `offset` (tunable): level before and after the sweep and its mean.
        OFFSET = 4 => "offset",
        /// Parameter `t_start` (tunable): start of the sweep (s).
        T_START = 5 => "t_start",
        /// Parameter `sweep` (tunable, integer): 0 linear, 1 logarithmic.
        SWEEP = 6 => "sweep",
        /// Parameter `after` (tunable, integer): 0 stop, 1 hold `f1`, 2 repeat.
        AFTER = 7 => "after",
        /// Output `y = offset + amplitude sin φ`.
        Y = 8 => "y",
        /// Output `f`: instantaneous frequency `φ'/2π` (Hz; 0 before the start and after a stop).
        F = 9 => "f",
    }

    /// Linear sweep 1 → 100 Hz in 10 s from `t = 0`, amplitude 1, stop at the end.
    pub fn new() -> Self {
        Chirp { p: ChirpParams::new(1.0, 100.0, 10.0, false) }
    }

    /// The sweep's parameters (after `configure`).
    pub fn params(&self) -> &ChirpParams {
        &self.p
    }

    fn load(&mut self, v: &[f64]) -> Result<(), BlockError> {
        let log = v[Self::SWEEP] == 1.0;
        let (f0, f1) = (v[Self::F0], v[Self::F1]);
        if log {
            for (name, f) in [("f0", f0), ("f1", f1)] {
                if f <= 0.0 {
                    return Err(BlockError::out_of_range(name, f, "(0, inf) for a logarithmic sweep (sweep = 1)"));
                }
            }
        }
        let after = match v[Self::AFTER] {
            0.0 => After::Stop,
            1.0 => After::Hold,
            _ => After::Repeat,
        };
        self.p = ChirpParams {
            amplitude: v[Self::AMPLITUDE],
            offset: v[Self::OFFSET],
            t_start: v[Self::T_START],
            after,
            ..ChirpParams::new(f0, f1, v[Self::DURATION], log)
        };
        Ok(())
    }

    fn write(&self, t: f64, v: &mut [f64]) {
        let (y, f) = self.p.output(t);
        v[Self::Y] = y;
        v[Self::F] = f;
    }
}

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Chirp",
        "swept sine f0 -> f1 over duration from t_start, linear or logarithmic, then stop, hold f1 or repeat",
        vec![
            VarSpec::tunable("f0", "Hz", 1.0).non_negative().describe("frequency at the start of the sweep"),
            VarSpec::tunable("f1", "Hz", 100.0).non_negative().describe("frequency at the end of the sweep"),
            VarSpec::tunable("duration", "s", 10.0).positive().describe("sweep time T"),
            VarSpec::tunable("amplitude", "", 1.0).describe("amplitude of the sine"),
            VarSpec::tunable("offset", "", 0.0).describe("level before and after the sweep, and its mean"),
            VarSpec::tunable("t_start", "s", 0.0).describe("start of the sweep"),
            VarSpec::tunable("sweep", "1", 0.0).integer().range(0.0, 1.0).describe("0 linear, 1 logarithmic"),
            VarSpec::tunable("after", "1", 0.0)
                .integer()
                .range(0.0, 2.0)
                .describe("after the sweep: 0 stop (offset), 1 hold f1 with continuous phase, 2 repeat"),
            VarSpec::output("y", "").describe("offset + amplitude sin(phi)"),
            VarSpec::output("f", "Hz").describe("instantaneous frequency (0 before the start and after a stop)"),
        ],
    )
});

impl Block for Chirp {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.load(v)
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.write(t0, v);
        Ok(())
    }
    fn evaluate(&mut self, t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.write(t, v);
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.write(t + h, v);
        Ok(())
    }
    fn state(&mut self, _out: &mut Vec<f64>) -> Result<(), BlockError> {
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut [], s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use torsion_core::Instance;

    fn inst(params: &[(&str, f64)]) -> Instance {
        let mut i = Instance::new("sweep", Box::new(Chirp::new()));
        for (n, x) in params {
            i.set(n, *x).unwrap();
        }
        i
    }

    /// `(t, y, f)` at `t = k h`, `k = 0 ..= steps`, through the instance.
    fn run(mut i: Instance, h: f64, steps: usize) -> Vec<(f64, f64, f64)> {
        i.initialize(0.0).unwrap();
        let mut out = vec![(0.0, i.get("y").unwrap(), i.get("f").unwrap())];
        for k in 1..=steps {
            i.do_step((k - 1) as f64 * h, h).unwrap();
            out.push((k as f64 * h, i.get("y").unwrap(), i.get("f").unwrap()));
        }
        out
    }

    /// The zero crossings of `y − offset`, linearly interpolated between samples.
    fn crossings(s: &[(f64, f64, f64)], offset: f64) -> Vec<f64> {
        s.windows(2)
            .filter_map(|w| {
                let (a, b) = (w[0].1 - offset, w[1].1 - offset);
                (a != 0.0 && a.signum() != b.signum()).then(|| w[0].0 + (w[1].0 - w[0].0) * a / (a - b))
            })
            .collect()
    }

    /// Between two zero crossings the phase advances by π, so the mean instantaneous frequency over
    /// the half period is `1/(2 Δt)`. Checked against the mean of the analytic `f(τ)` over the same
    /// interval (the formula written here, integrated by Simpson's rule, not the block's phase) over
    /// the whole sweep, for both sweeps, up and down; and the number of half periods against the
    /// closed-form total phase `φ(T)/π`.
    #[test]
    fn chirp_zero_crossings_follow_the_analytic_instantaneous_frequency() {
        let (f0, f1, big_t, t0) = (2.0, 40.0, 1.55, 0.25);
        let h = 2e-5;
        for (sweep, a, b) in [(0.0, f0, f1), (1.0, f0, f1), (0.0, f1, f0), (1.0, f1, f0)] {
            let i =
                inst(&[("f0", a), ("f1", b), ("duration", big_t), ("t_start", t0), ("sweep", sweep), ("offset", 0.3)]);
            let s = run(i, h, ((t0 + big_t) / h) as usize);
            let expect =
                |tau: f64| if sweep == 0.0 { a + (b - a) * tau / big_t } else { a * (b / a).powf(tau / big_t) };
            let mean = |x0: f64, x1: f64| {
                let m = 64;
                let d = (x1 - x0) / m as f64;
                let sum: f64 = (0..=m)
                    .map(|j| {
                        expect(x0 + j as f64 * d)
                            * if j == 0 || j == m {
                                1.0
                            } else if j % 2 == 1 {
                                4.0
                            } else {
                                2.0
                            }
                    })
                    .sum();
                sum * d / 3.0 / (x1 - x0)
            };
            let z = crossings(&s, 0.3);
            let mut worst = 0.0f64;
            for w in z.windows(2) {
                let est = 1.0 / (2.0 * (w[1] - w[0]));
                worst = worst.max((est / mean(w[0] - t0, w[1] - t0) - 1.0).abs());
            }
            assert!(worst < 1e-6, "sweep {sweep}, {a} -> {b} Hz: worst relative error {worst:e}");
            eprintln!(
                "sweep {sweep}, {a} -> {b} Hz: {} zero crossings, worst relative frequency error {worst:.1e}",
                z.len()
            );
            // total phase: linear π (f0 + f1) T, log 2π (f1 − f0) T/ln(f1/f0)
            let pi = std::f64::consts::PI;
            let total = if sweep == 0.0 { pi * (a + b) * big_t } else { TAU * (b - a) * big_t / (b / a).ln() };
            assert_eq!(z.len() as f64, (total / pi).floor(), "sweep {sweep}: half periods");
            // the frequency output is the analytic f at every sample of the sweep, 0 before it
            for &(t, _, f) in &s {
                let tau = t - t0;
                let want = if tau < 0.0 { 0.0 } else { expect(tau) };
                assert!((f - want).abs() <= 1e-12 * want.max(1.0), "sweep {sweep}, t = {t}: f = {f} vs {want}");
            }
            assert!(s.iter().filter(|p| p.0 < t0).all(|p| p.1 == 0.3), "offset before the start");
        }
        // the log sweep spends equal time per octave: f(T/2) = sqrt(f0 f1)
        let p = ChirpParams::new(f0, f1, big_t, true);
        assert!((p.freq(big_t / 2.0) - (f0 * f1).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn chirp_after_the_sweep_stops_holds_f1_or_repeats() {
        // T = 0.41: φ(T) = 10.25 π (linear), so no zero crossing after T falls on a sample
        let (f0, f1, big_t, h): (f64, f64, f64, f64) = (5.0, 20.0, 0.41, 1e-4);
        let base = [("f0", f0), ("f1", f1), ("duration", big_t), ("amplitude", 2.0), ("offset", -1.0)];
        let steps = (3.0 * big_t / h).round() as usize;
        let end = (big_t / h).round() as usize;
        for sweep in [0.0, 1.0] {
            let with = |after: f64| {
                let mut p = base.to_vec();
                p.extend([("sweep", sweep), ("after", after)]);
                run(inst(&p), h, steps)
            };
            // stop: offset and f = 0 after T; the sweep itself is the same in every mode
            let (stop, hold, rep) = (with(0.0), with(1.0), with(2.0));
            assert!(stop[end + 1..].iter().all(|p| p.1 == -1.0 && p.2 == 0.0), "sweep {sweep}: stop");
            for k in 0..end {
                assert_eq!(stop[k], hold[k], "sweep {sweep}: stop and hold agree during the sweep");
                assert_eq!(stop[k].1, rep[k].1, "sweep {sweep}: stop and repeat agree during the sweep");
            }
            // hold: continuous phase at T (the step in y is bounded by the slope 2π f1 A h), then
            // half periods of 1/(2 f1)
            let jump = (hold[end + 1].1 - hold[end].1).abs();
            assert!(jump <= TAU * f1 * 2.0 * h * 1.01, "sweep {sweep}: hold is continuous at T, |Δy| = {jump}");
            assert!(hold[end + 1..].iter().all(|p| p.2 == f1));
            let z = crossings(&hold[end..], -1.0);
            assert!(z.len() >= 32, "sweep {sweep}: {} crossings at f1 in 2 T", z.len());
            for w in z.windows(2) {
                assert!((w[1] - w[0] - 0.5 / f1).abs() < 1e-7, "sweep {sweep}: half period {}", w[1] - w[0]);
            }
            // repeat: period T (samples k and k + T/h, to round-off of the restart time)
            for k in 0..steps - end {
                let (a, b) = (rep[k], rep[k + end]);
                assert!((a.1 - b.1).abs() < 1e-9 && (a.2 - b.2).abs() < 1e-9, "sweep {sweep}, k = {k}: {a:?} {b:?}");
            }
            assert!((rep[end].2 - f0).abs() < 1e-9, "sweep {sweep}: the repeat restarts at f0 at t = T");
        }
    }

    #[test]
    fn chirp_bad_parameters_name_the_variable_value_and_range() {
        let mut i = inst(&[("sweep", 1.0), ("f0", 0.0)]);
        let e = i.initialize(0.0).unwrap_err().to_string();
        assert!(e.contains("'sweep' (Chirp)") && e.contains("f0 = 0") && e.contains("logarithmic"), "{e}");
        for (var, x, range) in [
            ("duration", 0.0, "(0, inf)"),
            ("f1", -1.0, "[0, inf)"),
            ("sweep", 2.0, "integer in [0, 1]"),
            ("after", 3.0, "integer in [0, 2]"),
            ("after", 0.5, "integer in [0, 2]"),
            ("t_start", f64::NAN, "finite real"),
        ] {
            let e = Instance::new("sweep", Box::new(Chirp::new())).set(var, x).unwrap_err().to_string();
            assert!(e.contains("(Chirp)") && e.contains(&format!("{var} = ")) && e.contains(range), "{e}");
        }
        // f0 = f1 is a sine in both sweeps
        for sweep in [0.0, 1.0] {
            let s = run(inst(&[("f0", 10.0), ("f1", 10.0), ("sweep", sweep)]), 1e-3, 200);
            for &(t, y, f) in &s {
                assert!((y - (TAU * 10.0 * t).sin()).abs() < 1e-12 && f == 10.0, "sweep {sweep}, t = {t}");
            }
        }
    }
}
