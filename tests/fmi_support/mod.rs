//! Helpers of the FMI tests (tests/fmi_interop.rs, tests/fmi3_interop.rs and the C-FMU tests
//! tests/fmu_*.rs, tests/fmi3_foreign.rs): the scratch folder, the pinned Python environment,
//! exporting with a fallback build of the FMU binary, the exported cases (every registered kind
//! plus variants) with their input signals, and the C FMUs of tests/fmu built and packed.
#![allow(dead_code)]

use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use torsion_blocks::plant::BenchParams;
use torsion_blocks::Arg;
use torsion_core::Instance;
use torsion_fmi::{Exported, Prepared, Settings};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Scratch folder for this test binary, `<test name>_work` next to it (kept after the run for inspection).
pub fn work() -> &'static Path {
    static W: OnceLock<PathBuf> = OnceLock::new();
    W.get_or_init(|| {
        let exe = std::env::current_exe().unwrap();
        let stem = exe.file_stem().unwrap().to_string_lossy().into_owned();
        let test = stem.rsplit_once('-').map_or(stem.as_str(), |(t, _)| t).to_string();
        let d = exe.parent().unwrap().join(format!("{test}_work"));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

/// The venv's python, created by tools/python-env.sh (pinned packages).
pub fn python() -> &'static Path {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let script = root().join("tools/python-env.sh");
        let out = Command::new("bash")
            .arg(&script)
            .output()
            .unwrap_or_else(|e| panic!("cannot run {}: {e} (bash is needed)", script.display()));
        assert!(
            out.status.success(),
            "tools/python-env.sh failed; the FMI interoperability tests need Python >= 3.9 with venv and pip, \
             and PyPI reachable for the pinned packages:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let p = PathBuf::from(String::from_utf8_lossy(&out.stdout).lines().last().unwrap_or("").trim());
        assert!(p.is_file(), "tools/python-env.sh printed '{}', which is not a python executable", p.display());
        p
    })
}

/// Run a driver script of tests/python with a JSON job; returns its JSON result.
pub fn run_python(script: &str, job: &Value, tag: &str) -> Value {
    let job_path = work().join(format!("{tag}_job.json"));
    let out_path = work().join(format!("{tag}_result.json"));
    std::fs::write(&job_path, serde_json::to_vec(job).unwrap()).unwrap();
    let out = Command::new(python())
        .arg(root().join("tests/python").join(script))
        .arg(&job_path)
        .arg(&out_path)
        .current_dir(work())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{script} failed:\n--- stdout\n{}\n--- stderr\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&std::fs::read(&out_path).unwrap()).unwrap()
}

/// Export, building the FMU binary first if it cannot be found (see docs/fmi.md).
pub fn export(kind: &str, s: &Settings, out: &Path) -> Exported {
    match torsion_fmi::export(kind, s, out) {
        Ok(e) => e,
        Err(torsion_fmi::ExportError::Binary { .. }) => {
            build_binary();
            torsion_fmi::export(kind, s, out).unwrap_or_else(|e| panic!("{e}"))
        }
        Err(e) => panic!("{e}"),
    }
}

/// Fallback: `cargo build --profile test -p torsion-fmi` into this test's target folder.
pub fn build_binary() {
    static DONE: OnceLock<()> = OnceLock::new();
    DONE.get_or_init(|| {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        eprintln!("fmi_interop: libtorsion_fmi.so not found next to the test binary; building it with {cargo}");
        let st = Command::new(&cargo)
            .args(["build", "--profile", "test", "-p", "torsion-fmi"])
            .current_dir(root())
            .status()
            .unwrap_or_else(|e| panic!("cannot run {cargo}: {e}"));
        assert!(st.success(), "`cargo build -p torsion-fmi` failed");
    });
}

/// A kind with the settings it is exported with.
pub struct Case {
    pub name: String,
    pub kind: &'static str,
    pub settings: Settings,
}

/// Every registered kind (bench values for the plant and the sampled blocks), plus variants.
pub fn cases() -> Vec<Case> {
    let b = BenchParams::new(0, 5, 4).unwrap();
    let mut v = Vec::new();
    for info in torsion_blocks::kinds() {
        let s = match info.kind {
            "TwoMass" => Settings::new().set("Jm", b.jm).set("Jl", b.jl).set("Ks", b.ks).set("b", 1e-4),
            "Table" => Settings::new().arg("table", Arg::Table(vec![(0.0, -1.0), (0.05, 2.0), (0.12, 0.5)])),
            "Step" => Settings::new().set("t_step", 0.0305).set("amplitude", 2.5),
            "Encoder" => Settings::new().set("ppr", b.ppr as f64),
            "Friction" => Settings::new().set("bv", 0.01).set("Fc", 0.2).set("Fs", 0.3),
            "Backlash" => Settings::new().set("alpha", 0.05).set("Km", 50.0).set("cm", 0.01),
            // period 31 bits of 3 samples: 93 samples, two periods and more in the 200 steps
            "Prbs" => Settings::new().set("n", 5.0).set("bit_samples", 3.0).set("seed", 19.0).set("amplitude", 0.2),
            // a linear sweep that ends within the 0.2 s and holds f1 after it
            "Chirp" => Settings::new()
                .set("f0", 2.0)
                .set("f1", 30.0)
                .set("duration", 0.12)
                .set("t_start", 0.01)
                .set("after", 1.0),
            "Noise" => Settings::new().set("mean", 0.5).set("sd", 2.0).set("seed", 2026.0),
            "Sum" => Settings::new().arg("signs", Arg::Text("+-+".into())),
            "Gain" => Settings::new().set("k", -2.5),
            _ => Settings::new(),
        };
        v.push(Case { name: info.kind.to_string(), kind: info.kind, settings: s });
    }
    let csv = work().join("table points.csv");
    std::fs::write(&csv, "t,y\n0,0\n0.1,1\n0.15,-2\n").unwrap();
    v.push(Case {
        name: "Table_file".into(),
        kind: "Table",
        settings: Settings::new().arg("file", Arg::Text(csv.to_string_lossy().into_owned())),
    });
    v.push(Case {
        name: "Chirp_log_repeat".into(),
        kind: "Chirp",
        settings: Settings::new()
            .set("f0", 5.0)
            .set("f1", 80.0)
            .set("duration", 0.07)
            .set("sweep", 1.0)
            .set("after", 2.0),
    });
    v.push(Case {
        name: "Noise_slow".into(),
        kind: "Noise",
        settings: Settings::new().set("Ts", 0.01).set("seed", 0.0),
    });
    v.push(Case { name: "NMassChain_4".into(), kind: "NMassChain", settings: Settings::new().arg("n", Arg::Num(4.0)) });
    v.push(Case {
        name: "Encoder_latched".into(),
        kind: "Encoder",
        settings: Settings::new().arg("latch", Arg::Num(1.0)).set("ppr", 8000.0),
    });
    v
}

/// Input signal of input number `i` at `t`: a sine of its own frequency and phase.
pub fn signal(i: usize, t: f64) -> f64 {
    let f = 3.0 + 2.0 * i as f64;
    0.5 + (2.0 * std::f64::consts::PI * f * t + i as f64).sin()
}

/// The block of `prepared` run natively with the calls FMPy's simulate_fmu makes: inputs
/// (name, vr, values at `times`) set in initialization mode and before every step, the
/// outputs `names` read at t0 and after every step; steps of t_{k+1} − t_k.
pub fn native(
    prepared: &Prepared,
    tag: &str,
    inputs: &[(String, u32, Vec<f64>)],
    times: &[f64],
    names: &[String],
) -> Vec<Vec<f64>> {
    let res = work().join(format!("{tag}_native_resources"));
    prepared.write_resources(&res).unwrap();
    let mut inst = prepared.cfg.instance("native", Some(&res)).unwrap();
    let set = |inst: &mut Instance, k: usize| {
        for (_, vr, u) in inputs {
            inst.set_real(&[*vr], &[u[k]]).unwrap();
        }
    };
    let read = |inst: &mut Instance, cols: &mut Vec<Vec<f64>>| {
        for (c, name) in cols.iter_mut().zip(names) {
            c.push(inst.get(name).unwrap());
        }
    };
    let mut cols = vec![Vec::new(); names.len()];
    inst.enter_initialization(0.0).unwrap();
    set(&mut inst, 0);
    inst.exit_initialization().unwrap();
    read(&mut inst, &mut cols);
    for k in 0..times.len() - 1 {
        set(&mut inst, k);
        inst.do_step(times[k], times[k + 1] - times[k]).unwrap();
        read(&mut inst, &mut cols);
    }
    cols
}

/// Exported runs and the answer of the Python driver that checked them all in one process.
pub struct Batch<R> {
    pub runs: Vec<R>,
    pub result: Value,
}

impl<R> Batch<R> {
    /// Run `script` (tests/python) on `{"fmus": [job(run), ...]}`.
    pub fn new(runs: Vec<R>, job: impl Fn(&R) -> Value, script: &str, tag: &str) -> Self {
        let job = serde_json::json!({ "fmus": runs.iter().map(job).collect::<Vec<_>>() });
        let result = run_python(script, &job, tag);
        eprintln!("{script} ran FMPy {} (numpy {})", result["fmpy"], result["numpy"]);
        Batch { runs, result }
    }

    /// The result of the FMU named `name` (a Python exception raised for it fails the test with its traceback).
    pub fn result_of(&self, name: &str) -> &Value {
        let r = self.result["fmus"].as_array().unwrap().iter().find(|r| r["name"] == name).unwrap();
        let raised = r["exception"].as_str().unwrap_or("");
        assert!(r.get("exception").is_none(), "{name}: the Python checks raised:\n{raised}");
        r
    }
}

/// Check the illegal calls a Python driver made on FMU `name`: at least `min` cases, each
/// returned its expected status, and a case named in `want` logged a message containing the text
/// next to it (cases on pointers that are not instances have no logger to log through).
pub fn check_illegal(name: &str, cases: &[Value], min: usize, want: &[(&str, &str)]) {
    assert!(cases.len() >= min, "{name}: {} cases", cases.len());
    for c in cases {
        let what = format!("{name}: {}", c["case"]);
        assert_eq!(c["status"], c["expected"], "{what}: {c}");
        let msgs: Vec<&str> = c["messages"].as_array().unwrap().iter().filter_map(Value::as_str).collect();
        if let Some((_, w)) = want.iter().find(|(case, _)| c["case"] == *case) {
            assert!(msgs.iter().any(|m| m.contains(w)), "{what}: expected a message containing '{w}', got {msgs:?}");
        }
    }
}

/// FMPy's FMI headers (`fmpy/c-code`), for the C FMUs the tests build.
pub fn fmi_headers() -> &'static Path {
    static H: OnceLock<PathBuf> = OnceLock::new();
    H.get_or_init(|| {
        let out = Command::new(python())
            .args(["-c", "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"])
            .output()
            .unwrap();
        let p = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
        assert!(p.join("fmi2Functions.h").is_file(), "FMPy's headers not found at {}", p.display());
        p
    })
}

/// Write the zip `path` of `entries` (name, bytes), in that order.
pub fn zip_file(path: &Path, entries: &[(&str, &[u8])]) {
    let mut z = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (name, bytes) in entries {
        z.start_file(*name, zip::write::SimpleFileOptions::default()).unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap();
}

/// A C FMU of the tests: `sources` (paths under tests/fmu; FMI 3 models name tests/fmu/fmi3_stubs.c
/// where they need it) compiled by `cc -shared` with FMPy's FMI headers, `-Wall -Wextra -Werror`,
/// `-DFMI_VERSION=2` or `3` and `-D` each of `defines` (`NAME` or `NAME=VALUE`), into `<out>.so`,
/// packed with `model_description` as the FMU `out` (binary `binaries/<platform>/<id>.so`; written as
/// `<out>.part`, then renamed). Returns `out`.
pub fn c_fmu(
    out: &Path,
    fmi3: bool,
    sources: &[&str],
    defines: &[String],
    id: &str,
    model_description: &str,
) -> PathBuf {
    let so = out.with_extension("so");
    let st = Command::new("cc")
        .args(["-shared", "-fPIC", "-O1", "-std=c99", "-Wall", "-Wextra", "-Werror"])
        .arg(format!("-DFMI_VERSION={}", if fmi3 { 3 } else { 2 }))
        .args(defines.iter().map(|d| format!("-D{d}")))
        .arg("-I")
        .arg(fmi_headers())
        .args(sources.iter().map(|s| root().join("tests/fmu").join(s)))
        .arg("-o")
        .arg(&so)
        .arg("-lm")
        .status()
        .expect("cannot run cc (a C compiler is needed for the C FMU tests)");
    assert!(st.success(), "cc failed on tests/fmu/{sources:?} with {defines:?}");
    let bin = std::fs::read(&so).unwrap();
    let platform = if fmi3 { torsion_fmu::fmu::platform3() } else { torsion_fmu::fmu::platform2().to_string() };
    let part = out.with_extension("part");
    let entry = format!("binaries/{platform}/{id}.so");
    zip_file(&part, &[("modelDescription.xml", model_description.as_bytes()), (&entry, &bin)]);
    std::fs::rename(&part, out).unwrap();
    out.to_path_buf()
}
