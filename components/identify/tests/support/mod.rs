//! Records of torsion's own bench for the identification tests: a `TwoMass` plant and an
//! 8000-count `Encoder` at 1 kHz in the co-simulation master, driven by an excitation source on
//! the torque, open loop or under a PI/IP speed controller (`PI2DoF`) with the excitation added
//! to its output through a `Sum` block:
//!
//! ```text
//!   open:    exc (Prbs | Table) ─► p.tau_m
//!   closed:  c.u ─► sum.u1,  exc.y ─► sum.u2,  sum.y ─► p.tau_m,  enc.w ─► c.y (reference 0)
//!   both:    p.phi_m ─► enc.phi;  recorded u = p.tau_m, y = enc.w (and e = exc.y in closed loop)
//! ```
//!
//! The excitation is the `Prbs` block (17-bit register, one bit per sample) or, for a chosen
//! signal such as an impulse, a `Table`. In a Gauss–Seidel step the source, the controller and the
//! sum are evaluated before the plant steps, so `u_k` is held over `[t_k, t_{k+1})` and `y_k` is
//! the count difference read at `t_k`: the layout of docs/commissioning.md §1.

#![allow(dead_code)]

use torsion_blocks::registry::{instantiate, Arg, Args};
use torsion_core::Instance;
use torsion_identify::{Params, Record};
use torsion_master::{Recorder, SystemBuilder};

/// Sample time of the bench (s).
pub const TS: f64 = 1e-3;
/// Encoder counts per revolution.
pub const PPR: f64 = 8000.0;
/// Register length of the PRBS excitation.
pub const PRBS_BITS: u32 = 17;

/// The speed loop of the experiment.
#[derive(Debug, Clone, Copy)]
pub enum Loop {
    /// No controller: the excitation is the torque.
    Open,
    /// `PI2DoF` on the encoder speed, reference 0, `wp` 1 (PI) or 0 (IP); excitation added to its output.
    Closed { kp: f64, ki: f64, wp: f64 },
}

/// The excitation source.
#[derive(Debug, Clone)]
pub enum Excitation {
    /// The `Prbs` block: `bits`-bit register, one bit per sample, `±amplitude`, register `seed`.
    Prbs { bits: u32, amplitude: f64, seed: u32 },
    /// A `Table` block of `(t, value)` points (piecewise linear, held outside).
    Table(Vec<(f64, f64)>),
}

/// `t_end` seconds of the bench under a `±amplitude` [`PRBS_BITS`]-bit PRBS of register `seed`
/// (`e` set in closed loop).
pub fn bench_record(p: &Params, lp: Loop, amplitude: f64, seed: u32, t_end: f64) -> Record {
    let ex = Excitation::Prbs { bits: PRBS_BITS, amplitude, seed };
    simulate(p, lp, &ex, PPR, (t_end / TS).round() as u64)
}

fn source(ex: &Excitation) -> Instance {
    match ex {
        Excitation::Prbs { bits, amplitude, seed } => instantiate(
            "exc",
            "Prbs",
            &Args::new(),
            &[("n", *bits as f64), ("bit_samples", 1.0), ("Ts", TS), ("amplitude", *amplitude), ("seed", *seed as f64)],
        )
        .unwrap(),
        Excitation::Table(points) => {
            let args = Args::from([("table".to_string(), Arg::Table(points.clone()))]);
            instantiate("exc", "Table", &args, &[]).unwrap()
        }
    }
}

/// `n` samples of the `Prbs` block alone (`bits`-bit register, `±amplitude`, register `seed`).
pub fn prbs(bits: u32, amplitude: f64, seed: u32, n: usize) -> Vec<f64> {
    samples(source(&Excitation::Prbs { bits, amplitude, seed }), n)
}

/// `n` samples of the `Noise` block (standard deviation `sd`, `seed`).
pub fn noise(sd: f64, seed: u32, n: usize) -> Vec<f64> {
    samples(instantiate("noise", "Noise", &Args::new(), &[("Ts", TS), ("sd", sd), ("seed", seed as f64)]).unwrap(), n)
}

/// The output `y` of a source instance at `0, Ts, …, (n − 1) Ts`.
fn samples(mut i: Instance, n: usize) -> Vec<f64> {
    i.initialize(0.0).unwrap();
    let mut y = vec![i.get("y").unwrap()];
    while y.len() < n {
        i.step(TS).unwrap();
        y.push(i.get("y").unwrap());
    }
    y
}

/// Simulate `steps` steps of the bench with the excitation `ex` and an encoder of `ppr` counts per
/// revolution (`steps + 1` samples).
pub fn simulate(p: &Params, lp: Loop, ex: &Excitation, ppr: f64, steps: u64) -> Record {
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
    b.add(source(ex)).unwrap();
    b.connect("p.phi_m", "enc.phi").unwrap();
    let closed = if let Loop::Closed { kp, ki, wp } = lp {
        let c = instantiate("c", "PI2DoF", &Args::new(), &[("Ts", TS), ("Kp", kp), ("Ki", ki), ("wp", wp)]).unwrap();
        b.add(c).unwrap();
        let args = Args::from([("signs".to_string(), Arg::Text("++".into()))]);
        b.add(instantiate("sum", "Sum", &args, &[]).unwrap()).unwrap();
        for (from, to) in [("enc.w", "c.y"), ("c.u", "sum.u1"), ("exc.y", "sum.u2"), ("sum.y", "p.tau_m")] {
            b.connect(from, to).unwrap();
        }
        true
    } else {
        b.connect("exc.y", "p.tau_m").unwrap();
        false
    };
    let mut recorder = Recorder::new().record("p.tau_m", "u").record("enc.w", "y");
    if closed {
        recorder = recorder.record("exc.y", "e");
    }
    let rec = b.observe(recorder);
    let mut sys = b.build(TS, 0.0).unwrap();
    sys.run_steps(steps).unwrap();
    let r = sys.observer(rec).unwrap();
    let t = r.time().to_vec();
    let (u, y) = (r.series("u").unwrap().to_vec(), r.series("y").unwrap().to_vec());
    let e = closed.then(|| r.series("e").unwrap().to_vec());
    Record::new(&t, u, y, e).unwrap()
}

/// A PI/IP gain set for a slow speed loop: crossover `ω_c = 0.3 ω_a`, `Kp = (Jm + Jl) ω_c`,
/// `Ki = Kp ω_c/5`.
pub fn slow_pi(p: &Params) -> (f64, f64) {
    let wc = 0.3 * (p.ks / p.jl).sqrt();
    let kp = (p.jm + p.jl) * wc;
    (kp, kp * wc / 5.0)
}

/// An open-loop record of any plant: a `±amplitude` PRBS of register `seed` drives the input
/// `torque` of the instances `add` puts into the builder, the `Encoder` reads the angle `angle`
/// (both `instance.variable` paths); `steps` steps.
pub fn open_record(
    add: impl FnOnce(&mut SystemBuilder),
    torque: &str,
    angle: &str,
    amplitude: f64,
    seed: u32,
    steps: u64,
) -> Record {
    let mut b = SystemBuilder::new();
    add(&mut b);
    b.add(instantiate("enc", "Encoder", &Args::new(), &[("Ts", TS), ("ppr", PPR)]).unwrap()).unwrap();
    b.add(source(&Excitation::Prbs { bits: PRBS_BITS, amplitude, seed })).unwrap();
    b.connect(angle, "enc.phi").unwrap();
    b.connect("exc.y", torque).unwrap();
    let rec = b.observe(Recorder::new().record("exc.y", "u").record("enc.w", "y"));
    let mut sys = b.build(TS, 0.0).unwrap();
    sys.run_steps(steps).unwrap();
    let r = sys.observer(rec).unwrap();
    Record::new(r.time(), r.series("u").unwrap().to_vec(), r.series("y").unwrap().to_vec(), None).unwrap()
}
