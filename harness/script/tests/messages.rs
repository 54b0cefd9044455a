//! Script error messages (issue 14, classes 6 and 7; docs/reliability.md): one prefix, numbers
//! with about 6 significant digits, a NaN at build called initialization, NaN-aware min/max.

use torsion_script::{run_script, Limits, Status};

fn error_of(src: &str) -> (usize, String) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.rhai");
    std::fs::write(&p, src).unwrap();
    let r = run_script(&p, &dir.path().join("out"), &Limits::default(), false);
    assert_eq!(r.status, Status::Error, "{r:?}");
    let e = r.error.unwrap();
    (e.line, e.message)
}

#[test]
fn an_instance_error_names_the_instance_once() {
    let (line, m) = error_of("let sys = system(1e-3);\nsys.add(\"p\", \"TwoMass\", #{ Jm: -1.0 });");
    assert_eq!(line, 2);
    assert_eq!(m.matches("instance 'p' (TwoMass)").count(), 1, "{m}");
    assert!(m.contains("Jm = -1 is out of range"), "{m}");
}

#[test]
fn huge_numbers_in_messages_are_short() {
    let (_, m) = error_of("let sys = system(1e-3);\nsys.add(\"p\", \"TwoMass\", #{ Jm: -1e300 });");
    assert!(m.contains("Jm = -1e300 is out of range"), "{m}");
    assert!(m.len() < 300, "{m}");
    let (_, m) = error_of("let a = linspace(0.0, 1.0, 1.5e300);");
    assert!(m.contains("got 1.5e300"), "{m}");
}

#[test]
fn design_errors_print_huge_numbers_short() {
    let (line, m) = error_of("let x = 1;\nlet d = design_ip(1e300);");
    assert_eq!(line, 2);
    assert!(m.contains("design_ip: inertia ratio q = 1e300 is outside the open interval (0, 1)"), "{m}");
    let longest = m.split(|c: char| !c.is_ascii_digit()).map(str::len).max().unwrap_or(0);
    assert!(longest <= 20, "a run of {longest} digits in {m}");
}

/// The closed-loop prefix named `q` as the design error does: printed once, short.
#[test]
fn a_closed_loop_at_a_huge_q_names_it_once_and_short() {
    let (line, m) = error_of("let g = design_ip(0.2);\nlet s = is_stable(\"IP\", 1e300, g);");
    assert_eq!(line, 2);
    assert!(m.contains("IP closed loop: inertia ratio q = 1e300 is outside"), "{m}");
    assert_eq!(m.matches("1e300").count(), 1, "{m}");
}

#[test]
fn a_non_finite_value_at_build_is_reported_as_initialization() {
    let (line, m) = error_of(
        "let sys = system(1e-3);\nsys.add(\"c\", \"Constant\", #{ value: 1e308 });\n\
         sys.add(\"ip\", \"IP\", #{ Kp: 1e10, Ki: 1.0, Ts: 1e-3 });\nsys.connect(\"c.y\", \"ip.y\");\n\
         sys.record(\"c.y\", \"c\");\nlet r = sys.run(0.01);",
    );
    assert_eq!(line, 6);
    assert!(m.contains("u_unsat = -inf") && m.contains("after initialization at base step 0"), "{m}");
    assert!(!m.contains("end-of-run"), "{m}");
}

#[test]
fn min_and_max_of_a_series_with_nan_are_errors() {
    for f in ["min", "max"] {
        let (line, m) =
            error_of(&format!("let s = series(\"x\", [0.0, 1.0, 2.0], [1.0, 0.0 / 0.0, 3.0]);\nlet v = s.{f}();"));
        assert_eq!(line, 2);
        assert!(m.contains(&format!("{f}(): series 'x' has NaN at t = 1 s (sample 1)")), "{m}");
    }
}
