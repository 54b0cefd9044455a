//! End-to-end: `torsion demo --out DIR` — the 000 bench at q = 0.2751 under IP
//! control with the 8000-ppr encoder and the ±3.84 N.m limit — writes its CSV and
//! the load speed settles to the reference.

use torsion::demo;

#[test]
fn demo_writes_the_csv_and_the_load_speed_settles_to_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let report = demo::run(dir.path()).unwrap();
    assert!(report.contains("q = 0.2751") && report.contains("overshoot"), "{report}");

    let path = dir.path().join("demo").join("bench_ip.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("time,w_ref,w_m,w_l,w_meas,tau_cmd,tau"));
    let rows: Vec<Vec<f64>> =
        lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect::<Vec<f64>>()).collect();
    // one row per 1 ms from 0 to T_END
    assert_eq!(rows.len(), (demo::T_END / 1e-3).round() as usize + 1);
    assert!(rows.iter().all(|r| r.len() == 7 && r.iter().all(|x| x.is_finite())));
    assert!((rows.last().unwrap()[0] - demo::T_END).abs() < 1e-12);

    let speed_quantum = std::f64::consts::TAU / (8000.0 * 1e-3);
    for r in &rows {
        let (t, w_ref, w_meas, tau_cmd, tau) = (r[0], r[1], r[4], r[5], r[6]);
        assert_eq!(w_ref, if t < demo::T_STEP - 1e-9 { 0.0 } else { demo::W_REF }, "step at t = {t}");
        // the measured speed is a whole number of encoder quanta (000 Sec. IV: 0.7854 rad/s)
        let k = w_meas / speed_quantum;
        assert!((k - k.round()).abs() < 1e-6, "w_meas = {w_meas} at t = {t}");
        // the applied torque is the controller's command through the ±3.84 N.m saturation
        assert_eq!(tau, tau_cmd.clamp(-3.84, 3.84), "tau = {tau} for tau_cmd = {tau_cmd} at t = {t}");
    }
    // the step is small enough to stay clear of the limit
    let peak = rows.iter().map(|r| r[6].abs()).fold(0.0, f64::max);
    assert!(peak < 0.5 * 3.84, "peak torque {peak}");

    // load speed in the last 0.5 s within 2 % of the reference, and on average within 0.5 %
    let tail: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] > demo::T_END - 0.5).collect();
    for r in &tail {
        assert!((r[3] - demo::W_REF).abs() < 0.02 * demo::W_REF, "w_l = {} at t = {}", r[3], r[0]);
    }
    let mean_wl = tail.iter().map(|r| r[3]).sum::<f64>() / tail.len() as f64;
    assert!((mean_wl - demo::W_REF).abs() < 0.005 * demo::W_REF, "mean w_l = {mean_wl}");
    // the IP design of 000 eq. 23 for q = 0.2751 < 0.3125 damps the step well (Fig. 5, Fig. 13)
    let max_wl = rows.iter().map(|r| r[3]).fold(f64::NEG_INFINITY, f64::max);
    assert!(max_wl < 1.1 * demo::W_REF, "overshoot: max w_l = {max_wl}");
    // a second run gives identical output (no hidden state, fixed-step, deterministic)
    let dir2 = tempfile::tempdir().unwrap();
    demo::run(dir2.path()).unwrap();
    assert_eq!(std::fs::read_to_string(dir2.path().join("demo/bench_ip.csv")).unwrap(), text);
}

/// The description `demo` writes is the system that ran: `torsion simulate` of it (README "Other
/// commands") reproduces the demo's CSV byte for byte.
#[test]
fn simulate_of_the_demo_description_writes_the_demo_csv() {
    let dir = tempfile::tempdir().unwrap();
    demo::run(dir.path()).unwrap();
    let json = dir.path().join("demo").join(demo::DESC_FILE);
    let out = dir.path().join("sim");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_torsion"))
        .args(["simulate", json.to_str().unwrap(), "--t-end", &demo::T_END.to_string(), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let demo_csv = std::fs::read(dir.path().join("demo/bench_ip.csv")).unwrap();
    let sim_csv = std::fs::read(out.join("ip_bench.csv")).unwrap();
    assert_eq!(sim_csv, demo_csv);
}
