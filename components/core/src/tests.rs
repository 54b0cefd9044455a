//! Lifecycle and checking tests of [`Instance`] on a minimal block:
//! `y' = k·u` (state output) and `z = k·u` (direct feedthrough).

use crate::*;
use std::sync::LazyLock;

const K: usize = 0;
const U: usize = 1;
const Y: usize = 2;
const Z: usize = 3;

static SPEC: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new(
        "Integrator",
        "y' = k u, z = k u",
        vec![
            VarSpec::tunable("k", "1/s", 2.0).positive().describe("gain"),
            VarSpec::input("u", "", 0.0),
            VarSpec::output("y", ""),
            VarSpec::output("z", "").feedthrough(&[U]),
            VarSpec::param("n", "", 1.0).integer().range(1.0, 10.0),
        ],
    )
});

struct Integrator {
    x: f64,
    k: f64,
}

impl Block for Integrator {
    fn spec(&self) -> &BlockSpec {
        &SPEC
    }
    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        if v[K] > 100.0 {
            return Err(BlockError::out_of_range("k", v[K], "(0, 100]"));
        }
        self.k = v[K];
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.x = 0.0;
        v[Y] = self.x;
        self.evaluate(0.0, v)?;
        Ok(())
    }
    fn evaluate(&mut self, _t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[Z] = self.k * v[U];
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.x += h * self.k * v[U];
        v[Y] = self.x;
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

fn inst() -> Instance {
    Instance::new("int1", Box::new(Integrator { x: 0.0, k: 0.0 }))
}

#[test]
fn spec_is_valid_and_lists_feedthrough() {
    assert_eq!(SPEC.validate(), Ok(()));
    assert!(SPEC.has_feedthrough());
    assert_eq!(SPEC.vr("z"), Some(Z as u32));
    assert_eq!(SPEC.vars[Z].depends_on, vec![U as u32]);
    assert!(SPEC.vars[Y].depends_on.is_empty());
}

#[test]
fn lifecycle_steps_and_feedthrough_is_lazy() {
    let mut i = inst();
    i.set_real(&[U as u32], &[3.0]).unwrap();
    i.initialize(0.0).unwrap();
    assert_eq!(i.get("z").unwrap(), 6.0);
    i.step(0.5).unwrap();
    assert_eq!(i.get("y").unwrap(), 3.0);
    assert_eq!(i.time(), 0.5);
    i.set_real(&[U as u32], &[1.0]).unwrap();
    assert_eq!(i.get("z").unwrap(), 2.0, "feedthrough output follows the new input before any step");
    i.terminate().unwrap();
    assert_eq!(i.phase(), Phase::Terminated);
}

#[test]
fn illegal_calls_are_errors_not_panics() {
    let mut i = inst();
    assert!(matches!(i.step(0.1), Err(Error::IllegalCall { call: "do_step", phase: Phase::Instantiated, .. })));
    assert!(matches!(i.exit_initialization(), Err(Error::IllegalCall { .. })));
    i.initialize(0.0).unwrap();
    assert!(matches!(i.enter_initialization(0.0), Err(Error::IllegalCall { .. })));
    // a fixed parameter cannot change while stepping
    let e = i.set("n", 2.0).unwrap_err();
    assert!(e.to_string().contains("'n'"), "{e}");
    // outputs are never settable
    assert!(matches!(i.set_real(&[Y as u32], &[1.0]), Err(Error::Forbidden { .. })));
    // unknown value reference, wrong type, length mismatch
    assert!(matches!(i.get_real(&[99], &mut [0.0]), Err(Error::UnknownValueRef { vr: 99, .. })));
    assert!(matches!(i.get_integer(&[Y as u32], &mut [0]), Err(Error::Forbidden { .. })));
    assert!(matches!(i.set_real(&[U as u32, K as u32], &[1.0]), Err(Error::LengthMismatch { .. })));
    assert!(matches!(i.step(0.0), Err(Error::Block { .. })));
    assert!(matches!(i.step(f64::NAN), Err(Error::Block { .. })));
}

#[test]
fn out_of_range_names_instance_variable_value_and_range() {
    let mut i = inst();
    let e = i.set("k", -1.0).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("int1") && msg.contains("Integrator") && msg.contains("k = -1"), "{msg}");
    assert!(msg.contains("(0, inf)"), "{msg}");
    assert!(i.set("u", f64::NAN).is_err(), "non-finite input rejected");
    // block-level validation in configure
    i.set("k", 500.0).unwrap();
    let e = i.initialize(0.0).unwrap_err();
    assert!(e.to_string().contains("k = 500"), "{e}");
}

#[test]
fn tunable_retune_is_applied_and_rejected_values_are_rolled_back() {
    let mut i = inst();
    i.set("u", 1.0).unwrap();
    i.initialize(0.0).unwrap();
    i.set("k", 4.0).unwrap();
    assert_eq!(i.get("z").unwrap(), 4.0);
    assert!(i.set("k", 1000.0).is_err());
    assert_eq!(i.get("k").unwrap(), 4.0, "rejected retune leaves the old value");
    assert_eq!(i.phase(), Phase::Stepping);
}

#[test]
fn snapshot_restore_continues_identically() {
    let mut a = inst();
    a.set("u", 1.5).unwrap();
    a.initialize(0.0).unwrap();
    a.step(0.1).unwrap();
    let snap = a.snapshot().unwrap();
    a.step(0.1).unwrap();
    let y_direct = a.get("y").unwrap();
    let mut b = inst();
    b.restore(&snap).unwrap();
    b.step(0.1).unwrap();
    assert_eq!(b.get("y").unwrap(), y_direct);
    assert_eq!(b.time(), a.time());
}

#[test]
fn reset_returns_to_start_values() {
    let mut i = inst();
    i.set("k", 3.0).unwrap();
    i.initialize(0.0).unwrap();
    i.reset();
    assert_eq!(i.phase(), Phase::Instantiated);
    assert_eq!(i.values()[K], 2.0);
}

#[test]
fn a_non_finite_feedthrough_output_is_an_error_on_get_not_a_value() {
    // z = k u = 2 * 1e308 overflows to inf: the lazy evaluate of get must refuse it
    let mut i = inst();
    i.initialize(0.0).unwrap();
    i.set_real(&[U as ValueRef], &[1e308]).unwrap();
    let mut z = [0.0];
    let e = i.get_real(&[Z as ValueRef], &mut z).unwrap_err();
    assert!(matches!(&e, Error::Block { source: BlockError::NonFinite { var, .. }, .. } if var == "z"), "{e}");
    assert_eq!(z, [0.0], "nothing handed out");
    assert_eq!(i.phase(), Phase::Failed);
}
