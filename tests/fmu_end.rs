//! FMUs that end the simulation, start values of `initial="exact"`/`"approx"` variables, and the
//! messages for variables torsion cannot exchange (issue 21, items 3, 4 and 7), against FMPy
//! running the same files.
//!
//! The FMUs are made at test time from tests/fmu/events.c (compiled with `cc` against FMPy's FMI
//! headers, as FMI 2.0 and FMI 3.0), after the Reference FMUs of the same names:
//! - **Stair**: a counter that ends the simulation at t = 9 s (FMI 2: `fmi2DoStep` returns Discard
//!   and `fmi2GetBooleanStatus(fmi2Terminated)` is true; FMI 3: `terminateSimulation`). torsion's
//!   run ends there with the same 46 rows as `fmpy.simulate_fmu`, in process and isolated, from a
//!   description, `torsion simulate`, a script (and its `summary.json`) and a study row; with
//!   `strict: true` it is an error.
//! - **VanDerPol**: outputs x0 (`initial="exact"`) and x1 (`initial="approx"`) set before
//!   initialization give FMPy's trajectory with the same `start_values`; a calculated output and
//!   an approx one during initialization stay refused.

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use torsion_master::{InstanceDesc, Kind, Record, SystemDesc};

#[path = "fmi_support/mod.rs"]
mod fmi_support;
use fmi_support::{c_fmu, run_python, work, zip_file};

const TOKEN: &str = "{5b1e43c2-21f0-4d3e-9a60-events00fmu}";

#[derive(Clone, Copy, PartialEq, Debug)]
enum Model {
    Stair,
    Vdp,
}

fn model_description(m: Model, v3: bool) -> String {
    let head = |name: &str, id: &str, stop: f64, step: f64| {
        let (ver, tok) = if v3 { ("3.0", "instantiationToken") } else { ("2.0", "guid") };
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"{ver}\" modelName=\"{name}\" \
             {tok}=\"{TOKEN}\">\n  <CoSimulation modelIdentifier=\"{id}\" canHandleVariableCommunicationStepSize=\"true\"/>\n  \
             <DefaultExperiment startTime=\"0\" stopTime=\"{stop}\" stepSize=\"{step}\"/>\n"
        )
    };
    match (m, v3) {
        (Model::Stair, false) => {
            head("Stair", "stair_c", 10.0, 0.2)
                + r#"  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="counter" valueReference="1" causality="output" variability="discrete" initial="exact"><Integer start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="2" dependencies=""/></Outputs></ModelStructure>
</fmiModelDescription>
"#
        }
        (Model::Stair, true) => {
            head("Stair", "stair_c", 10.0, 0.2)
                + r#"  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Int32 name="counter" valueReference="1" causality="output" variability="discrete" initial="exact" start="1"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="1" dependencies=""/></ModelStructure>
</fmiModelDescription>
"#
        }
        (Model::Vdp, false) => {
            head("VanDerPol", "vdp_c", 10.0, 0.1)
                + r#"  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous"><Real/></ScalarVariable>
    <ScalarVariable name="x0" valueReference="1" causality="output" variability="continuous" initial="exact"><Real start="2"/></ScalarVariable>
    <ScalarVariable name="x1" valueReference="3" causality="output" variability="continuous" initial="approx"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="e" valueReference="4" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="mu" valueReference="5" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="6" causality="parameter" variability="fixed" initial="exact"><String start="vdp"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies=""/><Unknown index="3" dependencies=""/><Unknown index="4" dependencies=""/></Outputs>
    <InitialUnknowns><Unknown index="3" dependencies=""/><Unknown index="4" dependencies="2 3"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#
        }
        (Model::Vdp, true) => {
            head("VanDerPol", "vdp_c", 10.0, 0.1)
                + r#"  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="x0" valueReference="1" causality="output" variability="continuous" initial="exact" start="2"/>
    <Float64 name="x1" valueReference="3" causality="output" variability="continuous" initial="approx" start="0"/>
    <Float64 name="e" valueReference="4" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="mu" valueReference="5" causality="parameter" variability="fixed" start="1"/>
    <String name="label" valueReference="6" causality="parameter" variability="fixed"><Start value="vdp"/></String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies=""/><Output valueReference="3" dependencies=""/><Output valueReference="4" dependencies=""/>
    <InitialUnknown valueReference="3" dependencies=""/><InitialUnknown valueReference="4" dependencies="1 3"/>
  </ModelStructure>
</fmiModelDescription>
"#
        }
    }
}

/// Compile tests/fmu/events.c as `m` in FMI 2 or 3 and pack it; built once per test binary.
fn fmu(m: Model, v3: bool) -> PathBuf {
    static BUILT: OnceLock<std::sync::Mutex<Vec<(Model, bool, PathBuf)>>> = OnceLock::new();
    let built = BUILT.get_or_init(Default::default);
    let mut built = built.lock().unwrap();
    if let Some((_, _, p)) = built.iter().find(|(a, b, _)| *a == m && *b == v3) {
        return p.clone();
    }
    let (id, define) = match m {
        Model::Stair => ("stair_c", "MODEL_STAIR"),
        Model::Vdp => ("vdp_c", "MODEL_VDP"),
    };
    let tag = format!("{id}{}", if v3 { 3 } else { 2 });
    let sources: &[&str] = if v3 { &["events.c", "fmi3_stubs.c"] } else { &["events.c"] };
    let defines = [define.to_string(), format!("TOKEN=\"{TOKEN}\"")];
    let path = c_fmu(&work().join(format!("{tag}.fmu")), v3, sources, &defines, id, &model_description(m, v3));
    built.push((m, v3, path.clone()));
    path
}

fn fmu_instance(name: &str, path: &Path) -> InstanceDesc {
    InstanceDesc { kind: Kind::Fmu(path.display().to_string()), ..InstanceDesc::block(name, "") }
}

/// A description of one FMU instance `name` recording `vars` (aliases = names).
fn desc_of(name: &str, path: &Path, h: f64, vars: &[&str]) -> SystemDesc {
    let mut d = SystemDesc::new(h);
    d.instances.push(fmu_instance(name, path));
    for v in vars {
        d.recording.vars.push(Record { path: format!("{name}.{v}"), alias: v.to_string() });
    }
    d
}

/// One FMPy run: `(name, path, outputs, start values, stop, interval)`.
type FmpyRun<'a> = (&'a str, &'a Path, &'a [&'a str], Value, f64, f64);

/// FMPy's `simulate_fmu` of each run.
fn fmpy(runs: &[FmpyRun<'_>], tag: &str) -> Value {
    let job = json!({ "runs": runs.iter().map(|(n, p, o, s, stop, dt)| json!({
        "name": n, "path": p, "output": o, "start_values": s, "stop_time": stop, "output_interval": dt,
    })).collect::<Vec<_>>() });
    run_python("fmpy_simulate.py", &job, tag)
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().unwrap_or_else(|| panic!("not an array: {v}")).iter().map(|x| x.as_f64().unwrap()).collect()
}

/// `rows` (time, then the columns) agree with FMPy's `r` in count and to within `tol`.
fn same_rows(what: &str, time: &[f64], cols: &[(&str, Vec<f64>)], r: &Value, tol: f64) {
    assert!(r.get("error").is_none(), "{what}: FMPy failed: {}", r["error"]);
    let ft = floats(&r["time"]);
    assert_eq!(
        time.len(),
        ft.len(),
        "{what}: {} rows, FMPy {} (last times {:?} / {:?})",
        time.len(),
        ft.len(),
        time.last(),
        ft.last()
    );
    for (k, (a, b)) in time.iter().zip(&ft).enumerate() {
        assert!((a - b).abs() <= 1e-12, "{what}: row {k}: t = {a}, FMPy {b}");
    }
    for (name, ys) in cols {
        let fy = floats(&r[*name]);
        for (k, (a, b)) in ys.iter().zip(&fy).enumerate() {
            assert!((a - b).abs() <= tol * b.abs().max(1.0), "{what}: {name} row {k} (t = {}): {a}, FMPy {b}", time[k]);
        }
    }
}

#[test]
fn stair_ends_the_run_at_9_s_with_fmpys_46_rows_and_strict_makes_it_an_error() {
    let (s2, s3) = (fmu(Model::Stair, false), fmu(Model::Stair, true));
    let py = fmpy(
        &[("s2", &s2, &["counter"], json!({}), 10.0, 0.2), ("s3", &s3, &["counter"], json!({}), 10.0, 0.2)],
        "stair",
    );
    for (v, path) in [("s2", &s2), ("s3", &s3)] {
        for isolate in [false, true] {
            let what = format!("{v}{}", if isolate { " isolated" } else { "" });
            let mut d = desc_of("stair", path, 0.2, &["counter"]);
            d.instances[0].isolate = isolate;
            if isolate {
                std::env::set_var(torsion_fmu::isolate::HOST_ENV, env!("CARGO_BIN_EXE_torsion"));
            }
            let sim = d.simulate(10.0, |_| {}).unwrap_or_else(|e| panic!("{what}: {e}"));
            let e = sim.result.ended.clone().unwrap_or_else(|| panic!("{what}: the run did not end early"));
            assert_eq!((e.instance.as_str(), e.time, e.step, e.reached), ("stair", 9.0, 45, 9.0), "{what}: {e}");
            assert!(e.reason.contains(if v == "s2" { "fmi2Terminated" } else { "terminateSimulation" }), "{e}");
            assert_eq!((sim.result.step_count, sim.result.time), (45, 9.0));
            let rec = &sim.recorder;
            let counter = rec.series("counter").unwrap().to_vec();
            assert_eq!(counter.first().copied(), Some(1.0));
            assert_eq!(counter.last().copied(), Some(10.0), "{what}: the last completed step's value is recorded");
            same_rows(&what, rec.time(), &[("counter", counter)], &py[v], 0.0);

            // strict: the same request is an error of the run, naming the FMU and the time.
            d.instances[0].strict = true;
            let err =
                d.simulate(10.0, |_| {}).err().unwrap_or_else(|| panic!("{what}: strict ran through")).to_string();
            assert!(
                err.contains("instance 'stair'") && err.contains("ended the simulation at t = 9 s"),
                "{what}: {err}"
            );
        }
    }
    std::env::remove_var(torsion_fmu::isolate::HOST_ENV);
}

#[test]
fn simulate_cli_writes_the_rows_up_to_the_end_and_says_who_ended_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = desc_of("stair", &fmu(Model::Stair, false), 0.2, &["counter"]);
    let file = dir.path().join("stair.json");
    std::fs::write(&file, d.to_json()).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_torsion"))
        .args(["simulate", "stair.json", "--t-end", "10", "--out", "out", "--isolate-fmus"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("note: stair.json: instance 'stair' (FMU stair_c) ended the simulation at t = 9 s: FMU Stair: fmi2DoStep returned Discard"),
        "{stderr}"
    );
    assert!(stdout.contains("45 base steps to t = 9 s (ended early by 'stair'; the stop time was 10 s)"), "{stdout}");
    let csv = std::fs::read_to_string(dir.path().join("out/stair.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 47, "header and 46 rows: {csv}");
    assert_eq!(lines[0], "time,counter");
    assert_eq!(lines[46], "9.0,10.0");
}

#[test]
fn a_script_run_and_summary_json_say_the_fmu_ended_it_and_a_study_row_has_the_column() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(fmu(Model::Stair, true), dir.path().join("stair.fmu")).unwrap();
    std::fs::copy(fmu(Model::Vdp, false), dir.path().join("vdp.fmu")).unwrap();
    std::fs::write(
        dir.path().join("stair.rhai"),
        r#"
        let sys = system(0.2);
        sys.add_fmu("stair", "stair.fmu");
        sys.record("stair.counter", "n");
        let r = sys.run(10.0, "stair");
        assert_true("the FMU ended the run", r.ended);
        assert_true("by stair", r.ended_by == "stair");
        assert_near("at 9 s", r.ended_at, 9.0, 1e-12);
        assert_near("the last row is at 9 s", r["n"].time[r["n"].len() - 1], 9.0, 1e-12);
        assert_near("with the counter at 10", r["n"].last(), 10.0, 0.0);
        let strict = system(0.2);
        strict.add_fmu("stair", "stair.fmu", #{}, #{ strict: true });
        strict.record("stair.counter", "n");
        strict.run(10.0, "strict");
        "#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let opts = torsion_script::RunnerOptions {
        paths: vec![dir.path().join("stair.rhai")],
        out: out.clone(),
        filter: None,
        limits: Default::default(),
        progress: false,
        allow_read: vec![],
    };
    let summary = torsion_script::run_all(&opts).unwrap();
    let r = &summary.scripts[0];
    assert!(r.assertions.iter().all(|a| a.passed), "{:?}", r.assertions);
    // The strict run is the script's error, at its line.
    let e = r.error.as_ref().unwrap();
    assert!(e.line == 14 && e.message.contains("ended the simulation at t = 9 s"), "{e:?}");
    let json: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let ended = &json["scripts"][0]["ended"];
    assert_eq!(ended.as_array().map(Vec::len), Some(1), "{json}");
    assert_eq!((ended[0]["run"].as_str(), ended[0]["instance"].as_str()), (Some("stair"), Some("stair")));
    assert_eq!(ended[0]["time"].as_f64(), Some(9.0));
    assert!(ended[0]["reason"].as_str().unwrap().contains("terminateSimulation"), "{json}");

    // A study over the stair beside a Van der Pol oscillator: every row ends at 9 s and says so,
    // its metric is over the run up to there.
    use torsion_master::study::{Exec, Metric, MetricOptions, MetricSpec, Plan, Study};
    let mut d = desc_of("stair", &fmu(Model::Stair, true), 0.1, &["counter"]);
    d.instances.push(fmu_instance("vdp", &fmu(Model::Vdp, false)));
    d.recording.vars.push(Record { path: "vdp.x0".into(), alias: "x0".into() });
    let plan = Plan::Grid { paths: vec!["vdp.mu".into()], values: vec![vec![0.5, 1.0]], zip: false };
    let m = vec![MetricSpec { alias: "counter".into(), metric: Metric::parse("counter", "final").unwrap() }];
    let st = Study::new(d, 10.0, plan, m, MetricOptions::default()).unwrap();
    let csv =
        String::from_utf8(st.run(&Exec { threads: Some(1), shard: None }, &|| {}).unwrap().to_csv().unwrap()).unwrap();
    assert_eq!(
        csv,
        "run,vdp.mu,counter.final,error,ended\n0,0.5,10.0,,stair at t = 9 s\n1,1.0,10.0,,stair at t = 9 s\n"
    );
}

#[test]
fn exact_and_approx_outputs_set_before_initialization_give_fmpys_trajectory() {
    let starts = json!({ "x0": 2.5, "x1": -0.5 });
    let (v2, v3) = (fmu(Model::Vdp, false), fmu(Model::Vdp, true));
    let outs: &[&str] = &["x0", "x1", "e"];
    let py = fmpy(&[("v2", &v2, outs, starts.clone(), 10.0, 0.1), ("v3", &v3, outs, starts, 10.0, 0.1)], "vdp");
    for (v, path) in [("v2", &v2), ("v3", &v3)] {
        // As description params (what add_fmu params, sys.set and SSP bindings become).
        let mut d = desc_of("vdp", path, 0.1, outs);
        d.set_param("vdp.x0", 2.5).unwrap();
        d.set_param("vdp.x1", -0.5).unwrap();
        let sim = d.simulate(10.0, |_| {}).unwrap_or_else(|e| panic!("{v}: {e}"));
        let rec = &sim.recorder;
        assert_eq!((rec.series("x0").unwrap()[0], rec.series("x1").unwrap()[0]), (2.5, -0.5), "{v}");
        let cols: Vec<(&str, Vec<f64>)> = outs.iter().map(|o| (*o, rec.series(o).unwrap().to_vec())).collect();
        same_rows(v, rec.time(), &cols, &py[v], 0.0);
        // Not the default start: the trajectory is FMPy's with these start values.
        assert!(rec.series("x0").unwrap()[50] != 2.0);

        // The lifecycle rules of FMI 2.0.4 §4.2.4 / FMI 3.0 §2.3.2, at the instance.
        let f = torsion_fmu::Fmu::open(path).unwrap();
        let mut inst = f.instantiate("vdp").unwrap();
        let e = inst.set("e", 1.0).unwrap_err().to_string();
        assert!(e.ends_with("cannot set 'e' in phase Instantiated: it has causality Output"), "{v}: {e}");
        inst.enter_initialization(0.0).unwrap();
        inst.set("x0", 3.0).unwrap(); // exact: also during initialization
        let e = inst.set("x1", 1.0).unwrap_err().to_string();
        assert!(e.contains("its start value can be set only before initialization (initial=\"approx\")"), "{v}: {e}");
        inst.exit_initialization().unwrap();
        assert_eq!(inst.get("x0").unwrap(), 3.0);
        let e = inst.set("x0", 1.0).unwrap_err().to_string();
        assert!(e.contains("in phase Stepping: it has causality Output; its start value can be set only before initialization ends"), "{v}: {e}");
    }
}

/// An SSP of the Van der Pol FMU with `x0` bound by an `ssv:Parameter` (SSP 1.0 §5.3.3).
fn vdp_ssp(dir: &Path, fmu: &Path) -> PathBuf {
    vdp_ssp_edited(dir, fmu, |s| s.to_string())
}

/// [`vdp_ssp`] with its SystemStructure.ssd changed by `edit`.
fn vdp_ssp_edited(dir: &Path, fmu: &Path, edit: impl Fn(&str) -> String) -> PathBuf {
    let ssd = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="vdp">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="vdp" type="application/x-fmu-sharedlibrary" source="resources/vdp.fmu">
        <ssd:Connectors><ssd:Connector name="x0" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="start"><ssv:Parameters>
            <ssv:Parameter name="x0"><ssv:Real value="2.5"/></ssv:Parameter>
            <ssv:Parameter name="x1"><ssv:Real value="-0.5"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="10"><ssd:Annotations>
    <ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.1"/></osp:Algorithm></ssc:Annotation>
  </ssd:Annotations></ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#;
    let path = dir.join("vdp.ssp");
    let ssd = edit(ssd);
    zip_file(&path, &[("SystemStructure.ssd", ssd.as_bytes()), ("resources/vdp.fmu", &std::fs::read(fmu).unwrap())]);
    path
}

#[test]
fn an_ssp_binding_of_an_exact_output_runs_as_the_description_param_does() {
    let dir = tempfile::tempdir().unwrap();
    let path = fmu(Model::Vdp, false);
    let mut d = desc_of("vdp", &path, 0.1, &["x0", "x1"]);
    d.set_param("vdp.x0", 2.5).unwrap();
    d.set_param("vdp.x1", -0.5).unwrap();
    let want = d.simulate(10.0, |_| {}).unwrap().recorder;
    let mut s = torsion_ssp::import(&vdp_ssp(dir.path(), &path)).unwrap();
    assert_eq!(s.instances[0].params.pairs(), [("x0", 2.5), ("x1", -0.5)]);
    s.recording = d.recording.clone();
    let got = s.simulate(10.0, |_| {}).unwrap().recorder;
    assert_eq!((got.time(), got.series("x0"), got.series("x1")), (want.time(), want.series("x0"), want.series("x1")));
}

#[test]
fn a_script_sets_an_exact_output_and_names_why_a_string_variable_is_unusable() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(fmu(Model::Vdp, true), dir.path().join("vdp.fmu")).unwrap();
    let src = r#"
        let sys = system(0.1);
        sys.add_fmu("vdp", "vdp.fmu", #{ x0: 2.5 });
        sys.set("vdp.x1", -0.5);
        sys.record("vdp.x0", "x0");
        let r = sys.run(1.0, "vdp");
        assert_near("x0 starts at the value set", r["x0"].first(), 2.5, 0.0);
        sys.CALL;
        "#;
    let want = "variable 'label' cannot be set, connected or recorded: type String is not supported (Float64, Float32, Int8..Int64, UInt8..UInt64, Enumeration and Boolean are) (causality parameter)";
    for call in [
        r#"set("vdp.label", 1.0)"#,
        r#"record("vdp.label", "l")"#,
        r#"connect("vdp.label", "vdp.x0")"#,
        r#"get("vdp.label")"#,
    ] {
        let p = dir.path().join("s.rhai");
        std::fs::write(&p, src.replace("CALL", call)).unwrap();
        let r = torsion_script::run_script(&p, &dir.path().join("out"), &Default::default(), false);
        assert!(r.assertions.iter().all(|a| a.passed), "{:?}", r.assertions);
        let e = r.error.unwrap().message;
        assert!(e.contains("instance 'vdp' (FMU vdp_c): ") && e.contains(want), "{call}: {e}");
    }
    // The description file names it too, with its JSON path.
    let mut d = desc_of("vdp", &fmu(Model::Vdp, false), 0.1, &["x0"]);
    d.set_param("vdp.label", 1.0).unwrap();
    let e = d.check().unwrap_err().to_string();
    assert!(e.starts_with("instances[0]: instance 'vdp' (FMU vdp_c): variable 'label' cannot be set, connected or recorded: type String is not supported (Real, Integer, Enumeration and Boolean are)"), "{e}");
}

/// #21 item 7: the SSP importer's connector and binding checks give the importer's reason for
/// a variable the FMU has but cannot exchange, not "has no variable".
#[test]
fn an_ssp_connector_or_binding_of_a_string_variable_names_why_it_is_unusable() {
    let dir = tempfile::tempdir().unwrap();
    let path = fmu(Model::Vdp, false);
    let want = "variable 'label' (parameter) cannot be connected or bound: type String is not supported (Real, Integer, Enumeration and Boolean are)";
    let connector = vdp_ssp_edited(dir.path(), &path, |s| {
        s.replace(r#"<ssd:Connector name="x0" kind="output">"#, r#"<ssd:Connector name="label" kind="parameter">"#)
    });
    let e = torsion_ssp::import(&connector).unwrap_err().to_string();
    assert!(e.contains("the FMU 'resources/vdp.fmu': ") && e.contains(want), "{e}");
    let binding = vdp_ssp_edited(dir.path(), &path, |s| {
        s.replace(r#"<ssv:Parameter name="x1">"#, r#"<ssv:Parameter name="label">"#)
    });
    let e = torsion_ssp::import(&binding).unwrap_err().to_string();
    assert!(e.contains("binding for unknown parameter: the FMU 'resources/vdp.fmu': ") && e.contains(want), "{e}");
    // A name the FMU does not have at all is still "has no variable".
    let unknown =
        vdp_ssp_edited(dir.path(), &path, |s| s.replace(r#"name="x0" kind="output""#, r#"name="nope" kind="output""#));
    let e = torsion_ssp::import(&unknown).unwrap_err().to_string();
    assert!(e.contains("the FMU 'resources/vdp.fmu' has no variable 'nope'"), "{e}");
}

/// #21 item 8: a script `System` keeps the FMU it loaded: its runs and the edits between them
/// make new instances of it but do not unpack and load the file again.
#[test]
fn a_script_system_loads_its_fmu_once_for_all_its_runs_and_edits() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("vdp.fmu");
    std::fs::copy(fmu(Model::Vdp, false), &file).unwrap();
    let src = r#"
        let sys = system(0.1);
        sys.add_fmu("vdp", "vdp.fmu", #{ x0: 2.5 });
        sys.record("vdp.x0", "x0");
        let a = sys.run(1.0, "a");
        sys.set("vdp.x1", -0.5);
        sys.record("vdp.x1", "x1");
        let b = sys.run(1.0, "b");
        let copy = sys;
        let c = copy.run(2.0, "c");
        assert_near("each run starts from the start value set", b["x0"].first(), 2.5, 0.0);
        assert_true("the edit reached the second run", b["x1"].first() == -0.5 && a["x0"].len() == b["x1"].len());
        assert_near("a new instance for each run", c["x0"].first(), 2.5, 0.0);
        "#;
    let p = dir.path().join("s.rhai");
    std::fs::write(&p, src).unwrap();
    let r = torsion_script::run_script(&p, &dir.path().join("out"), &Default::default(), false);
    assert!(r.error.is_none(), "{:?}", r.error);
    assert!(r.assertions.len() == 3 && r.assertions.iter().all(|a| a.passed), "{:?}", r.assertions);
    assert_eq!(torsion_fmu::Fmu::loads_of(&file), 1, "three runs and three edits, one load");
}

#[test]
fn a_scheduled_execution_only_fmu_is_refused_naming_scheduled_execution() {
    let path = work().join("se_only.fmu");
    let md = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Clocked" instantiationToken="{TOKEN}">
  <ScheduledExecution modelIdentifier="clocked"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Clock name="tick" valueReference="1" causality="input" intervalVariability="constant" intervalDecimal="0.1"/>
    <Float64 name="y" valueReference="2" causality="output" variability="discrete" clocks="1"/>
  </ModelVariables>
  <ModelStructure><Output valueReference="2"/></ModelStructure>
</fmiModelDescription>
"#
    );
    zip_file(&path, &[("modelDescription.xml", md.as_bytes())]);
    let e = torsion_fmu::Fmu::open(&path).unwrap_err().to_string();
    assert!(e.contains("it offers only Scheduled Execution (<ScheduledExecution>"), "{e}");
    assert!(!e.contains("there is no <CoSimulation> element"), "{e}");
}
