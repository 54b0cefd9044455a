//! Tests of the master with tiny private blocks (independent of torsion-blocks).
//!
//! - `Gain`: `y = k·u` (direct feedthrough, no state);
//! - `Integ`: `x' = u` by forward Euler, `x` state-only (exact for a held input);
//! - `Ramp`: source `y = b + a·t` (state-only output, written at `t + h`);
//! - `TwoPath`: `y1 = u1 + 1`, `y2 = 3·u2` (two independent feedthrough paths);
//! - `Probe`: sampled (`Ts`), `y = u` sampled (feedthrough), `z` = `u` of the previous
//!   sample (state-only), logs the `(t, h)` of every `do_step`;
//! - `Bad`: `y` becomes NaN after `n_bad` steps, and its `fail_at`-th `do_step` (if > 0) is a block
//!   error; `Sqrt`: `y = sqrt(u)` (NaN for `u < 0`);
//! - `Typed`: integer/boolean inputs and outputs; `Sink`: an input without start value.
//!
//! The stateless ones (`Gain`, `TwoPath`, `Sqrt`, `Typed`, `Sink`) are one `Pure` block with
//! their equations as function pointers.

pub(crate) mod desc;
mod ending;
mod errors;
mod jacobi;
mod manip;
mod multirate;
mod order;
mod recorder;
mod scale;
mod snapshot;
mod time;
mod two_phase;

use crate::*;
use std::sync::{Arc, LazyLock, Mutex};
use torsion_core::{check_sample_step, restore_into, Block, BlockError, BlockSpec, Instance, VarSpec};

// ---------------------------------------------------------------- Pure (stateless)
/// A stateless block: `eval` writes the feedthrough outputs (in `initialize` and
/// `evaluate`), `step` the state-free rest (in `initialize` and `do_step`).
pub(crate) struct Pure {
    spec: &'static BlockSpec,
    eval: fn(&mut [f64]),
    step: fn(&mut [f64]),
}
impl Block for Pure {
    fn spec(&self) -> &BlockSpec {
        self.spec
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        (self.eval)(v);
        (self.step)(v);
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        (self.eval)(v);
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        (self.step)(v);
        Ok(())
    }
    fn state(&mut self, _out: &mut Vec<f64>) -> Result<(), BlockError> {
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut [], s)
    }
}
fn pure(name: &str, spec: &'static BlockSpec, eval: fn(&mut [f64]), step: fn(&mut [f64])) -> Instance {
    Instance::new(name, Box::new(Pure { spec, eval, step }))
}
fn nothing(_v: &mut [f64]) {}

/// `Gain`: `y = k u` (k tunable).
static GAIN: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Gain",
        "y = k u",
        vec![VarSpec::tunable("k", "1", 2.0), VarSpec::input("u", "", 0.0), VarSpec::output("y", "").feedthrough(&[1])],
    )
});
pub(crate) fn gain(name: &str, k: f64) -> Instance {
    let mut i = pure(name, &GAIN, |v| v[2] = v[0] * v[1], nothing);
    i.set("k", k).unwrap();
    i
}

// ---------------------------------------------------------------- Integ
pub(crate) struct Integ {
    x: f64,
}
static INTEG: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Integ",
        "x' = u",
        vec![VarSpec::param("x0", "", 0.0), VarSpec::input("u", "", 0.0), VarSpec::output("x", "")],
    )
});
impl Block for Integ {
    fn spec(&self) -> &BlockSpec {
        &INTEG
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.x = v[0];
        v[2] = self.x;
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.x += h * v[1];
        v[2] = self.x;
        Ok(())
    }
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.push(self.x);
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        let mut x = [0.0];
        restore_into(&mut x, s)?;
        self.x = x[0];
        Ok(())
    }
}
pub(crate) fn integ(name: &str) -> Instance {
    Instance::new(name, Box::new(Integ { x: 0.0 }))
}

// ---------------------------------------------------------------- Ramp
pub(crate) struct Ramp;
static RAMP: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Ramp",
        "y = b + a t",
        vec![VarSpec::param("a", "", 1.0), VarSpec::param("b", "", 0.0), VarSpec::output("y", "")],
    )
});
impl Block for Ramp {
    fn spec(&self) -> &BlockSpec {
        &RAMP
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[2] = v[1] + v[0] * t0;
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[2] = v[1] + v[0] * (t + h);
        Ok(())
    }
    fn state(&mut self, _out: &mut Vec<f64>) -> Result<(), BlockError> {
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut [], s)
    }
}
pub(crate) fn ramp(name: &str, a: f64, b: f64) -> Instance {
    let mut i = Instance::new(name, Box::new(Ramp));
    i.set("a", a).unwrap();
    i.set("b", b).unwrap();
    i
}

// ---------------------------------------------------------------- TwoPath
static TWO: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "TwoPath",
        "y1 = u1 + 1, y2 = 3 u2",
        vec![
            VarSpec::input("u1", "", 0.0),
            VarSpec::input("u2", "", 0.0),
            VarSpec::output("y1", "").feedthrough(&[0]),
            VarSpec::output("y2", "").feedthrough(&[1]),
        ],
    )
});
pub(crate) fn two_path(name: &str) -> Instance {
    let eval = |v: &mut [f64]| {
        v[2] = v[0] + 1.0;
        v[3] = 3.0 * v[1];
    };
    pure(name, &TWO, eval, nothing)
}

// ---------------------------------------------------------------- Probe (sampled)
pub(crate) type Log = Arc<Mutex<Vec<(f64, f64)>>>;
pub(crate) struct Probe {
    ts: f64,
    z: f64,
    n: f64,
    log: Log,
}
static PROBE: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Probe",
        "sampled: y = u (sample), z = u of the previous sample",
        vec![
            VarSpec::param("Ts", "s", 0.01).positive(),
            VarSpec::input("u", "", 0.0),
            VarSpec::output("y", "").feedthrough(&[1]).discrete(),
            VarSpec::output("z", "").discrete(),
            VarSpec::local("n", ""),
        ],
    )
    .sampled()
});
impl Block for Probe {
    fn spec(&self) -> &BlockSpec {
        &PROBE
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.ts = v[0];
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.z = 0.0;
        self.n = 0.0;
        v[3] = 0.0;
        v[4] = 0.0;
        self.evaluate(t0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[2] = v[1];
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        check_sample_step(h, self.ts)?;
        self.log.lock().unwrap().push((t, h));
        self.z = v[1];
        self.n += 1.0;
        v[3] = self.z;
        v[4] = self.n;
        Ok(())
    }
    fn sample_time(&self) -> Option<f64> {
        Some(self.ts)
    }
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.extend([self.z, self.n]);
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        let mut x = [0.0; 2];
        restore_into(&mut x, s)?;
        [self.z, self.n] = x;
        Ok(())
    }
}
pub(crate) fn probe(name: &str, ts: f64) -> (Instance, Log) {
    let log = Log::default();
    let mut i = Instance::new(name, Box::new(Probe { ts: 0.0, z: 0.0, n: 0.0, log: log.clone() }));
    i.set("Ts", ts).unwrap();
    (i, log)
}

// ---------------------------------------------------------------- Bad, Sqrt
pub(crate) struct Bad {
    n: f64,
}
static BAD: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Bad",
        "y = NaN after n_bad steps; the fail_at-th do_step (if > 0) fails",
        vec![
            VarSpec::param("n_bad", "", 5.0).integer(),
            VarSpec::output("y", ""),
            VarSpec::param("fail_at", "", 0.0).integer(),
        ],
    )
});
impl Block for Bad {
    fn spec(&self) -> &BlockSpec {
        &BAD
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.n = 0.0;
        v[1] = 0.0;
        Ok(())
    }
    fn do_step(&mut self, _t: f64, _h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.n += 1.0;
        if self.n == v[2] {
            return Err(BlockError::Other(format!("do_step number {} refused", self.n)));
        }
        v[1] = if self.n >= v[0] { f64::NAN } else { self.n };
        Ok(())
    }
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        out.push(self.n);
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        let mut x = [0.0];
        restore_into(&mut x, s)?;
        self.n = x[0];
        Ok(())
    }
}
pub(crate) fn bad(name: &str, n_bad: f64) -> Instance {
    let mut i = Instance::new(name, Box::new(Bad { n: 0.0 }));
    i.set("n_bad", n_bad).unwrap();
    i
}

static SQRT: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Sqrt",
        "y = sqrt(u)",
        vec![VarSpec::input("u", "", 1.0), VarSpec::output("y", "").feedthrough(&[0])],
    )
});
pub(crate) fn sqrt(name: &str) -> Instance {
    pure(name, &SQRT, |v| v[1] = v[0].sqrt(), nothing)
}

// ---------------------------------------------------------------- Typed, Sink
static TYPED: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Typed",
        "integer and boolean ports",
        vec![
            VarSpec::input("ui", "", 0.0).integer(),
            VarSpec::input("ub", "", 0.0).boolean(),
            VarSpec::output("yi", "").integer().start(3.0),
            VarSpec::output("yb", "").boolean().start(1.0),
        ],
    )
});
pub(crate) fn typed(name: &str) -> Instance {
    pure(name, &TYPED, nothing, nothing)
}

static SINK: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new("Sink", "must be driven", vec![VarSpec::input("u", "", 0.0).no_start(), VarSpec::local("seen", "")])
});
pub(crate) fn sink(name: &str) -> Instance {
    pure(name, &SINK, nothing, |v| v[1] = v[0])
}

/// Builder with the given instances (in order) and connections.
pub(crate) fn builder(insts: Vec<Instance>, conns: &[(&str, &str)]) -> SystemBuilder {
    let mut b = SystemBuilder::new();
    for i in insts {
        b.add(i).unwrap();
    }
    for (s, d) in conns {
        b.connect(s, d).unwrap();
    }
    b
}
