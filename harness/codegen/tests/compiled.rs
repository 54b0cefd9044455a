//! `--compiled` runs (`torsion_codegen::compiled`) against the interpreted master: the CSV of the
//! recording byte for byte — the IP bench of 000 Sec. IV with a sinusoidal load torque (so `sin`
//! of the std math runs in the generated code) recorded every 7th step (decimation and the last
//! row) — and a second description of the same structure with other parameter values served by
//! the same library (the Monte Carlo case: no second build).
//!
//! A Monte Carlo study of the same bench through `compiled::StudyEngine` writes the master's
//! table byte for byte, its rows run by the library (none left to the master), and a row whose
//! values the master refuses (a negative inertia) is left to the master, whose error text it has.
//!
//! Cost: one release build of a small cdylib into `$CARGO_TARGET_DIR/codegen-tests-cache` when
//! the cache is cold (about 9 s wall), about 2 s when warm.

use std::path::{Path, PathBuf};
use torsion_codegen::compiled::{self, Cache};
use torsion_master::{Connection, InstanceDesc, SystemDesc};

fn cache() -> Cache {
    let base = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target"));
    Cache::at(base.join("codegen-tests-cache"))
}

fn bench() -> SystemDesc {
    let mut d = torsion_experiments::workloads::paper_ip().unwrap().desc().unwrap();
    d.instances.push(InstanceDesc::block("load", "Sine").with(&[("amplitude", 0.05), ("freq", 3.0), ("phase", 0.3)]));
    d.connections.push(Connection { from: "load.y".into(), to: "plant.tau_l".into() });
    d.recording.every = 7;
    d
}

fn csv_of(r: &torsion_master::Recorder) -> Vec<u8> {
    let mut v = Vec::new();
    r.write_csv_to(&mut v, "mem").unwrap();
    v
}

#[test]
fn a_compiled_run_writes_the_interpreted_csv_byte_for_byte_and_one_build_serves_other_values() {
    let t_end = 2.0;
    let d = bench();
    let want = csv_of(&d.simulate(t_end, |_| {}).unwrap().recorder);
    let (rec, c) = compiled::simulate(&d, t_end, &cache()).unwrap();
    let got = csv_of(&rec);
    assert_eq!(rec.len(), 2000 / 7 + 2, "rows every 7th step and the last");
    assert!(
        got == want,
        "compiled CSV differs:\n{}\nvs\n{}",
        String::from_utf8_lossy(&got[..400]),
        String::from_utf8_lossy(&want[..400])
    );

    let mut d2 = d.clone();
    d2.set_param("plant.Jl", 7e-3).unwrap();
    d2.set_param("ctrl.Kp", 0.05).unwrap();
    d2.set_param("load.freq", 5.0).unwrap();
    let want2 = csv_of(&d2.simulate(t_end, |_| {}).unwrap().recorder);
    let (rec2, c2) = compiled::simulate(&d2, t_end, &cache()).unwrap();
    assert_eq!(c2.key, c.key, "same structure, same library");
    assert!(c2.cached, "the second run builds nothing");
    assert!(csv_of(&rec2) == want2, "compiled CSV of the second parameter set differs");
    assert!(want2 != want, "the parameters changed the run");
}

#[test]
fn a_study_through_the_generated_code_writes_the_masters_table_byte_for_byte() {
    use std::sync::Arc;
    use torsion_master::study::{Dist, Exec, Metric, MetricOptions, MetricSpec, Plan, Study};
    let d = bench();
    let jl = d.param_value("plant.Jl").unwrap();
    let kp = d.param_value("ctrl.Kp").unwrap();
    let m = |alias: &str, name: &str| MetricSpec { alias: alias.into(), metric: Metric::parse(alias, name).unwrap() };
    let metrics = vec![
        m("w_l", "overshoot"),
        m("w_l", "settling_time"),
        m("tau", "frac_at_limit"),
        m("tau", "max_abs"),
        m("w_m", "rms"),
        m("w_m", "peak_to_peak"),
        m("w_l", "diverged"),
    ];
    let mut o = MetricOptions { limit: Some(0.3), tol: 1e-9, window: Some((0.5, 1.5)), ..MetricOptions::default() };
    o.step.t_step = Some(0.1);
    let plan = |jl_lo: f64| Plan::MonteCarlo {
        paths: vec!["plant.Jl".into(), "ctrl.Kp".into()],
        dists: vec![
            Dist::new("uniform", jl_lo, 1.2 * jl, "plant.Jl").unwrap(),
            Dist::new("uniform", kp, 1.5 * kp, "ctrl.Kp").unwrap(),
        ],
        n: 12,
        seed: 5,
    };
    let exec = Exec { threads: Some(2), shard: None };
    // the second study draws negative inertias too: those rows fail in the master's checks
    for (jl_lo, failing) in [(0.8 * jl, false), (-2.0 * jl, true)] {
        let st = Study::new(d.clone(), 1.5, plan(jl_lo), metrics.clone(), o).unwrap();
        let want = st.run(&exec, &|| {}).unwrap();
        let engine = Arc::new(compiled::StudyEngine::new(&d, &cache()).unwrap());
        let got = st.clone().with_engine(engine.clone()).run(&exec, &|| {}).unwrap();
        assert!(got.to_csv().unwrap() == want.to_csv().unwrap(), "the tables differ (failing rows: {failing})");
        assert_eq!(engine.rows_run() + want.failed(), 12, "every row that ran to its end ran compiled");
        let text = String::from_utf8(want.to_csv().unwrap()).unwrap();
        assert_eq!(want.failed() > 0, failing, "negative inertias fail: {} rows\n{text}", want.failed());
    }
}
