//! Grammar fuzzing of the rhai API (issue 14; docs/reliability.md, "rhai API fuzzing"): random
//! scripts of valid and invalid calls, wrong types, huge and non-finite numbers, hostile paths.
//! Each must end in a clean pass/fail or an error with `line:column` — never a panic, never a run
//! past its time limit, never a file outside its output folder.
//!
//! `cargo test` runs 32 scripts; `TORSION_FUZZ_CASES=5000 cargo test -p torsion-script --test
//! fuzz_api` runs longer.

use proptest::prelude::*;
use std::path::Path;
use std::time::{Duration, Instant};
use torsion_script::{run_script, Limits, Status};

fn cases() -> u32 {
    std::env::var("TORSION_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(32)
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("1".to_string()),
        Just("-1".to_string()),
        Just("0.001".to_string()),
        Just("0.5".to_string()),
        Just("2.5".to_string()),
        Just("1e300".to_string()),
        Just("-1e300".to_string()),
        Just("1e-300".to_string()),
        Just("(0.0/0.0)".to_string()),
        Just("(1.0/0.0)".to_string()),
        Just("(-1.0/0.0)".to_string()),
        Just("9223372036854775807".to_string()),
        Just("-9223372036854775807".to_string()),
        (-1e4f64..1e4).prop_map(|x| format!("{x:e}")),
        (-5i64..40).prop_map(|i| i.to_string()),
    ]
}

/// A number for the design functions: mostly inside their useful ranges, sometimes extreme.
fn dnum() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => (0.01..5.0f64).prop_map(|x| format!("{x:e}")),
        1 => (-5.0..5.0f64).prop_map(|x| format!("{x:e}")),
        2 => number(),
    ]
}

fn ctrl() -> impl Strategy<Value = String> {
    prop_oneof![Just("\"IP\""), Just("\"MIP\""), Just("\"MIPD\""), Just("\"PI\"")].prop_map(str::to_string)
}

/// A call of the design API (papers 000 and 001) with `dnum` arguments.
fn design_call() -> impl Strategy<Value = String> {
    let n = || dnum();
    prop_oneof![
        (n()).prop_map(|q| format!("g = design_mip({q});")),
        (n()).prop_map(|q| format!("g = design_mipd({q});")),
        (n(), n(), n(), n()).prop_map(|(a, b, c, d)| format!("g = gains({a}, {b}, {c}, {d});")),
        (n(), n(), n()).prop_map(|(j, w, q)| format!("let pg = g.physical({j}, {w}, {q});")),
        (ctrl(), n()).prop_map(|(c, q)| format!("let cr = char_ratios({c}, {q}, g);")),
        (ctrl(), n()).prop_map(|(c, q)| format!("let cp = char_poly({c}, {q}, g);")),
        (ctrl(), n()).prop_map(|(c, q)| format!("let st = is_stable({c}, {q}, g); let sd = stability({c}, {q}, g);")),
        (ctrl(), n(), text(), n(), n()).prop_map(|(c, q, o, t, d)| format!("s = cl_step({c}, {q}, g, {o}, {t}, {d});")),
        (ctrl(), n(), n()).prop_map(|(c, q, t)| format!("s = cl_step({c}, {q}, g, \"load\", {t}, 0.01);")),
        (n(), n(), n(), n()).prop_map(|(r, z, x, w)| format!("let pp = pi_place({r}, {z}, {x}, {w});")),
        (n(), n(), n()).prop_map(|(r, z, x)| format!("let om = omega_max({r}, {z}, {x});")),
        (n(), n(), n(), n(), n(), n())
            .prop_map(|(r, z, x, w, k, t)| format!("let pd = pid_place({r}, {z}, {x}, {w}, {k}, {t});")),
        (n(), n(), n(), n(), n(), n())
            .prop_map(|(r, z, kp, ki, kd, t)| format!("let a1 = j1({r}, {z}, {kp}, {ki}, {kd}, {t}, 1.0, 0.0, 1.3);")),
        (n(), n(), n(), n(), n()).prop_map(|(r, z, x, wp, m)| format!("let am = j1_argmax({r}, {z}, {x}, {wp}, {m});")),
        (n(), n(), n(), n(), n(), n())
            .prop_map(|(r, z, kp, ki, kd, t)| format!("let a2 = j2({r}, {z}, {kp}, {ki}, {kd}, {t});")),
        (n(), n(), n()).prop_map(|(r, z, x)| format!("let a3 = j2_argmin({r}, {z}, {x});")),
        (n(), n(), n(), n(), n(), n(), text(), n()).prop_map(|(r, z, kp, ki, kd, t, o, te)| format!(
            "s = loop_step({r}, {z}, {kp}, {ki}, {kd}, {t}, 1.0, 0.0, {o}, {te}, 0.01);"
        )),
    ]
}

fn text() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("\"\"".to_string()),
        Just("\"a\"".to_string()),
        Just("\"r1\"".to_string()),
        Just("\"src.y\"".to_string()),
        Just("\"p.w_l\"".to_string()),
        Just("\"p.tau_m\"".to_string()),
        Just("\"src\"".to_string()),
        Just("\"../escape\"".to_string()),
        Just("\"/etc/passwd\"".to_string()),
        Just("\"../../Cargo.toml\"".to_string()),
        Just("\"a/b\"".to_string()),
        Just("\"time\"".to_string()),
        Just("\"x\\ny\"".to_string()),
        "[a-z_.]{1,12}".prop_map(|s| format!("\"{s}\"")),
    ]
}

fn kind() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("\"Constant\""),
        Just("\"TwoMass\""),
        Just("\"Inertia\""),
        Just("\"Saturation\""),
        Just("\"Step\""),
        Just("\"IP\""),
        Just("\"Table\""),
        Just("\"Encoder\""),
        Just("\"NMassChain\""),
        Just("\"Nope\""),
    ]
    .prop_map(str::to_string)
}

/// Any value: numbers, strings, arrays, maps, unit, booleans.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => number(),
        2 => text(),
        1 => Just("()".to_string()),
        1 => Just("true".to_string()),
        1 => prop::collection::vec(number(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => (text(), number()).prop_map(|(k, v)| format!("#{{ {}: {v} }}", k.trim_matches('"').replace(['.', '/', '\\', '\n'], "_").trim_start_matches(|c: char| !c.is_ascii_alphabetic()).to_string() + "k")),
        1 => Just("#{ file: \"../../Cargo.toml\" }".to_string()),
        1 => Just("#{ table: [[0.0, 1.0], [1.0, 2.0]] }".to_string()),
        1 => Just("#{ Jm: -1.0 }".to_string()),
        1 => Just("#{ value: 1e308 }".to_string()),
    ]
}

/// One statement of the API's grammar (names `sys`, `r`, `s` exist after the prelude).
fn statement() -> impl Strategy<Value = String> {
    prop_oneof![
        (value()).prop_map(|h| format!("sys = system({h});")),
        (text(), kind(), value()).prop_map(|(n, k, m)| format!("sys.add({n}, {k}, {m});")),
        (text(), kind()).prop_map(|(n, k)| format!("sys.add({n}, {k});")),
        (text(), value()).prop_map(|(p, x)| format!("sys.set({p}, {x});")),
        (text(), text()).prop_map(|(a, b)| format!("sys.connect({a}, {b});")),
        (text(), text()).prop_map(|(a, b)| format!("sys.record({a}, {b});")),
        (text(), value()).prop_map(|(a, m)| format!("sys.rate({a}, {m});")),
        (value()).prop_map(|n| format!("sys.every({n});")),
        (text()).prop_map(|n| format!("sys.coupling({n});")),
        (value()).prop_map(|t| format!("r = sys.run({t});")),
        (value(), text()).prop_map(|(t, n)| format!("r = sys.run({t}, {n});")),
        (text()).prop_map(|a| format!("s = r[{a}];")),
        Just("let m = s.max();".to_string()),
        Just("let m = s.min();".to_string()),
        (value(), value()).prop_map(|(a, b)| format!("s = s.window({a}, {b});")),
        (value()).prop_map(|t| format!("let v = s.at({t});")),
        Just("let i = step_info(s);".to_string()),
        (value()).prop_map(|x| format!("let i = step_info(s, #{{ settling: {x} }});")),
        (text(), value(), value()).prop_map(|(t, v, l)| format!("assert_lt({t}, {v}, {l});")),
        (text(), value(), value(), value()).prop_map(|(t, v, a, b)| format!("assert_near({t}, {v}, {a}, {b});")),
        (text(), value()).prop_map(|(t, v)| format!("assert_true({t}, {v});")),
        (text(), value()).prop_map(|(t, v)| format!("metric({t}, {v});")),
        (value(), value(), value()).prop_map(|(a, b, n)| format!("let l = linspace({a}, {b}, {n});")),
        (text(), value(), value()).prop_map(|(n, h, c)| format!("write_csv({n}, {h}, {c});")),
        (text()).prop_map(|n| format!("write_csv({n}, [\"a\"], [[1.0, 2.0]]);")),
        (text()).prop_map(|p| format!("let t = read_csv({p});")),
        (text(), text()).prop_map(|(n, t)| format!("let f = figure({n}, {t}); f.series(s, \"s\"); f.save();")),
        (text(), text()).prop_map(|(n, t)| format!("plot_speeds(r, {n}, {t});")),
        (value()).prop_map(|q| format!("let g = design_ip({q});")),
        design_call(),
        design_call(),
        design_call(),
        (value(), value()).prop_map(|(m, n)| format!("let b = bench({m}, {n});")),
        (value()).prop_map(|x| format!("print({x});")),
        (value()).prop_map(|x| format!("let z = {x} + {x};")),
        Just("let k = 0; while k < 1000000000 { k += 1; }".to_string()),
        Just("let a = []; loop { a.push(1); }".to_string()),
        Just("let q = \"x\"; loop { q += q; }".to_string()),
        Just("fn f(x) { f(x + 1) } f(0);".to_string()),
    ]
}

const PRELUDE: &str = "let g = design_ip(0.2);\nlet sys = system(1e-3);\nsys.add(\"src\", \"Constant\", #{ value: 0.5 });\nsys.record(\"src.y\", \"y\");\nlet r = sys.run(0.01, \"r0\");\nlet s = r[\"y\"];\n";

fn files_below(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                files_below(&p, out);
            } else {
                out.push(p);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_scripts_pass_fail_or_stop_with_a_place(body in prop::collection::vec(statement(), 1..8)) {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("scripts");
        std::fs::create_dir_all(&dir).unwrap();
        let src = format!("{PRELUDE}{}\n", body.join("\n"));
        let script = dir.join("fuzz.rhai");
        std::fs::write(&script, &src).unwrap();
        let out = root.path().join("out");
        let timeout = Duration::from_millis(1500);
        let limits = Limits {
            timeout,
            max_steps: 100_000,
            max_values: 400_000,
            max_output_bytes: 2 << 20,
            ..Limits::default()
        };
        let start = Instant::now();
        let r = std::panic::catch_unwind(|| run_script(&script, &out, &limits, false));
        let elapsed = start.elapsed();
        prop_assert!(r.is_ok(), "panic on:\n{src}");
        let r = r.unwrap();
        prop_assert!(elapsed < timeout + Duration::from_secs(5), "{elapsed:?} on:\n{src}");
        match r.status {
            Status::Error => {
                let e = r.error.as_ref().unwrap();
                prop_assert!(e.line > 0 && e.column > 0, "no place: {e:?} on:\n{src}");
                prop_assert!(!e.message.is_empty());
            }
            Status::Fail | Status::Pass => {}
        }
        // nothing written outside the output folder
        let mut files = Vec::new();
        files_below(root.path(), &mut files);
        for f in files {
            prop_assert!(f == script || f.starts_with(&out), "{} written by:\n{src}", f.display());
        }
    }
}
