//! FMU import (issue 11): FMUs as blocks in torsion's master.
//!
//! - round trip: the IP bench experiment of 000 Sec. IV with every block replaced
//!   by torsion's own exported FMI 2.0 or FMI 3.0 FMU is bit-identical to the
//!   native blocks, under Gauss–Seidel and Jacobi coupling;
//! - foreign FMUs made at test time: a C two-mass plant (tests/fmu/twomass.c,
//!   compiled with `cc` against FMPy's FMI headers) as FMI 2.0 and FMI 3.0,
//!   closed around torsion's IP controller, agrees with FMPy stepping the same
//!   FMU with the same inputs (tests/python/fmu_replay.py) to ≤ 1e-12;
//! - bad FMUs are each one clear error, no crash, and no temporary folder is left.
//!
//! The Python environment is made by tools/python-env.sh (as in tests/fmi_interop.rs).

use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Arc, OnceLock};
use torsion_blocks::plant::BenchParams;
use torsion_blocks::Arg;
use torsion_core::log::MemoryLog;
use torsion_core::{Causality, Instance};
use torsion_fmi::Settings;
use torsion_fmu::{Fmu, FmuError, InstanceOptions, OpenOptions};
use torsion_master::{Coupling, Recorder, SystemBuilder};

#[path = "fmi_support/mod.rs"]
mod fmi_support;
use fmi_support::{python, root, run_python, work, zip_file};

/// Export (building the FMU binary first if it cannot be found); see `fmi_support::export`.
fn export(kind: &str, s: &Settings, out: &Path) {
    fmi_support::export(kind, s, out);
}

/// A fresh empty folder under `work()`.
fn fresh(name: &str) -> PathBuf {
    let d = work().join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

// ───────────────────────────── the C FMU ─────────────────────────────

/// Options of a C FMU build.
#[derive(Clone, Default)]
struct CFmu {
    v3: bool,
    /// Extra `-D` defines (FAULT_NULL, OMIT_DOSTEP).
    defines: Vec<&'static str>,
    /// GUID / token in modelDescription.xml (default: the one compiled in).
    md_token: Option<&'static str>,
    /// Extra attributes on <CoSimulation>.
    cs_attrs: &'static str,
    can_state: bool,
    step_size: Option<f64>,
}

const TOKEN: &str = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}";

fn model_description(o: &CFmu) -> String {
    let token = o.md_token.unwrap_or(TOKEN);
    let de = o.step_size.map(|h| format!(r#"<DefaultExperiment startTime="0" stepSize="{h}"/>"#)).unwrap_or_default();
    let state = if o.can_state { "true" } else { "false" };
    let units = ["kg.m2", "N.m/rad", "N.m", "rad/s", "rad", "W"].map(|u| format!(r#"<Unit name="{u}"/>"#)).join("");
    let de = format!("<UnitDefinitions>{units}</UnitDefinitions>\n  {de}");
    if !o.v3 {
        let real = |name: &str, vr: u32, attrs: &str, body: &str| {
            format!(r#"<ScalarVariable name="{name}" valueReference="{vr}" {attrs}><Real {body}/></ScalarVariable>"#)
        };
        let p = r#"causality="parameter" variability="fixed" initial="exact""#;
        let o_ = r#"causality="output" variability="continuous" initial="calculated""#;
        let vars = [
            real("Jm", 0, p, r#"start="0.004" min="0" unit="kg.m2""#),
            real("Jl", 1, p, r#"start="0.006" min="0" unit="kg.m2""#),
            real("Ks", 2, p, r#"start="2.45" unit="N.m/rad""#),
            real("bs", 3, r#"causality="parameter" variability="tunable" initial="exact""#, r#"start="0""#),
            r#"<ScalarVariable name="n_sub" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Integer start="4" min="1"/></ScalarVariable>"#.to_string(),
            real("fail_at", 5, p, r#"start="1e9""#),
            real("tau", 6, r#"causality="input" variability="continuous""#, r#"start="0" unit="N.m""#),
            real("w_m", 7, o_, r#"unit="rad/s""#),
            real("phi_m", 8, o_, r#"unit="rad""#),
            real("w_l", 9, o_, r#"unit="rad/s""#),
            real("phi_l", 10, o_, r#"unit="rad""#),
            real("tau_s", 11, o_, r#"unit="N.m""#),
            real("p", 12, o_, r#"unit="W""#),
            r#"<ScalarVariable name="moving" valueReference="13" causality="local" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>"#.to_string(),
            r#"<ScalarVariable name="label" valueReference="14" causality="parameter" variability="fixed" initial="exact"><String start="plant"/></ScalarVariable>"#.to_string(),
        ];
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="twomass_c" guid="{token}" description="two-mass plant in C">
  <CoSimulation modelIdentifier="twomass_c" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="{state}" canSerializeFMUstate="{state}" {cs}/>
  {de}
  <ModelVariables>
    {vars}
  </ModelVariables>
  <ModelStructure><Outputs>
    <Unknown index="8" dependencies=""/><Unknown index="9" dependencies=""/><Unknown index="10" dependencies=""/>
    <Unknown index="11" dependencies=""/><Unknown index="12" dependencies=""/><Unknown index="13" dependencies="7"/>
  </Outputs></ModelStructure>
</fmiModelDescription>
"#,
            cs = o.cs_attrs,
            vars = vars.join("\n    ")
        )
    } else {
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="twomass_c" instantiationToken="{token}" description="two-mass plant in C">
  <CoSimulation modelIdentifier="twomass_c" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="{state}" {cs}/>
  {de}
  <ModelVariables>
    <Float64 name="time" valueReference="99" causality="independent" variability="continuous"/>
    <Float64 name="Jm" valueReference="0" causality="parameter" variability="fixed" start="0.004" min="0" unit="kg.m2"/>
    <Float64 name="Jl" valueReference="1" causality="parameter" variability="fixed" start="0.006" min="0"/>
    <Float64 name="Ks" valueReference="2" causality="parameter" variability="fixed" start="2.45"/>
    <Float64 name="bs" valueReference="3" causality="parameter" variability="tunable" start="0"/>
    <Int32 name="n_sub" valueReference="4" causality="parameter" variability="fixed" start="4" min="1"/>
    <Float64 name="fail_at" valueReference="5" causality="parameter" variability="fixed" start="1e9"/>
    <Float64 name="tau" valueReference="6" causality="input" start="0" unit="N.m"/>
    <Float64 name="w_m" valueReference="7" causality="output"/>
    <Float64 name="phi_m" valueReference="8" causality="output"/>
    <Float64 name="w_l" valueReference="9" causality="output"/>
    <Float64 name="phi_l" valueReference="10" causality="output"/>
    <Float64 name="tau_s" valueReference="11" causality="output"/>
    <Float64 name="p" valueReference="12" causality="output"/>
    <Boolean name="moving" valueReference="13" causality="local" variability="discrete"/>
    <String name="label" valueReference="14" causality="parameter" variability="fixed"><Start value="plant"/></String>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="7" dependencies=""/><Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/><Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/><Output valueReference="12" dependencies="6"/>
  </ModelStructure>
</fmiModelDescription>
"#,
            cs = o.cs_attrs
        )
    }
}

/// Compile tests/fmu/twomass.c and pack it as `{tag}.fmu` (modelDescription from `o`).
fn c_fmu(tag: &str, o: &CFmu) -> PathBuf {
    let sources: &[&str] = if o.v3 { &["twomass.c", "fmi3_stubs.c"] } else { &["twomass.c"] };
    let defines: Vec<String> = o.defines.iter().map(|d| d.to_string()).chain([format!("TOKEN=\"{TOKEN}\"")]).collect();
    fmi_support::c_fmu(&work().join(format!("{tag}.fmu")), o.v3, sources, &defines, "twomass_c", &model_description(o))
}

fn ip_gains(b: &BenchParams) -> (f64, f64) {
    let g = torsion_design::design_ip(b.q).unwrap().gains.denormalize(b.jm, b.wa, b.q).unwrap();
    (g.kp, g.ki)
}

// ───────────────────────────── round trip ─────────────────────────────

/// 000 Sec. IV: step reference, IP controller (CRA, Ts = 1 ms, ±3.84 N·m), saturation,
/// TwoMass bench plant (q = 0.2751), 8000 ppr encoder; the encoder's speed is fed back.
fn ip_blocks(latched: bool) -> Vec<(&'static str, &'static str, Settings)> {
    let b = BenchParams::new(0, 5, 4).unwrap();
    let (kp, ki) = ip_gains(&b);
    let lim = b.torque_limit;
    let mut enc = Settings::new().set("Ts", b.ts).set("ppr", b.ppr as f64);
    if latched {
        enc = enc.arg("latch", Arg::Num(1.0));
    }
    vec![
        ("ref", "Step", Settings::new().set("t_step", 0.5 * b.ts).set("y0", 0.0).set("amplitude", 10.0)),
        (
            "ctrl",
            "IP",
            Settings::new()
                .set("Ts", b.ts)
                .set("Kp", kp)
                .set("Ki", ki)
                .set("u_min", -lim)
                .set("u_max", lim)
                .set("aw", 1.0),
        ),
        ("sat", "Saturation", Settings::new().set("lo", -lim).set("hi", lim)),
        ("plant", "TwoMass", Settings::new().set("Jm", b.jm).set("Jl", b.jl).set("Ks", b.ks)),
        ("enc", "Encoder", enc),
    ]
}

const IP_CONNS: [(&str, &str); 5] = [
    ("ref.y", "ctrl.r"),
    ("enc.w", "ctrl.y"),
    ("ctrl.u", "sat.u"),
    ("sat.y", "plant.tau_m"),
    ("plant.phi_m", "enc.phi"),
];

/// Run the IP loop over `insts`; every output of every instance is recorded.
fn run_ip(insts: Vec<Instance>, c: Coupling, steps: u64) -> Vec<(String, Vec<f64>)> {
    let mut sb = SystemBuilder::new();
    let mut paths = Vec::new();
    for i in insts {
        for v in i.spec().vars.iter().filter(|v| v.causality == Causality::Output) {
            paths.push(format!("{}.{}", i.name(), v.name));
        }
        sb.add(i).unwrap();
    }
    for (a, b) in IP_CONNS {
        sb.connect(a, b).unwrap();
    }
    sb.coupling(c);
    let mut rec = Recorder::new();
    for p in &paths {
        rec = rec.record(p, p);
    }
    let h = sb.observe(rec);
    let mut sys = sb.build(1e-3, 0.0).unwrap();
    sys.run_steps(steps).unwrap();
    let rec = sys.observer(h).unwrap();
    paths.iter().map(|p| (p.clone(), rec.series(p).unwrap().to_vec())).collect()
}

#[test]
fn the_ip_experiment_from_torsions_own_fmus_is_bit_identical_to_the_native_blocks() {
    use torsion_fmi::FmiVersion::{Fmi2, Fmi3};
    for (latched, c, fmi) in [
        (false, Coupling::GaussSeidel, Fmi2),
        (true, Coupling::Jacobi, Fmi2),
        (false, Coupling::Jacobi, Fmi2),
        (false, Coupling::GaussSeidel, Fmi3),
        (true, Coupling::Jacobi, Fmi3),
    ] {
        let blocks: Vec<_> = ip_blocks(latched).into_iter().map(|(n, k, s)| (n, k, s.fmi(fmi))).collect();
        let native: Vec<Instance> =
            blocks.iter().map(|(n, k, s)| torsion_fmi::prepare(k, s).unwrap().cfg.instance(n, None).unwrap()).collect();
        let dir = fresh(&format!("roundtrip_{latched}_{fmi:?}"));
        let fmus: Vec<Instance> = blocks
            .iter()
            .map(|(n, k, s)| {
                let p = dir.join(format!("{n}.fmu"));
                export(k, s, &p);
                let fmu = Fmu::open(&p).unwrap();
                let v = if fmi == Fmi2 { torsion_fmu::FmiVersion::Fmi2 } else { torsion_fmu::FmiVersion::Fmi3 };
                assert_eq!(fmu.version(), v);
                assert_eq!(fmu.spec().vars.len(), torsion_fmi::prepare(k, s).unwrap().spec.vars.len());
                fmu.instantiate(n).unwrap()
            })
            .collect();
        let a = run_ip(native, c, 3000);
        let b = run_ip(fmus, c, 3000);
        assert_eq!(a.len(), b.len());
        for ((pa, xa), (pb, xb)) in a.iter().zip(&b) {
            assert_eq!(pa, pb);
            assert_eq!(xa.len(), 3001);
            for (k, (x, y)) in xa.iter().zip(xb).enumerate() {
                assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "{fmi:?} {c:?} latched={latched}: {pa} at step {k}: native {x}, FMU {y}"
                );
            }
        }
        let w = &a.iter().find(|(p, _)| p == "plant.w_m").unwrap().1;
        if c == Coupling::GaussSeidel || latched {
            assert!((w[3000] - 10.0).abs() < 0.5, "{c:?}: the loop follows the 10 rad/s step: w_m(3 s) = {}", w[3000]);
        }
    }
}

// ───────────────────────────── foreign FMUs ─────────────────────────────

/// How a plant FMU is closed around the IP controller.
struct Loop {
    coupling: Coupling,
    /// The plant's torque input and speed output.
    input: &'static str,
    output: &'static str,
    /// The outputs the model description makes feedthrough.
    ft: &'static [&'static str],
    /// A message the FMU logs for the instance, if any.
    log: Option<&'static str>,
}

const C_LOOP: Loop =
    Loop { coupling: Coupling::GaussSeidel, input: "tau", output: "w_m", ft: &["p"], log: Some("instantiated") };

/// A torsion IP controller (native) closed around `plant`.
fn closed_loop(plant: Instance, steps: u64, l: &Loop) -> (Vec<f64>, Vec<(String, Vec<f64>)>) {
    let b = BenchParams::new(0, 5, 4).unwrap();
    let (kp, ki) = ip_gains(&b);
    let lim = b.torque_limit;
    let s =
        Settings::new().set("Ts", b.ts).set("Kp", kp).set("Ki", ki).set("u_min", -lim).set("u_max", lim).set("aw", 1.0);
    let ctrl = torsion_fmi::prepare("IP", &s).unwrap().cfg.instance("ctrl", None).unwrap();
    let rs = Settings::new().set("t_step", 0.5 * b.ts).set("amplitude", 10.0);
    let r = torsion_fmi::prepare("Step", &rs).unwrap().cfg.instance("ref", None).unwrap();
    let outs: Vec<String> = plant
        .spec()
        .vars
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| format!("plant.{}", v.name))
        .collect();
    let mut sb = SystemBuilder::new();
    sb.add(r).unwrap().add(ctrl).unwrap().add(plant).unwrap();
    sb.connect("ref.y", "ctrl.r").unwrap();
    sb.connect("ctrl.u", &format!("plant.{}", l.input)).unwrap();
    sb.connect(&format!("plant.{}", l.output), "ctrl.y").unwrap();
    sb.coupling(l.coupling);
    let mut rec = Recorder::new().record(&format!("plant.{}", l.input), "tau");
    for o in &outs {
        rec = rec.record(o, o);
    }
    let h = sb.observe(rec);
    let mut sys = sb.build(b.ts, 0.0).unwrap();
    sys.run_steps(steps).unwrap();
    let rec = sys.observer(h).unwrap();
    let u = rec.series("tau").unwrap().to_vec();
    (u, outs.iter().map(|o| (o.trim_start_matches("plant.").to_string(), rec.series(o).unwrap().to_vec())).collect())
}

/// The master's closed loop over `fmu` vs FMPy replaying its input sequence.
fn agrees_with_fmpy(fmu_path: &Path, tag: &str, params: &[(&str, f64)], l: &Loop) {
    let log = MemoryLog::new();
    let fmu = Fmu::open(fmu_path).unwrap();
    let mut plant =
        fmu.instantiate_with("plant", &InstanceOptions { log: Some(Arc::new(log.clone())), debug_log: true }).unwrap();
    for (n, x) in params {
        plant.set(n, *x).unwrap();
    }
    let steps = 2000;
    let (u, outs) = closed_loop(plant, steps, l);
    let w = &outs.iter().find(|(n, _)| n == l.output).unwrap().1;
    assert!((w[steps as usize] - 10.0).abs() < 1.0, "{tag}: the IP loop over the plant reaches 10 rad/s: {}", w[2000]);
    let spec = fmu.spec();
    let is_ft = |n: &str| !spec.vars[spec.vr(n).unwrap() as usize].depends_on.is_empty();
    let state: Vec<&str> = outs.iter().map(|(n, _)| n.as_str()).filter(|n| !is_ft(n)).collect();
    let ft: Vec<&str> = outs.iter().map(|(n, _)| n.as_str()).filter(|n| is_ft(n)).collect();
    assert_eq!(ft, l.ft, "{tag}: the feedthrough outputs of ModelStructure");
    let params: serde_json::Map<String, Value> = params.iter().map(|(n, x)| (n.to_string(), json!(x))).collect();
    let res = run_python(
        "fmu_replay.py",
        &json!({"fmu": fmu_path, "h": 1e-3, "steps": steps, "params": params, "input": l.input,
                "u": &u[..steps as usize], "state_outputs": state, "ft_outputs": ft}),
        tag,
    );
    let mut worst = 0.0f64;
    for (n, xs) in &outs {
        let (key, len) = if is_ft(n) { ("ft", steps as usize) } else { ("state", steps as usize + 1) };
        let ys: Vec<f64> = res[key][n].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        assert_eq!(ys.len(), len, "{tag}: {n}");
        let xs = &xs[..len];
        for (k, (x, y)) in xs.iter().zip(&ys).enumerate() {
            let d = (x - y).abs();
            worst = worst.max(d);
            assert!(d <= 1e-12, "{tag}: {n} at step {k}: master {x}, FMPy {y}");
        }
    }
    eprintln!("{tag}: max |master − FMPy| = {worst:e} over {} outputs × {steps} steps", outs.len());
    let recs = log.records();
    if let Some(m) = l.log {
        assert!(
            recs.iter().any(|r| r.instance == "plant" && r.message == m),
            "{tag}: the FMU's log message reaches the instance's log sink: {recs:?}"
        );
    }
}

#[test]
fn a_c_fmi2_plant_closed_around_torsions_ip_controller_agrees_with_fmpy() {
    let p = c_fmu("c2", &CFmu { can_state: true, ..Default::default() });
    let fmu = Fmu::open(&p).unwrap();
    // type and causality mapping
    let spec = fmu.spec();
    let var = |n: &str| &spec.vars[spec.vr(n).unwrap() as usize];
    assert_eq!(spec.kind, "FMU twomass_c");
    assert_eq!(var("n_sub").ty, torsion_core::VarType::Integer);
    assert_eq!((var("n_sub").min, var("n_sub").start), (1.0, 4.0));
    assert_eq!(var("moving").ty, torsion_core::VarType::Boolean);
    assert_eq!(var("moving").causality, Causality::Local);
    assert_eq!(var("bs").variability, torsion_core::Variability::Tunable);
    assert_eq!(var("Jm").unit, "kg.m2");
    assert_eq!(var("p").depends_on, vec![spec.vr("tau").unwrap()]);
    assert!(var("w_m").depends_on.is_empty());
    assert!(spec.vr("label").is_none());
    let why = fmu.why_unusable("label").unwrap();
    assert!(why.contains("String") && why.contains("label"), "{why}");
    agrees_with_fmpy(&p, "c_fmi2", &[("n_sub", 7.0), ("bs", 1e-3)], &C_LOOP);
}

#[test]
fn a_c_fmi3_plant_closed_around_torsions_ip_controller_agrees_with_fmpy() {
    let p = c_fmu("c3", &CFmu { v3: true, can_state: true, ..Default::default() });
    let fmu = Fmu::open(&p).unwrap();
    assert_eq!(fmu.version(), torsion_fmu::FmiVersion::Fmi3);
    assert!(fmu.spec().vr("time").is_none(), "the independent variable is not in the table");
    agrees_with_fmpy(&p, "c_fmi3", &[("n_sub", 3.0), ("Ks", 3.0)], &C_LOOP);
}

/// Snapshots go through the FMU state: serialized (FMI 2 here) or kept in the
/// instance (FMI 3 here, no serialization declared); none without canGetAndSetFMUstate.
#[test]
fn snapshots_restore_the_fmu_state_or_fail_clearly() {
    for (tag, v3) in [("snap2", false), ("snap3", true)] {
        let p = c_fmu(tag, &CFmu { v3, can_state: true, ..Default::default() });
        let mut i = Fmu::open(&p).unwrap().instantiate("x").unwrap();
        i.initialize(0.0).unwrap();
        i.set("tau", 0.3).unwrap();
        for _ in 0..10 {
            i.step(1e-3).unwrap();
        }
        let snap = i.snapshot().unwrap();
        let run = |i: &mut Instance| {
            let mut w = Vec::new();
            for k in 0..20 {
                i.set("tau", (k as f64 * 0.1).sin()).unwrap();
                i.step(1e-3).unwrap();
                w.push(i.get("w_m").unwrap());
            }
            w
        };
        let a = run(&mut i);
        i.restore(&snap).unwrap();
        let b = run(&mut i);
        assert_eq!(a, b, "{tag}: the run after restore repeats the run after the snapshot");
    }
    let p = c_fmu("snap_none", &CFmu::default());
    let mut i = Fmu::open(&p).unwrap().instantiate("x").unwrap();
    i.initialize(0.0).unwrap();
    let snap = i.snapshot().unwrap();
    let e = i.restore(&snap).unwrap_err().to_string();
    assert!(e.contains("canGetAndSetFMUstate") && e.contains("'x'"), "{e}");
}

/// An FMU that cannot vary its step, with DefaultExperiment stepSize = 2 ms: the
/// master derives rate 2 from a 1 ms base step and refuses a 0.3 ms base step.
#[test]
fn an_fmu_is_stepped_only_with_a_step_it_can_take() {
    let o = CFmu { step_size: Some(2e-3), ..Default::default() };
    let mut md = model_description(&o);
    md = md.replace(
        r#"canHandleVariableCommunicationStepSize="true""#,
        r#"canHandleVariableCommunicationStepSize="false""#,
    );
    let so = c_fmu("fixed_src", &o);
    let bin = read_entry(&so, "binaries/linux64/twomass_c.so");
    let p = work().join("fixed.fmu");
    zip_file(&p, &[("modelDescription.xml", md.as_bytes()), ("binaries/linux64/twomass_c.so", &bin)]);
    let fmu = Fmu::open(&p).unwrap();
    assert_eq!(fmu.sample_time(), Some(2e-3));
    let mut sb = SystemBuilder::new();
    sb.add(fmu.instantiate("plant").unwrap()).unwrap();
    let sys = sb.build(1e-3, 0.0).unwrap();
    assert_eq!(sys.rate("plant"), Some(2));
    let mut sb = SystemBuilder::new();
    sb.add(fmu.instantiate("plant").unwrap()).unwrap();
    let e = sb.build(3e-4, 0.0).err().expect("a 0.3 ms base step is refused").to_string();
    assert!(e.contains("plant"), "{e}");
    // Stepped directly: any constant step (the DefaultExperiment step is only the preferred
    // one), and no other step after the first.
    let mut i = fmu.instantiate("direct").unwrap();
    i.initialize(0.0).unwrap();
    i.step(1e-3).unwrap();
    i.step(1e-3).unwrap();
    let e = i.step(2e-3).unwrap_err().to_string();
    assert!(e.contains("cannot handle a variable communication step") && e.contains("0.001"), "{e}");
}

fn read_entry(fmu: &Path, name: &str) -> Vec<u8> {
    use std::io::Read;
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut e = z.by_name(name).unwrap();
    let mut v = Vec::new();
    e.read_to_end(&mut v).unwrap();
    v
}

#[test]
fn an_fmu_that_can_be_instantiated_only_once_refuses_a_second_instance() {
    let p = c_fmu("once", &CFmu { cs_attrs: r#"canBeInstantiatedOnlyOncePerProcess="true""#, ..Default::default() });
    let fmu = Fmu::open(&p).unwrap();
    let a = fmu.instantiate("a").unwrap();
    let e = fmu.instantiate("b").err().expect("a second instance is refused").to_string();
    assert!(e.contains("canBeInstantiatedOnlyOncePerProcess") && e.contains("'a'") && e.contains("'b'"), "{e}");
    drop(a);
    fmu.instantiate("b").unwrap();
}

/// pythonfmu FMUs (made here with `pythonfmu build`). Their binary calls into
/// libpython without linking it: the host process must have libpython loaded
/// with its symbols global before the FMU binary is loaded, or loading fails
/// with `undefined symbol: _Py_NoneStruct`. The importer does not do that (it
/// is a property of these FMUs, not of FMI); this test harness does, with
/// `dlopen(RTLD_NOW | RTLD_GLOBAL)` of the venv's libpython, kept loaded for the
/// rest of the process. pythonfmu declares every output as depending on every
/// input (no `dependencies` attribute), so the loop with the IP controller (whose
/// `u` is feedthrough from `y`) is algebraic: it is closed with Jacobi coupling.
#[test]
fn pythonfmu_plants_closed_around_torsions_ip_controller_agree_with_fmpy() {
    preload_libpython();
    let dest = fresh("pythonfmu");
    for script in ["py_lag.py", "py_twomass.py"] {
        let st = Command::new(python())
            .args(["-m", "pythonfmu", "build", "-f"])
            .arg(root().join("tests/fmu").join(script))
            .arg("-d")
            .arg(&dest)
            .status()
            .unwrap();
        assert!(st.success(), "pythonfmu build {script} failed");
    }
    let lag = Loop { coupling: Coupling::Jacobi, input: "u", output: "y", ft: &["y"], log: None };
    agrees_with_fmpy(&dest.join("PyLag.fmu"), "pythonfmu_lag", &[("T", 0.4), ("k", 90.0)], &lag);
    let fmu = Fmu::open(dest.join("PyLag.fmu")).unwrap();
    assert_eq!(fmu.spec().vars[fmu.spec().vr("k").unwrap() as usize].variability, torsion_core::Variability::Tunable);
    let tm = Loop {
        coupling: Coupling::Jacobi,
        input: "tau",
        output: "w_m",
        ft: &["w_m", "phi_m", "w_l", "phi_l"],
        log: None,
    };
    agrees_with_fmpy(&dest.join("PyTwoMass.fmu"), "pythonfmu_twomass", &[("n_sub", 5.0), ("Ks", 2.45)], &tm);
}

/// See [`pythonfmu_plants_closed_around_torsions_ip_controller_agree_with_fmpy`].
fn preload_libpython() {
    static DONE: OnceLock<()> = OnceLock::new();
    DONE.get_or_init(|| {
        let out = Command::new(python())
            .args(["-c", "import sysconfig, os; print(os.path.join(sysconfig.get_config_var('LIBDIR'), sysconfig.get_config_var('INSTSONAME')))"])
            .output()
            .unwrap();
        let lib = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
        assert!(
            lib.is_file(),
            "libpython not found at '{}': pythonfmu FMUs need a Python built with --enable-shared",
            lib.display()
        );
        use libloading::os::unix::{Library, RTLD_GLOBAL, RTLD_NOW};
        #[allow(unsafe_code)] // dlopen of libpython (workspace lints deny unsafe elsewhere)
        // SAFETY: dlopen runs only libpython's ELF initializers, which do not start the interpreter
        // (no Python code runs); the handle is leaked, so its symbols stay loaded for the FMU binaries.
        let l = unsafe { Library::open(Some(&lib), RTLD_NOW | RTLD_GLOBAL) }
            .unwrap_or_else(|e| panic!("cannot load {}: {e}", lib.display()));
        std::mem::forget(l);
    });
}

// ───────────────────────────── bad FMUs ─────────────────────────────

/// Open `path` with a private temp root; the error, after checking that the root is empty.
fn open_err(path: &Path, tag: &str) -> String {
    let tmp = fresh(&format!("tmp_{tag}"));
    let r = Fmu::open_with(path, &OpenOptions { temp_root: Some(tmp.clone()) });
    let e = match r {
        Ok(_) => panic!("{tag}: {} opened", path.display()),
        Err(e) => e,
    };
    let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().collect();
    assert!(left.is_empty(), "{tag}: temporary folders left behind: {left:?}");
    e.to_string()
}

/// Open (fine), instantiate: the error, after dropping everything and checking the temp root.
fn instantiate_err(path: &Path, tag: &str) -> String {
    let tmp = fresh(&format!("tmp_{tag}"));
    let fmu = Fmu::open_with(path, &OpenOptions { temp_root: Some(tmp.clone()) }).unwrap();
    assert!(fmu.unpacked_dir().starts_with(&tmp));
    let e = fmu.instantiate("x").err().unwrap_or_else(|| panic!("{tag}: instantiated")).to_string();
    drop(fmu);
    assert_eq!(std::fs::read_dir(&tmp).unwrap().count(), 0, "{tag}: temporary folder left behind");
    e
}

fn has(e: &str, parts: &[&str]) {
    for p in parts {
        assert!(e.contains(p), "error '{e}' does not mention '{p}'");
    }
}

#[test]
fn bad_fmus_are_each_one_clear_error_without_leftovers() {
    let md2 = model_description(&CFmu::default());
    let bin = std::fs::read({
        let p = c_fmu("bad_src", &CFmu::default());
        let out = work().join("bad_src.so");
        std::fs::write(&out, read_entry(&p, "binaries/linux64/twomass_c.so")).unwrap();
        out
    })
    .unwrap();
    let bin_entry = "binaries/linux64/twomass_c.so";
    let mk = |tag: &str, md: &str, with_bin: bool| {
        let p = work().join(format!("{tag}.fmu"));
        let mut entries: Vec<(&str, &[u8])> = vec![("modelDescription.xml", md.as_bytes())];
        if with_bin {
            entries.push((bin_entry, &bin));
        }
        zip_file(&p, &entries);
        p
    };

    let e = open_err(&work().join("nope.fmu"), "missing");
    has(&e, &["nope.fmu", "cannot read"]);

    let p = work().join("text.fmu");
    std::fs::write(&p, "this is not a zip").unwrap();
    has(&open_err(&p, "notzip"), &["text.fmu", "not an FMU", "zip"]);

    let p = work().join("nomd.fmu");
    zip_file(&p, &[("readme.txt", b"hello")]);
    has(&open_err(&p, "nomd"), &["nomd.fmu", "no modelDescription.xml", "readme.txt"]);

    let p = mk("malformed", "<fmiModelDescription fmiVersion=\"2.0\"><CoSimulation", false);
    has(&open_err(&p, "malformed"), &["malformed.fmu", "not well-formed XML"]);

    let p = mk("fmi1", &md2.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="1.0""#), true);
    has(&open_err(&p, "fmi1"), &["fmi1.fmu", "fmiVersion=\"1.0\"", "FMI 2.0 and FMI 3.0"]);
    let p = mk("fmi9", &md2.replace(r#"fmiVersion="2.0""#, r#"fmiVersion="9.1""#), true);
    has(&open_err(&p, "fmi9"), &["fmiVersion=\"9.1\""]);

    let me = md2.replace("<CoSimulation ", "<ModelExchange ");
    has(&open_err(&mk("me", &me, true), "me"), &["me.fmu", "Model Exchange", "twomass_c"]);

    let p = work().join("winonly.fmu");
    zip_file(&p, &[("modelDescription.xml", md2.as_bytes()), ("binaries/win64/twomass_c.dll", b"MZ")]);
    has(&open_err(&p, "nobin"), &["no binary for this platform", "binaries/linux64/twomass_c.so", "win64"]);

    let p = c_fmu("nodostep", &CFmu { defines: vec!["OMIT_DOSTEP"], ..Default::default() });
    has(&open_err(&p, "nodostep"), &["nodostep.fmu", "fmi2DoStep", "does not export"]);
    let p = c_fmu("nodostep3", &CFmu { v3: true, defines: vec!["OMIT_DOSTEP"], ..Default::default() });
    has(&open_err(&p, "nodostep3"), &["fmi3DoStep"]);

    let p = mk("garbage_bin", &md2, false);
    zip_file(&p, &[("modelDescription.xml", md2.as_bytes()), (bin_entry, b"\x7fELF garbage")]);
    has(&open_err(&p, "garbage"), &["cannot load the binary", bin_entry]);

    let p = c_fmu("null", &CFmu { defines: vec!["FAULT_NULL"], ..Default::default() });
    has(&instantiate_err(&p, "null"), &["'x'", "fmi2Instantiate returned NULL", "refusing to instantiate x"]);
    let p = c_fmu("null3", &CFmu { v3: true, defines: vec!["FAULT_NULL"], ..Default::default() });
    has(&instantiate_err(&p, "null3"), &["fmi3InstantiateCoSimulation returned NULL", "refusing"]);

    let p = c_fmu("guid", &CFmu { md_token: Some("{other}"), ..Default::default() });
    has(&instantiate_err(&p, "guid"), &["fmi2Instantiate returned NULL", "GUID mismatch: got {other}"]);
    let p = c_fmu("token3", &CFmu { v3: true, md_token: Some("{other}"), ..Default::default() });
    has(&instantiate_err(&p, "token3"), &["returned NULL", "instantiationToken mismatch"]);

    // A description that names an unknown output index.
    let bad_index = md2.replace(r#"<Unknown index="8" dependencies=""/>"#, r#"<Unknown index="80" dependencies=""/>"#);
    has(&open_err(&mk("badindex", &bad_index, true), "badindex"), &["index=\"80\"", "1..=15"]);
}

/// Hostile model descriptions (issue #25, classes 3 and 5) are refused by the one reader
/// (torsion-fmi-schema) with the FMU, `modelDescription.xml:line:column`, the variable, the
/// attribute, the value and what is allowed — not turned into 0 or accepted.
#[test]
fn hostile_model_descriptions_are_refused_with_file_line_and_column() {
    let md2 = model_description(&CFmu::default());
    let mk = |tag: &str, md: &str| {
        let p = work().join(format!("{tag}.fmu"));
        zip_file(&p, &[("modelDescription.xml", md.as_bytes())]);
        p
    };
    let line_of = |needle: &str| md2.lines().position(|l| l.contains(needle)).unwrap() + 1;
    for bad in ["NaN", "INF", "1e400"] {
        let md = md2.replace(r#"start="2.45""#, &format!(r#"start="{bad}""#));
        let e = open_err(&mk(&format!("start_{bad}"), &md), &format!("start_{bad}"));
        let at = format!("modelDescription.xml:{}:", line_of(r#"name="Ks""#));
        has(&e, &[&format!("start_{bad}.fmu"), &at, "'Ks'", &format!("start=\"{bad}\""), "finite"]);
    }
    let md = md2.replace(r#"name="Jl" valueReference="1""#, r#"name="Jl" valueReference="0""#);
    let e = open_err(&mk("dup_vr", &md), "dup_vr");
    has(&e, &["dup_vr.fmu", "'Jl'", "'Jm'", "valueReference=\"0\"", "must be unique"]);
    let md = md2.replace(r#"<Integer start="4" min="1"/>"#, r#"<Integer start="4294967296" min="1"/>"#);
    has(&open_err(&mk("int_range", &md), "int_range"), &["'n_sub'", "4294967296", "[-2147483648, 2147483647]"]);
    // Over the reader's bound (128 MiB): refused with the bound, after reading no more than it.
    let huge = format!("{}<!--{}-->", md2, " ".repeat(torsion_fmi_schema::MAX_BYTES as usize));
    let e = open_err(&mk("huge_md", &huge), "huge_md");
    has(&e, &["huge_md.fmu", &format!("larger than {} bytes", torsion_fmi_schema::MAX_BYTES)]);
}

/// A doStep that returns fmi2Error stops the run: instance, function, time, log message.
#[test]
fn a_failing_do_step_stops_the_master_with_instance_function_time_and_log() {
    for (tag, v3, func) in [("dostep2", false, "fmi2DoStep"), ("dostep3", true, "fmi3DoStep")] {
        let p = c_fmu(tag, &CFmu { v3, ..Default::default() });
        let fmu = Fmu::open(&p).unwrap();
        let mut plant = fmu.instantiate("plant").unwrap();
        plant.set("fail_at", 0.0105).unwrap();
        let mut sb = SystemBuilder::new();
        sb.add(plant).unwrap();
        let mut sys = sb.build(1e-3, 0.0).unwrap();
        let e = sys.run_steps(100).unwrap_err().to_string();
        has(&e, &["'plant'", func, "returned Error", "t = 0.011", "fail_at"]);
        assert_eq!(sys.step_count(), 11, "{tag}: the run stops at the failing step");
        let again = sys.step().unwrap_err().to_string();
        assert!(again.contains(func), "{tag}: the system stays failed: {again}");
    }
}

#[test]
fn instance_names_that_c_cannot_take_are_refused() {
    let p = c_fmu("names", &CFmu::default());
    let fmu = Fmu::open(&p).unwrap();
    assert!(matches!(fmu.instantiate(""), Err(FmuError::BadName { .. })));
    assert!(matches!(fmu.instantiate("a\0b"), Err(FmuError::BadName { .. })));
}

/// `torsion blocks --fmu FILE.fmu`: the native table format plus the FMU facts; a bad file is one error line.
#[test]
fn torsion_blocks_lists_an_fmus_variables_like_a_native_kind() {
    let p = c_fmu("cli", &CFmu { can_state: true, ..Default::default() });
    let o = Command::new(env!("CARGO_BIN_EXE_torsion")).args(["blocks", "--fmu"]).arg(&p).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}{}", String::from_utf8_lossy(&o.stderr));
    assert!(text.starts_with("FMU twomass_c — two-mass plant in C (FMI 2.0 Co-Simulation"), "{text}");
    assert!(text.contains("vr  name         causality  variability type     unit"), "{text}");
    let row = text.lines().find(|l| l.contains(" p ")).unwrap();
    assert!(row.contains("Output") && row.contains("feedthrough from tau"), "{row}");
    let row = text.lines().find(|l| l.contains(" n_sub ")).unwrap();
    assert!(
        row.contains("Parameter") && row.contains("Integer") && row.contains("integer in [1, 2147483647]"),
        "{row}"
    );
    assert!(text.contains("not usable: label (parameter): type String is not supported"), "{text}");
    assert!(text.contains("FMU value references: Jm=0, Jl=1"), "{text}");
    let bad = work().join("cli_bad.fmu");
    std::fs::write(&bad, "no zip").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_torsion")).args(["blocks", "--fmu"]).arg(&bad).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.starts_with("error: FMU ") && err.contains("cli_bad.fmu"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

// ───────────────────────────── in an SSP ─────────────────────────────

/// The IP loop of 000 Sec. IV around the foreign C plant (FMI 2.0) as a description:
/// native `ref`, `ctrl` (IP, ±3.84 N·m) and `enc`, `plant` = `Kind::Fmu(fmu)`; Jacobi
/// coupling (libcosim's); every output of the plant and the controller recorded.
fn c_plant_loop(fmu: &Path) -> torsion_master::SystemDesc {
    use torsion_master::{Connection, InstanceDesc, Kind, Record, SystemDesc};
    let b = BenchParams::new(0, 5, 4).unwrap();
    let (kp, ki) = ip_gains(&b);
    let lim = b.torque_limit;
    let mut d = SystemDesc::new(b.ts);
    d.coupling = Coupling::Jacobi;
    d.instances.push(InstanceDesc::block("ref", "Step").with(&[("amplitude", 10.0), ("t_step", 0.5 * b.ts)]));
    d.instances.push(InstanceDesc::block("ctrl", "IP").with(&[
        ("Kp", kp),
        ("Ki", ki),
        ("Ts", b.ts),
        ("u_max", lim),
        ("u_min", -lim),
    ]));
    d.instances.push(InstanceDesc::block("enc", "Encoder").with(&[("Ts", b.ts), ("ppr", b.ppr as f64)]));
    let mut plant =
        InstanceDesc::block("plant", "TwoMass").with(&[("Jm", b.jm), ("Jl", b.jl), ("Ks", b.ks), ("n_sub", 5.0)]);
    plant.kind = Kind::Fmu(fmu.display().to_string());
    d.instances.push(plant);
    for (from, to) in [("ref.y", "ctrl.r"), ("enc.w", "ctrl.y"), ("ctrl.u", "plant.tau"), ("plant.phi_m", "enc.phi")] {
        d.connections.push(Connection { from: from.into(), to: to.into() });
    }
    for p in ["plant.w_m", "plant.phi_m", "plant.w_l", "plant.tau_s", "ctrl.u", "enc.w"] {
        d.recording.vars.push(Record { path: p.into(), alias: p.into() });
    }
    d
}

fn record_run(d: &torsion_master::SystemDesc, t_end: f64) -> Vec<(String, Vec<f64>)> {
    let sim = d.simulate(t_end, |_| {}).unwrap();
    d.recording.vars.iter().map(|r| (r.path.clone(), sim.recorder.series(&r.alias).unwrap().to_vec())).collect()
}

/// A system with a foreign (non-torsion) FMU leaves as SSP and comes back: the import
/// makes the C plant a `Kind::Fmu` instance whose file lives in the import cache (not in
/// a folder that disappears with the import), the imported system reproduces the
/// original run bit for bit, re-export gives the same SSD, and libcosim runs the same
/// `.ssp` (Jacobi, like torsion) to ≤ 1e-9 on every recorded variable.
#[test]
fn an_ssp_with_a_foreign_c_fmu_round_trips_and_runs_in_libcosim() {
    let fmu = c_fmu("c2_ssp", &CFmu { can_state: true, ..Default::default() });
    let d = c_plant_loop(&fmu);
    let t_end = 1.5;
    let ours = record_run(&d, t_end);
    let w_m = &ours.iter().find(|(p, _)| p == "plant.w_m").unwrap().1;
    assert!((w_m.last().unwrap() - 10.0).abs() < 0.5, "the IP loop closes around the C plant: {}", w_m.last().unwrap());

    let dir = fresh("ssp_foreign");
    let ssp = dir.join("c_loop.ssp");
    let opts = torsion_ssp::ExportOptions { stop_time: Some(t_end), ..Default::default() };
    let ex = torsion_ssp::export(&d, &ssp, &opts).unwrap();
    assert!(ex.entries.iter().any(|e| e == "resources/c2_ssp.fmu"), "the C FMU is packed: {:?}", ex.entries);
    let ssd1 = read_entry(&ssp, "SystemStructure.ssd");

    let back = torsion_ssp::import(&ssp).unwrap();
    let plant = back.instances.iter().find(|i| i.name == "plant").unwrap();
    let torsion_master::Kind::Fmu(rel) = &plant.kind else { panic!("the C plant came back as {:?}", plant.kind) };
    let cached = back.fmu_path(rel);
    assert!(cached.starts_with(torsion_ssp::import::cache_root()), "{} is in the import cache", cached.display());
    assert_eq!(std::fs::read(&cached).unwrap(), std::fs::read(&fmu).unwrap(), "the cached FMU is the packed one");
    assert!(plant.params.get("n_sub") == Some(5.0), "the parameter binding came back: {:?}", plant.params);
    // Importing again reuses the cache entry (no second copy per import).
    let again = torsion_ssp::import(&ssp).unwrap();
    assert_eq!(again.instances[3].kind, plant.kind);
    // The original is gone: the imported system runs from the cache alone.
    let ssp_only = dir.join("moved.ssp");
    std::fs::rename(&ssp, &ssp_only).unwrap();
    let theirs = record_run(&back, t_end);
    assert_eq!(ours, theirs, "the imported system reproduces the original run bit for bit");

    let ssp2 = dir.join("c_loop_again.ssp");
    torsion_ssp::export(&back, &ssp2, &opts).unwrap();
    assert_eq!(ssd1, read_entry(&ssp2, "SystemStructure.ssd"), "export → import → export gives the same SSD");

    // libcosim from the .ssp alone (harness/ssp/tests/python/ssp_check.py).
    let observe: Vec<Value> = d
        .recording
        .vars
        .iter()
        .map(|r| {
            let (i, v) = r.path.split_once('.').unwrap();
            json!([i, v])
        })
        .collect();
    let steps = d.steps_to(t_end).unwrap();
    let job = json!({"validate": [ssp_only], "libcosim": [{"ssp": ssp_only, "steps": steps, "h": d.base_step, "observe": observe}]});
    let (jp, rp) = (dir.join("job.json"), dir.join("result.json"));
    std::fs::write(&jp, job.to_string()).unwrap();
    let out = Command::new(python())
        .arg(root().join("harness/ssp/tests/python/ssp_check.py"))
        .arg(&jp)
        .arg(&rp)
        .output()
        .unwrap();
    assert!(out.status.success(), "ssp_check.py: {}", String::from_utf8_lossy(&out.stderr));
    let res: Value = serde_json::from_slice(&std::fs::read(&rp).unwrap()).unwrap();
    for (p, problems) in res["validate"].as_object().unwrap() {
        assert!(problems.as_array().unwrap().is_empty(), "{p} fails the SSP 1.0 schema: {problems}");
    }
    let lc = &res["libcosim"][0]["series"];
    for (path, y) in &ours {
        let l: Vec<f64> = serde_json::from_value(lc[path].clone()).unwrap();
        let at: Vec<usize> = serde_json::from_value(lc[format!("{path}#step")].clone()).unwrap();
        assert_eq!(at.len(), y.len(), "{path}: libcosim samples every step");
        let diff = at.iter().zip(&l).map(|(&n, x)| (x - y[n]).abs()).fold(0.0, f64::max);
        eprintln!("libcosim {path}: max |libcosim − torsion Jacobi| = {diff:.3e}");
        assert!(diff <= 1e-9, "{path}: libcosim vs torsion Jacobi {diff}");
    }
}

/// Two different FMUs with the same file name are packed as two entries (`plant.fmu`,
/// `plant_2.fmu`), each component keeping its own; the same FMU twice is packed once.
#[test]
fn an_ssp_keeps_different_fmus_of_the_same_file_name_apart() {
    use torsion_master::{InstanceDesc, Kind, SystemDesc};
    let a = c_fmu("same_a", &CFmu { can_state: true, ..Default::default() });
    let b = c_fmu("same_b", &CFmu { can_state: false, ..Default::default() });
    let dir = fresh("ssp_same_name");
    for (sub, src) in [("a", &a), ("b", &b)] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
        std::fs::copy(src, dir.join(sub).join("plant.fmu")).unwrap();
    }
    let mut d = SystemDesc::new(1e-3);
    for (name, sub) in [("p1", "a"), ("p2", "b"), ("p3", "a")] {
        let mut i = InstanceDesc::block(name, "TwoMass");
        i.kind = Kind::Fmu(format!("{sub}/plant.fmu"));
        d.instances.push(i);
    }
    d.base_dir = Some(dir.clone());
    let ssp = dir.join("two.ssp");
    let ex = torsion_ssp::export(&d, &ssp, &Default::default()).unwrap();
    let fmus: Vec<&String> = ex.entries.iter().filter(|e| e.ends_with(".fmu")).collect();
    assert_eq!(fmus, ["resources/plant.fmu", "resources/plant_2.fmu"], "{:?}", ex.entries);
    assert_eq!(read_entry(&ssp, "resources/plant.fmu"), std::fs::read(&a).unwrap());
    assert_eq!(read_entry(&ssp, "resources/plant_2.fmu"), std::fs::read(&b).unwrap());
    let back = torsion_ssp::import(&ssp).unwrap();
    let bytes = |i: usize| {
        let Kind::Fmu(p) = &back.instances[i].kind else { panic!("{:?}", back.instances[i].kind) };
        std::fs::read(back.fmu_path(p)).unwrap()
    };
    assert_eq!(bytes(0), std::fs::read(&a).unwrap());
    assert_eq!(bytes(1), std::fs::read(&b).unwrap());
    assert_eq!(bytes(2), std::fs::read(&a).unwrap());
}

/// Issue 25: a study over an FMU declaring `canBeInstantiatedOnlyOncePerProcess` runs its
/// rows one at a time, so the table does not depend on `--threads` (it had rows fail at
/// random with "a second instance is refused").
#[test]
fn a_study_of_a_once_per_process_fmu_gives_the_same_table_at_any_thread_count() {
    use torsion_master::study::{Exec, MetricOptions, MetricSpec, Plan, Study};
    let p =
        c_fmu("once_study", &CFmu { cs_attrs: r#"canBeInstantiatedOnlyOncePerProcess="true""#, ..Default::default() });
    let mut d = torsion_master::SystemDesc::new(1e-3);
    d.instances.push(torsion_master::InstanceDesc {
        name: "plant".into(),
        kind: torsion_master::Kind::Fmu(p.display().to_string()),
        args: Default::default(),
        params: Default::default(),
        rate: None,
        isolate: false,
        call_timeout: None,
        strict: false,
        interface: Default::default(),
    });
    d.recording.vars.push(torsion_master::Record { path: "plant.w_l".into(), alias: "w".into() });
    d.set_param("plant.tau", 0.1).unwrap();
    let plan = Plan::Grid {
        paths: vec!["plant.Jl".into()],
        values: vec![vec![0.004, 0.005, 0.006, 0.007, 0.008, 0.009]],
        zip: false,
    };
    let m = vec![MetricSpec { alias: "w".into(), metric: torsion_master::study::Metric::parse("w", "final").unwrap() }];
    let st = Study::new(d, 0.05, plan, m, MetricOptions::default()).unwrap();
    let csv = |t: usize| st.run(&Exec { threads: Some(t), shard: None }, &|| {}).unwrap().to_csv().unwrap();
    let one = csv(1);
    assert!(!String::from_utf8_lossy(&one).contains("refused"), "{}", String::from_utf8_lossy(&one));
    assert_eq!(csv(4), one);
}

/// Checking a description edit (`SystemDesc::check_edit`, what every rhai `System` edit runs)
/// instantiates no FMU: with the one instance an only-once FMU allows already alive, a
/// description of two more instances of it checks (variables, parameters, a connection), while
/// building it is refused for the second instance in the process.
#[test]
fn checking_a_description_edit_instantiates_no_fmu() {
    use torsion_master::{Connection, InstanceDesc, Kind, SystemDesc};
    let p =
        c_fmu("once_check", &CFmu { cs_attrs: r#"canBeInstantiatedOnlyOncePerProcess="true""#, ..Default::default() });
    let fmu = Fmu::open(&p).unwrap();
    let alive = fmu.instantiate("alive").unwrap();
    let spec = fmu.spec();
    let input = spec.vars.iter().find(|v| v.causality == Causality::Input).unwrap().name.to_string();
    let output = spec.vars.iter().find(|v| v.causality == Causality::Output).unwrap().name.to_string();
    let mut d = SystemDesc::new(1e-3);
    for name in ["a", "b"] {
        let mut i = InstanceDesc::block(name, "Constant");
        i.kind = Kind::Fmu(p.to_string_lossy().into_owned());
        d.instances.push(i);
    }
    d.connections.push(Connection { from: format!("a.{output}"), to: format!("b.{input}") });
    d.check_edit().unwrap();
    let e = d.builder().err().expect("instantiating is refused while 'alive' lives").to_string();
    assert!(e.contains("canBeInstantiatedOnlyOncePerProcess"), "{e}");
    // A wrong variable is still found without instantiating.
    d.connections[0].to = "b.no_such_input".into();
    let e = d.check_edit().unwrap_err().to_string();
    assert!(e.contains("no_such_input"), "{e}");
    drop(alive);
}

/// An FMU that logs 8 MB with each failure, end to end: the importer cuts the message to
/// `MAX_LOG_MESSAGE_CHARS` at the C logger, so a study's error cells, `summary.json` and the
/// runner's output stay small, and the table stays under `--max-output` and in the manifest.
#[test]
fn an_fmu_logging_megabytes_leaves_small_error_cells_summary_and_output() {
    let fmu = c_fmu("loud", &CFmu { defines: vec!["LOG_BYTES=8000000"], ..Default::default() });
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("s");
    std::fs::create_dir_all(&s).unwrap();
    std::fs::copy(&fmu, s.join("loud.fmu")).unwrap();
    let script = r#"
let sys = system(1e-3);
sys.add_fmu("plant", "loud.fmu", #{ tau: 0.1 });
sys.record("plant.w_l", "w");
let t = sweep(sys, 0.01, #{ "plant.fail_at": [0.005, 1.0, 0.002, 1.0] }, #{ metrics: #{ w: ["final"] }, name: "loud" });
assert_true("four rows", t.len() == 4);
"#;
    std::fs::write(s.join("loud.rhai"), script).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_torsion"))
        .current_dir(dir.path())
        .args(["run", "s", "--out", "out", "--max-output", "1000000", "--threads", "2"])
        .output()
        .unwrap();
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.len() + stderr.len() < 20_000, "{} bytes of output", stdout.len() + stderr.len());
    let csv = std::fs::read_to_string(dir.path().join("out/loud/loud.csv")).unwrap();
    let failed: Vec<&str> = csv.lines().filter(|l| l.contains("fmi2DoStep returned Error")).collect();
    assert_eq!(failed.len(), 2, "{csv}");
    let max = torsion_fmu::abi::MAX_LOG_MESSAGE_CHARS;
    for l in &failed {
        assert!(l.contains("characters)") && l.len() < 2 * max + 1000, "a row of {} bytes", l.len());
    }
    assert!(csv.len() < 10_000, "{} bytes", csv.len());
    let summary = std::fs::read_to_string(dir.path().join("out/summary.json")).unwrap();
    assert!(summary.len() < 20_000, "summary.json: {} bytes", summary.len());
    let manifest = std::fs::read_to_string(dir.path().join("out/loud/.torsion-manifest")).unwrap();
    assert!(manifest.lines().any(|l| l.contains("loud.csv")), "{manifest}");
}
