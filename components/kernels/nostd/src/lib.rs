//! # torsion-kernels-nostd — the kernels without std
//!
//! A `#![no_std]` crate that depends on `torsion-kernels` with the `libm` feature only: that it
//! builds (`cargo build -p torsion-kernels-nostd`) shows the kernels need neither `std` nor an
//! allocator. [`run`] is the IP bench loop of 000 Sec. IV (step reference → IP/MIP/MIPD controller
//! with limit and anti-windup → two-mass plant → encoder → controller), written on the kernels
//! only, with fixed arrays — the shape generated firmware code takes. Its tests (which link std
//! for the test harness) compare it with the library blocks bit for bit.
#![no_std]
#![forbid(unsafe_code)]

use torsion_kernels::controller::{self, Limits, Mats, NX};
use torsion_kernels::{encoder, sources, two_mass, Math};

/// The configured loop: the kernels' parameters and the controller's initial state.
#[derive(Debug, Clone, Copy)]
pub struct Bench {
    /// Reference `Step`.
    pub reference: sources::Step,
    /// Controller matrices (from the std side's discretization).
    pub ctrl: Mats,
    /// Controller limit and anti-windup.
    pub limits: Limits,
    /// Controller state at `t0`.
    pub ctrl_x0: [f64; NX],
    /// Encoder.
    pub enc: encoder::Params,
    /// Plant with its ZOH matrices for the step `h`.
    pub plant: two_mass::Params,
    /// Base step = sample time (s).
    pub h: f64,
}

/// `[ωm, ωl, φm, τm]` after `steps` steps of `h` from rest, Gauss–Seidel order: at each step the
/// controller, the encoder and the plant advance with their inputs held, then at `t + h` the encoder
/// reads the plant's motor angle and the controller the reference and the measured speed.
pub fn run<M: Math>(b: &Bench, steps: u64) -> [f64; 4] {
    let mut xc = b.ctrl_x0;
    let mut plant = two_mass::State::default();
    let mut prev = encoder::count::<M>(plant.x[0], b.enc.ppr);
    let mut r = b.reference.value(0.0);
    let mut y = encoder::reading(&b.enc, prev, prev).w;
    let mut tau = controller::sample(&b.ctrl, &b.limits, &xc, [r, y]).u;
    for k in 0..steps {
        let t = (k as f64) * b.h;
        controller::advance(&b.ctrl, &b.limits, &mut xc, [r, y]);
        prev = encoder::count::<M>(plant.x[0], b.enc.ppr);
        two_mass::step(&b.plant, &mut plant, tau, 0.0);
        r = b.reference.value(t + b.h);
        let c = encoder::count::<M>(plant.x[0], b.enc.ppr);
        y = encoder::reading(&b.enc, c, prev).w;
        tau = controller::sample(&b.ctrl, &b.limits, &xc, [r, y]).u;
    }
    let o = two_mass::output(&b.plant, &plant);
    [o.w_m, o.w_l, o.phi_m, tau]
}
