//! Foreign FMI 3.0 FMUs (issue 21 items 2, 5, 6), checked against FMPy running the same files.
//!
//! There are no Reference-FMUs in the repository and no internet, so two small FMI 3.0 C FMUs
//! after them are built at test time (`cc` against FMPy's headers; tests/fmu/fmi3_layer.c):
//! VanDerPol (tests/fmu/vanderpol3.c: Float64 states x0, x1, parameter mu) and Feedthrough
//! (tests/fmu/feedthrough3.c: an input/output pair of every type Float32 … UInt64 and Boolean,
//! Float64 arrays with `<Dimension start>`, an Int32 array whose extent is a structural parameter,
//! an Int64 parameter of 2^53 + 1). Both pass `fmpy validate`.
//!
//! - import: every type, the arrays as elements `name[i]` (1-based) with start values and
//!   extents, set and got through torsion's instance, agree with FMPy (tests/python/fmpy3_foreign.py)
//!   value for value, integers exactly;
//! - arrays: an index out of range is one error naming the variable, the index and the range;
//!   torsion's own NMassChain FMI 3.0 FMU imports with its arrays and runs bit-identically to the
//!   native block;
//! - integers: each type's true range is enforced (2^64 refused for a UInt64, Int8 … UInt32 at
//!   their bounds); an Int64 value that f64 cannot hold is refused by name — given by a script,
//!   in a description, or returned by the FMU — and an exact Int64 start value stays exact;
//! - SSP: a hand-written SSD holding VanDerPol and Feedthrough (bindings, element connectors)
//!   runs with `torsion simulate` and agrees with FMPy stepping the same FMUs from the same SSD;
//!   `sys.export_ssp` of a system holding them writes their connectors with kinds and types, the
//!   SSD validates against FMPy's SSP 1.0 schemas, and the exported SSP runs the same.

#[path = "fmi_support/mod.rs"]
mod fmi_support;

use fmi_support::{root, run_python, work, zip_file};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use torsion_core::{Error, VarType};
use torsion_fmu::Fmu;

/// Build tests/fmu/{src}.c over the layer as `{id}.fmu` with tests/fmu/{src}.xml.
fn c_fmu(src: &str, id: &str) -> PathBuf {
    let xml = std::fs::read_to_string(root().join(format!("tests/fmu/{src}.xml"))).unwrap();
    let token = xml.split("instantiationToken=\"").nth(1).unwrap().split('"').next().unwrap();
    let sources = [format!("{src}.c"), "fmi3_stubs.c".to_string()];
    let sources: Vec<&str> = sources.iter().map(String::as_str).collect();
    fmi_support::c_fmu(&work().join(format!("{id}.fmu")), true, &sources, &[format!("TOKEN=\"{token}\"")], id, &xml)
}

fn vanderpol() -> PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| c_fmu("vanderpol3", "VanDerPol")).clone()
}

fn feedthrough() -> PathBuf {
    static P: OnceLock<PathBuf> = OnceLock::new();
    P.get_or_init(|| c_fmu("feedthrough3", "Feedthrough")).clone()
}

/// A JSON number or an exact integer string (fmpy3_foreign.py writes Python ints as text).
fn exact(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Number(n) => format!("{}", n.as_f64().unwrap()),
        v => panic!("not a number: {v}"),
    }
}

const TWO_53: f64 = 9007199254740992.0;

/// What is set on Feedthrough (name, value) before initialization, and the outputs compared.
fn feedthrough_case() -> (Vec<(&'static str, f64)>, Vec<&'static str>) {
    let set = vec![
        ("Float32_continuous_input", 0.1),
        ("Float64_continuous_input", 2.0),
        ("Float64_discrete_input", -3.5),
        ("Int8_input", -128.0),
        ("UInt8_input", 255.0),
        ("Int16_input", -32768.0),
        ("UInt16_input", 65535.0),
        ("Int32_input", 2147483647.0),
        ("UInt32_input", 4294967295.0),
        ("Int64_input", -TWO_53),
        ("UInt64_input", 1152921504606846976.0), // 2^60: beyond 2^53, and an f64
        ("Boolean_input", 1.0),
        ("Float64_array_input[3]", 7.0),
        ("gains[2]", 5.0),
    ];
    let get = vec![
        "Float32_continuous_output",
        "Float64_continuous_output",
        "Float64_discrete_output",
        "Int8_output",
        "UInt8_output",
        "Int16_output",
        "UInt16_output",
        "Int32_output",
        "UInt32_output",
        "Int64_output",
        "UInt64_output",
        "Boolean_output",
        "Float64_array_output[1]",
        "Float64_array_output[2]",
        "Float64_array_output[3]",
        "scaled[1]",
        "scaled[2]",
        "scaled[3]",
        "counts[1]",
        "counts[2]",
        "wide",
    ];
    (set, get)
}

#[test]
fn every_type_and_the_arrays_of_a_foreign_fmi3_fmu_import_and_agree_with_fmpy() {
    let p = feedthrough();
    let fmu = Fmu::open(&p).unwrap();
    let spec = fmu.spec();
    let var = |n: &str| &spec.vars[spec.vr(n).unwrap_or_else(|| panic!("no variable {n}")) as usize];
    // arrays: elements 1-based, extents from <Dimension start> and from the structural parameter n = 2
    for n in ["Float64_array_input[1]", "Float64_array_input[3]", "gains[3]", "scaled[3]", "counts[1]", "counts[2]"] {
        var(n);
    }
    assert!(spec.vr("counts[3]").is_none() && spec.vr("gains[0]").is_none() && spec.vr("gains").is_none());
    assert_eq!([var("gains[1]").start, var("gains[2]").start, var("gains[3]").start], [1.0, 2.0, 3.0]);
    assert_eq!(var("counts[2]").ty, VarType::Integer);
    assert_eq!(var("Float64_array_input[2]").causality, torsion_core::Causality::Input);
    // the array output depends on the whole array input
    let deps: Vec<&str> =
        var("Float64_array_output[1]").depends_on.iter().map(|&d| spec.vars[d as usize].name.as_ref()).collect();
    assert_eq!(deps, ["Float64_array_input[1]", "Float64_array_input[2]", "Float64_array_input[3]"]);
    assert!(fmu.unsupported().is_empty(), "{:?}", fmu.unsupported());

    let (set, get) = feedthrough_case();
    let mut inst = fmu.instantiate("ft").unwrap();
    for (n, x) in &set {
        inst.set(n, *x).unwrap_or_else(|e| panic!("set {n} = {x}: {e}"));
    }
    inst.initialize(0.0).unwrap();
    let ours: Vec<f64> = get.iter().map(|n| inst.get(n).unwrap()).collect();
    // the values themselves (Feedthrough: output = input; scaled = gains·u; counts[j] = Int32_input + j)
    let by = |n: &str| ours[get.iter().position(|g| *g == n).unwrap()];
    assert_eq!(by("Float32_continuous_output"), 0.1f32 as f64);
    assert_eq!([by("scaled[1]"), by("scaled[2]"), by("scaled[3]")], [2.0, 10.0, 6.0]);
    assert_eq!([by("Float64_array_output[2]"), by("Float64_array_output[3]")], [0.0, 7.0]);
    assert_eq!(by("UInt64_output"), 1152921504606846976.0);
    // big = 2^53 + 1 is not sent back rounded: wide = big - 1 + Int64_input = 2^53 + (-2^53) = 0
    assert_eq!(by("wide"), 0.0, "the FMU kept its exact Int64 start value");

    let res =
        run_python("fmpy3_foreign.py", &json!({"runs": [{"tag": "ft", "fmu": p, "set": set, "get": get}]}), "types");
    let theirs = &res["runs"]["ft"];
    for (n, x) in get.iter().zip(&ours) {
        let y = exact(&theirs[n]);
        // integers compare as exact integer text, reals bit for bit
        let x_text = if var(n).ty == VarType::Real { format!("{x}") } else { format!("{}", *x as i128) };
        assert_eq!(x_text, y, "{n}: torsion {x}, FMPy {y}");
    }
}

#[test]
fn an_index_out_of_range_is_one_error_naming_the_variable_index_and_range() {
    let fmu = Fmu::open(feedthrough()).unwrap();
    let mut inst = fmu.instantiate("ft").unwrap();
    for (name, range) in [
        ("gains[4]", "3 elements, gains[1] … gains[3]"),
        ("gains[0]", "3 elements, gains[1] … gains[3]"),
        ("counts[3]", "2 elements, counts[1] … counts[2]"),
        ("gains[1,1]", "3 elements, gains[1] … gains[3]"),
    ] {
        let e = inst.set(name, 1.0).unwrap_err();
        assert!(
            matches!(&e, Error::NoElement { name: n, range: r, .. }
                if n == name && *r == format!("'{}' has {range}", name.split('[').next().unwrap())),
            "{e}"
        );
        let text = e.to_string();
        assert!(text.contains(name) && text.contains("out of range") && text.contains(range), "{text}");
    }
    // a name that is no array stays an unknown variable
    assert!(matches!(inst.set("nothing[1]", 1.0).unwrap_err(), Error::UnknownVariable { .. }));
}

#[test]
fn integers_are_checked_at_their_true_bounds_and_never_rounded() {
    let fmu = Fmu::open(feedthrough()).unwrap();
    let mut inst = fmu.instantiate("ft").unwrap();
    let refused = |inst: &mut torsion_core::Instance, n: &str, x: f64| {
        let e = inst.set(n, x).unwrap_err();
        assert!(matches!(&e, Error::OutOfRange { var, .. } if var == n), "{n} = {x}: {e}");
        e.to_string()
    };
    for (n, lo, hi) in [
        ("Int8_input", -128.0, 127.0),
        ("UInt8_input", 0.0, 255.0),
        ("Int16_input", -32768.0, 32767.0),
        ("UInt16_input", 0.0, 65535.0),
        ("Int32_input", -2147483648.0, 2147483647.0),
        ("UInt32_input", 0.0, 4294967295.0),
    ] {
        inst.set(n, lo).unwrap();
        inst.set(n, hi).unwrap();
        refused(&mut inst, n, lo - 1.0);
        refused(&mut inst, n, hi + 1.0);
    }
    let text = refused(&mut inst, "UInt64_input", 18446744073709551616.0);
    assert!(text.contains("[0, 18446744073709551616)"), "2^64 is refused, the range says so: {text}");
    inst.set("UInt64_input", 18446744073709549568.0).unwrap(); // the largest f64 below 2^64
    refused(&mut inst, "Int64_input", 9223372036854775808.0); // 2^63
    inst.set("Int64_input", -9223372036854775808.0).unwrap(); // -2^63
    refused(&mut inst, "Int64_input", 0.5);

    // an Int64 value the FMU returns that f64 cannot hold: refused by name, value and range
    let mut inst = fmu.instantiate("ft2").unwrap();
    inst.set("Int64_input", 1.0).unwrap(); // wide = 2^53 + 1
    let e = inst.initialize(0.0).unwrap_err().to_string();
    for part in ["fmi3GetInt64", "'wide' (valueReference 37)", "9007199254740993", "±2^53", "9007199254740992"] {
        assert!(e.contains(part), "missing '{part}' in: {e}");
    }
}

/// rhai: `add_fmu` params, `set`, `record` and `connect` address array elements; a script's
/// integer beyond 2^53 is refused by name; an out-of-range index names the range.
#[test]
fn scripts_address_elements_and_refuse_inexact_integers() {
    let d = tempfile::tempdir().unwrap();
    std::fs::copy(vanderpol(), d.path().join("VanDerPol.fmu")).unwrap();
    std::fs::copy(feedthrough(), d.path().join("Feedthrough.fmu")).unwrap();
    let script = r#"let sys = system(0.01);
sys.add_fmu("vdp", "VanDerPol.fmu", #{ mu: 1.5 });
sys.add_fmu("ft", "Feedthrough.fmu", #{ "gains[3]": 4.0 });
sys.connect("vdp.x1", "ft.Float64_array_input[2]");
sys.connect("vdp.x0", "ft.Float64_continuous_input");
sys.set("ft.Int32_input", 7);
sys.record("ft.scaled[3]", "s3");
sys.record("ft.Float64_array_output[2]", "a2");
sys.record("vdp.x1", "x1");
sys.record("vdp.x0", "x0");
sys.record("ft.counts[2]", "c2");
sys.run(0.5, "arrays");
let e1 = "";
try { sys.set("ft.gains[7]", 1.0); } catch (e) { e1 = `${e}`; }
assert_true(`index out of range: ${e1}`, e1.contains("gains[7]") && e1.contains("3 elements, gains[1] … gains[3]"));
let e2 = "";
try { sys.set("ft.Int64_input", 9007199254740993); } catch (e) { e2 = `${e}`; }
assert_true(`inexact integer: ${e2}`, e2.contains("ft.Int64_input") && e2.contains("9007199254740993") && e2.contains("±2^53"));
"#;
    std::fs::write(d.path().join("arrays.rhai"), script).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_torsion"))
        .args(["run", "arrays.rhai", "--out", "out"])
        .current_dir(d.path())
        .output()
        .unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{text}");
    let csv = std::fs::read_to_string(d.path().join("out/arrays/arrays.csv")).unwrap();
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap_or_else(|| panic!("no column {n} in {head:?}"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 51);
    for r in &rows {
        assert_eq!(r[col("s3")], 4.0 * r[col("x0")], "scaled[3] = gains[3]·x0 with gains[3] bound to 4");
        assert_eq!(r[col("a2")], r[col("x1")], "Float64_array_output[2] = the element input connected to x1");
        assert_eq!(r[col("c2")], 9.0, "counts[2] = Int32_input + 2");
    }
    assert_ne!(rows[50][col("x1")], 0.0, "the oscillator moves");
}

#[test]
fn torsions_own_nmasschain_fmi3_fmu_imports_with_its_arrays() {
    use torsion_fmi::{FmiVersion, Settings};
    let s = Settings::new().arg("n", torsion_blocks::Arg::Num(4.0)).fmi(FmiVersion::Fmi3);
    let p = work().join("NMassChain3.fmu");
    fmi_support::export("NMassChain", &s, &p);
    let fmu = Fmu::open(&p).unwrap();
    let native = torsion_fmi::prepare("NMassChain", &s).unwrap();
    let xml = String::from_utf8(torsion_fmi::export::read_entry(&p, "modelDescription.xml").unwrap()).unwrap();
    assert!(xml.contains("<Dimension start=\"4\"/>"), "the export declares arrays");
    // every native variable `J2` is the element `J[2]` of the FMU, in the same order
    let spec = fmu.spec();
    assert_eq!(spec.vars.len(), native.spec.vars.len());
    assert!(fmu.unsupported().is_empty(), "{:?}", fmu.unsupported());
    let mut arrays = 0;
    for (a, b) in native.spec.vars.iter().zip(&spec.vars) {
        if a.name != b.name {
            arrays += 1;
            let i = a.name.find(|c: char| c.is_ascii_digit()).unwrap();
            let (p, rest) = a.name.split_at(i);
            let k = rest.find(|c: char| !c.is_ascii_digit()).unwrap_or(rest.len());
            assert_eq!(b.name, format!("{p}{}[{}]", &rest[k..], &rest[..k]), "{} ↔ {}", a.name, b.name);
        }
        assert_eq!((a.causality, a.ty), (b.causality, b.ty), "{}", a.name);
    }
    assert!(arrays >= 8, "the per-mass parameters and outputs are arrays ({arrays} elements)");
    // set one element, step, compare with the native block bit for bit
    let elem = spec.vars.iter().find(|v| v.name.contains("[2]") && v.causality == torsion_core::Causality::Parameter);
    let elem = elem.unwrap().name.to_string();
    let native_name = native.spec.vars[spec.vr(&elem).unwrap() as usize].name.to_string();
    let mut a = native.cfg.instance("chain", None).unwrap();
    let mut b = fmu.instantiate("chain").unwrap();
    let x = 1.25 * a.get(&native_name).unwrap();
    a.set(&native_name, x).unwrap();
    b.set(&elem, x).unwrap();
    let tau = native.spec.vars.iter().position(|v| v.causality == torsion_core::Causality::Input).unwrap();
    let tau_b = &spec.vars[tau].name.to_string();
    let tau_a = native.spec.vars[tau].name.to_string();
    a.initialize(0.0).unwrap();
    b.initialize(0.0).unwrap();
    let h = 1e-3;
    for k in 0..200 {
        let u = (k as f64 * 0.05).sin();
        a.set(&tau_a, u).unwrap();
        b.set(tau_b, u).unwrap();
        a.step(h).unwrap();
        b.step(h).unwrap();
        for (i, v) in native.spec.vars.iter().enumerate() {
            if v.causality == torsion_core::Causality::Output {
                let (x, y) = (a.values()[i], b.values()[i]);
                assert_eq!(x.to_bits(), y.to_bits(), "{} at step {k}: native {x}, FMU {y}", v.name);
            }
        }
    }
}

// ───────────────────────────── SSP ─────────────────────────────

/// A foreign SSD (no torsion annotation): VanDerPol (mu bound to 1.5) drives Feedthrough's
/// continuous input and an element of its array input; Feedthrough's gains[3] and Int32_input
/// are bound; libcosim's fixed-step algorithm with h = 0.01 s.
const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" version="1.0" name="vdp_ft">
  <ssd:System name="system">
    <ssd:Elements>
      <ssd:Component name="vdp" type="application/x-fmu-sharedlibrary" source="resources/VanDerPol.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x0" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="x1" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="vdp"><ssv:Parameters>
          <ssv:Parameter name="mu"><ssv:Real value="1.5"/></ssv:Parameter>
        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="ft" type="application/x-fmu-sharedlibrary" source="resources/Feedthrough.fmu">
        <ssd:Connectors>
          <ssd:Connector name="Float64_continuous_input" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="Float64_array_input[2]" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="Float64_continuous_output" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="Float64_array_output[2]" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="scaled[3]" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="counts[2]" kind="output"><ssc:Integer/></ssd:Connector>
          <ssd:Connector name="Int32_output" kind="output"><ssc:Integer/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="ft"><ssv:Parameters>
          <ssv:Parameter name="gains[3]"><ssv:Real value="4"/></ssv:Parameter>
          <ssv:Parameter name="Int32_input"><ssv:Integer value="7"/></ssv:Parameter>
        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="vdp" startConnector="x0" endElement="ft" endConnector="Float64_continuous_input"/>
      <ssd:Connection startElement="vdp" startConnector="x1" endElement="ft" endConnector="Float64_array_input[2]"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="2">
    <ssd:Annotations><ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.01"/></osp:Algorithm></ssc:Annotation></ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#;

fn torsion(args: &[&str], dir: &Path) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_torsion")).args(args).current_dir(dir).output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "torsion {args:?}: {text}");
    text
}

/// The CSV as columns by header.
fn columns(path: &Path) -> Vec<(String, Vec<String>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let mut cols: Vec<(String, Vec<String>)> =
        lines.next().unwrap().split(',').map(|h| (h.to_string(), Vec::new())).collect();
    for l in lines {
        for (c, x) in cols.iter_mut().zip(l.split(',')) {
            c.1.push(x.to_string());
        }
    }
    cols
}

/// Every FMPy series equals torsion's column of the same name (reals bit for bit, integers exactly).
fn agree(cols: &[(String, Vec<String>)], fmpy: &Value, steps: usize, tag: &str) {
    let series = fmpy.as_object().unwrap();
    assert_eq!(series.len(), 7, "{tag}: the output connectors: {:?}", series.keys());
    for (name, ys) in series {
        let xs = &cols.iter().find(|(h, _)| h == name).unwrap_or_else(|| panic!("{tag}: no column {name}")).1;
        let ys = ys.as_array().unwrap();
        assert_eq!((xs.len(), ys.len()), (steps + 1, steps + 1), "{tag}: {name}");
        for (k, (x, y)) in xs.iter().zip(ys).enumerate() {
            let (x, y) = (x.parse::<f64>().unwrap(), exact(y).parse::<f64>().unwrap());
            assert_eq!(x.to_bits(), y.to_bits(), "{tag}: {name} at step {k}: torsion {x}, FMPy {y}");
        }
    }
}

#[test]
fn an_ssd_of_fmi3_vanderpol_and_feedthrough_runs_and_agrees_with_fmpy_and_exports_its_connectors() {
    let d = tempfile::tempdir().unwrap();
    let ssp = d.path().join("vdp_ft.ssp");
    let (vdp, ft) = (std::fs::read(vanderpol()).unwrap(), std::fs::read(feedthrough()).unwrap());
    zip_file(
        &ssp,
        &[
            ("SystemStructure.ssd", SSD.as_bytes()),
            ("resources/VanDerPol.fmu", &vdp),
            ("resources/Feedthrough.fmu", &ft),
        ],
    );
    let steps = 200;
    torsion(&["simulate", "vdp_ft.ssp", "--out", "sim"], d.path());
    let cols = columns(&d.path().join("sim/vdp_ft.csv"));
    let x0 = &cols.iter().find(|(h, _)| h == "vdp.x0").unwrap().1;
    assert_eq!(x0[0].parse::<f64>().unwrap(), 2.0, "x0 starts at its start value");
    let res = run_python(
        "fmpy3_foreign.py",
        &json!({"ssps": [{"tag": "ssd", "ssp": ssp, "steps": steps, "h": 0.01}]}),
        "ssd",
    );
    agree(&cols, &res["ssps"]["ssd"], steps, "hand-written SSD");

    // export: the imported system written again as SSP, through a script's `export_ssp`
    std::fs::write(
        d.path().join("again.rhai"),
        "let sys = load_system(\"vdp_ft.ssp\");\nsys.export_ssp(\"again.ssp\");\nassert_true(\"exported\", true);\n",
    )
    .unwrap();
    torsion(&["run", "again.rhai", "--out", "out"], d.path());
    let again = d.path().join("out/again/again.ssp");
    let mut z = zip::ZipArchive::new(std::fs::File::open(&again).unwrap()).unwrap();
    let mut ssd = String::new();
    std::io::Read::read_to_string(&mut z.by_name("SystemStructure.ssd").unwrap(), &mut ssd).unwrap();
    drop(z);
    for want in [
        r#"<ssd:Connector name="Float64_array_input[2]" kind="input"><ssc:Real/></ssd:Connector>"#,
        r#"<ssd:Connector name="Int8_input" kind="input"><ssc:Integer/></ssd:Connector>"#,
        r#"<ssd:Connector name="UInt64_output" kind="output"><ssc:Integer/></ssd:Connector>"#,
        r#"<ssd:Connector name="Boolean_output" kind="output"><ssc:Boolean/></ssd:Connector>"#,
        r#"<ssd:Connector name="Float32_continuous_output" kind="output"><ssc:Real/></ssd:Connector>"#,
        r#"<ssd:Connector name="counts[2]" kind="output"><ssc:Integer/></ssd:Connector>"#,
        r#"<ssd:Connector name="x0" kind="output"><ssc:Real/></ssd:Connector>"#,
        r#"<ssv:Parameter name="gains[3]"><ssv:Real value="4.0"/></ssv:Parameter>"#,
        r#"<ssv:Parameter name="mu"><ssv:Real value="1.5"/></ssv:Parameter>"#,
    ] {
        assert!(ssd.contains(want), "the exported SSD lacks {want}:\n{ssd}");
    }
    assert!(!ssd.contains("name=\"gains[1]\" kind"), "parameters are not connectors");
    // the exported SSP validates against FMPy's SSP 1.0 schemas and runs the same
    torsion(&["simulate", "out/again/again.ssp", "--out", "sim2"], d.path());
    let cols2 = columns(&d.path().join("sim2/again.csv"));
    for (h, xs) in &cols {
        let ys = &cols2.iter().find(|(g, _)| g == h).unwrap_or_else(|| panic!("no column {h} after export")).1;
        assert_eq!(xs, ys, "{h}: the exported SSP runs as the original");
    }
    let res = run_python(
        "fmpy3_foreign.py",
        &json!({"ssps": [{"tag": "again", "ssp": again, "steps": 0, "h": 0.01}]}),
        "again",
    );
    assert!(res["ssps"]["again"].as_object().unwrap().len() > 7, "FMPy read and validated the exported SSD");
}
