//! Test helpers: characteristic polynomials, closed loops, transfer functions.

use crate::lti::StateSpace;
use nalgebra::{Complex, DMatrix};
use torsion_core::Instance;

/// Coefficients `c[0..=n]` (ascending powers, `c[n] = 1`) of `det(sI − A)` by Faddeev–LeVerrier.
pub fn charpoly(a: &DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    let mut c = vec![0.0; n + 1];
    c[n] = 1.0;
    let mut m = DMatrix::<f64>::zeros(n, n);
    for k in 1..=n {
        m = a * &m + &eye * c[n - k + 1];
        c[n - k] = -(a * &m).trace() / k as f64;
    }
    c
}

/// Plant `P_n = (s² + 1)/(q s³ + s)` (000 eq. 6) in controllable canonical form (1 input, 1 output, no D).
pub fn normalized_plant(q: f64) -> StateSpace {
    StateSpace::new(
        DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0 / q, 0.0]),
        DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]),
        DMatrix::from_row_slice(1, 3, &[1.0 / q, 0.0, 1.0 / q]),
        DMatrix::zeros(1, 1),
    )
    .unwrap()
}

/// Closed loop of plant `p` (strictly proper, u → y) and controller `k` (inputs `[r, y]`, output u):
/// state `[xp, xk]`, input r, output y.
pub fn close_loop(p: &StateSpace, k: &StateSpace) -> StateSpace {
    let (np, nk) = (p.states(), k.states());
    let dky = k.d[(0, 1)];
    let dkr = k.d[(0, 0)];
    let mut a = DMatrix::<f64>::zeros(np + nk, np + nk);
    a.view_mut((0, 0), (np, np)).copy_from(&(&p.a + &p.b * dky * &p.c));
    a.view_mut((0, np), (np, nk)).copy_from(&(&p.b * &k.c));
    a.view_mut((np, 0), (nk, np)).copy_from(&(k.b.column(1) * &p.c));
    a.view_mut((np, np), (nk, nk)).copy_from(&k.a);
    let mut b = DMatrix::<f64>::zeros(np + nk, 1);
    b.view_mut((0, 0), (np, 1)).copy_from(&(&p.b * dkr));
    b.view_mut((np, 0), (nk, 1)).copy_from(&k.b.column(0));
    let mut c = DMatrix::<f64>::zeros(1, np + nk);
    c.view_mut((0, 0), (1, np)).copy_from(&p.c);
    StateSpace::new(a, b, c, DMatrix::zeros(1, 1)).unwrap()
}

/// `C (sI − A)⁻¹ B[:, col] + D[0, col]` at complex `s`.
pub fn tf(ss: &StateSpace, col: usize, s: Complex<f64>) -> Complex<f64> {
    let n = ss.states();
    let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
        (if i == j { s } else { Complex::new(0.0, 0.0) }) - Complex::new(ss.a[(i, j)], 0.0)
    });
    let inv = m.try_inverse().unwrap();
    let b = ss.b.column(col).map(|x| Complex::new(x, 0.0));
    let c = ss.c.map(|x| Complex::new(x, 0.0));
    (c * inv * b)[(0, 0)] + ss.d[(0, col)]
}

/// Evaluate a polynomial with ascending real coefficients at complex `s`.
pub fn polyval(c: &[f64], s: Complex<f64>) -> Complex<f64> {
    c.iter().rev().fold(Complex::new(0.0, 0.0), |acc, &x| acc * s + x)
}

/// Assert two coefficient vectors agree to `tol` relative to the largest magnitude.
pub fn assert_coeffs(got: &[f64], want: &[f64], tol: f64, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: degree");
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= tol * scale, "{what}: coefficient of s^{i}: got {g}, want {w}");
    }
}

/// Set `(name, value)` pairs on an instance.
pub fn set_all(i: &mut Instance, vals: &[(&str, f64)]) {
    for (n, x) in vals {
        i.set(n, *x).unwrap_or_else(|e| panic!("set {n} = {x}: {e}"));
    }
}
