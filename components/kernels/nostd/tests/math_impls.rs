//! `StdMath` (the platform libm, glibc here) against `Libm` (the pure-Rust `libm` crate), the two
//! `Math` implementations of the kernels: the rounding functions agree bit for bit (they are exact),
//! the transcendental ones within two units in the last place — and not bit for bit (measured with
//! glibc 2.x and libm 0.2.16 on x86_64: `exp` differs at 655 of 10 060 arguments, `exp_m1` at 2,
//! `tanh` at 2542 of 12 192, `sin` at 294 of 12 192, by up to 2 ulp), which is why the blocks keep `StdMath` and firmware
//! that must reproduce a simulation of a block with `exp`/`tanh`/`sin` exactly uses the same
//! implementation on both sides.

use torsion_kernels::{Libm, Math, StdMath};

/// Deterministic arguments: a log-spaced sweep of both signs plus edge cases.
fn args() -> Vec<f64> {
    let mut v = vec![0.0, -0.0, 0.5, -0.5, 1.5, 2.5, -2.5, 1e-300, 4503599627370495.5, 1e15 + 0.5];
    let mut x = 1e-12;
    while x < 1e6 {
        v.extend([x, -x, x + 0.5, -(x + 0.5)]);
        x *= 1.0137;
    }
    v
}

/// Distance in units in the last place (both finite, same sign or both tiny).
fn ulps(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 {
            i64::MIN - i
        } else {
            i
        }
    };
    key(a).abs_diff(key(b))
}

#[test]
fn rounding_functions_are_bit_identical() {
    for x in args() {
        let pairs = [
            (StdMath::floor(x), Libm::floor(x)),
            (StdMath::round(x), Libm::round(x)),
            (StdMath::trunc(x), Libm::trunc(x)),
            (StdMath::round_ties_even(x), Libm::round_ties_even(x)),
        ];
        for (i, (a, b)) in pairs.into_iter().enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "function {i} at {x:e}: {a} vs {b}");
        }
    }
}

#[test]
fn transcendental_functions_agree_within_two_ulp_but_not_bit_for_bit() {
    type F = fn(f64) -> f64;
    let funcs: [(&str, F, F, f64); 4] = [
        ("exp", StdMath::exp, Libm::exp, 700.0),
        ("exp_m1", StdMath::exp_m1, Libm::exp_m1, 700.0),
        ("tanh", StdMath::tanh, Libm::tanh, 1e6),
        ("sin", StdMath::sin, Libm::sin, 1e6),
    ];
    let mut any_differ = false;
    for (name, a, b, range) in funcs {
        let (mut worst, mut differ, mut n) = (0, 0, 0);
        for x in args().into_iter().filter(|x| x.abs() <= range) {
            let d = ulps(a(x), b(x));
            worst = worst.max(d);
            differ += usize::from(d > 0);
            n += 1;
        }
        assert!(worst <= 2, "{name}: {worst} ulp apart ({differ} of {n} arguments differ)");
        println!("{name}: {differ} of {n} arguments differ (at most {worst} ulp)");
        any_differ |= differ > 0;
    }
    assert!(
        any_differ,
        "the two implementations agree everywhere: the Math trait would not be needed for bit identity"
    );
}
