//! A block that ends the simulation ([`BlockError::Terminated`], what an FMU's
//! `terminateSimulation` becomes): the run stops at the end of that block's step, after the
//! communication point there is computed and observed; later calls are refused; `strict` makes
//! it an error; a snapshot from before continues to the same end.

use super::*;

/// `Stop`: `y = t` (state-only, written at `t + h`); the step that reaches `t_stop` ends the
/// simulation.
struct Stop;
static STOP: LazyLock<BlockSpec> = LazyLock::new(|| {
    BlockSpec::new("Stop", "y = t; ends at t_stop", vec![VarSpec::param("t_stop", "s", 1.0), VarSpec::output("y", "s")])
});
impl Block for Stop {
    fn spec(&self) -> &BlockSpec {
        &STOP
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[1] = t0;
        Ok(())
    }
    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        v[1] = t + h;
        if t + h >= v[0] - 1e-9 {
            return Err(BlockError::Terminated { t: t + h, reason: "t_stop reached".into() });
        }
        Ok(())
    }
    fn state(&mut self, _out: &mut Vec<f64>) -> Result<(), BlockError> {
        Ok(())
    }
    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        restore_into(&mut [], s)
    }
}
fn stop(name: &str, t_stop: f64) -> Instance {
    let mut i = Instance::new(name, Box::new(Stop));
    i.set("t_stop", t_stop).unwrap();
    i
}

/// `stop → g (×2) → x (∫)`, with `stop` at rate `m`, recording `stop.y`, `g.y` and `x.x`.
fn system(m: u32, coupling: Coupling, strict: bool) -> (System, Handle<Recorder>) {
    let mut b = builder(vec![stop("stop", 0.5), gain("g", 2.0), integ("x")], &[("stop.y", "g.u"), ("g.y", "x.u")]);
    b.rate("stop", m).unwrap().coupling(coupling).strict("stop", strict).unwrap();
    let rec = b.observe(Recorder::new().record("stop.y", "t").record("g.y", "g").record("x.x", "x"));
    (b.build(0.1, 0.0).unwrap(), rec)
}

#[test]
fn the_run_ends_at_the_communication_point_where_the_block_asks() {
    for coupling in [Coupling::GaussSeidel, Coupling::Jacobi] {
        let (mut sys, rec) = system(1, coupling, false);
        let r = sys.run_until(2.0).unwrap();
        let e = r.ended.clone().expect("ended");
        assert_eq!((e.instance.as_str(), e.kind.as_str(), e.step, e.time, e.reached), ("stop", "Stop", 5, 0.5, 0.5));
        assert_eq!(e.to_string(), "instance 'stop' (Stop) ended the simulation at t = 0.5 s: t_stop reached");
        assert_eq!((r.steps, r.step_count, r.time), (5, 5, 0.5));
        let rows = sys.observer(rec).unwrap();
        assert_eq!(rows.time().len(), 6, "{coupling:?}: rows 0 .. 0.5 s");
        // The last step's values, and the communication point at 0.5 s computed from them.
        assert_eq!(rows.series("t").unwrap().last(), Some(&0.5));
        let g_last = if coupling == Coupling::GaussSeidel { 1.0 } else { 0.8 }; // Jacobi: one step of delay
        assert!((rows.series("g").unwrap().last().unwrap() - g_last).abs() < 1e-12, "{coupling:?}");
        // Later calls are refused with who ended it; terminate still works.
        for e in [sys.run_until(2.0).unwrap_err(), sys.step().unwrap_err(), sys.set("g.k", 1.0).unwrap_err()] {
            assert!(matches!(&e, Error::Ended { instance, step: 5, .. } if instance == "stop"), "{e}");
            assert!(e.to_string().starts_with("the simulation was ended by instance 'stop' at t = 0.5 s"), "{e}");
        }
        assert_eq!(sys.instance("stop").unwrap().phase(), torsion_core::Phase::Terminated);
        sys.terminate().unwrap();
    }
}

#[test]
fn a_slow_block_ends_the_run_at_the_end_of_its_macro_step() {
    // rate 3: steps 0 → 0.3 → 0.6; the one ending at 0.6 reaches t_stop = 0.5.
    let (mut sys, rec) = system(3, Coupling::GaussSeidel, false);
    let r = sys.run_until(2.0).unwrap();
    let e = r.ended.unwrap();
    assert_eq!((e.step, e.time), (6, 6.0 * 0.1));
    let rows = sys.observer(rec).unwrap();
    assert_eq!(rows.time().len(), 7);
    let t = rows.series("t").unwrap();
    // Held during the macro step, published at its end.
    let near = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    assert!(near(&t[3..], &[0.3, 0.3, 0.3, 0.6]), "{t:?}");
    assert!(near(&rows.series("g").unwrap()[6..], &[1.2]));
}

#[test]
fn strict_makes_it_an_error_and_a_snapshot_from_before_runs_to_the_same_end() {
    let (mut sys, _) = system(1, Coupling::GaussSeidel, true);
    let e = sys.run_until(2.0).unwrap_err();
    assert!(
        matches!(&e, Error::Instance(torsion_core::Error::Block { instance, source: BlockError::Terminated { .. }, .. }) if instance == "stop"),
        "{e}"
    );
    assert!(matches!(sys.run_until(2.0).unwrap_err(), Error::Failed { .. }));

    let (mut sys, rec) = system(1, Coupling::GaussSeidel, false);
    sys.run_until(0.2).unwrap();
    let snap = sys.snapshot().unwrap();
    let first = sys.run_until(2.0).unwrap().ended.unwrap();
    let x_end = *sys.observer(rec).unwrap().series("x").unwrap().last().unwrap();
    sys.restore(&snap).unwrap();
    let again = sys.run_until(2.0).unwrap().ended.unwrap();
    assert_eq!(first, again);
    assert_eq!(sys.observer(rec).unwrap().series("x").unwrap().last(), Some(&x_end));
}
