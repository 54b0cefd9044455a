//! Out-of-process FMUs (issue 23, `torsion_fmu::isolate`).
//!
//! C FMUs built at test time from tests/fmu/twomass.c, as FMI 2.0 and FMI 3.0 (`-DFAULT=…`,
//! `-DCHATTY`), that segfault, abort, exit, spin, allocate without bound, touch a page past the
//! end of a mapped file (SIGBUS) or write to stdout and stderr:
//! - alone, each fault is one error of that instance naming the FMU, the model, the
//!   signal or exit status (or the timeout), the FMI function and the time; the master
//!   stops at the faulting step; the host process is gone afterwards (reaped);
//! - the isolated FMUs of one system share one host: two instances there give the bits of
//!   two in-process ones, and a crash of one is the error of the other too (naming the one
//!   that crashed);
//! - an isolated FMU gives the bits of the in-process one, through a snapshot, a run
//!   on, a restore and a rerun (FMI 2 and 3);
//! - in a Monte Carlo (`torsion run --isolate-fmus`, or `isolate: true`) the rows whose
//!   `fail_at` falls inside the run crash (FMI 2, SIGSEGV, the FMU writing to stdout on every
//!   step) or time out (FMI 3, spinning) and record the error, the other rows are
//!   byte-identical to the in-process study of the same FMU built without the fault (where
//!   those rows end with an error status instead), no FMU output reaches torsion's, no host
//!   outlives the run, and `torsion run` ends normally;
//! - the host's stdout and stderr never reach torsion's (`torsion simulate --isolate-fmus`);
//! - rhai `add_fmu` options are checked by name and range.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;
use torsion_core::Instance;
use torsion_fmu::isolate::{self, IsolateOptions};
use torsion_fmu::Fmu;
use torsion_master::SystemBuilder;

#[path = "fmi_support/mod.rs"]
mod fmi_support;
use fmi_support::work;

const TOKEN: &str = "{5d7c2a4e-23aa-4c1e-9f00-1501a7ed0023}";

/// The FMI 2.0 or 3.0 description of the C plant: the parameters, the input `tau`, four outputs.
fn model_description(v3: bool) -> String {
    if v3 {
        let f = |n: &str, vr: u32, rest: &str| format!(r#"<Float64 name="{n}" valueReference="{vr}" {rest}/>"#);
        let p = r#"causality="parameter" variability="fixed""#;
        let vars = [
            f("time", 99, r#"causality="independent" variability="continuous""#),
            f("Jm", 0, &format!(r#"{p} start="0.004""#)),
            f("Jl", 1, &format!(r#"{p} start="0.006""#)),
            f("Ks", 2, &format!(r#"{p} start="2.45""#)),
            f("fail_at", 5, &format!(r#"{p} start="1e9""#)),
            f("tau", 6, r#"causality="input" start="0""#),
            f("w_m", 7, r#"causality="output""#),
            f("phi_m", 8, r#"causality="output""#),
            f("w_l", 9, r#"causality="output""#),
            f("phi_l", 10, r#"causality="output""#),
        ];
        return format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="twomass_c" instantiationToken="{TOKEN}">
  <CoSimulation modelIdentifier="twomass_c" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true"/>
  <ModelVariables>
    {}
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="7" dependencies=""/><Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/><Output valueReference="10" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>
"#,
            vars.join("\n    ")
        );
    }
    let real = |n: &str, vr: u32, a: &str, s: &str| {
        format!(r#"<ScalarVariable name="{n}" valueReference="{vr}" {a}><Real {s}/></ScalarVariable>"#)
    };
    let p = r#"causality="parameter" variability="fixed" initial="exact""#;
    let o = r#"causality="output" variability="continuous" initial="calculated""#;
    let vars = [
        real("Jm", 0, p, r#"start="0.004""#),
        real("Jl", 1, p, r#"start="0.006""#),
        real("Ks", 2, p, r#"start="2.45""#),
        real("fail_at", 5, p, r#"start="1e9""#),
        real("tau", 6, r#"causality="input" variability="continuous""#, r#"start="0""#),
        real("w_m", 7, o, ""),
        real("phi_m", 8, o, ""),
        real("w_l", 9, o, ""),
        real("phi_l", 10, o, ""),
    ];
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="twomass_c" guid="{TOKEN}">
  <CoSimulation modelIdentifier="twomass_c" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <ModelVariables>
    {}
  </ModelVariables>
  <ModelStructure><Outputs>
    <Unknown index="6" dependencies=""/><Unknown index="7" dependencies=""/><Unknown index="8" dependencies=""/><Unknown index="9" dependencies=""/>
  </Outputs></ModelStructure>
</fmiModelDescription>
"#,
        vars.join("\n    ")
    )
}

/// tests/fmu/twomass.c compiled as FMI 2.0 (`v3` false) or 3.0 with `defines`, packed as `<tag>.fmu`.
fn c_fmu_v(tag: &str, v3: bool, defines: &[&str]) -> PathBuf {
    let sources: &[&str] = if v3 { &["twomass.c", "fmi3_stubs.c"] } else { &["twomass.c"] };
    let defines: Vec<String> = defines.iter().map(|d| d.to_string()).chain([format!("TOKEN=\"{TOKEN}\"")]).collect();
    let path = work().join(format!("iso_{tag}.fmu"));
    fmi_support::c_fmu(&path, v3, sources, &defines, "twomass_c", &model_description(v3))
}

/// [`c_fmu_v`] as FMI 2.0.
fn c_fmu(tag: &str, defines: &[&str]) -> PathBuf {
    c_fmu_v(tag, false, defines)
}

/// Isolation options with the `torsion` binary as host.
fn iso(timeout_s: f64, memory_mib: u64) -> IsolateOptions {
    IsolateOptions {
        call_timeout: Duration::from_secs_f64(timeout_s),
        memory_limit: memory_mib << 20,
        host: Some(PathBuf::from(env!("CARGO_BIN_EXE_torsion"))),
    }
}

fn alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

fn has(e: &str, parts: &[&str]) {
    for p in parts {
        assert!(e.contains(p), "expected '{p}' in: {e}");
    }
}

/// A source driving `tau` of the plant `inst`; system at h = 1 ms.
fn driven(plant: Instance) -> torsion_master::System {
    let mut b = SystemBuilder::new();
    let a = torsion_blocks::Args::new();
    b.add(torsion_blocks::instantiate("src", "Sine", &a, &[("amplitude", 0.3), ("freq", 7.0)]).unwrap()).unwrap();
    b.add(plant).unwrap();
    b.connect("src.y", "crash.tau").unwrap();
    b.build(1e-3, 0.0).unwrap()
}

#[test]
fn each_fault_of_an_isolated_fmu_is_one_named_error_of_that_instance() {
    let cases: [(bool, &str, f64, u64, &[&str]); 9] = [
        (false, "SEGV", 60.0, 2048, &["crashed (SIGSEGV) in fmi2DoStep at t = 0.011 s", "bounded to 2048 MiB"]),
        (false, "ABORT", 60.0, 2048, &["crashed (SIGABRT) in fmi2DoStep at t = 0.011 s"]),
        (false, "EXIT", 60.0, 2048, &["ended the host process (exit status 3) in fmi2DoStep at t = 0.011 s"]),
        (false, "BUS", 60.0, 2048, &["crashed (SIGBUS) in fmi2DoStep at t = 0.011 s"]),
        (
            false,
            "SPIN",
            0.5,
            2048,
            &["): fmi2DoStep at t = 0.011 s did not return within 0.5 s (call_timeout); the host was killed"],
        ),
        (false, "ALLOC", 60.0, 512, &["crashed (SIGSEGV) in fmi2DoStep at t = 0.011 s", "bounded to 512 MiB"]),
        (true, "SEGV", 60.0, 2048, &["crashed (SIGSEGV) in fmi3DoStep at t = 0.011 s", "bounded to 2048 MiB"]),
        (true, "BUS", 60.0, 2048, &["crashed (SIGBUS) in fmi3DoStep at t = 0.011 s"]),
        (
            true,
            "SPIN",
            0.5,
            2048,
            &["): fmi3DoStep at t = 0.011 s did not return within 0.5 s (call_timeout); the host was killed"],
        ),
    ];
    for (v3, fault, timeout, mib, parts) in cases {
        let tag = format!("{}{}", fault.to_lowercase(), if v3 { "3" } else { "" });
        let path = c_fmu_v(&tag, v3, &[&format!("FAULT={fault}")]);
        let block = isolate::block(&path, "crash", &Default::default(), &iso(timeout, mib)).unwrap();
        let pid = block.host_pid();
        assert!(alive(pid), "{tag}: the host runs");
        let mut plant = Instance::new("crash", Box::new(block));
        plant.set("fail_at", 0.0105).unwrap();
        let mut sys = driven(plant);
        let e = sys.run_steps(100).unwrap_err().to_string();
        eprintln!("{tag}: {e}");
        has(&e, &["FMU 'crash' (twomass_c)"]);
        has(&e, parts);
        assert_eq!(sys.step_count(), 11, "{tag}: the run stops at the faulting step: {e}");
        let again = sys.step().unwrap_err().to_string();
        assert!(again.contains("FMU 'crash'"), "{tag}: the instance stays failed: {again}");
        assert!(!alive(pid), "{tag}: the host {pid} is gone and reaped");
        drop(sys);
    }
}

/// Two plants `a` and `b` driven by one source; system at h = 1 ms.
fn driven2(a: Instance, b: Instance) -> torsion_master::System {
    let mut s = SystemBuilder::new();
    let args = torsion_blocks::Args::new();
    s.add(torsion_blocks::instantiate("src", "Sine", &args, &[("amplitude", 0.3), ("freq", 7.0)]).unwrap()).unwrap();
    s.add(a).unwrap();
    s.add(b).unwrap();
    s.connect("src.y", "a.tau").unwrap();
    s.connect("src.y", "b.tau").unwrap();
    s.build(1e-3, 0.0).unwrap()
}

#[test]
fn the_isolated_fmus_of_a_group_share_one_host_and_its_fate() {
    let plain = c_fmu("group_plain", &[]);
    let segv = c_fmu("group_segv", &["FAULT=SEGV"]);
    let names = ["a.w_m", "a.phi_l", "b.w_m", "b.phi_l"];
    let bits = |sys: &mut torsion_master::System| {
        let mut out = Vec::new();
        for _ in 0..200 {
            sys.step().unwrap();
            out.extend(names.iter().map(|n| sys.get(n).unwrap().to_bits()));
        }
        out
    };
    let fmu = Fmu::open(&plain).unwrap();
    let (mut a, mut b) = (fmu.instantiate("a").unwrap(), fmu.instantiate("b").unwrap());
    b.set("Jl", 9e-3).unwrap();
    let native = bits(&mut driven2(a, b));

    let group = isolate::Group::new(&iso(60.0, 2048));
    let t = Duration::from_secs(60);
    let (ba, bb) = (
        group.block(&plain, "a", &Default::default(), t).unwrap(),
        group.block(&plain, "b", &Default::default(), t).unwrap(),
    );
    let pid = ba.host_pid();
    assert_eq!(pid, bb.host_pid(), "one host for the group");
    assert_eq!(group.host_pid(), Some(pid));
    (a, b) = (Instance::new("a", Box::new(ba)), Instance::new("b", Box::new(bb)));
    b.set("Jl", 9e-3).unwrap();
    let mut sys = driven2(a, b);
    let before = group.exchanges();
    assert!(bits(&mut sys) == native, "two instances in one host give the bits of two in-process ones");
    // The plants have no feedthrough (no evaluate is sent): their two posted steps travel in one exchange.
    assert_eq!(group.exchanges() - before, 200, "one exchange per base step for both FMUs");
    drop(sys);
    assert!(alive(pid), "the group keeps its host while it lives");
    drop(group);
    assert!(!alive(pid), "the host ends with the group and its blocks");

    let group = isolate::Group::new(&iso(60.0, 2048));
    a = group.instantiate(&segv, "a", &Default::default(), t).unwrap();
    b = group.instantiate(&plain, "b", &Default::default(), t).unwrap();
    a.set("fail_at", 0.0105).unwrap();
    let pid = group.host_pid().unwrap();
    let mut sys = driven2(a, b);
    let e = sys.run_steps(100).unwrap_err().to_string();
    has(&e, &["FMU 'a' (twomass_c) crashed (SIGSEGV) in fmi2DoStep at t = 0.011 s"]);
    assert!(!alive(pid), "the host is gone");
    assert_eq!(group.host_pid(), None, "no host runs for the group");
    let e = sys.step().unwrap_err().to_string();
    has(&e, &["FMU 'a' (twomass_c) crashed (SIGSEGV)"]);
    let mut c = group.instantiate(&plain, "c", &Default::default(), t).unwrap();
    let fresh = group.host_pid().unwrap();
    assert_ne!(fresh, pid, "a group whose host died starts a new one");
    c.set("Jl", 9e-3).unwrap();
    drop((sys, c, group));
    assert!(!alive(fresh));

    // In one exchange, the second FMU's step crashes or hangs: the first one's step is done,
    // the error is the second one's, with its own call_timeout.
    let spin = c_fmu("group_spin", &["FAULT=SPIN"]);
    for (bad, timeout, what) in [
        (&segv, 60.0, "FMU 'b' (twomass_c) crashed (SIGSEGV) in fmi2DoStep at t = 0.011 s"),
        (&spin, 0.5, "FMU 'b' (twomass_c): fmi2DoStep at t = 0.011 s did not return within 0.5 s (call_timeout)"),
    ] {
        let group = isolate::Group::new(&iso(60.0, 2048));
        a = group.instantiate(&plain, "a", &Default::default(), t).unwrap();
        b = group.instantiate(bad, "b", &Default::default(), Duration::from_secs_f64(timeout)).unwrap();
        b.set("fail_at", 0.0105).unwrap();
        let pid = group.host_pid().unwrap();
        let mut sys = driven2(a, b);
        let e = sys.run_steps(100).unwrap_err().to_string();
        has(&e, &[what]);
        assert_eq!(sys.instance("a").unwrap().time(), 0.012, "a's step in the same exchange is complete: {e}");
        assert_eq!(sys.instance("b").unwrap().time(), 0.011);
        assert!(!alive(pid), "the host is gone");
        drop((sys, group));
    }
}

/// Every value of every step, as bits.
fn trace(sys: &mut torsion_master::System, steps: u64) -> Vec<u64> {
    let names = ["crash.w_m", "crash.phi_m", "crash.w_l", "crash.phi_l", "src.y"];
    let mut out = Vec::new();
    for _ in 0..steps {
        sys.step().unwrap();
        out.extend(names.iter().map(|n| sys.get(n).unwrap().to_bits()));
    }
    out
}

#[test]
fn an_isolated_fmu_gives_the_bits_of_the_in_process_one_through_save_and_restore() {
    for v3 in [false, true] {
        let path = c_fmu_v(if v3 { "plain3" } else { "plain" }, v3, &[]);
        let run = |plant: Instance| {
            let mut sys = driven(plant);
            let mut t = trace(&mut sys, 300);
            let snap = sys.snapshot().unwrap();
            let ahead = trace(&mut sys, 200);
            sys.restore(&snap).unwrap();
            let again = trace(&mut sys, 200);
            assert_eq!(ahead, again, "a restore replays the same bits");
            t.extend(ahead);
            t
        };
        let mut native = Fmu::open(&path).unwrap().instantiate("crash").unwrap();
        native.set("Jl", 7.5e-3).unwrap();
        let mut isolated = isolate::instantiate(&path, "crash", &Default::default(), &iso(60.0, 2048)).unwrap();
        isolated.set("Jl", 7.5e-3).unwrap();
        let (a, b) = (run(native), run(isolated));
        assert_eq!(a.len(), 500 * 5);
        assert!(a == b, "FMI {}: isolated and in-process FMU differ", if v3 { 3 } else { 2 });
    }
}

/// `torsion <args>` in `dir`: (success, stdout, stderr).
fn torsion(dir: &Path, args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_torsion")).current_dir(dir).args(args).output().unwrap();
    let s = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.success(), s(&out.stdout), s(&out.stderr))
}

/// The parent process id of `pid` ("" if it is gone).
fn ppid(pid: &str) -> String {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    stat.rsplit_once(')').and_then(|(_, r)| r.split_whitespace().nth(1)).unwrap_or("").to_string()
}

/// Hosts (`… __torsion-fmu-host`) that are neither this test process's nor those of a
/// program it runs (a `torsion run` of a test running alongside): orphans of a CLI run.
fn stray_hosts() -> Vec<String> {
    let me = std::process::id().to_string();
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let cmd = std::fs::read(e.path().join("cmdline")).unwrap_or_default();
        if !String::from_utf8_lossy(&cmd).contains(isolate::HOST_ARG) {
            continue;
        }
        let parent = ppid(&e.file_name().to_string_lossy());
        if parent != me && ppid(&parent) != me {
            out.push(format!("{} (parent {parent})", e.file_name().to_string_lossy()));
        }
    }
    out
}

/// The study script of the Monte Carlo tests: `fail_at` uniform on [0, 0.2] s, runs of 0.1 s.
const MC: &str = r#"
let sys = system(1e-3);
sys.add("src", "Sine", #{ amplitude: 0.3, freq: 7.0 });
sys.add_fmu("crash", "crash.fmu", #{ Jl: 7.5e-3 }, OPTIONS);
sys.connect("src.y", "crash.tau");
sys.record("crash.w_l", "w_l");
let t = monte_carlo(sys, 0.1, 16, #{ "crash.fail_at": #{ uniform: [0.0, 0.2] } },
                    #{ metrics: #{ w_l: ["final", "max_abs"] }, seed: 3, name: "mc" });
assert_true("every row is in the table", t.len() == 16);
"#;

/// Run [`MC`] over `fmu` with `options` (rhai map) and `flags`; the rows of `mc.csv`.
fn mc(tag: &str, fmu: &Path, options: &str, flags: &[&str]) -> Vec<String> {
    let dir = work().join(format!("mc_{tag}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("s")).unwrap();
    std::fs::copy(fmu, dir.join("s/crash.fmu")).unwrap();
    std::fs::write(dir.join("s/mc.rhai"), MC.replace("OPTIONS", options)).unwrap();
    let mut args = vec!["run", "s", "--out", "out", "--threads", "2"];
    args.extend(flags);
    let (ok, out, err) = torsion(&dir, &args);
    assert!(ok, "{tag}: torsion run ends normally\n{out}\n{err}");
    assert!(!out.contains("twomass_c:") && !err.contains("twomass_c:"), "{tag}: no FMU output in torsion's");
    let csv = std::fs::read_to_string(dir.join("out/mc/mc.csv")).unwrap();
    csv.lines().map(str::to_string).collect()
}

/// The rows of `native` (in process, the FMU without its fault) against the isolated
/// studies `isolated` of the FMU with the fault: a row that fails in process (`fail_at`
/// reached) carries `error` in each isolated study with the same run and parameter; every
/// other row is byte-identical.
fn check_rows(native: &[String], isolated: &[&Vec<String>], error: &str) {
    assert_eq!(native.len(), 17, "header and 16 rows: {native:?}");
    let (mut good, mut bad) = (0, 0);
    for iso in isolated {
        assert_eq!(native[0], iso[0]);
    }
    for (i, row) in native.iter().enumerate().skip(1) {
        if row.contains("returned Error") {
            bad += 1;
            for iso in isolated {
                has(&iso[i], &[error]);
                let p = |r: &str| r.split(',').take(2).collect::<Vec<_>>().join(",");
                assert_eq!(p(&iso[i]), p(row), "row {i}: the same run and parameter value");
            }
        } else {
            good += 1;
            for iso in isolated {
                assert_eq!(&iso[i], row, "row {i}: a good row is the in-process row");
            }
        }
    }
    assert!(good >= 4 && bad >= 4, "the draw has good and failing rows: {good} good, {bad} bad");
    assert_eq!(stray_hosts(), Vec::<String>::new(), "no host outlives torsion run");
}

#[test]
fn a_monte_carlo_over_a_crashing_fmu_keeps_its_good_rows_bit_for_bit() {
    let plain = c_fmu("mc_plain", &[]);
    let segv = c_fmu("mc_segv", &["FAULT=SEGV", "CHATTY"]);
    let native = mc("native", &plain, "#{}", &[]);
    let by_flag = mc("flag", &segv, "#{}", &["--isolate-fmus"]);
    let by_option = mc("option", &segv, "#{ isolate: true, call_timeout: 5.0 }", &[]);
    check_rows(&native, &[&by_flag, &by_option], "FMU 'crash' (twomass_c) crashed (SIGSEGV) in fmi2DoStep at t = ");
}

#[test]
fn a_monte_carlo_over_a_hanging_fmi3_fmu_times_out_its_bad_rows_only() {
    let plain = c_fmu_v("mc_plain3", true, &[]);
    let spin = c_fmu_v("mc_spin3", true, &["FAULT=SPIN"]);
    let native = mc("native3", &plain, "#{}", &[]);
    let timed = mc("spin3", &spin, "#{ isolate: true, call_timeout: 0.3 }", &[]);
    check_rows(&native, &[&timed], "did not return within 0.3 s (call_timeout); the host was killed");
}

#[test]
fn the_hosts_output_stays_out_of_torsions_and_the_csv_is_the_in_process_one() {
    let fmu = c_fmu("chatty", &["CHATTY"]);
    let dir = work().join("chatty");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(&fmu, dir.join("chatty.fmu")).unwrap();
    let desc = r#"{"format": "torsion-system", "version": 1, "base_step": 0.001, "stop_time": 0.05,
        "instances": [{"name": "src", "kind": "Sine", "params": {"amplitude": 0.3, "freq": 7.0}},
                      {"name": "crash", "kind": "fmu", "path": "chatty.fmu", "params": {"Jl": 0.0075}}],
        "connections": [{"from": "src.y", "to": "crash.tau"}],
        "recording": {"vars": [{"path": "crash.w_l", "alias": "w_l"}, {"path": "crash.phi_m", "alias": "phi_m"}]}}"#;
    std::fs::write(dir.join("chatty.json"), desc).unwrap();
    let (ok, out, err) = torsion(&dir, &["simulate", "chatty.json", "--out", "native"]);
    assert!(ok, "{out}\n{err}");
    assert!(out.contains("twomass_c: doStep at t = 0.049"), "in process, the FMU writes into torsion's stdout");
    let (ok, out, err) = torsion(&dir, &["simulate", "chatty.json", "--out", "iso", "--isolate-fmus"]);
    assert!(ok, "{out}\n{err}");
    assert!(!out.contains("twomass_c:") && !err.contains("twomass_c:"), "isolated, it does not:\n{out}\n{err}");
    let csv = |d: &str| std::fs::read(dir.join(d).join("chatty.csv")).unwrap();
    assert_eq!(csv("native"), csv("iso"), "the same CSV bytes");
}

#[test]
fn add_fmu_options_are_checked_by_name() {
    let fmu = c_fmu("opts", &[]);
    for (opts, expect) in [
        ("#{ isolate: 1 }", "isolate must be true or false"),
        ("#{ call_timeout: -1.0 }", "call_timeout = -1 s is outside (0, 86400] s"),
        ("#{ isolated: true }", "unknown option 'isolated'; options: isolate, call_timeout"),
    ] {
        let dir = work().join("opts");
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("s")).unwrap();
        std::fs::copy(&fmu, dir.join("s/crash.fmu")).unwrap();
        let script = format!("let sys = system(1e-3);\nsys.add_fmu(\"crash\", \"crash.fmu\", #{{}}, {opts});\n");
        std::fs::write(dir.join("s/o.rhai"), script).unwrap();
        let (ok, out, err) = torsion(&dir, &["run", "s", "--out", "out"]);
        let summary = std::fs::read_to_string(dir.join("out/summary.json")).unwrap_or_default();
        assert!(!ok, "{opts}: the script fails");
        assert!(
            summary.contains(expect) || out.contains(expect) || err.contains(expect),
            "{opts}: {summary}\n{out}\n{err}"
        );
    }
}

#[test]
fn the_edits_of_a_script_system_start_no_host_and_its_run_one() {
    let fmu = c_fmu("edits", &[]);
    let dir = work().join("edits");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("s")).unwrap();
    std::fs::copy(&fmu, dir.join("s/crash.fmu")).unwrap();
    // The host program as a wrapper that counts its starts (PR_SET_PDEATHSIG, the exchange
    // area's descriptor and the memory bound survive the `exec`).
    let count = dir.join("starts");
    let wrapper = dir.join("host.sh");
    std::fs::write(
        &wrapper,
        format!("#!/bin/sh\necho start >> '{}'\nexec '{}' \"$@\"\n", count.display(), env!("CARGO_BIN_EXE_torsion")),
    )
    .unwrap();
    let mode = std::os::unix::fs::PermissionsExt::from_mode(0o755);
    std::fs::set_permissions(&wrapper, mode).unwrap();
    let script = r#"
let sys = system(1e-3);
sys.add("src", "Sine", #{ amplitude: 0.3, freq: 7.0 });
sys.add_fmu("crash", "crash.fmu", #{}, #{ isolate: true });
sys.connect("src.y", "crash.tau");
for i in 0..5 { sys.set("crash.Jl", 6e-3 + i * 1e-4); }
sys.record("crash.w_l", "w_l");
assert_true("the parameter as set", sys.get("crash.Jl") == 6.4e-3);
sys.run(0.01, "edits");
"#;
    std::fs::write(dir.join("s/edits.rhai"), script).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_torsion"))
        .current_dir(&dir)
        .env(isolate::HOST_ENV, &wrapper)
        .args(["run", "s", "--out", "out"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let starts = std::fs::read_to_string(&count).unwrap().lines().count();
    // Edits and `get` are checked against the model description (torsion_fmu::check): no host.
    assert_eq!(starts, 1, "no host for the 8 checked edits and the get, one for the run");
    assert_eq!(stray_hosts(), Vec::<String>::new(), "no host outlives torsion run");
}
