//! SSP export checked by other tools (issue 12): the SSD validates against FMPy's SSP 1.0
//! schemas (lxml), libcosim runs the exported IP bench from the `.ssp` alone and reproduces
//! torsion's Jacobi run, FMPy's `simulate_ssp` runs it too (with the bindings passed by hand),
//! and the split-layout bench with backlash runs in libcosim. Python: tools/python-env.sh.

use serde_json::{json, Value};
use std::path::PathBuf;
use std::process::Command;
use torsion_blocks::plant::BenchParams;
use torsion_design::Controller;
use torsion_experiments::bench::{Layout, Mesh};
use torsion_experiments::Experiment;
use torsion_master::{Coupling, SystemDesc};
use torsion_ssp::{export, ExportOptions};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// This test binary's own work folder next to it, emptied once per process: files a previous
/// run left there (written by an older torsion, or by a failed run) are not taken for a user's.
fn work() -> PathBuf {
    static W: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    W.get_or_init(|| {
        let d = std::env::current_exe().unwrap().parent().unwrap().join("ssp_interop_work");
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    })
    .clone()
}

fn python() -> PathBuf {
    let script = root().join("tools/python-env.sh");
    let out = Command::new("bash").arg(&script).output().expect("bash runs tools/python-env.sh");
    assert!(out.status.success(), "tools/python-env.sh failed: {}", String::from_utf8_lossy(&out.stderr));
    PathBuf::from(String::from_utf8(out.stdout).unwrap().trim())
}

fn run_python(job: &Value, name: &str) -> Value {
    let w = work();
    let (jp, rp) = (w.join(format!("{name}_job.json")), w.join(format!("{name}_result.json")));
    std::fs::write(&jp, job.to_string()).unwrap();
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/python/ssp_check.py");
    let out = Command::new(python()).arg(&script).arg(&jp).arg(&rp).output().unwrap();
    assert!(
        out.status.success(),
        "ssp_check.py failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(&rp).unwrap()).unwrap()
}

/// 000 Fig. 13: IP at q = 0.2751 on the two-mass bench (m = 0, n = 5, shaft 4), encoder, limit.
fn ip_bench(layout: Layout) -> SystemDesc {
    let b = BenchParams::new(0, 5, 4).unwrap();
    let g = torsion_experiments::design::cra(&b, Controller::Ip).unwrap().gains;
    let mut x = Experiment::new(b, Controller::Ip, g);
    x.layout = layout;
    let mut d = x.desc().unwrap();
    d.coupling = Coupling::Jacobi;
    d
}

/// Record every recorded variable of `d` from torsion's own run to `t_end`: (path, series).
fn torsion_run(d: &SystemDesc, t_end: f64) -> Vec<(String, Vec<f64>)> {
    let sim = d.simulate(t_end, |_| {}).unwrap();
    let rec = sim.recorder;
    d.recording.vars.iter().map(|r| (r.path.clone(), rec.series(&r.alias).unwrap().to_vec())).collect()
}

fn observe(d: &SystemDesc) -> Vec<Value> {
    d.recording
        .vars
        .iter()
        .map(|r| {
            let (i, v) = r.path.split_once('.').unwrap();
            json!([i, v])
        })
        .collect()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn exported_ip_bench_validates_and_runs_in_libcosim_and_fmpy_like_torsion_jacobi() {
    let w = work();
    let two = ip_bench(Layout::TwoMass);
    let b = BenchParams::new(0, 5, 4).unwrap();
    let split = ip_bench(Layout::Split(Mesh::suggested(&b, 0.02)));
    let (t2, ts) = (2.0, 0.5);
    let p2 = w.join("ip_bench.ssp");
    let ps = w.join("ip_bench_split.ssp");
    let opts = ExportOptions { stop_time: Some(t2), ..Default::default() };
    let e2 = export(&two, &p2, &opts).unwrap();
    export(&split, &ps, &ExportOptions { stop_time: Some(ts), ..Default::default() }).unwrap();
    assert_eq!(e2.entries[0], "SystemStructure.ssd");
    assert_eq!(e2.entries.len(), 1 + 4, "one FMU per kind: {:?}", e2.entries);
    let steps2 = two.steps_to(t2).unwrap();
    let steps_s = split.steps_to(ts).unwrap();
    let res = run_python(
        &json!({
            "validate": [p2, ps],
            "libcosim": [
                {"ssp": p2, "steps": steps2, "h": two.base_step, "observe": observe(&two)},
                {"ssp": ps, "steps": steps_s, "h": split.base_step, "observe": observe(&split)},
            ],
            "fmpy": [{"ssp": p2, "steps": steps2, "h": two.base_step, "observe": observe(&two)}],
        }),
        "ip_bench",
    );
    for (p, problems) in res["validate"].as_object().unwrap() {
        assert!(problems.as_array().unwrap().is_empty(), "{p} fails the SSP 1.0 schema: {problems}");
    }
    let mut report = String::new();
    for (k, (d, t_end)) in [(&two, t2), (&split, ts)].into_iter().enumerate() {
        let ours = torsion_run(d, t_end);
        let lc = &res["libcosim"][k]["series"];
        for (path, y) in &ours {
            let l: Vec<f64> = serde_json::from_value(lc[path].clone()).unwrap();
            // libcosim samples a slow component at its own steps only (#step: the step numbers)
            let at: Vec<usize> = serde_json::from_value(lc[format!("{path}#step")].clone()).unwrap();
            assert!(at.len() * 10 >= y.len() - 1, "{path}: {} libcosim samples", at.len());
            let ys: Vec<f64> = at.iter().map(|&n| y[n]).collect();
            let diff = max_diff(&l, &ys);
            report += &format!("libcosim {} {path}: max |libcosim - torsion Jacobi| = {diff:.3e}\n", k);
            assert!(diff <= 1e-9, "{path}: libcosim vs torsion Jacobi {diff}");
        }
    }
    // The loop is closed: the motor follows the 10 rad/s step.
    let w_m: Vec<f64> = serde_json::from_value(res["libcosim"][0]["series"]["plant.w_m"].clone()).unwrap();
    let end = *w_m.last().unwrap();
    assert!((end - 10.0).abs() < 0.5, "libcosim w_m({t2} s) = {end}");
    // FMPy: its rows are the values after the step from the row's time (t + h), from zeros
    // at t0 (no initialization of the connections): compared with torsion's Jacobi run.
    let fm = &res["fmpy"][0];
    let ours = torsion_run(&two, t2);
    for (path, y) in &ours {
        let f: Vec<f64> = serde_json::from_value(fm["series"][path].clone()).unwrap();
        let n = f.len().min(y.len() - 1);
        let d = max_diff(&f[..n], &y[1..=n]);
        report += &format!("fmpy {path}: {} rows, max |fmpy(t) - torsion Jacobi(t+h)| = {d:.3e}\n", f.len());
    }
    let fw: Vec<f64> = serde_json::from_value(fm["series"]["plant.w_m"].clone()).unwrap();
    let fend = *fw.last().unwrap();
    report += &format!("fmpy w_m(end) = {fend}\n");
    eprintln!("{report}");
    std::fs::write(w.join("ip_bench_report.txt"), &report).unwrap();
    assert!((fend - 10.0).abs() < 0.5, "FMPy closes the loop too: w_m = {fend}");
}

/// torsion's component annotation `org.torsion.fmu` (how a foreign FMU is run: here
/// `interface="co-simulation"` on the IP bench's plant, given as its exported FMU file) leaves the
/// SSD valid SSP 1.0 for FMPy, and libcosim runs it exactly as the same SSP without it.
#[test]
fn the_torsion_fmu_annotation_leaves_the_ssd_valid_for_libcosim_and_fmpy() {
    use torsion_master::desc::FmuInterface;
    let w = work();
    let two = ip_bench(Layout::TwoMass);
    let t = 0.5;
    let opts = ExportOptions { stop_time: Some(t), ..Default::default() };
    let plain = w.join("annotation_plain.ssp");
    export(&two, &plain, &opts).unwrap();
    let i = two.instances.iter().position(|i| i.name == "plant").unwrap();
    let entry = format!("resources/{}.fmu", two.instances[i].kind.name());
    let mut z = zip::ZipArchive::new(std::fs::File::open(&plain).unwrap()).unwrap();
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(&mut z.by_name(&entry).unwrap(), &mut bytes).unwrap();
    let fmu = w.join("annotated_plant.fmu");
    std::fs::write(&fmu, bytes).unwrap();
    let mut d = two.clone();
    d.instances[i].kind = torsion_master::Kind::Fmu(fmu.display().to_string());
    d.instances[i].args = Default::default();
    d.instances[i].interface = FmuInterface::CoSimulation;
    let annotated = w.join("annotation.ssp");
    let e = export(&d, &annotated, &opts).unwrap();
    assert_eq!(e.ssd.matches(r#"type="org.torsion.fmu"><torsion:Interface"#).count(), 1, "{}", e.ssd);
    assert!(e.ssd.contains(r#"interface="co-simulation"/>"#), "{}", e.ssd);
    let steps = two.steps_to(t).unwrap();
    let run = |p: &PathBuf| json!({"ssp": p, "steps": steps, "h": two.base_step, "observe": observe(&two)});
    let res = run_python(
        &json!({"validate": [plain, annotated], "read": [annotated], "libcosim": [run(&plain), run(&annotated)]}),
        "annotation",
    );
    for (p, problems) in res["validate"].as_object().unwrap() {
        assert!(problems.as_array().unwrap().is_empty(), "{p} fails the SSP 1.0 schema: {problems}");
    }
    assert_eq!(res["read"][annotated.display().to_string()].as_array().unwrap().len(), d.instances.len());
    let (a, b) = (&res["libcosim"][0]["series"], &res["libcosim"][1]["series"]);
    for r in &two.recording.vars {
        assert!(!a[&r.path].as_array().unwrap().is_empty(), "{}", r.path);
        assert_eq!(a[&r.path], b[&r.path], "{}: libcosim runs the annotated SSP differently", r.path);
    }
    // torsion reads it back: the plant is its own block again (its Co-Simulation), equal to the plain SSP.
    let back = torsion_ssp::import(&annotated).unwrap();
    assert_eq!(torsion_run(&back, t), torsion_run(&torsion_ssp::import(&plain).unwrap(), t));
}
