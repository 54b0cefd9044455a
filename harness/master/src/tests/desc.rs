//! `SystemDesc`: the JSON format (round trip, exact numbers, errors with paths) and the build
//! path (a description builds the same system as the builder calls it stands for).

use crate::bench::{add_bench, Controller, Experiment, Layout, Mesh};
use crate::desc::{Change, InstanceDesc};
use crate::*;
use torsion_blocks::plant::BenchParams;
use torsion_blocks::{instantiate, Arg, Args};

fn ip_bench() -> Experiment {
    // 000 Fig. 13 loop at q = 0.2751; the gains are not the design's (any stable pair will do here)
    Experiment::new(BenchParams::paper(0, 5).unwrap(), Controller::Ip, (0.07244, 0.21128, 0.0, 0.0))
}

fn json_err(text: &str) -> (String, String) {
    match SystemDesc::from_json(text, "x.json") {
        Err(Error::Json { file, path, msg, line, column }) => {
            assert_eq!(file, "x.json");
            assert!(line >= 1 && column >= 1, "{line}:{column}");
            (path, msg)
        }
        other => panic!("expected a JSON error, got {other:?}"),
    }
}

/// A small valid description as JSON, with `patch` applied to its text.
fn patched(from: &str, to: &str) -> String {
    let d = ip_bench().desc().unwrap().to_json();
    assert!(d.contains(from), "{from} not in the description");
    d.replacen(from, to, 1)
}

#[test]
fn json_round_trips_exactly_and_is_a_fixed_point() {
    let mut d = ip_bench().desc().unwrap();
    // numbers that only the shortest round-trip form keeps: 0.1 + 0.2, a subnormal, 1/3
    d.instances[0].params.set("amplitude", 0.1 + 0.2);
    d.instances[1].params.set("Kp", 1.0 / 3.0);
    d.start_time = 5e-324;
    d.title = Some("IP bench, q = 0.2751".into());
    d.stop_time = Some(3.0);
    d.changes.push(Change { t: 1.0, path: "ref.amplitude".into(), value: 12.5 });
    d.instances.push(InstanceDesc {
        args: Args::from([("table".to_string(), Arg::Table(vec![(0.0, 1.0), (2.0, -0.5)]))]),
        ..InstanceDesc::block("tab", "Table")
    });
    let text = d.to_json();
    let back = SystemDesc::from_json(&text, "x.json").unwrap();
    assert_eq!(back, d);
    assert_eq!(back.instances[0].params.get("amplitude").unwrap().to_bits(), (0.1f64 + 0.2).to_bits());
    assert_eq!(back.start_time.to_bits(), 5e-324f64.to_bits());
    assert_eq!(back.to_json(), text, "to_json of a read description reproduces the bytes");
    assert!(text.starts_with("{\n  \"format\": \"torsion-system\",\n  \"version\": 1,\n") && text.ends_with("}\n"));
    // parameters keep the order they were set in; setting again keeps the place
    let mut p = d.instances[1].params.clone();
    p.set("Kp", 2.0);
    assert_eq!(p.0.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>()[..3], ["Ki", "Kp", "Ts"]);
}

#[test]
fn shape_errors_name_the_json_path() {
    let (path, msg) = json_err(&patched("\"base_step\"", "\"base_stpe\""));
    assert_eq!(path, "base_stpe");
    assert!(msg.contains("unknown field `base_stpe`"), "{msg}");
    let (path, msg) = json_err(&patched("\"amplitude\": 10.0", "\"amplitude\": \"NaN\""));
    assert_eq!(path, "instances[0].params.amplitude");
    assert!(msg.contains("invalid type: string \"NaN\", expected f64"), "{msg}");
    let (path, _) = json_err(&patched("\"every\": 1", "\"every\": -1"));
    assert_eq!(path, "recording.every");
    let (path, msg) = json_err(&patched("\"name\": \"enc\",", "\"name\": \"enc\", \"colour\": 1,"));
    assert_eq!(path, "instances[2].colour");
    assert!(msg.contains("unknown field `colour`"), "{msg}");
    let (path, msg) = json_err(&patched("\"amplitude\": 10.0", "\"amplitude\": 1e999"));
    assert_eq!(path, "instances[0].params.amplitude");
    assert!(msg.contains("out of range"), "{msg}");
    let (path, msg) = json_err(&patched("\"kind\": \"Encoder\"", "\"kind\": \"fmu\""));
    assert_eq!(path, "instances[2]");
    assert!(msg.contains("needs a \"path\""), "{msg}");
    let (path, msg) = json_err(&patched("\"Ts\": 0.001,", "\"Ts\": 0.001, \"Ts\": 0.002,"));
    assert_eq!(path, "instances[1].params");
    assert!(msg.contains("'Ts' is given twice"), "{msg}");
    let (path, _) = json_err("{\"format\": \"torsion-system\", \"version\": 1, \"base_step\": 0.001} trailing");
    assert_eq!(path, ".");
    assert!(matches!(
        SystemDesc::from_json(&patched("\"version\": 1", "\"version\": 7"), "x.json"),
        Err(Error::DescVersion { found: 7, supported: 1 })
    ));
    assert!(matches!(
        SystemDesc::from_json(&patched("torsion-system", "ssp"), "x.json"),
        Err(Error::DescFormat { found }) if found == "ssp"
    ));
}

/// `check` of the description patched from `from` to `to`: the JSON path and the inner error.
fn check_err(from: &str, to: &str) -> (String, Error) {
    let d = SystemDesc::from_json(&patched(from, to), "x.json").unwrap();
    match d.check() {
        Err(Error::At { at, source }) => (at, *source),
        other => panic!("expected an error at a path, got {other:?}"),
    }
}

#[test]
fn system_errors_name_the_element_and_the_builder_facts() {
    let (at, e) = check_err("\"kind\": \"Encoder\"", "\"kind\": \"Encodr\"");
    assert_eq!(at, "instances[2]");
    assert!(
        matches!(&e, Error::Build(b) if matches!(&**b, torsion_blocks::BuildError::UnknownKind { kind, .. } if kind == "Encodr"))
    );
    let (at, e) = check_err("\"from\": \"ref.y\"", "\"from\": \"rf.y\"");
    assert_eq!(at, "connections[0]");
    assert!(matches!(&e, Error::UnknownInstance { name, .. } if name == "rf"), "{e}");
    let (at, e) = check_err("\"to\": \"enc.phi\"", "\"to\": \"enc.theta\"");
    assert_eq!(at, "connections[1]");
    assert!(matches!(&e, Error::UnknownVariable { instance, name, .. } if instance == "enc" && name == "theta"));
    let (at, e) = check_err("\"to\": \"enc.phi\"", "\"to\": \"ctrl.r\"");
    assert_eq!(at, "connections[1]");
    assert!(matches!(&e, Error::DrivenTwice { input, .. } if input == "ctrl.r"), "{e}");
    let (at, e) = check_err("\"Ts\": 0.001,\n        \"ppr\"", "\"Ts\": -0.001,\n        \"ppr\"");
    assert_eq!(at, "instances[2]");
    let msg = e.to_string();
    assert!(msg.contains("enc") && msg.contains("Ts") && msg.contains("-0.001"), "{msg}");
    let (at, e) = check_err("\"alias\": \"w_m\"", "\"alias\": \"w_ref\"");
    assert_eq!(at, "recording.vars[1].alias");
    assert!(e.to_string().contains("'w_ref' is used twice"), "{e}");
    let (at, e) = check_err("\"path\": \"plant.w_l\"", "\"path\": \"plant.w_x\"");
    assert_eq!(at, "recording.vars[2].path");
    assert!(matches!(&e, Error::UnknownVariable { name, .. } if name == "w_x"));
    // a start value on an input that a connection drives is refused where it is set
    let mut d = ip_bench().desc().unwrap();
    d.instances[1].params.set("r", 3.0);
    match d.check() {
        Err(Error::At { at, source }) => {
            assert_eq!(at, "instances[1].params.r");
            assert!(
                matches!(*source, Error::ConnectedInput { ref input, ref from } if input == "ctrl.r" && from == "ref.y")
            );
        }
        other => panic!("{other:?}"),
    }
    // checks that only the build can make (an unconnected input without start value) come through as they are
    let mut d = ip_bench().desc().unwrap();
    d.connections.retain(|c| c.to != "enc.phi");
    assert!(matches!(d.check(), Ok(()) | Err(Error::Unconnected { .. })));
}

#[test]
fn a_description_builds_the_system_its_builder_calls_make() {
    // The IP bench desc against the same loop wired by hand through SystemBuilder and add_bench:
    // every recorded value bit for bit, both couplings and both layouts.
    for split in [false, true] {
        for coupling in [Coupling::GaussSeidel, Coupling::Jacobi] {
            let mut x = ip_bench();
            let p = x.params;
            if split {
                x.layout = Layout::Split(Mesh::suggested(&p, 0.01));
            }
            let mut d = x.desc().unwrap();
            d.coupling = coupling;
            let sim = d.simulate(0.5, |_| {}).unwrap();

            let mut b = SystemBuilder::new();
            b.coupling(coupling);
            let a = Args::new();
            b.add(instantiate("ref", "Step", &a, &[("amplitude", 10.0)]).unwrap()).unwrap();
            let c = [("Ts", p.ts), ("Kp", 0.07244), ("Ki", 0.21128), ("u_min", -3.84), ("u_max", 3.84)];
            b.add(instantiate("ctrl", "IP", &a, &c).unwrap()).unwrap();
            b.add(instantiate("enc", "Encoder", &a, &[("Ts", p.ts), ("ppr", 8000.0)]).unwrap()).unwrap();
            let ports = add_bench(&mut b, "plant", &p, x.layout).unwrap();
            // add_bench names the split parts plant_rotor, ...; the description uses rotor, ...
            let fix = |s: &str| if split { s.replacen("plant_", "", 1) } else { s.to_string() };
            b.connect("ref.y", "ctrl.r").unwrap();
            b.connect(&ports.phi_m, "enc.phi").unwrap();
            b.connect("enc.w", "ctrl.y").unwrap();
            b.connect("ctrl.u", &ports.tau_m).unwrap();
            let rec = b.observe(
                Recorder::new()
                    .record("ref.y", "w_ref")
                    .record(&ports.w_m, "w_m")
                    .record(&ports.w_l, "w_l")
                    .record("enc.w", "w_meas")
                    .record("ctrl.u_unsat", "tau_cmd")
                    .record("ctrl.u", "tau"),
            );
            let mut sys = b.build(x.h(), 0.0).unwrap();
            sys.run_until(0.5).unwrap();
            let r = sys.observer(rec).unwrap();
            assert_eq!(fix(&ports.w_l), d.recording.vars[2].path);
            assert_eq!(fix(&ports.tau_m), d.connections.iter().find(|c| c.from == "ctrl.u").unwrap().to);
            for alias in ["w_ref", "w_m", "w_l", "w_meas", "tau_cmd", "tau"] {
                let (a, b) = (sim.recorder.series(alias).unwrap(), r.series(alias).unwrap());
                assert_eq!(a.len(), b.len());
                let same = a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
                assert!(same, "split {split}, {coupling:?}: {alias} differs");
            }
            let wl = sim.recorder.series("w_l").unwrap();
            assert!(wl.iter().any(|&w| w > 5.0), "split {split}, {coupling:?}: the loop moves the load");
        }
    }
}

#[test]
fn end_times_must_be_on_the_grid_and_after_the_start() {
    let d = ip_bench().desc().unwrap();
    assert_eq!(d.steps_to(0.5).unwrap(), 500);
    assert!(matches!(d.steps_to(0.0015), Err(Error::OffGrid { t, .. }) if t == 0.0015));
    assert!(matches!(d.steps_to(0.0004), Err(Error::OffGrid { .. })));
    assert!(matches!(d.steps_to(0.0), Err(Error::InThePast { .. })));
    assert!(matches!(d.simulate(-1.0, |_| {}), Err(Error::InThePast { .. }) | Err(Error::OffGrid { .. })));
    // the scripted changes of a description fire on the grid: the reference amplitude set at
    // 0.2 s (Step's output is state-only, computed by do_step: it shows from the next point on)
    let mut d = ip_bench().desc().unwrap();
    d.instances[0].params.set("amplitude", 0.0);
    d.changes.push(Change { t: 0.2, path: "ref.amplitude".into(), value: 10.0 });
    let sim = d.simulate(0.3, |_| {}).unwrap();
    let (t, w) = (sim.recorder.time(), sim.recorder.series("w_ref").unwrap());
    for (ti, wi) in t.iter().zip(w) {
        assert_eq!(*wi, if *ti < 0.201 - 1e-9 { 0.0 } else { 10.0 }, "w_ref at t = {ti}");
    }
}

#[test]
fn bench_experiment_refuses_options_the_controller_does_not_have() {
    let mut x = ip_bench();
    x.td = 0.1;
    assert!(matches!(x.desc(), Err(Error::BenchOption { option: "td", .. })));
    let mut x = ip_bench();
    (x.controller, x.kd) = (Controller::Mip, 1e-3);
    assert!(matches!(x.desc(), Err(Error::BenchOption { option: "kd", controller, .. }) if controller == "MIP"));
    let mut x = ip_bench();
    x.limit = 0.0;
    assert!(matches!(x.desc(), Err(Error::BenchOption { option: "limit", value, .. }) if value == 0.0));
}

mod fuzz {
    //! The JSON reader on arbitrary bytes and on mutated valid files: always `Ok` or one
    //! error (never a panic), and an `Ok` description checks without a panic too.
    //! `PROPTEST_CASES=20000 cargo test -p torsion-master desc::fuzz` runs it longer.
    use super::*;
    use proptest::prelude::*;

    fn valid() -> String {
        let mut x = ip_bench();
        x.layout = Layout::Split(Mesh::suggested(&x.params, 0.01));
        x.load_torque = 0.5;
        x.desc().unwrap().to_json()
    }

    fn read(text: &str) {
        if let Ok(d) = SystemDesc::from_json(text, "f.json") {
            let _ = d.check();
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
        #[test]
        fn arbitrary_text_is_refused_or_read(s in "\\PC{0,200}") {
            read(&s);
        }

        #[test]
        fn mutated_files_are_refused_or_read(
            edits in proptest::collection::vec((any::<prop::sample::Index>(), 0usize..6, "[-0-9a-z.\"{}\\[\\]:,e]{0,4}"), 1..4)
        ) {
            let mut s = valid().into_bytes();
            for (at, len, with) in edits {
                let i = at.index(s.len());
                let j = (i + len).min(s.len());
                s.splice(i..j, with.bytes());
            }
            if let Ok(text) = std::str::from_utf8(&s) {
                read(text);
            }
        }
    }
}

/// `isolate` and `call_timeout` belong to kind `fmu`; `call_timeout` is in (0, 86400] s; both
/// survive a round trip and are not written when not set.
#[test]
fn isolate_and_call_timeout_are_for_fmus_and_bounded() {
    let (path, msg) = json_err(&patched("\"kind\": \"Encoder\"", "\"kind\": \"Encoder\", \"isolate\": true"));
    assert_eq!(path, "instances[2]");
    assert!(
        msg.contains("\"isolate\" and \"call_timeout\" are only for kind \"fmu\", not for kind \"Encoder\""),
        "{msg}"
    );
    let fmu = "\"kind\": \"fmu\", \"path\": \"enc.fmu\"";
    for bad in ["0.0", "-1.0", "86401.0"] {
        let (path, msg) = json_err(&patched("\"kind\": \"Encoder\"", &format!("{fmu}, \"call_timeout\": {bad}")));
        assert_eq!(path, "instances[2]");
        assert!(msg.contains("s is outside (0, 86400] s"), "{bad}: {msg}");
    }
    let text = patched("\"kind\": \"Encoder\"", &format!("{fmu}, \"isolate\": true, \"call_timeout\": 2.5"));
    let d = SystemDesc::from_json(&text, "x.json").unwrap();
    assert!(d.instances[2].isolate);
    assert_eq!(d.instances[2].call_timeout, Some(2.5));
    assert_eq!(SystemDesc::from_json(&d.to_json(), "x.json").unwrap(), d);
    assert!(!ip_bench().desc().unwrap().to_json().contains("isolate"), "not written when false");
}
