//! `SystemDesc`: the JSON format (round trip, exact numbers, errors with paths) and the build
//! path (a description builds the same system as the builder calls it stands for).

use crate::desc::{Change, InstanceDesc, Params};
use crate::*;
use torsion_blocks::{Arg, Args};

/// The IP loop of the paper-000 bench at q = 0.2751 as a description: `ref` Step 10 rad/s →
/// `ctrl` IP (Kp = 0.07244, Ki = 0.21128: any stable pair, not the design's; ±3.84 N.m) →
/// `plant` TwoMass, `enc` Encoder (8000 ppr) → `ctrl.y`; 1 ms. The bytes are
/// `torsion_experiments::Experiment::desc` of that loop (pinned there).
pub(crate) fn ip_bench() -> SystemDesc {
    SystemDesc::from_json(include_str!("ip_bench.json"), "ip_bench.json").unwrap()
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
    let d = ip_bench().to_json();
    assert!(d.contains(from), "{from} not in the description");
    d.replacen(from, to, 1)
}

#[test]
fn json_round_trips_exactly_and_is_a_fixed_point() {
    let mut d = ip_bench();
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
    assert_eq!(p.iter().map(|(n, _)| n).collect::<Vec<_>>()[..3], ["Ki", "Kp", "Ts"]);
    assert_eq!(p.get("Kp"), Some(2.0));
}

/// Parameters are indexed by name: 200 000 of them (an FMU's every input) read, keep their order,
/// are found and set in place, and a name given twice is named — in linear time (the duplicate
/// check and `set` scanned the list: quadratic, minutes at this size).
#[test]
fn a_description_with_200000_parameters_reads_in_order_and_names_a_duplicate() {
    let n = 200_000;
    let body: Vec<String> = (0..n).map(|i| format!("\"v{}\": {i}", (i * 7919) % n)).collect();
    let text = format!("{{{}}}", body.join(", "));
    let mut p: Params = serde_json::from_str(&text).unwrap();
    assert_eq!(p.len(), n);
    assert_eq!(p.iter().nth(1), Some(("v7919", 1.0)));
    assert_eq!(p.get("v0"), Some(0.0));
    p.set("v7919", -1.0);
    assert_eq!((p.len(), p.iter().nth(1)), (n, Some(("v7919", -1.0))));
    let twice = format!("{{{}, \"v7919\": 3}}", body.join(", "));
    let e = serde_json::from_str::<Params>(&twice).unwrap_err().to_string();
    assert!(e.contains("'v7919' is given twice"), "{e}");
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
    let mut d = ip_bench();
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
    let mut d = ip_bench();
    d.connections.retain(|c| c.to != "enc.phi");
    assert!(matches!(d.check(), Ok(()) | Err(Error::Unconnected { .. })));
}

#[test]
fn end_times_must_be_on_the_grid_and_after_the_start() {
    let d = ip_bench();
    assert_eq!(d.steps_to(0.5).unwrap(), 500);
    assert!(matches!(d.steps_to(0.0015), Err(Error::OffGrid { t, .. }) if t == 0.0015));
    assert!(matches!(d.steps_to(0.0004), Err(Error::OffGrid { .. })));
    assert!(matches!(d.steps_to(0.0), Err(Error::InThePast { .. })));
    assert!(matches!(d.simulate(-1.0, |_| {}), Err(Error::InThePast { .. }) | Err(Error::OffGrid { .. })));
    // the scripted changes of a description fire on the grid: the reference amplitude set at
    // 0.2 s (Step's output is state-only, computed by do_step: it shows from the next point on)
    let mut d = ip_bench();
    d.instances[0].params.set("amplitude", 0.0);
    d.changes.push(Change { t: 0.2, path: "ref.amplitude".into(), value: 10.0 });
    let sim = d.simulate(0.3, |_| {}).unwrap();
    let (t, w) = (sim.recorder.time(), sim.recorder.series("w_ref").unwrap());
    for (ti, wi) in t.iter().zip(w) {
        assert_eq!(*wi, if *ti < 0.201 - 1e-9 { 0.0 } else { 10.0 }, "w_ref at t = {ti}");
    }
}

mod fuzz {
    //! The JSON reader on arbitrary bytes and on mutated valid files: always `Ok` or one
    //! error (never a panic), and an `Ok` description checks without a panic too.
    //! `PROPTEST_CASES=20000 cargo test -p torsion-master desc::fuzz` runs it longer.
    use super::*;
    use proptest::prelude::*;

    /// The IP loop in the bench's split layout (rotor, gear Backlash, drive, shaft, load) with a
    /// load torque step (`dist`): `torsion_experiments::Experiment::desc` (pinned there).
    fn valid() -> String {
        include_str!("ip_bench_split.json").to_string()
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

        /// Descriptions with file references (a Table's `file`, an FMU's `path`), mutated:
        /// every reference goes through the one resolver, and one that keeps files inside a
        /// folder (`torsion_core::output::resolve_inside`) never lets a path out of it.
        #[test]
        fn references_of_mutated_files_all_pass_the_resolver(
            edits in proptest::collection::vec((any::<prop::sample::Index>(), 0usize..6, "[-0-9a-z./\"{}\\[\\]:,]{0,4}"), 1..4)
        ) {
            let tmp = tempfile::Builder::new().prefix("torsion-desc-fuzz-").tempdir().unwrap();
            let root = tmp.path().to_path_buf();
            std::fs::create_dir_all(root.join("sub")).unwrap();
            std::fs::write(root.join("sub/p.csv"), "0,1\n1,2\n").unwrap();
            let text = r#"{"format": "torsion-system", "version": 1, "base_step": 0.001,
              "instances": [{"name": "t", "kind": "Table", "args": {"file": "sub/p.csv"}},
                            {"name": "f", "kind": "fmu", "path": "sub/m.fmu"}]}"#;
            let mut s = text.as_bytes().to_vec();
            for (at, len, with) in edits {
                let i = at.index(s.len());
                let j = (i + len).min(s.len());
                s.splice(i..j, with.bytes());
            }
            let Ok(text) = std::str::from_utf8(&s) else { return Ok(()) };
            let Ok(mut d) = SystemDesc::from_json(text, "f.json") else { return Ok(()) };
            d.base_dir = Some(root.clone());
            let refs = d.file_refs();
            let mut seen = Vec::new();
            let r: Result<(), String> = d.map_file_refs(|at, p| {
                seen.push(at.to_string());
                let rel = p.strip_prefix(&root).map_err(|_| format!("{} is not under the root", p.display()))?;
                match torsion_core::output::resolve_inside(&root, &rel.to_string_lossy())? {
                    Some(full) => Ok(full),
                    None => Ok(root.join(rel)),
                }
            });
            if r.is_ok() {
                prop_assert_eq!(seen, refs.iter().map(|(at, _)| at.clone()).collect::<Vec<_>>());
                let root = root.canonicalize().unwrap();
                for (_, p) in d.file_refs() {
                    let p = std::path::Path::new(&p);
                    prop_assert!(p.canonicalize().map_or(true, |c| c.starts_with(&root)), "{} escapes", p.display());
                }
                let _ = d.check();
            }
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
    assert!(!ip_bench().to_json().contains("isolate"), "not written when false");
}
