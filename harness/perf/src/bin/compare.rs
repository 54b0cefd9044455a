//! Side-by-side comparison of the IP bench experiment (000 Fig. 13, `torsion_experiments::workloads::paper_ip`:
//! Step, IP with its ±3.84 N·m limit, Encoder 8000 ppr, TwoMass bench (0, 5); 1 ms base step,
//! 4 s = 4000 steps) across tools.
//!
//! ```text
//! cargo run -p torsion-perf --release --bin compare                 # wall-clock table
//! cargo run -p torsion-perf --release --bin compare -- --callgrind  # + instruction counts
//! cargo run -p torsion-perf --release --bin compare -- --no-python  # Rust rows only
//! cargo run -p torsion-perf --release --bin compare -- --me          # the Model Exchange table
//! ```
//!
//! Rows (each tool in its own process invocation, the same experiment and step sizes):
//! 1. the hand-fused equations (`torsion_perf::fused::equations`, the floor), and the library's
//!    block structs with static dispatch (`fused::blocks`); the minimal generic loop over the
//!    same instances through `dyn Block` (`fused::dyn_loop`, with and without finite checks) and
//!    through an enum of the built-in kinds (`fused::enum_loop`), over one flat value arena
//!    (`fused::arena_loop`); the system's generated code (`torsion_codegen::compiled`, the
//!    `compiled` row: `torsion simulate --compiled`);
//! 2. torsion's master, without and with an in-memory recorder of 6 columns;
//! 3. libcosim (libcosimpy) running torsion's exported FMUs of the 4 instances (`python/libcosim_ip.py`);
//! 4. FMPy driving the exported plant FMU with the controller in Python (`python/fmpy_ip.py`), and
//!    the 4 FMUs from a Python master loop (`python/fmpy_fmus.py`);
//! 5. python-control and scipy on the linear closed loop (no encoder, no limit), against torsion's
//!    master on the same linear loop (`python/linear.py`).
//!
//! `--me`: a Model Exchange FMU in C (the oscillator `x'' = −9x` of tests/fmu/me_models.c, built
//! with `cc` against FMPy's FMI headers), 20 s on a 10 ms output grid at `rtol` 1e-6: torsion
//! (`SystemDesc` kind `fmu`, `interface: "model-exchange"`, `bdf` and `tsit45`) against FMPy's
//! `simulate_fmu(fmi_type="ModelExchange", solver="CVode")` (`python/fmpy_me.py`), CPU time per run
//! and the largest error against `cos 3t` of each.
//!
//! Wall times are medians over repetitions inside each process (interpreter start-up and imports
//! excluded). `--callgrind` reruns each Rust row under `valgrind --tool=callgrind` at 4000 and
//! 40 000 steps and reports instructions per base step (the difference over 36 000 steps) and per
//! experiment (minus an empty run): repeatable on a shared machine. See docs/performance.md.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;
use torsion_experiments::workloads;
use torsion_experiments::Experiment;
use torsion_master::{System, SystemDesc};
use torsion_perf::fused;

type RunFn = fn(&Experiment, u64) -> Result<[f64; 4], torsion_perf::Error>;

/// The final state `[w_m, w_l, phi_m, tau_m]` of the plant of `sys`.
fn plant_state(sys: &System) -> Result<[f64; 4], torsion_perf::Error> {
    Ok([sys.get("plant.w_m")?, sys.get("plant.w_l")?, sys.get("plant.phi_m")?, sys.get("plant.tau_m")?])
}

fn master_recorded(e: &Experiment, steps: u64) -> Result<[f64; 4], torsion_perf::Error> {
    let d = e.desc()?;
    let mut b = d.builder()?;
    let h = b.observe(d.recorder(steps as usize + 2));
    let mut sys = b.build(d.base_step, d.start_time)?;
    sys.run_steps(steps)?;
    let n = sys.observer(h).map_or(0, |r| r.len());
    std::hint::black_box(n);
    plant_state(&sys)
}

fn master_jacobi(e: &Experiment, steps: u64) -> Result<[f64; 4], torsion_perf::Error> {
    let mut d = e.desc()?;
    d.coupling = torsion_master::Coupling::Jacobi;
    let mut sys = d.build()?;
    sys.run_steps(steps)?;
    plant_state(&sys)
}

fn master_linear(e: &Experiment, steps: u64) -> Result<[f64; 4], torsion_perf::Error> {
    let mut sys = workloads::linear_desc(e)?.build()?;
    sys.run_steps(steps)?;
    plant_state(&sys)
}

fn other(what: impl ToString) -> torsion_perf::Error {
    torsion_perf::Error::Block(torsion_core::BlockError::Other(what.to_string()))
}

/// Folder of the exported FMUs: `$CARGO_TARGET_DIR/bench-fmus` when that variable is set,
/// else `target/bench-fmus` of the workspace.
fn fmu_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map_or_else(|| root.join("target"), PathBuf::from).join("bench-fmus")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The FMUs of [`export_fmus`] by kind, opened once per process (unpacked, loaded) and dropped
/// by [`close_bench_fmus`] at the end of `main` (which removes their unpacked folders).
type Fmus = Vec<(String, Arc<torsion_fmu::Fmu>)>;
static BENCH_FMUS: std::sync::Mutex<Option<Fmus>> = std::sync::Mutex::new(None);

fn bench_fmus(d: &SystemDesc) -> Result<Fmus, torsion_perf::Error> {
    let mut g = BENCH_FMUS.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(f) = g.as_ref() {
        return Ok(f.clone());
    }
    let dir = fmu_dir(&root());
    if !d.instances.iter().all(|i| dir.join(format!("{}.fmu", i.kind.name())).is_file()) {
        export_fmus(d, &dir).map_err(other)?;
    }
    let mut v = Vec::new();
    for i in &d.instances {
        let k = i.kind.name();
        v.push((k.to_string(), torsion_fmu::Fmu::open(dir.join(format!("{k}.fmu"))).map_err(other)?));
    }
    *g = Some(v.clone());
    Ok(v)
}

fn close_bench_fmus() {
    BENCH_FMUS.lock().unwrap_or_else(|p| p.into_inner()).take();
}

/// (2d): the master over the exported FMI 2.0 FMUs of the description's instances (parameters
/// baked at export), imported with torsion-fmu, connected as the description.
fn master_fmu(e: &Experiment, steps: u64) -> Result<[f64; 4], torsion_perf::Error> {
    master_over_fmus(e, steps, false)
}

/// (2e): (2d) with the FMUs in a host process (`torsion_fmu::isolate`, one host for the
/// system as a description makes it; this binary is the host), started anew for each run.
fn master_fmu_isolated(e: &Experiment, steps: u64) -> Result<[f64; 4], torsion_perf::Error> {
    master_over_fmus(e, steps, true)
}

fn master_over_fmus(e: &Experiment, steps: u64, isolated: bool) -> Result<[f64; 4], torsion_perf::Error> {
    let d = e.desc()?;
    let f = bench_fmus(&d)?;
    let mut b = torsion_master::SystemBuilder::new();
    let hosts = torsion_fmu::isolate::Group::new(&Default::default());
    for i in &d.instances {
        let fmu = f.iter().find(|(k, _)| k == i.kind.name()).map(|(_, f)| f).ok_or_else(|| other("FMU missing"))?;
        let inst = if isolated {
            hosts.instantiate(fmu.path(), &i.name, &Default::default(), torsion_fmu::isolate::DEFAULT_CALL_TIMEOUT)
        } else {
            fmu.instantiate(&i.name)
        };
        b.add(inst.map_err(other)?)?;
    }
    for c in &d.connections {
        b.connect(&c.from, &c.to)?;
    }
    let mut sys = b.build(d.base_step, d.start_time)?;
    sys.run_steps(steps)?;
    plant_state(&sys)
}

fn dyn_nocheck(e: &Experiment, steps: u64) -> Result<[f64; 4], torsion_perf::Error> {
    fused::dyn_loop(e, steps, false)
}

fn dyn_check(e: &Experiment, steps: u64) -> Result<[f64; 4], torsion_perf::Error> {
    fused::dyn_loop(e, steps, true)
}

/// The generated code of the description (`torsion_codegen::compiled`, built once per structure
/// into the user's cache, loaded), the 4 plant values as its outputs, no recording.
fn compiled(e: &Experiment, steps: u64) -> Result<[f64; 4], torsion_perf::Error> {
    let other = |e: torsion_codegen::CodegenError| torsion_perf::Error::Fused { what: e.to_string() };
    let mut d = e.desc()?;
    d.recording.vars = ["plant.w_m", "plant.w_l", "plant.phi_m", "plant.tau_m"]
        .iter()
        .map(|p| torsion_master::Record { path: p.to_string(), alias: p.replace('.', "_") })
        .collect();
    let l = torsion_codegen::lower(&d, None).map_err(other)?;
    let cache = torsion_codegen::compiled::Cache::default_dir().map_err(other)?;
    let c = torsion_codegen::compiled::load(&l, &cache).map_err(other)?;
    let out = c.run_final(&l, steps).map_err(other)?;
    Ok([out[0], out[1], out[2], out[3]])
}

const RUST_ROWS: [(&str, &str, RunFn); 13] = [
    ("fused", "(1) hand-fused equations, static, no master (floor)", fused::equations),
    ("blocks", "(1b) library block structs, static dispatch, no master", fused::blocks),
    ("dyn", "(1c) minimal loop over dyn Block instances, no checks", dyn_nocheck),
    ("dyn-check", "(1d) (1c) + finite checks of every output after every call", dyn_check),
    ("enum", "(1e) (1c) with an enum of the library's blocks instead of dyn Block", fused::enum_loop),
    ("arena", "(1f) (1c) with one flat value arena and absolute copy indices", fused::arena_loop),
    ("compiled", "(1g) the system's generated code (torsion codegen, --compiled), loaded", compiled),
    ("master", "(2) torsion master, recording off", fused::master),
    ("master-rec", "(2b) torsion master, Recorder of 6 columns", master_recorded),
    ("master-jacobi", "(2c) torsion master, Jacobi coupling (libcosim's algorithm)", master_jacobi),
    ("master-fmu", "(2d) torsion master over the 4 exported FMI 2.0 FMUs (torsion-fmu import)", master_fmu),
    (
        "master-fmu-isolated",
        "(2e) (2d) with the FMUs in one host process (isolate; CPU columns: this process only)",
        master_fmu_isolated,
    ),
    ("master-linear", "(5r) torsion master, linear loop (no encoder/limit)", master_linear),
];

struct Opts {
    reps: usize,
    long: u64,
    callgrind: bool,
    python: Option<Option<PathBuf>>,
    only: Option<(String, u64)>,
    /// `--sweep [THREADS]`: run the 1000-run q sweep instead (as `torsion sweep`).
    sweep: Option<Option<usize>>,
    /// `--mc N`: N Monte Carlo runs of the IP bench, interpreted and compiled, side by side.
    mc: Option<usize>,
    /// `--me`: the Model Exchange table instead.
    me: bool,
}

fn parse() -> Result<Opts, String> {
    let mut o = Opts {
        reps: 50,
        long: 400_000,
        callgrind: false,
        python: Some(None),
        only: None,
        sweep: None,
        mc: None,
        me: false,
    };
    let mut args = std::env::args().skip(1);
    let mut steps = 4000;
    let mut only = None;
    while let Some(a) = args.next() {
        let mut val = |name: &str| args.next().ok_or_else(|| format!("{name} needs a value"));
        match a.as_str() {
            "--reps" => o.reps = val("--reps")?.parse().map_err(|e| format!("--reps: {e}"))?,
            "--long" => o.long = val("--long")?.parse().map_err(|e| format!("--long: {e}"))?,
            "--callgrind" => o.callgrind = true,
            "--sweep" => o.sweep = Some(None),
            "--mc" => o.mc = Some(val("--mc")?.parse().map_err(|e| format!("--mc: {e}"))?),
            "--sweep-threads" => {
                o.sweep = Some(Some(val("--sweep-threads")?.parse().map_err(|e| format!("--sweep-threads: {e}"))?))
            }
            "--no-python" => o.python = None,
            "--me" => o.me = true,
            "--python" => o.python = Some(Some(PathBuf::from(val("--python")?))),
            "--only" => only = Some(val("--only")?),
            "--steps" => steps = val("--steps")?.parse().map_err(|e| format!("--steps: {e}"))?,
            "-h" | "--help" => {
                return Err("usage: compare [--reps N] [--long STEPS] [--callgrind] [--no-python | --python PATH] \
                            | --sweep | --sweep-threads N | --mc RUNS | --me"
                    .into())
            }
            other => return Err(format!("unknown argument '{other}'")),
        }
    }
    o.reps = o.reps.max(1);
    o.only = only.map(|n| (n, steps));
    Ok(o)
}

/// `--mc N`: a Monte Carlo of `N` runs of the IP bench (4 s at 1 ms, `plant.Jl` and `plant.Ks`
/// uniform in ±20 %), one thread, interpreted and compiled side by side (CPU seconds and their
/// ratio), twice:
///
/// - the study (`torsion_master::study::Study`, as `monte_carlo(...)` in a script): metrics
///   `w_l` overshoot and settling time, `tau` fraction at the limit, `w_m` peak to peak; the
///   compiled study through `torsion_codegen::compiled::StudyEngine` (built once, the cache warmed
///   first; the engine's preparation is inside the timing); the two tables compared byte for byte;
/// - recorded runs (the 6 columns of the bench, as `torsion simulate`): `SystemDesc::simulate`
///   against one `compiled::Prepared`, the recordings compared bit for bit.
fn monte_carlo(n: usize) -> Result<(), String> {
    use torsion_master::study::{Dist, Exec, Metric, MetricOptions, MetricSpec, Plan, Study};
    let s = |e: &dyn std::fmt::Display| e.to_string();
    let e = workloads::paper_ip().map_err(|e| s(&e))?;
    let d = e.desc().map_err(|e| s(&e))?;
    let t_end = workloads::T_END;
    let cache = torsion_codegen::compiled::Cache::default_dir().map_err(|e| s(&e))?;
    torsion_codegen::compiled::Prepared::new(&d, &cache).map_err(|e| s(&e))?; // warm the cache
    let nominal = |p: &str| d.param_value(p).map_err(|e| s(&e));
    let (jl, ks) = (nominal("plant.Jl")?, nominal("plant.Ks")?);
    let dists = vec![
        Dist::new("uniform", 0.8 * jl, 1.2 * jl, "plant.Jl").map_err(|e| s(&e))?,
        Dist::new("uniform", 0.8 * ks, 1.2 * ks, "plant.Ks").map_err(|e| s(&e))?,
    ];
    let plan = Plan::MonteCarlo { paths: vec!["plant.Jl".into(), "plant.Ks".into()], dists, n, seed: 24 };
    let m =
        |alias: &str, name: &str| Metric::parse(alias, name).map(|metric| MetricSpec { alias: alias.into(), metric });
    let metrics = vec![
        m("w_l", "overshoot").map_err(|e| s(&e))?,
        m("w_l", "settling_time").map_err(|e| s(&e))?,
        m("tau", "frac_at_limit").map_err(|e| s(&e))?,
        m("w_m", "peak_to_peak").map_err(|e| s(&e))?,
    ];
    let mut options = MetricOptions { limit: Some(e.limit), tol: 1e-9 * e.limit, ..MetricOptions::default() };
    options.step.t_step = Some(e.t_step);
    options.step.y_final = Some(e.step);
    let st = Study::new(d.clone(), t_end, plan, metrics, options).map_err(|e| s(&e))?;
    let one = Exec { threads: Some(1), shard: None };
    // the rows run on a worker thread: CPU time of the process (this thread waits)
    let t = process_cpu();
    let table_int = st.run(&one, &|| {}).map_err(|e| s(&e))?;
    let st_int = process_cpu() - t;
    let t = process_cpu();
    let engine = torsion_codegen::compiled::StudyEngine::new(&d, &cache).map_err(|e| s(&e))?;
    let table_cmp = st.clone().with_engine(Arc::new(engine)).run(&one, &|| {}).map_err(|e| s(&e))?;
    let st_cmp = process_cpu() - t;
    let (a, b) = (table_int.to_csv().map_err(|e| s(&e))?, table_cmp.to_csv().map_err(|e| s(&e))?);
    println!(
        "Monte Carlo study, {n} runs of the IP bench (4 s, plant.Jl and plant.Ks in ±20 %, 4 metrics), one thread:\n\
         interpreted master: {st_int:.3} s CPU ({:.3} ms/run)\n\
         compiled:           {st_cmp:.3} s CPU ({:.3} ms/run)\n\
         interpreted / compiled = {:.2}; tables byte-identical: {}; failed rows: {}",
        1e3 * st_int / n as f64,
        1e3 * st_cmp / n as f64,
        st_int / st_cmp,
        a == b,
        table_int.failed(),
    );
    let descs: Vec<SystemDesc> = (0..n).map(|i| st.row_desc(i).map(|(_, d)| d)).collect::<Result<_, String>>()?;
    let steps = d.steps_to(t_end).map_err(|e| s(&e))?;
    // each recording reduced to a checksum of its bits right away (the same work on both sides;
    // 10 000 recordings of 4001 rows would not fit in memory), the first one compared as CSV
    let sum = |r: &torsion_master::Recorder| {
        let cols = d.recording.vars.iter().map(|v| r.series(&v.alias).unwrap_or_default());
        cols.chain([r.time()]).flatten().fold(0u64, |h, x| (h ^ x.to_bits()).wrapping_mul(0x0100_0000_01b3))
    };
    let t = thread_cpu();
    let mut interpreted = Vec::with_capacity(n);
    for di in &descs {
        interpreted.push(sum(&di.simulate(t_end, |_| {}).map_err(|e| s(&e))?.recorder));
    }
    let t_int = thread_cpu() - t;
    let t = thread_cpu();
    let p = torsion_codegen::compiled::Prepared::new(&d, &cache).map_err(|e| s(&e))?;
    let mut compiled = Vec::with_capacity(n);
    for di in &descs {
        compiled.push(sum(&p.values(di).and_then(|v| p.record(di, &v, steps, None)).map_err(|e| s(&e))?));
    }
    let t_cmp = thread_cpu() - t;
    let csv = |r: &torsion_master::Recorder| {
        let mut v = Vec::new();
        r.write_csv_to(&mut v, "mem").map(|()| v)
    };
    let first_int = descs[0].simulate(t_end, |_| {}).map_err(|e| s(&e))?.recorder;
    let first_cmp = p.values(&descs[0]).and_then(|v| p.record(&descs[0], &v, steps, None)).map_err(|e| s(&e))?;
    let same = interpreted == compiled && csv(&first_int).map_err(|e| s(&e))? == csv(&first_cmp).map_err(|e| s(&e))?;
    println!(
        "Recorded runs, the same {n} rows (6 columns, every step):\n\
         interpreted master: {t_int:.3} s CPU ({:.3} ms/run)\n\
         compiled:           {t_cmp:.3} s CPU ({:.3} ms/run)\n\
         interpreted / compiled = {:.2}; recordings bit-identical (checksums, the first as CSV bytes): {same}",
        1e3 * t_int / n as f64,
        1e3 * t_cmp / n as f64,
        t_int / t_cmp
    );
    Ok(())
}

/// The Model Exchange table (`--me`, module doc): the oscillator FMU built into
/// `fmu_dir/me_oscillator.fmu`, torsion's two methods and FMPy's CVode at the same `rtol` and
/// output grid.
fn model_exchange(opts: &Opts) -> Result<(), String> {
    const T_END: f64 = 20.0;
    const H: f64 = 0.01;
    const RTOL: f64 = 1e-6;
    let root = root();
    let py = python_path(opts.python.as_ref().ok_or("--me needs Python (FMPy's FMI headers and its row)")?, &root)?;
    let out = Command::new(&py)
        .args(["-c", "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"])
        .output()
        .map_err(|e| format!("{}: {e}", py.display()))?;
    let headers = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    let dir = fmu_dir(&root);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let so = dir.join("me_oscillator.so");
    let st = Command::new("cc")
        .args(["-shared", "-fPIC", "-O2", "-std=c99", "-DMODEL=2", "-DFMI_VERSION=2"])
        .arg("-DTOKEN=\"{8c4e810f-3df3-4a00-8276-176fa3c9f022}\"")
        .arg("-I")
        .arg(&headers)
        .arg(root.join("tests/fmu/me_models.c"))
        .arg("-o")
        .arg(&so)
        .arg("-lm")
        .status()
        .map_err(|e| format!("cannot run cc: {e}"))?;
    if !st.success() {
        return Err("cc failed on tests/fmu/me_models.c".into());
    }
    let fmu = dir.join("me_oscillator.fmu");
    {
        let md = std::fs::read(root.join("harness/perf/me/oscillator.xml")).map_err(|e| e.to_string())?;
        let bin = std::fs::read(&so).map_err(|e| e.to_string())?;
        let f = std::fs::File::create(&fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
        let mut z = zip::ZipWriter::new(f);
        let entry = format!("binaries/{}/me_model.so", torsion_fmu::fmu::platform2());
        for (name, bytes) in [("modelDescription.xml", &md), (&entry, &bin)] {
            z.start_file(name, zip::write::SimpleFileOptions::default()).map_err(|e| e.to_string())?;
            std::io::Write::write_all(&mut z, bytes).map_err(|e| e.to_string())?;
        }
        z.finish().map_err(|e| e.to_string())?;
        let _ = std::fs::remove_file(&so);
    }
    println!(
        "Model Exchange: the C oscillator x'' = -9 x, x(0) = 1 ({}), {T_END} s, output every {H} s, rtol {RTOL:e}",
        fmu.display()
    );
    let reps = opts.reps.clamp(3, 20);
    println!("\n| row | CPU, one {T_END} s run | wall | max abs(x - cos 3t) | × rtol | FMPy CPU / row CPU |");
    println!("|---|---:|---:|---:|---:|---:|");
    let mut rows: Vec<(String, f64, f64, f64)> = Vec::new();
    for solver in ["bdf", "tsit45"] {
        let json = format!(
            r#"{{"format": "torsion-system", "version": 1, "base_step": {H},
               "instances": [{{"name": "osc", "kind": "fmu", "path": "{}", "interface": "model-exchange",
                               "solver": "{solver}", "rtol": {RTOL:e}}}],
               "recording": {{"vars": [{{"path": "osc.y", "alias": "y"}}]}}}}"#,
            fmu.display()
        );
        let d = SystemDesc::from_json(&json, "me.json").map_err(|e| e.to_string())?;
        let (mut wall, mut cpu, mut err) = (Vec::new(), Vec::new(), 0.0f64);
        for _ in 0..reps {
            let (t, c) = (Instant::now(), thread_cpu());
            let sim = d.simulate(T_END, |_| {}).map_err(|e| e.to_string())?;
            cpu.push(thread_cpu() - c);
            wall.push(t.elapsed().as_secs_f64());
            let (ts, ys) = (sim.recorder.time(), sim.recorder.series("y").ok_or("no y")?);
            err = ts.iter().zip(ys).map(|(t, y)| (y - (3.0 * t).cos()).abs()).fold(0.0, f64::max);
        }
        rows.push((format!("torsion {solver}"), median(cpu), median(wall), err));
    }
    let params =
        format!(r#"{{"fmu": "{}", "t_end": {T_END}, "h": {H}, "rtol": {RTOL:e}, "reps": {reps}}}"#, fmu.display());
    let fmpy = python_rows(&py, &root.join("harness/perf/python/fmpy_me.py"), &params)?;
    let f = fmpy.first().ok_or("no FMPy row")?;
    let f_cpu = f.cpu_s;
    rows.push((format!("FMPy CVode ({})", f.note), f.cpu_s, f.wall_s, f.check.unwrap_or(f64::NAN)));
    for (name, cpu, wall, err) in rows {
        println!(
            "| {name} | {} | {} | {err:.2e} | {:.3} | {:.1} |",
            fmt_time(cpu),
            fmt_time(wall),
            err / RTOL,
            f_cpu / cpu
        );
    }
    Ok(())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

struct Row {
    name: String,
    what: String,
    /// Median wall time of one whole 4 s experiment (s).
    wall_s: f64,
    /// Median CPU time of the same (s): the thread's for Rust rows, the process's for Python rows.
    cpu_s: f64,
    /// CPU time per base step from a long run (ns), Rust rows.
    step_ns: Option<f64>,
    /// Instructions per base step and per experiment (callgrind).
    ir: Option<(f64, f64)>,
    /// `phi_m(4 s)` (rad): the motor angle integrates the whole speed trajectory.
    check: Option<f64>,
    note: String,
}

/// CPU time of the process, all threads (s).
#[allow(unsafe_code)] // one libc call, with its `// SAFETY:` comment
fn process_cpu() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid out-pointer; CLOCK_PROCESS_CPUTIME_ID is supported on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// CPU time of the calling thread (s).
#[allow(unsafe_code)] // one libc call, with its `// SAFETY:` comment
fn thread_cpu() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid out-pointer; CLOCK_THREAD_CPUTIME_ID is supported on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// `(wall, cpu, cpu ns per step of a long run, final state)`, medians.
fn time_rust(
    e: &Experiment,
    f: RunFn,
    reps: usize,
    long: u64,
) -> Result<(f64, f64, f64, [f64; 4]), torsion_perf::Error> {
    let n = workloads::steps(e);
    let mut out = f(e, n)?;
    for _ in 0..3 {
        out = f(e, n)?;
    }
    let (mut wall, mut cpu) = (Vec::with_capacity(reps), Vec::with_capacity(reps));
    for _ in 0..reps {
        let (t, c) = (Instant::now(), thread_cpu());
        out = std::hint::black_box(f(e, n)?);
        cpu.push(thread_cpu() - c);
        wall.push(t.elapsed().as_secs_f64());
    }
    let mut per_step = Vec::new();
    for _ in 0..3 {
        let c = thread_cpu();
        std::hint::black_box(f(e, long)?);
        per_step.push((thread_cpu() - c) * 1e9 / long as f64);
    }
    Ok((median(wall), median(cpu), median(per_step), out))
}

/// Instructions of `compare --only NAME --steps S` under callgrind.
fn callgrind(exe: &Path, name: &str, steps: u64) -> Result<f64, String> {
    let out = Command::new("valgrind")
        .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
        .arg(exe)
        .args(["--only", name, "--steps", &steps.to_string()])
        .output()
        .map_err(|e| format!("cannot run valgrind: {e}"))?;
    let err = String::from_utf8_lossy(&out.stderr);
    err.lines()
        .find_map(|l| l.split("Collected :").nth(1))
        .and_then(|x| x.trim().replace(',', "").parse::<f64>().ok())
        .ok_or_else(|| format!("no 'Collected' line from callgrind for {name}: {}", err.lines().last().unwrap_or("")))
}

fn python_path(opt: &Option<PathBuf>, root: &Path) -> Result<PathBuf, String> {
    if let Some(p) = opt {
        return Ok(p.clone());
    }
    let script = root.join("harness/perf/python/env.sh");
    let out = Command::new("bash").arg(&script).output().map_err(|e| format!("{}: {e}", script.display()))?;
    if !out.status.success() {
        return Err(format!("{} failed: {}", script.display(), String::from_utf8_lossy(&out.stderr).trim()));
    }
    Ok(PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()))
}

/// Experiment parameters for the Python scripts, as JSON (the scripts use them as given):
/// the physical values of `e` for the scripts that write the loop out, and for those that run
/// the exported FMUs the description's `instances` (`[name, kind]`, the FMU `fmu_dir/KIND.fmu`)
/// and `connections` (`[from instance, variable, to instance, variable]`) in the master's
/// Gauss–Seidel order (see [`gs_connections`]).
fn params_json(e: &Experiment, reps: usize, fmu_dir: &Path) -> Result<String, torsion_perf::Error> {
    let d = e.desc()?;
    let p = &e.params;
    let q = |s: &str| format!("\"{s}\"");
    let instances: Vec<String> =
        d.instances.iter().map(|i| format!("[{}, {}]", q(&i.name), q(i.kind.name()))).collect();
    let mut conns = Vec::new();
    for (from, to) in gs_connections(&d)? {
        let (a, x) = torsion_master::split_path(&from)?;
        let (b, y) = torsion_master::split_path(&to)?;
        conns.push(format!("[{}, {}, {}, {}]", q(a), q(x), q(b), q(y)));
    }
    Ok(format!(
        "{{\"jm\": {:e}, \"jl\": {:e}, \"ks\": {:e}, \"kp\": {:e}, \"ki\": {:e}, \"step\": {:e}, \"t_end\": {:e}, \
         \"h\": {:e}, \"ts\": {:e}, \"limit\": {:e}, \"ppr\": {:e}, \"reps\": {reps}, \"fmu_dir\": {}, \
         \"instances\": [{}], \"connections\": [{}]}}",
        p.jm,
        p.jl,
        p.ks,
        e.gains.kp,
        e.gains.ki,
        e.step,
        workloads::T_END,
        e.h(),
        p.ts,
        e.limit,
        p.ppr as f64,
        q(&fmu_dir.display().to_string()),
        instances.join(", "),
        conns.join(", ")
    ))
}

/// The connections of `d` as `(from, to)` paths in the master's Gauss–Seidel order: those
/// into an instance the communication point evaluates, in its evaluation order
/// ([`System::evaluation_order`]), then the rest. A Python master that copies them in this
/// order (each FMU evaluating on `getReal` after its inputs are set) makes the same transfers.
fn gs_connections(d: &SystemDesc) -> Result<Vec<(String, String)>, torsion_perf::Error> {
    let sys = d.build()?;
    let order = sys.evaluation_order();
    let rank = |to: &str| {
        let inst = to.split_once('.').map_or(to, |(i, _)| i);
        order.iter().position(|n| *n == inst).unwrap_or(order.len())
    };
    let mut c: Vec<(String, String)> = d.connections.iter().map(|c| (c.from.clone(), c.to.clone())).collect();
    c.sort_by_key(|(_, to)| rank(to));
    Ok(c)
}

/// Export the blocks of the description's instances as FMUs `dir/KIND.fmu` (parameters baked),
/// and the torque trajectory of torsion's master as `dir/tau.csv` (for FMPy's input-table row).
fn export_fmus(d: &SystemDesc, dir: &Path) -> Result<(), String> {
    use torsion_fmi::{export, Settings};
    std::fs::create_dir_all(dir).map_err(|err| format!("{}: {err}", dir.display()))?;
    for i in &d.instances {
        let settings = i.params.pairs().into_iter().fold(Settings::new(), |s, (n, v)| s.set(n, v));
        let kind = i.kind.name();
        export(kind, &settings, &dir.join(format!("{kind}.fmu"))).map_err(|err| err.to_string())?;
    }
    let sim = d.simulate(workloads::T_END, |_| {}).map_err(|err| err.to_string())?;
    sim.recorder.write_csv(dir.join("tau.csv")).map_err(|err| err.to_string())?;
    torsion_core::output::add_to_manifest(dir, &["tau.csv".into()]).map_err(|err| err.to_string())
}

/// Run one Python script; each output line `ROW name|what|wall_s|cpu_s|phi_m|note` is a row.
fn python_rows(py: &Path, script: &Path, params: &str) -> Result<Vec<Row>, String> {
    let out =
        Command::new(py).arg(script).arg(params).output().map_err(|e| format!("cannot run {}: {e}", py.display()))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<Row> = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("ROW "))
        .filter_map(|l| {
            let f: Vec<&str> = l.split('|').collect();
            (f.len() == 6).then(|| Row {
                name: f[0].into(),
                what: f[1].into(),
                wall_s: f[2].parse().unwrap_or(f64::NAN),
                cpu_s: f[3].parse().unwrap_or(f64::NAN),
                step_ns: None,
                ir: None,
                check: f[4].parse().ok(),
                note: f[5].into(),
            })
        })
        .collect();
    if rows.is_empty() || !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("no output");
        if rows.is_empty() {
            return Err(format!("{}: {last}", script.display()));
        }
    }
    Ok(rows)
}

fn main() -> std::process::ExitCode {
    torsion_fmu::isolate::serve_if_host(); // the host of row (2e)'s isolated FMUs
    let code = main_inner();
    close_bench_fmus();
    code
}

fn main_inner() -> std::process::ExitCode {
    let opts = match parse() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("{e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    match run(opts) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(opts: Opts) -> Result<(), String> {
    if let Some(n) = opts.mc {
        return monte_carlo(n);
    }
    if opts.me {
        return model_exchange(&opts);
    }
    if let Some(threads) = opts.sweep {
        let cfg = torsion_perf::sweep::Config { threads, ..Default::default() };
        let s = torsion_perf::sweep::run_with_progress(&cfg).map_err(|e| e.to_string())?;
        print!("{}", s.summary());
        return Ok(());
    }
    let e = workloads::paper_ip().map_err(|e| e.to_string())?;
    if let Some((name, steps)) = &opts.only {
        if name == "none" {
            return Ok(());
        }
        if name == "sweep" {
            // `--only sweep --steps RUNS`: the sweep with RUNS runs on one thread (for callgrind)
            let cfg = torsion_perf::sweep::Config { runs: *steps as usize, threads: Some(1), ..Default::default() };
            std::hint::black_box(torsion_perf::sweep::run(&cfg, None).map_err(|e| e.to_string())?);
            return Ok(());
        }
        let (_, _, f) = RUST_ROWS.iter().find(|r| r.0 == name).ok_or_else(|| format!("unknown row '{name}'"))?;
        std::hint::black_box(f(&e, *steps).map_err(|e| e.to_string())?);
        return Ok(());
    }
    let root = root();
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    println!(
        "IP bench experiment: q = {:.4}, Kp = {:.5} N.m.s/rad, Ki = {:.5} N.m/rad, step {} rad/s, {} s at h = {} s ({} steps)",
        e.params.q,
        e.gains.kp,
        e.gains.ki,
        e.step,
        workloads::T_END,
        e.h(),
        workloads::steps(&e)
    );
    // the FMUs of this experiment, for row (2d) and the FMPy and libcosim rows (an `--only` run
    // uses the FMUs already on disk, exporting them only when missing)
    let fmu_dir = fmu_dir(&root);
    let desc = e.desc().map_err(|e| e.to_string())?;
    export_fmus(&desc, &fmu_dir).map_err(|why| format!("FMU export to {}: {why}", fmu_dir.display()))?;
    let mut rows = Vec::new();
    for (name, what, f) in RUST_ROWS {
        let (wall_s, cpu_s, step_ns, out) =
            time_rust(&e, f, opts.reps, opts.long).map_err(|e| format!("{name}: {e}"))?;
        let ir = if opts.callgrind {
            let base = callgrind(&exe, "none", 0)?;
            let a = callgrind(&exe, name, 4000)?;
            let b = callgrind(&exe, name, 40_000)?;
            Some(((b - a) / 36_000.0, a - base))
        } else {
            None
        };
        rows.push(Row {
            name: name.into(),
            what: what.into(),
            wall_s,
            cpu_s,
            step_ns: Some(step_ns),
            ir,
            check: Some(out[2]),
            note: String::new(),
        });
    }
    let floor = fused::equations(&e, workloads::steps(&e)).map_err(|e| e.to_string())?;
    for r in rows.iter_mut().filter(|r| !matches!(r.name.as_str(), "fused" | "master-linear" | "master-jacobi")) {
        r.note = if r.check == Some(floor[2]) { "bit-identical to (1)".into() } else { "DIFFERS from (1)".into() };
    }
    let mut missing = Vec::new();
    if let Some(py) = &opts.python {
        match python_path(py, &root) {
            Err(why) => missing.push(format!("Python rows: {why}")),
            Ok(py) => {
                let params = params_json(&e, 20, &fmu_dir).map_err(|e| e.to_string())?;
                for script in ["linear.py", "python_loop.py", "fmpy_ip.py", "fmpy_fmus.py", "libcosim_ip.py"] {
                    match python_rows(&py, &root.join("harness/perf/python").join(script), &params) {
                        Ok(r) => rows.extend(r),
                        Err(why) => missing.push(why),
                    }
                }
            }
        }
    }
    print_table(&rows);
    for m in missing {
        println!("not measured: {m}");
    }
    Ok(())
}

fn print_table(rows: &[Row]) {
    let by = |n: &str| rows.iter().find(|r| r.name == n);
    let (floor, master, lin, jac) = (by("fused"), by("master"), by("master-linear"), by("master-jacobi"));
    println!(
        "\n| row | what | wall, one 4 s run | CPU, one 4 s run | CPU ns/step (long run) | CPU × floor | tool/master (CPU) | Ir/step | Ir/step × floor | phi_m(4 s) rad | note |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    for r in rows {
        let linear = r.name.starts_with("python-control") || r.name.starts_with("scipy");
        let base = if linear {
            lin
        } else if r.name.starts_with("libcosim") {
            jac.or(master)
        } else {
            master
        };
        let x_floor = floor.filter(|_| !linear).map_or(String::new(), |f| format!("{:.2}", r.cpu_s / f.cpu_s));
        let x_master = base.map_or(String::new(), |m| format!("{:.1}", r.cpu_s / m.cpu_s));
        let (ir, irx) = match (r.ir, floor.and_then(|f| f.ir)) {
            (Some((a, _)), Some((f, _))) => (format!("{a:.0}"), format!("{:.2}", a / f)),
            _ => (String::new(), String::new()),
        };
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.name,
            r.what,
            fmt_time(r.wall_s),
            fmt_time(r.cpu_s),
            r.step_ns.map_or(String::new(), |x| format!("{x:.1}")),
            x_floor,
            x_master,
            ir,
            irx,
            r.check.map_or(String::new(), |x| format!("{x:.9}")),
            r.note
        );
    }
    for r in rows {
        if let Some((a, b)) = r.ir {
            println!(
                "callgrind {}: {a:.1} instructions per base step, {b:.0} per whole 4 s experiment (incl. build)",
                r.name
            );
        }
    }
}

fn fmt_time(s: f64) -> String {
    if !s.is_finite() {
        "n/a".into()
    } else if s < 1e-3 {
        format!("{:.1} µs", s * 1e6)
    } else if s < 1.0 {
        format!("{:.2} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}
