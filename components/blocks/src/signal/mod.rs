//! Signal blocks: measurement, nonlinear signal shaping and sources.
//!
//! - [`encoder`]: incremental encoder (`Encoder`, sampled): counts, measured angle and
//!   the difference-quotient speed with the 000 bench's coarse resolution;
//! - [`chirp`]: linear or logarithmic swept sine (`Chirp`, a function of time);
//! - [`gain`]: static gain (`Gain`), `y = k u`;
//! - [`noise`]: seeded Gaussian white noise (`Noise`, sampled), counter-based SplitMix64 + Box–Muller;
//! - [`prbs`]: maximum-length pseudo-random binary sequence (`Prbs`, sampled), LFSR of 2..=32 bits;
//! - [`quantizer`]: uniform quantizer (`Quantizer`) with four rounding modes;
//! - [`saturation`]: limiter (`Saturation`) with a limit flag, default ±3.84 N·m;
//! - [`sources`]: `Constant`, `Step`, `Ramp`, `Sine` (outputs are functions of time);
//! - [`sum`]: sum of signed inputs (`Sum`), the signs a structural argument;
//! - [`table`]: piecewise-linear time table (`Table`) from points or a CSV file.
//!
//! Documentation with equations, ports and test names: `docs/blocks/signal.md`.

use crate::registry::{KindInfo, Registry};

pub mod chirp;
pub mod encoder;
pub mod gain;
pub mod noise;
pub mod prbs;
pub mod quantizer;
pub mod saturation;
pub mod sources;
pub mod sum;
pub mod table;

pub use chirp::Chirp;
pub use encoder::Encoder;
pub use gain::Gain;
pub use noise::Noise;
pub use prbs::Prbs;
pub use quantizer::{Quantizer, Rounding};
pub use saturation::Saturation;
pub use sources::{Constant, Ramp, Sine, Step};
pub use sum::Sum;
pub use table::{Table, TableError};

/// Snap `x` to the nearest multiple of `grid` when it lies within
/// `1e-9·max(1, |x|)` of it, else return `x` unchanged.
///
/// Used before `floor`/rounding so that values meant to be exactly on a
/// quantization edge (e.g. `φ = k·2π/ppr`, or `u = 0.3` with `q = 0.1`, where
/// `0.3/0.1 = 2.9999999999999996`) are not put one level low by round-off.
/// (The kernels' [`torsion_kernels::snap`] with std math.)
#[cfg(test)]
pub(crate) fn snap(x: f64, grid: f64) -> f64 {
    torsion_kernels::snap::<torsion_kernels::StdMath>(x, grid)
}

/// Register the kinds of this module.
pub fn register(r: &mut Registry) {
    r.add(KindInfo {
        kind: "Encoder",
        summary: "incremental encoder sampled at Ts: counts = floor(phi ppr / 2 pi), speed by difference quotient",
        structural: &[(
            "latch",
            "output timing (Arg::Num): 0 = current sample, feedthrough from phi (default); \
             1 = latched at do_step, one sample later, no feedthrough (for Jacobi coupling)",
        )],
        make: Encoder::from_args,
    });
    r.add(KindInfo {
        kind: "Quantizer",
        summary: "uniform quantizer y = offset + q R((u - offset)/q), R = round/floor/truncate/round-half-even",
        structural: &[],
        make: |_| Ok(Box::new(Quantizer::new())),
    });
    r.add(KindInfo {
        kind: "Saturation",
        summary: "limiter y = min(max(u, lo), hi) with limit flag, default +-3.84 N.m (000 bench)",
        structural: &[],
        make: |_| Ok(Box::new(Saturation::new())),
    });
    r.add(KindInfo {
        kind: "Constant",
        summary: "constant source y = value",
        structural: &[],
        make: |_| Ok(Box::new(Constant::new())),
    });
    r.add(KindInfo {
        kind: "Step",
        summary: "step source y = y0 for t < t_step, y0 + amplitude for t >= t_step",
        structural: &[],
        make: |_| Ok(Box::new(Step::new())),
    });
    r.add(KindInfo {
        kind: "Ramp",
        summary: "ramp source y = y0 + slope (t - t_start) for t_start <= t <= t_end, held outside",
        structural: &[],
        make: |_| Ok(Box::new(Ramp::new())),
    });
    r.add(KindInfo {
        kind: "Sine",
        summary: "sine source y = offset + amplitude sin(2 pi freq t + phase)",
        structural: &[],
        make: |_| Ok(Box::new(Sine::new())),
    });
    r.add(KindInfo {
        kind: "Table",
        summary: "piecewise-linear time table y(t) from points or a two-column CSV file, held outside its range",
        structural: &[
            ("table", "points (t, y) with strictly increasing t (Arg::Table)"),
            ("file", "path of a CSV file with two columns t, y; one header row allowed (Arg::Text)"),
        ],
        make: Table::from_args,
    });
    r.add(KindInfo {
        kind: "Prbs",
        summary: "maximum-length PRBS sampled at Ts: LFSR of n bits (2..=32), bit held bit_samples samples, \
                  y = offset +- amplitude, period (2^n - 1) bit_samples samples",
        structural: &[],
        make: |_| Ok(Box::new(Prbs::new())),
    });
    r.add(KindInfo {
        kind: "Chirp",
        summary:
            "swept sine y = offset + amplitude sin(phi), f0 -> f1 linear or logarithmic over duration from t_start, \
                  then stop, hold f1 or repeat",
        structural: &[],
        make: |_| Ok(Box::new(Chirp::new())),
    });
    r.add(KindInfo {
        kind: "Noise",
        summary: "Gaussian white noise y = mean + sd z_k sampled at Ts, z_k by Box-Muller from a counter-based \
                  SplitMix64 stream of seed",
        structural: &[],
        make: |_| Ok(Box::new(Noise::new())),
    });
    r.add(KindInfo {
        kind: "Sum",
        summary: "sum of signed inputs y = s1 u1 + ... + sn un, direct feedthrough",
        structural: &[("signs", "one '+' or '-' per input, 1 to 64 inputs (Arg::Text, e.g. \"+-\"; default \"++\")")],
        make: Sum::from_args,
    });
    r.add(KindInfo {
        kind: "Gain",
        summary: "gain y = k u, direct feedthrough",
        structural: &[],
        make: |_| Ok(Box::new(Gain::new())),
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::registry::{create, kinds_of, Arg, Args};

    #[test]
    fn all_signal_kinds_are_registered_with_valid_specs() {
        // exactly these kinds come from this module, so each one is checked below
        let plain = ["Encoder", "Quantizer", "Saturation", "Constant", "Step", "Ramp", "Sine"];
        let signals = ["Prbs", "Chirp", "Noise", "Sum", "Gain"];
        assert_eq!(kinds_of(super::register), [&plain[..], &["Table"], &signals[..]].concat());
        for k in signals {
            let b = create(k, &Args::new()).unwrap_or_else(|e| panic!("{k}: {e}"));
            assert_eq!(b.spec().kind, k);
            assert_eq!(b.spec().validate(), Ok(()));
        }
        for k in plain {
            let b = create(k, &Args::new()).unwrap_or_else(|e| panic!("{k}: {e}"));
            assert_eq!(b.spec().kind, k);
            assert_eq!(b.spec().validate(), Ok(()));
        }
        let mut a = Args::new();
        a.insert("table".into(), Arg::Table(vec![(0.0, 1.0), (1.0, 2.0)]));
        let b = create("Table", &a).unwrap();
        assert_eq!(b.spec().validate(), Ok(()));
        assert!(!create("Encoder", &Args::new()).unwrap().spec().variable_step, "encoder is sampled");
    }

    #[test]
    fn snap_only_moves_values_within_tolerance() {
        assert_eq!(snap(2.9999999999999996, 1.0), 3.0);
        assert_eq!(snap(2.9999, 1.0), 2.9999);
        assert_eq!(snap(2.4999999999999996, 0.5), 2.5);
        assert_eq!(snap(-7.000000000001, 1.0), -7.0);
        assert_eq!(snap(0.3, 1.0), 0.3);
    }
}
