//! # torsion-kernels — the block equations as `no_std` kernels
//!
//! One source of truth for the arithmetic of every block of `torsion-blocks`: each module holds a
//! block's **parameters** (precomputed coefficients, e.g. the ZOH matrices `Φ`, `Γ` of the
//! two-mass plant, which the std side computes at configure time with `torsion_design::expm`), its
//! **state**, and plain functions from inputs to outputs. No allocation, no `std`, no dependency but
//! the optional `libm`. The `Block` implementations of `torsion-blocks` keep the variable table,
//! validation, configuration and snapshots, and call these kernels for every number they write;
//! generated code (issue 24) calls the same functions.
//!
//! The floating-point operations and their order are those the blocks always had, so a kernel
//! called with [`StdMath`] gives the blocks' results bit for bit (every script's CSVs are
//! unchanged). Transcendental and rounding functions come from a [`Math`] implementation:
//! - [`StdMath`] (feature `std`): Rust's std, i.e. the platform libm (glibc on Linux) — the blocks;
//! - [`Libm`] (feature `libm`): the pure-Rust `libm` crate — `no_std` targets.
//!
//! `floor`, `round`, `trunc`, `round_ties_even` are exact (correctly rounded by definition) in both;
//! `exp`, `exp_m1`, `tanh`, `sin` may differ in the last bit between them (test
//! `tests/math_impls.rs` measures it), so code that must equal a simulation bit for bit uses the
//! implementation the simulation used.
//!
//! | module | block kinds | arithmetic per step |
//! |---|---|---|
//! | [`zoh`] | (TwoMass, NMassChain) | `x ← Φ x + Γ u` |
//! | [`two_mass`] | `TwoMass` | ZOH step, outputs `φm, φl, ωm, ωl, τs` |
//! | [`chain`] | `NMassChain` | ZOH step on caller-owned slices, outputs |
//! | [`inertia`] | `Inertia` | exact step for a held torque (`exp_m1`) |
//! | [`shaft`] | `Shaft` | spring–damper torque |
//! | [`backlash`] | `Backlash` | dead zone + non-adhesive contact |
//! | [`friction`] | `Friction` | Stribeck (`exp`), Karnopp / `tanh` |
//! | [`saturation`] | `Saturation` | limiter + flag |
//! | [`quantizer`] | `Quantizer` | snap + rounding rule |
//! | [`encoder`] | `Encoder` | count (`floor`), difference-quotient speed |
//! | [`sources`] | `Constant`, `Step`, `Ramp`, `Sine` | `y(t)` (`sin`) |
//! | [`table`] | `Table` | piecewise-linear interpolation on caller-owned slices |
//! | [`controller`] | `IP`, `MIP`, `MIPD`, `PI2DoF`, `PID2DoF` | `u = sat(Cd x + Dd w)`, anti-windup, `x ← Ad x + Bd [w, c]` |
#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "std")]
extern crate std;

pub mod backlash;
pub mod chain;
pub mod controller;
pub mod encoder;
pub mod friction;
pub mod inertia;
pub mod quantizer;
pub mod saturation;
pub mod shaft;
pub mod sources;
pub mod table;
pub mod two_mass;
pub mod zoh;

/// The transcendental and rounding functions a kernel needs, as associated functions (static
/// dispatch: a kernel generic over `M: Math` compiles to direct calls).
pub trait Math {
    /// Largest integer `≤ x`.
    fn floor(x: f64) -> f64;
    /// Nearest integer, half-way cases away from zero.
    fn round(x: f64) -> f64;
    /// Integer part (toward zero).
    fn trunc(x: f64) -> f64;
    /// Nearest integer, half-way cases to even.
    fn round_ties_even(x: f64) -> f64;
    /// `eˣ`.
    fn exp(x: f64) -> f64;
    /// `eˣ − 1`, accurate near 0.
    fn exp_m1(x: f64) -> f64;
    /// Hyperbolic tangent.
    fn tanh(x: f64) -> f64;
    /// Sine (radians).
    fn sin(x: f64) -> f64;
}

/// [`Math`] by Rust's std (the platform libm): the blocks' functions.
#[cfg(feature = "std")]
#[derive(Debug, Clone, Copy, Default)]
pub struct StdMath;

#[cfg(feature = "std")]
impl Math for StdMath {
    #[inline(always)]
    fn floor(x: f64) -> f64 {
        x.floor()
    }
    #[inline(always)]
    fn round(x: f64) -> f64 {
        x.round()
    }
    #[inline(always)]
    fn trunc(x: f64) -> f64 {
        x.trunc()
    }
    #[inline(always)]
    fn round_ties_even(x: f64) -> f64 {
        x.round_ties_even()
    }
    #[inline(always)]
    fn exp(x: f64) -> f64 {
        x.exp()
    }
    #[inline(always)]
    fn exp_m1(x: f64) -> f64 {
        x.exp_m1()
    }
    #[inline(always)]
    fn tanh(x: f64) -> f64 {
        x.tanh()
    }
    #[inline(always)]
    fn sin(x: f64) -> f64 {
        x.sin()
    }
}

/// [`Math`] by the pure-Rust `libm` crate: `no_std` builds.
#[cfg(feature = "libm")]
#[derive(Debug, Clone, Copy, Default)]
pub struct Libm;

#[cfg(feature = "libm")]
impl Math for Libm {
    #[inline(always)]
    fn floor(x: f64) -> f64 {
        libm::floor(x)
    }
    #[inline(always)]
    fn round(x: f64) -> f64 {
        libm::round(x)
    }
    #[inline(always)]
    fn trunc(x: f64) -> f64 {
        libm::trunc(x)
    }
    #[inline(always)]
    fn round_ties_even(x: f64) -> f64 {
        libm::roundeven(x)
    }
    #[inline(always)]
    fn exp(x: f64) -> f64 {
        libm::exp(x)
    }
    #[inline(always)]
    fn exp_m1(x: f64) -> f64 {
        libm::expm1(x)
    }
    #[inline(always)]
    fn tanh(x: f64) -> f64 {
        libm::tanh(x)
    }
    #[inline(always)]
    fn sin(x: f64) -> f64 {
        libm::sin(x)
    }
}

/// Snap `x` to the nearest multiple of `grid` when it lies within `1e-9·max(1, |x|)` of it, else
/// return `x` unchanged: values meant to be exactly on a quantization edge (`φ = k·2π/ppr`, or
/// `0.3/0.1 = 2.9999999999999996`) are not put one level low by round-off before `floor`/rounding.
#[inline]
pub fn snap<M: Math>(x: f64, grid: f64) -> f64 {
    let r = M::round(x / grid) * grid;
    if (x - r).abs() <= 1e-9 * x.abs().max(1.0) {
        r
    } else {
        x
    }
}
