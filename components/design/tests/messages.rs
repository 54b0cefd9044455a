//! Numbers in the design crate's messages (issue 14, class 7; docs/reliability.md): through
//! `torsion_core::Num`, about 6 significant digits, so 1e300 prints `1e300`, not 301 digits.

use torsion_design::{
    assign_ratios, design_ip, Candidate, Controller, DesignError, Fix, Gain, Gains, Poly, Rejection, RouthViolation,
    TwoMass,
};

/// The longest run of consecutive decimal digits in `s`.
fn longest_digit_run(s: &str) -> usize {
    s.split(|c: char| !c.is_ascii_digit()).map(str::len).max().unwrap_or(0)
}

/// `m` contains every `want` and no run of more than 8 digits.
fn check(m: &str, want: &[&str]) {
    for w in want {
        assert!(m.contains(w), "{w:?} not in {m:?}");
    }
    assert!(longest_digit_run(m) <= 8, "a long run of digits in {m:?}");
}

#[test]
fn huge_and_tiny_numbers_in_design_messages_are_short() {
    // QOutOfRange, from the design functions.
    check(&design_ip(1e300).unwrap_err().to_string(), &["inertia ratio q = 1e300 is outside"]);
    check(&design_ip(-1e-300).unwrap_err().to_string(), &["inertia ratio q = -1e-300 is outside"]);

    // OutOfRange, from the argument checks and as the variant.
    check(
        &torsion_design::placement::check_omega_star(1e300).unwrap_err().to_string(),
        &["omega_star = 1e300 is out of range"],
    );
    check(&TwoMass::new(1.0, 1.0, 1.0, -1e-300).unwrap_err().to_string(), &["b = -1e-300 is out of range"]);
    check(&DesignError::out_of_range("x", 1e-300, "> 1").to_string(), &["x = 1e-300 is out of range"]);

    check(&TwoMass::new(-1e-300, 1.0, 1.0, 0.0).unwrap_err().to_string(), &["Jm = -1e-300 is out of range"]);

    // NonPositive (a tiny negative ratio target) and NonFinite (as the variant: the checks only build it for
    // NaN and ±inf, which print as Rust prints them).
    let e = assign_ratios(Controller::Mip, 0.5, &[2.5, -1e-300], &[Fix::Value(Gain::Td, 0.1)]).unwrap_err();
    check(&e.to_string(), &["γ target = -1e-300 is not allowed: must be > 0"]);
    for (v, s) in [(1e300, "y = 1e300 is not finite"), (1e-300, "y = 1e-300 is not finite"), (f64::INFINITY, "y = inf")]
    {
        check(&DesignError::NonFinite { name: "y", value: v }.to_string(), &[s]);
    }

    // Routh–Hurwitz violations, from the test itself.
    let e = Poly::new(&[1.0, -1e300, 1.0]).routh().unwrap_err();
    assert_eq!(e, RouthViolation::Coefficient { index: 1, value: -1e300 });
    check(&e.to_string(), &["coefficient a_1 = -1e300 is not positive"]);
    check(&Poly::new(&[-1e-300, 1.0, 1.0]).routh().unwrap_err().to_string(), &["a_0 = -1e-300 is not positive"]);
    let v = RouthViolation::FirstColumn { power: 2, value: -1e300, sign_changes: 2 };
    check(&v.to_string(), &["first-column entry -1e300 is not positive"]);

    // Candidates and their rejections, alone and in NoAdmissibleSolution.
    let gains = Gains { kp: 1e300, ki: 1e-300, kd: 0.0, td: 0.0 };
    let tiny = Candidate {
        gains,
        tau: 1e300,
        ratios: vec![],
        rejection: Some(Rejection::NonPositive { name: "K_i*", value: -1e-300 }),
    };
    check(
        &tiny.to_string(),
        &["K_p = 1e300, K_i = 1e-300, K_d = 0, T_d = 0", "τ = 1e300", "K_i* = -1e-300 is not > 0"],
    );
    let huge = Candidate { rejection: Some(Rejection::Unstable(v)), ..tiny.clone() };
    check(&huge.to_string(), &["unstable: Routh table row s^2: first-column entry -1e300"]);
    let e = DesignError::NoAdmissibleSolution { controller: Controller::Ip, q: 1e-300, candidates: vec![tiny, huge] };
    check(
        &e.to_string(),
        &["no admissible IP design at q = 1e-300: 2 real candidate(s)", "K_i* = -1e-300", "entry -1e300"],
    );

    // Polynomials and poles in messages.
    check(&Poly::new(&[1e-300, 0.0, -1e300]).to_string(), &["-1e300 s^2 + 1e-300"]);
    let e = Poly::new(&[1e300, f64::NAN, 1e-300]).roots().unwrap_err().to_string();
    check(&e, &["invalid polynomial for root finding: 1e-300 s^2 + NaN s + 1e300 (allowed"]);
    check(&DesignError::Unstable { re: 1e300, im: -1e-300 }.to_string(), &["pole 1e300 -1e-300i has Re ≥ 0"]);
    check(&DesignError::Unstable { re: 0.0, im: 2.5 }.to_string(), &["pole 0 +2.5i has Re ≥ 0"]);
}
