//! One experiment description from end to end: a script builds the IP bench at q = 0.2751, runs
//! it and saves it; `torsion simulate` on the saved file writes the same CSV bytes, and so does
//! `torsion simulate --compiled` (the system's generated code, docs/codegen.md); a second
//! script loads it, saves it again (same JSON bytes), edits and runs it.

use std::path::Path;
use torsion::simulate::{simulate, SimulateArgs};
use torsion_script::{run_script, Limits, ScriptReport, Status};

fn run(dir: &Path, name: &str, src: &str) -> ScriptReport {
    let p = dir.join(name);
    std::fs::write(&p, src).unwrap();
    let r = run_script(&p, &dir.join("out"), &Limits::default(), false);
    let failed: Vec<_> = r.assertions.iter().filter(|a| !a.passed).map(|a| a.text.clone()).collect();
    assert_eq!(r.status, Status::Pass, "{name}: error {:?}, failed {failed:?}", r.error);
    r
}

#[test]
fn a_saved_script_system_simulates_to_the_same_bytes_and_reloads_to_the_same_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    run(
        dir.path(),
        "save.rhai",
        r#"
        let b = bench(0, 5);
        let sys = bench_system(b, "IP", design_ip(b.q).physical(b), #{ step: 20.0, t_step: 0.1 });
        let r = sys.run(1.0, "ip_bench");
        assert_lt("IP at q = 0.2751 settles without overshoot", step_info(r["w_l"], #{ t_step: 0.1 }).overshoot, 1.0);
        sys.save("ip_bench.json");
        "#,
    );
    let saved = std::fs::read_to_string(out.join("ip_bench.json")).unwrap();
    let script_csv = std::fs::read(out.join("ip_bench.csv")).unwrap();

    let cli_out = dir.path().join("cli");
    let args = SimulateArgs::new(out.join("ip_bench.json"), Some(1.0), cli_out.clone());
    let s = simulate(&args).unwrap();
    assert_eq!(s.csv, cli_out.join("ip_bench.csv"));
    assert_eq!(s.steps, 1000);
    assert_eq!(std::fs::read(&s.csv).unwrap(), script_csv, "torsion simulate writes the script's CSV bytes");

    // the generated code of the same description (`--compiled`, built once into the shared
    // target folder's cache): the same bytes
    let target = std::env::var_os("CARGO_TARGET_DIR").map(std::path::PathBuf::from);
    let cache =
        target.unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target")).join("codegen-tests-cache");
    std::env::set_var("TORSION_CACHE_DIR", &cache);
    let mut args = SimulateArgs::new(out.join("ip_bench.json"), Some(1.0), dir.path().join("compiled"));
    args.compiled = true;
    let c = simulate(&args).unwrap();
    assert_eq!(std::fs::read(&c.csv).unwrap(), script_csv, "torsion simulate --compiled writes the same bytes");

    // load_system reads from the script's folder: copy the description there
    std::fs::copy(out.join("ip_bench.json"), dir.path().join("ip_bench.json")).unwrap();
    run(
        dir.path(),
        "load.rhai",
        r#"
        let sys = load_system("ip_bench.json");
        sys.save("again.json");
        let r0 = sys.run(1.0, "reloaded");
        sys.set("ctrl.Kp", sys.get("ctrl.Kp") * 2.0);
        let r1 = sys.run(1.0, "edited");
        assert_true("the edit changes the response", r1["w_l"].at(0.3) != r0["w_l"].at(0.3));
        "#,
    );
    assert_eq!(std::fs::read_to_string(out.join("again.json")).unwrap(), saved, "load + save reproduces the JSON");
    assert_eq!(std::fs::read(out.join("reloaded.csv")).unwrap(), script_csv, "a loaded description runs the same");
}

#[test]
fn simulate_needs_a_stop_time_and_names_bad_files() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.json");
    let args = |t: Option<f64>| SimulateArgs::new(f.clone(), t, dir.path().join("o"));
    std::fs::write(&f, "{\"format\": \"torsion-system\", \"version\": 1, \"base_step\": 0.001, \"instances\": []}")
        .unwrap();
    let e = format!("{:#}", simulate(&args(None)).unwrap_err());
    assert!(e.contains("no stop time") && e.contains("--t-end"), "{e}");
    let e = format!("{:#}", simulate(&args(Some(1.0))).unwrap_err());
    assert!(e.contains("nothing is recorded"), "{e}");
    std::fs::write(
        &f,
        "{\"format\": \"torsion-system\", \"version\": 1, \"base_step\": 0.001, \"instances\": [{\"name\": \"a\"}]}",
    )
    .unwrap();
    let e = format!("{:#}", simulate(&args(Some(1.0))).unwrap_err());
    assert!(e.contains("s.json:1:") && e.contains("instances[0]") && e.contains("missing field `kind`"), "{e}");
    std::fs::write(&f, "not json").unwrap();
    let e = format!("{:#}", simulate(&args(Some(1.0))).unwrap_err());
    assert!(e.contains("s.json:1:") && e.contains("expected"), "{e}");
}

#[test]
fn script_edits_are_checked_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.rhai");
    for (src, line, want) in [
        ("let s = system(1e-3);\ns.add(\"a\", \"Step\");\ns.add(\"g\", \"Saturation\");\ns.connect(\"a.y\", \"g.u\");\ns.set(\"g.u\", 1.0);", 5, "is connected from 'a.y'"),
        ("let s = system(1e-3);\ns.add(\"a\", \"Step\");\ns.record(\"a.y\", \"y\");\ns.run(0.0015);", 4, "not on the time grid"),
        ("let s = system(1e-3);\ns.add(\"a\", \"Step\");\ns.record(\"a.y\", \"y\");\ns.run(0.0004);", 4, "not on the time grid"),
        ("let s = system(1e-3);\ns.add(\"a\", \"Step\");\ns.add(\"a\", \"Step\");", 3, "already added"),
        ("let s = system(1e-3);\ns.save(\"../x.json\");", 2, "not allowed"),
        ("let s = load_system(\"/etc/passwd\");", 1, "only files inside the script's folder"),
    ] {
        std::fs::write(&p, src).unwrap();
        let r = run_script(&p, &dir.path().join("out"), &Limits::default(), false);
        assert_eq!(r.status, Status::Error, "{src}");
        let e = r.error.unwrap();
        assert_eq!(e.line, line, "{src}: {}", e.message);
        assert!(e.message.contains(want), "{src}: {}", e.message);
    }
}

#[path = "fmi_support/mod.rs"]
mod fmi_support;

#[test]
fn an_fmu_instance_runs_like_the_native_block_and_saves_with_a_relative_path() {
    // The IP bench with its TwoMass plant replaced by torsion's own exported FMU (FMI 2.0):
    // bit-identical to the native plant under both couplings; the saved description names the
    // FMU relative to itself; `torsion simulate` and a script's `load_system` of it run the same.
    use torsion_design::Controller;
    use torsion_experiments::Experiment;
    use torsion_master::{Coupling, Kind, SystemDesc};
    let dir = tempfile::tempdir().unwrap();
    let fmu = dir.path().join("fmus").join("TwoMass.fmu");
    fmi_support::export("TwoMass", &torsion_fmi::Settings::new(), &fmu);
    let p = torsion_blocks::plant::BenchParams::paper(0, 5).unwrap();
    let g = torsion_experiments::design::cra(&p, Controller::Ip).unwrap().gains;
    for coupling in [Coupling::GaussSeidel, Coupling::Jacobi] {
        let mut native = Experiment::new(p, Controller::Ip, g).desc().unwrap();
        native.coupling = coupling;
        let mut with_fmu = native.clone();
        let plant = with_fmu.index("plant").unwrap();
        with_fmu.instances[plant].kind = Kind::Fmu(fmu.display().to_string());
        let (a, b) = (native.simulate(0.5, |_| {}).unwrap(), with_fmu.simulate(0.5, |_| {}).unwrap());
        let mut csv_a = Vec::new();
        let mut csv_b = Vec::new();
        a.recorder.write_csv_to(&mut csv_a, "a").unwrap();
        b.recorder.write_csv_to(&mut csv_b, "b").unwrap();
        assert_eq!(csv_a, csv_b, "{coupling:?}: the FMU plant gives the native plant's bytes");
        assert!(a.recorder.series("w_l").unwrap().iter().any(|&w| w > 5.0), "the loop moves the load");
        if coupling == Coupling::GaussSeidel {
            let out = dir.path().join("out");
            std::fs::create_dir_all(&out).unwrap();
            let f = out.join("bench_fmu.json");
            with_fmu.relocated(&out).save(&f).unwrap();
            let text = std::fs::read_to_string(&f).unwrap();
            assert!(text.contains("\"kind\": \"fmu\",\n      \"path\": \"../fmus/TwoMass.fmu\""), "{text}");
            let args = SimulateArgs::new(f.clone(), Some(0.5), dir.path().join("cli"));
            assert_eq!(std::fs::read(simulate(&args).unwrap().csv).unwrap(), csv_a);
            assert_eq!(SystemDesc::load(&f).unwrap().to_json(), text);
        }
    }
    // in a script: add_fmu next to the native kind, the same response bit for bit
    run(
        dir.path(),
        "fmu.rhai",
        r#"
        fn plant(sys) {
            sys.add("tau", "Step", #{ amplitude: 0.1, t_step: 0.01 });
            sys.connect("tau.y", "p.tau_m");
            sys.record("p.w_l", "w_l");
            sys
        }
        let a = system(1e-3);
        a.add("p", "TwoMass", #{ Ks: 2.0 });
        let b = system(1e-3);
        b.add_fmu("p", "fmus/TwoMass.fmu", #{ Ks: 2.0 });
        let ra = plant(a).run(0.3, "native");
        let rb = plant(b).run(0.3, "fmu");
        assert_true("the FMU plant moves", rb["w_l"].last() > 0.0);
        assert_lt("FMU = native plant", rb["w_l"].minus(ra["w_l"]).abs().max(), 1e-300);
        "#,
    );
}
