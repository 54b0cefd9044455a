//! Jacobi (libcosim) vs Gauss–Seidel: the delay on each kind of connection.

use super::*;

fn sink_input(coupling: Coupling, gains: usize, steps: u64) -> Vec<f64> {
    let mut insts = vec![ramp("src", 1.0, 0.0)];
    let mut conns = Vec::new();
    let mut prev = "src.y".to_string();
    let names: Vec<String> = (1..=gains).map(|i| format!("g{i}")).collect();
    for n in &names {
        insts.push(gain(n, 2.0));
    }
    insts.push(integ("sink"));
    let ins: Vec<String> = names.iter().map(|n| format!("{n}.u")).collect();
    let outs: Vec<String> = names.iter().map(|n| format!("{n}.y")).collect();
    for j in 0..gains {
        conns.push((prev.clone(), ins[j].clone()));
        prev = outs[j].clone();
    }
    conns.push((prev, "sink.u".to_string()));
    let conns: Vec<(&str, &str)> = conns.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
    let mut b = builder(insts, &conns);
    b.coupling(coupling);
    let rec = b.observe(Recorder::new().record("sink.u", "u"));
    let mut sys = b.build(0.5, 0.0).unwrap();
    sys.run_steps(steps).unwrap();
    sys.observer(rec).unwrap().series("u").unwrap().to_vec()
}

#[test]
fn one_feedthrough_block_jacobi_lags_gauss_seidel_by_exactly_one_step() {
    let gs = sink_input(Coupling::GaussSeidel, 1, 20);
    let jac = sink_input(Coupling::Jacobi, 1, 20);
    assert_eq!(gs.len(), 21);
    for (k, &x) in gs.iter().enumerate() {
        assert_eq!(x, 2.0 * (k as f64 * 0.5), "GS: no delay");
    }
    assert_eq!(jac[0], gs[0], "initialization propagates like libcosim");
    assert_eq!(&jac[1..], &gs[..20], "Jacobi = GS delayed by one base step");
}

#[test]
fn each_feedthrough_block_on_a_path_adds_one_step_in_jacobi() {
    let gs = sink_input(Coupling::GaussSeidel, 3, 20);
    let jac = sink_input(Coupling::Jacobi, 3, 20);
    assert_eq!(&jac[3..], &gs[..18]);
    assert_eq!(&jac[..3], &[gs[0]; 3], "before the delay line fills: the consistent value at t0");
}

#[test]
fn a_state_only_connection_has_no_delay_in_either_mode() {
    let run = |c: Coupling| {
        let mut b = builder(vec![integ("x"), ramp("src", 1.0, 0.0)], &[("src.y", "x.u")]);
        b.coupling(c);
        let rec = b.observe(Recorder::new().record("x.u", "u").record("src.y", "s"));
        let mut sys = b.build(0.5, 0.0).unwrap();
        sys.run_steps(10).unwrap();
        let r = sys.observer(rec).unwrap();
        (r.series("u").unwrap().to_vec(), r.series("s").unwrap().to_vec())
    };
    for c in [Coupling::GaussSeidel, Coupling::Jacobi] {
        let (u, s) = run(c);
        assert_eq!(u, s, "{c:?}");
    }
}
