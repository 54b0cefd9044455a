//! Records of torsion's own bench for the identification tests: a `TwoMass` plant and an
//! 8000-count `Encoder` at 1 kHz in the co-simulation master, driven by a PRBS on the torque,
//! open loop or under a PI/IP speed controller (`PI2DoF`) with the PRBS added to its output.
//!
//! The PRBS is generated here ([`prbs`], the parameters of the `Prbs` block: register length `n`,
//! `bit_samples`, amplitude, seed) and added to the torque by a manipulator that sets the plant's
//! `tau_m` before each communication point to `u_c + e_k`, with `u_c` the controller's last
//! output — so the loop carries one extra sample of delay, which the closed-loop estimate does
//! not care about. Once the `Prbs` and `Sum` blocks are in the registry this becomes a
//! `Prbs → Sum ← controller` wiring.

#![allow(dead_code)]

use torsion_blocks::registry::{instantiate, Args};
use torsion_identify::{Params, Record};
use torsion_master::{FnManipulator, Recorder, SystemBuilder};

/// Sample time of the bench (s).
pub const TS: f64 = 1e-3;
/// Encoder counts per revolution.
pub const PPR: f64 = 8000.0;

/// A maximum-length sequence of `±amplitude` from an `n`-bit Fibonacci LFSR (taps of a primitive
/// trinomial/pentanomial for `n` in 9..=20), each bit held `bit_samples` samples.
pub fn prbs(n: u32, bit_samples: usize, amplitude: f64, seed: u32, len: usize) -> Vec<f64> {
    let taps: &[u32] = match n {
        9 => &[9, 5],
        10 => &[10, 7],
        11 => &[11, 9],
        15 => &[15, 14],
        17 => &[17, 14],
        18 => &[18, 11],
        20 => &[20, 17],
        _ => panic!("no taps for n = {n}"),
    };
    let mask = (1u32 << n) - 1;
    let mut reg = (seed & mask).max(1);
    let mut out = Vec::with_capacity(len);
    while out.len() < len {
        let bit = taps.iter().fold(0, |acc, &t| acc ^ (reg >> (t - 1))) & 1;
        reg = ((reg << 1) | bit) & mask;
        for _ in 0..bit_samples {
            out.push(if reg & 1 == 1 { amplitude } else { -amplitude });
        }
    }
    out.truncate(len);
    out
}

/// The speed loop of the experiment.
#[derive(Debug, Clone, Copy)]
pub enum Loop {
    /// No controller: the PRBS is the torque.
    Open,
    /// `PI2DoF` on the encoder speed, reference 0, `wp` 1 (PI) or 0 (IP); PRBS added to its output.
    Closed { kp: f64, ki: f64, wp: f64 },
}

/// Simulate `t_end` seconds of the bench and return the record (`e` set in closed loop).
pub fn bench_record(p: &Params, lp: Loop, amplitude: f64, seed: u32, t_end: f64) -> Record {
    let n = (t_end / TS).round() as usize;
    simulate(p, lp, prbs(17, 1, amplitude, seed, n + 1), PPR)
}

/// Simulate the bench with the excitation samples `e` (one per step, `len() − 1` steps) and an
/// encoder of `ppr` counts per revolution.
pub fn simulate(p: &Params, lp: Loop, e: Vec<f64>, ppr: f64) -> Record {
    let n = e.len() - 1;
    let mut b = SystemBuilder::new();
    let plant = instantiate(
        "p",
        "TwoMass",
        &Args::new(),
        &[("Jm", p.jm), ("Jl", p.jl), ("Ks", p.ks), ("b", p.b), ("bm", p.bm), ("bl", p.bl)],
    )
    .unwrap();
    b.add(plant).unwrap();
    b.add(instantiate("enc", "Encoder", &Args::new(), &[("Ts", TS), ("ppr", ppr)]).unwrap()).unwrap();
    b.connect("p.phi_m", "enc.phi").unwrap();
    let closed = if let Loop::Closed { kp, ki, wp } = lp {
        let c = instantiate("c", "PI2DoF", &Args::new(), &[("Ts", TS), ("Kp", kp), ("Ki", ki), ("wp", wp)]).unwrap();
        b.add(c).unwrap();
        b.connect("enc.w", "c.y").unwrap();
        true
    } else {
        false
    };
    let ex = e.clone();
    b.manipulate(FnManipulator(move |k: u64, _t: f64, sys: &mut torsion_master::SystemMut<'_>| {
        let uc = if closed { sys.view().get("c.u")? } else { 0.0 };
        sys.set_path("p.tau_m", uc + ex[k as usize])
    }));
    let rec = b.observe(Recorder::new().record("p.tau_m", "u").record("enc.w", "y"));
    let mut sys = b.build(TS, 0.0).unwrap();
    sys.run_steps(n as u64).unwrap();
    let r = sys.observer(rec).unwrap();
    let (t, u, y) = (r.time().to_vec(), r.series("u").unwrap().to_vec(), r.series("y").unwrap().to_vec());
    let e = closed.then(|| e[..t.len()].to_vec());
    Record::new(&t, u, y, e).unwrap()
}

/// A PI/IP gain set for a slow speed loop: crossover `ω_c = 0.3 ω_a`, `Kp = (Jm + Jl) ω_c`,
/// `Ki = Kp ω_c/5`.
pub fn slow_pi(p: &Params) -> (f64, f64) {
    let wc = 0.3 * (p.ks / p.jl).sqrt();
    let kp = (p.jm + p.jl) * wc;
    (kp, kp * wc / 5.0)
}
