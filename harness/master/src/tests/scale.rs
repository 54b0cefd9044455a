//! Building scales linearly: the incremental Gauss–Seidel sweep gives exactly the events of the
//! sweep that rescans every instance (random systems), its work grows linearly with the system
//! (an operation count, not a clock), and descriptions of many instances build with unique-name
//! and driven-twice checks by hash.

use super::*;
use crate::schedule::{gauss_seidel, gauss_seidel_counted, gauss_seidel_rescan, Conn};
use crate::view::VarId;
use proptest::prelude::*;
use std::cell::Cell;
use torsion_core::Causality;

/// One of the private blocks by number: Gain, TwoPath, Integ (state only), Ramp (source).
fn block(kind: u8, name: &str) -> Instance {
    match kind % 4 {
        0 => gain(name, 2.0),
        1 => two_path(name),
        2 => integ(name),
        _ => ramp(name, 1.0, 0.0),
    }
}

/// Instances of `kinds`, every input driven by the output `pick[j]` chooses (or none), as resolved connections.
fn system(kinds: &[u8], pick: &[(bool, usize)]) -> (Vec<Instance>, Vec<Conn>) {
    let insts: Vec<Instance> = kinds.iter().enumerate().map(|(i, &k)| block(k, &format!("b{i}"))).collect();
    let vars = |c: Causality| -> Vec<VarId> {
        let mut v = Vec::new();
        for (i, inst) in insts.iter().enumerate() {
            for vr in inst.spec().with_causality(c) {
                v.push(VarId { inst: i as u32, vr });
            }
        }
        v
    };
    let (ins, outs) = (vars(Causality::Input), vars(Causality::Output));
    let mut conns = Vec::new();
    for (j, d) in ins.iter().enumerate() {
        let (on, k) = pick[j % pick.len()];
        if on && !outs.is_empty() {
            let s = outs[(k + j) % outs.len()];
            conns.push(Conn { src: s.inst, src_vr: s.vr, dst: d.inst, dst_vr: d.vr });
        }
    }
    (insts, conns)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn the_incremental_sweep_gives_the_events_of_the_rescanning_sweep(
        kinds in proptest::collection::vec(0u8..4, 1..24),
        pick in proptest::collection::vec((any::<bool>(), 0usize..64), 1..48),
    ) {
        let (insts, conns) = system(&kinds, &pick);
        match (gauss_seidel(&insts, &conns), gauss_seidel_rescan(&insts, &conns)) {
            (Ok(a), Ok(b)) => {
                prop_assert_eq!(a.events, b.events);
                prop_assert_eq!(a.copies, b.copies);
                prop_assert_eq!(a.late, b.late);
            }
            (Err(a), Err(b)) => prop_assert_eq!(a.to_string(), b.to_string()),
            (a, b) => prop_assert!(false, "{:?} vs {:?}", a.map(|s| s.events), b.map(|s| s.events)),
        }
    }
}

/// A chain of `n` gains inserted sink-first (the order that made the rescanning sweep look at
/// every instance before each event): its schedule's work count.
fn chain_work(n: usize) -> u64 {
    let insts: Vec<Instance> = (0..n).map(|i| gain(&format!("g{i}"), 1.0)).collect();
    let conns: Vec<Conn> = (1..n).map(|i| Conn { src: i as u32, src_vr: 2, dst: (i - 1) as u32, dst_vr: 1 }).collect();
    let work = Cell::new(0);
    let s = gauss_seidel_counted(&insts, &conns, &work).unwrap();
    assert_eq!(s.events.len(), n);
    assert_eq!(s.events[0].inst as usize, n - 1, "the chain's source is evaluated first");
    work.get()
}

#[test]
fn the_schedules_work_grows_linearly_with_the_chain() {
    let (a, b) = (chain_work(5_000), chain_work(20_000));
    // linear: 4x the chain, 4x the work (the rescanning sweep: 16x)
    assert!(b as f64 <= 4.05 * a as f64, "work {a} for 5 000 gains, {b} for 20 000");
    assert!(a <= 20 * 5_000, "work {a} for 5 000 gains: a few visits per instance");
}

#[test]
fn a_system_of_many_instances_builds_and_names_its_duplicates_and_double_drives() {
    let n = 20_000;
    let mut b = SystemBuilder::new();
    for i in 0..n {
        b.add(gain(&format!("g{i}"), 1.0)).unwrap();
    }
    for i in 1..n {
        b.connect(&format!("g{i}.y"), &format!("g{}.u", i - 1)).unwrap();
    }
    let e = b.add(gain("g7", 1.0)).err().unwrap();
    assert!(matches!(&e, Error::DuplicateInstance { name } if name == "g7"), "{e}");
    let e = b.connect("g9.y", "g3.u").err().unwrap();
    match &e {
        Error::DrivenTwice { input, first, second } => {
            assert_eq!((input.as_str(), first.as_str(), second.as_str()), ("g3.u", "g4.y", "g9.y"))
        }
        e => panic!("{e}"),
    }
    assert!(b.instance("g19999").is_some() && b.instance("g20000").is_none());
    let rec = b.observe(Recorder::new().record("g0.y", "y0").record(&format!("g{}.y", n - 1), "yn"));
    let mut sys = b.build(0.01, 0.0).unwrap();
    assert_eq!(sys.evaluation_order().len(), n);
    sys.run_steps(2).unwrap();
    assert_eq!(sys.observer(rec).unwrap().len(), 3);
}
