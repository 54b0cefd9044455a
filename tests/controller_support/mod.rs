//! Small dense linear algebra for the controller end-to-end tests, written independently of the crates
//! under test (no nalgebra, no `torsion_blocks::lti`): matrix exponential, zero-order hold, characteristic
//! polynomial, Schur–Cohn test, spectral radius. Matrices are row-major `Vec<Vec<f64>>`; polynomials are
//! ascending coefficient vectors.
//!
//! Every routine is a fixed number of arithmetic operations (no iteration to convergence), so the tests
//! that use them always terminate.

#![allow(dead_code)]

use torsion_blocks::plant::BenchParams;

pub type Mat = Vec<Vec<f64>>;

pub fn zeros(n: usize, m: usize) -> Mat {
    vec![vec![0.0; m]; n]
}

pub fn eye(n: usize) -> Mat {
    let mut a = zeros(n, n);
    for (i, row) in a.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    a
}

pub fn mul(a: &Mat, b: &Mat) -> Mat {
    let (n, k, m) = (a.len(), b.len(), b[0].len());
    let mut c = zeros(n, m);
    for i in 0..n {
        for l in 0..k {
            let x = a[i][l];
            for j in 0..m {
                c[i][j] += x * b[l][j];
            }
        }
    }
    c
}

pub fn add(a: &Mat, b: &Mat, kb: f64) -> Mat {
    a.iter().zip(b).map(|(ra, rb)| ra.iter().zip(rb).map(|(x, y)| x + kb * y).collect()).collect()
}

pub fn scale(a: &Mat, k: f64) -> Mat {
    a.iter().map(|r| r.iter().map(|x| k * x).collect()).collect()
}

pub fn trace(a: &Mat) -> f64 {
    (0..a.len()).map(|i| a[i][i]).sum()
}

/// Frobenius norm.
pub fn norm(a: &Mat) -> f64 {
    a.iter().flatten().map(|x| x * x).sum::<f64>().sqrt()
}

pub fn matvec(a: &Mat, x: &[f64]) -> Vec<f64> {
    a.iter().map(|r| r.iter().zip(x).map(|(p, q)| p * q).sum()).collect()
}

/// `e^A` by scaling and squaring: `A/2^s` with `‖A/2^s‖ ≤ 1/2`, Taylor series to order 24 (truncation
/// `< 0.5^25/25! ≈ 1e-33` relative), then `s` squarings.
pub fn expm(a: &Mat) -> Mat {
    let n = a.len();
    let nrm = norm(a);
    let s = if nrm > 0.5 { (nrm / 0.5).log2().ceil() as i32 } else { 0 };
    let x = scale(a, 0.5f64.powi(s));
    let mut term = eye(n);
    let mut sum = eye(n);
    for k in 1..=24 {
        term = scale(&mul(&term, &x), 1.0 / k as f64);
        sum = add(&sum, &term, 1.0);
    }
    for _ in 0..s {
        sum = mul(&sum, &sum);
    }
    sum
}

/// Zero-order hold of `ẋ = A x + B u` (one input `b`): `[[Φ, Γ], [0, 1]] = exp([[A, b], [0, 0]] h)`.
pub fn zoh(a: &Mat, b: &[f64], h: f64) -> (Mat, Vec<f64>) {
    let n = a.len();
    let mut aug = zeros(n + 1, n + 1);
    for i in 0..n {
        for j in 0..n {
            aug[i][j] = a[i][j] * h;
        }
        aug[i][n] = b[i] * h;
    }
    let e = expm(&aug);
    let phi = (0..n).map(|i| e[i][..n].to_vec()).collect();
    let gam = (0..n).map(|i| e[i][n]).collect();
    (phi, gam)
}

/// `det(zI − A)`, ascending coefficients (leading 1), by Faddeev–LeVerrier:
/// `M_1 = I`, `c_{n−k} = −tr(A M_k)/k`, `M_{k+1} = A M_k + c_{n−k} I`.
pub fn charpoly(a: &Mat) -> Vec<f64> {
    let n = a.len();
    let mut c = vec![0.0; n + 1];
    c[n] = 1.0;
    let mut m = zeros(n, n);
    for k in 1..=n {
        m = add(&mul(a, &m), &eye(n), c[n - k + 1]);
        c[n - k] = -trace(&mul(a, &m)) / k as f64;
    }
    c
}

/// Schur–Cohn test: are all roots of `p` (ascending coefficients, degree ≥ 1) strictly inside the unit
/// circle? Recursion: `p` of degree `n` is Schur stable iff `|p_0| < |p_n|` and the degree-`(n−1)`
/// polynomial `(p_n p(z) − p_0 z^n p(1/z))/z` is Schur stable. On failure the error names the step
/// (`n − degree`) and the violated inequality.
pub fn schur_cohn(p: &[f64]) -> Result<(), String> {
    let mut a: Vec<f64> = p.to_vec();
    let mut step = 0;
    while a.len() > 1 {
        let n = a.len() - 1;
        let (a0, an) = (a[0], a[n]);
        if a0.abs() >= an.abs() {
            return Err(format!("step {step} (degree {n}): |a0| = {:.6e} >= |an| = {:.6e}", a0.abs(), an.abs()));
        }
        let mut b: Vec<f64> = (1..=n).map(|j| an * a[j] - a0 * a[n - j]).collect();
        let s = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        b.iter_mut().for_each(|x| *x /= s);
        a = b;
        step += 1;
    }
    Ok(())
}

/// Spectral radius `ρ(A) = lim ‖A^k‖^{1/k}` with `k = 2^60` by 60 normalized squarings:
/// `A^{2^j} = e^{l_j} M_j`, `‖M_j‖ = 1`, `ρ ≈ exp(l_j / 2^j)`. The error in `ln ρ` is about
/// `ln(cond)/2^60` plus rounding: effectively exact for the 5×5 loops here.
pub fn spectral_radius(a: &Mat) -> f64 {
    let s0 = norm(a);
    if s0 == 0.0 {
        return 0.0;
    }
    let mut m = scale(a, 1.0 / s0);
    let mut l = s0.ln();
    let mut k = 1.0f64;
    for _ in 0..60 {
        let sq = mul(&m, &m);
        let s = norm(&sq);
        if s == 0.0 {
            return 0.0;
        }
        m = scale(&sq, 1.0 / s);
        l = 2.0 * l + s.ln();
        k *= 2.0;
    }
    (l / k).exp()
}

/// The speed loop of the two-mass plant without the rigid-body angle (it does not feed back):
/// `x = [θ, ωm, ωl]`, `θ̇ = ωm − ωl`, `Jm ω̇m = τm − Ks θ`, `Jl ω̇l = Ks θ` (no friction, no damping).
/// Returns `(A, B)`; the measured output is `ωm = x[1]`.
pub fn speed_plant(jm: f64, jl: f64, ks: f64) -> (Mat, Vec<f64>) {
    let a = vec![vec![0.0, 1.0, -1.0], vec![-ks / jm, 0.0, 0.0], vec![ks / jl, 0.0, 0.0]];
    (a, vec![0.0, 1.0 / jm, 0.0])
}

/// The bench case `(m, n) = (2, 0)` with the 4 mm shaft (000 Sec. IV, Fig. 14(a, b)): `q ≈ 0.7964`.
pub fn bench_q07964() -> BenchParams {
    BenchParams::new(2, 0, 4).expect("bench case (2, 0), 4 mm shaft")
}

/// Normalized m-IPD gains `(Kp*, Ki*, Kd*, Td*)` for `γ1 = 2.5`, `γ2 = γ3 = γ4 = 2` (000 eqs. 43–46), in
/// closed form, independently of `torsion_design`.
///
/// With the ratios fixed, every coefficient of `c(s) = Σ a_i s^i` (000 eq. 14) follows from `a0` and
/// `τ = a1/a0`: `a_i = a0 τ^i κ_i`, `κ = [1, 1, 1/2.5, 1/12.5, 1/125, 1/2500]`. Matching eq. 14
/// (`a0 = Ki`, `a1 = Kp`, `a2 = 1 + Ki + Kd`, `a3 = Td + Kp`, `a4 = q + Kd`, `a5 = q Td`) leaves two
/// conditions: `a5 = q (a3 − a1)` gives `κ5 x² − q κ3 x + q = 0` in `x = τ²`, and `a4 − q = a2 − 1 − a0`
/// gives `a0 = (q − 1)/(κ4 x² − κ2 x + 1)`. The admissible root (`Ki, Kp, Td > 0`) is the smaller `x`;
/// real roots need `q ≥ 4 κ5/κ3² = 1/4`.
pub fn mipd_cra(q: f64) -> [f64; 4] {
    let k = [1.0, 1.0, 1.0 / 2.5, 1.0 / 12.5, 1.0 / 125.0, 1.0 / 2500.0];
    let disc = (q * k[3]).powi(2) - 4.0 * k[5] * q;
    assert!(disc >= 0.0, "no real m-IPD solution for q = {q}");
    let x = (q * k[3] - disc.sqrt()) / (2.0 * k[5]);
    let tau = x.sqrt();
    let a0 = (q - 1.0) / (k[4] * x * x - k[2] * x + 1.0);
    let a: Vec<f64> = (0..6).map(|i| a0 * tau.powi(i as i32) * k[i]).collect();
    [a[1], a[0], a[2] - 1.0 - a[0], a[3] - a[1]]
}

/// Physical gains (000 eqs. 7–10): `Kp = Kp* Jm ωa/q`, `Ki = Ki* Jm ωa²/q`, `Kd = Kd* Jm/q`, `Td = Td*/ωa`.
pub fn denormalize(g: [f64; 4], jm: f64, wa: f64, q: f64) -> [f64; 4] {
    [g[0] * jm * wa / q, g[1] * jm * wa * wa / q, g[2] * jm / q, g[3] / wa]
}
