//! Step-loop overhead of the master against hand-fused loops over the same blocks.
//!
//! `cargo run --release -p torsion-harness --example step_overhead`
//!
//! Loop: ramp r -> e = r - y (feedthrough) -> u = k e (feedthrough) -> x1' = u -> y' = x1 ... a
//! chain of trivial blocks, so the per-step work is almost only the master's bookkeeping
//! (the worst case for the ratio). The later benchmark with real plant blocks does more work per block.

use std::hint::black_box;
use std::sync::LazyLock;
use std::time::Instant;
use torsion_core::{restore_into, Block, BlockError, BlockSpec, Instance, VarSpec};
use torsion_harness::{Coupling, SystemBuilder};

struct Ramp;
static RAMP: LazyLock<BlockSpec> = LazyLock::new(|| BlockSpec::new("Ramp", "y = t", vec![VarSpec::output("y", "")]));
impl Block for Ramp {
    fn spec(&self) -> &BlockSpec {
        &RAMP
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[0] = t0;
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[0] = (t + h).sin();
        Ok(())
    }
    fn state(&self, _o: &mut Vec<f64>) {}
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut [], s)
    }
}

struct Sub;
static SUB: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Sub",
        "y = a - b",
        vec![VarSpec::input("a", "", 0.0), VarSpec::input("b", "", 0.0), VarSpec::output("y", "").feedthrough(&[0, 1])],
    )
});
impl Block for Sub {
    fn spec(&self) -> &BlockSpec {
        &SUB
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.evaluate(t0, v);
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) {
        v[2] = v[0] - v[1];
    }
    fn do_step(&mut self, _t: f64, _h: f64, _v: &mut [f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn state(&self, _o: &mut Vec<f64>) {}
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut [], s)
    }
}

struct Gain;
static GAIN: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new("Gain", "y = 3 u", vec![VarSpec::input("u", "", 0.0), VarSpec::output("y", "").feedthrough(&[0])])
});
impl Block for Gain {
    fn spec(&self) -> &BlockSpec {
        &GAIN
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.evaluate(t0, v);
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) {
        v[1] = 3.0 * v[0];
    }
    fn do_step(&mut self, _t: f64, _h: f64, _v: &mut [f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn state(&self, _o: &mut Vec<f64>) {}
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut [], s)
    }
}

struct Integ {
    x: f64,
    d: f64,
}
static INTEG: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new("Integ", "x' = u - d x", vec![VarSpec::input("u", "", 0.0), VarSpec::output("x", "")])
});
impl Block for Integ {
    fn spec(&self) -> &BlockSpec {
        &INTEG
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.x = 0.0;
        v[1] = 0.0;
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.x += h * (v[0] - self.d * self.x);
        v[1] = self.x;
        Ok(())
    }
    fn state(&self, o: &mut Vec<f64>) {
        o.push(self.x);
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        let mut x = [0.0];
        restore_into(&mut x, s)?;
        self.x = x[0];
        Ok(())
    }
}

const N: u64 = 2_000_000;
const H: f64 = 1e-4;

fn master(c: Coupling) -> (f64, f64) {
    let mut b = SystemBuilder::new();
    b.add(Instance::new("r", Box::new(Ramp))).unwrap();
    b.add(Instance::new("e", Box::new(Sub))).unwrap();
    b.add(Instance::new("k", Box::new(Gain))).unwrap();
    b.add(Instance::new("x1", Box::new(Integ { x: 0.0, d: 0.1 }))).unwrap();
    b.add(Instance::new("x2", Box::new(Integ { x: 0.0, d: 0.2 }))).unwrap();
    for (s, d) in [("r.y", "e.a"), ("x2.x", "e.b"), ("e.y", "k.u"), ("k.y", "x1.u"), ("x1.x", "x2.u")] {
        b.connect(s, d).unwrap();
    }
    b.coupling(c);
    let mut sys = b.build(H, 0.0).unwrap();
    let t = Instant::now();
    sys.run_steps(N).unwrap();
    (t.elapsed().as_secs_f64() * 1e9 / N as f64, sys.get("x2.x").unwrap())
}

/// Static dispatch, everything inlined, no checks: the lower bound.
fn fused_static() -> (f64, f64) {
    let (mut r, mut e, mut k) = (Ramp, Sub, Gain);
    let (mut i1, mut i2) = (Integ { x: 0.0, d: 0.1 }, Integ { x: 0.0, d: 0.2 });
    let (mut vr, mut ve, mut vk, mut v1, mut v2) = ([0.0; 1], [0.0; 3], [0.0; 2], [0.0; 2], [0.0; 2]);
    r.initialize(0.0, &mut vr).unwrap();
    i1.initialize(0.0, &mut v1).unwrap();
    i2.initialize(0.0, &mut v2).unwrap();
    let t = Instant::now();
    for n in 0..N {
        let tk = (n as f64) * H;
        ve[0] = vr[0];
        ve[1] = v2[1];
        e.evaluate(tk, &mut ve);
        vk[0] = ve[2];
        k.evaluate(tk, &mut vk);
        v1[0] = vk[1];
        v2[0] = v1[1];
        r.do_step(tk, H, &mut vr).unwrap();
        e.do_step(tk, H, &mut ve).unwrap();
        k.do_step(tk, H, &mut vk).unwrap();
        i1.do_step(tk, H, &mut v1).unwrap();
        i2.do_step(tk, H, &mut v2).unwrap();
        black_box(&v2);
    }
    (t.elapsed().as_secs_f64() * 1e9 / N as f64, v2[1])
}

/// The same loop through `dyn Block` and value vectors on the heap, with the
/// finite check: what a hand-written loop over boxed blocks costs.
fn fused_dyn() -> (f64, f64) {
    let mut blocks: Vec<Box<dyn Block>> = vec![
        Box::new(Ramp),
        Box::new(Sub),
        Box::new(Gain),
        Box::new(Integ { x: 0.0, d: 0.1 }),
        Box::new(Integ { x: 0.0, d: 0.2 }),
    ];
    let mut v: Vec<Vec<f64>> = blocks.iter().map(|b| b.spec().start_values()).collect();
    for (b, v) in blocks.iter_mut().zip(&mut v) {
        b.configure(v).unwrap();
        b.initialize(0.0, v).unwrap();
    }
    let t = Instant::now();
    for n in 0..N {
        let tk = (n as f64) * H;
        v[1][0] = v[0][0];
        v[1][1] = v[4][1];
        blocks[1].evaluate(tk, &mut v[1]);
        v[2][0] = v[1][2];
        blocks[2].evaluate(tk, &mut v[2]);
        v[3][0] = v[2][1];
        v[4][0] = v[3][1];
        for (b, v) in blocks.iter_mut().zip(&mut v) {
            b.do_step(tk, H, v).unwrap();
            assert!(v.iter().all(|x| x.is_finite()));
        }
    }
    (t.elapsed().as_secs_f64() * 1e9 / N as f64, v[4][1])
}

fn main() {
    // `step_overhead [static|dyn|gs|jacobi]` runs one variant (for `perf stat`).
    if let Some(which) = std::env::args().nth(1) {
        let (ns, _) = match which.as_str() {
            "static" => fused_static(),
            "dyn" => fused_dyn(),
            "gs" => master(Coupling::GaussSeidel),
            _ => master(Coupling::Jacobi),
        };
        println!("{which}: {ns:.1} ns/step");
        return;
    }
    for _ in 0..2 {
        let (fs, a) = fused_static();
        let (fd, b) = fused_dyn();
        let (gs, c) = master(Coupling::GaussSeidel);
        let (ja, _) = master(Coupling::Jacobi);
        assert_eq!(a, b);
        assert_eq!(a, c, "the master computes exactly the hand-fused loop");
        println!(
            "ns/step: fused static {fs:.1}, fused dyn {fd:.1}, master GS {gs:.1} ({:.2}x static, {:.2}x dyn), \
             master Jacobi {ja:.1}",
            gs / fs,
            gs / fd
        );
    }
}
