//! `NMassChain`: `n` inertias joined by `n − 1` damped shafts (001 eqs. 6–7), exact ZOH.
//!
//! The size `n` (2..=16) is structural, so the kernel works on caller-owned slices: generated code
//! passes fixed arrays (`[f64; 2 n]`, `Φ` as `[f64; 4 n²]`), the block its vectors allocated at
//! configure time. State `x = [φ_1, θ_1, …, θ_{n−1}, ω_1, …, ω_n]`, `θ_i = φ_i − φ_{i+1}`; a step is
//! [`crate::zoh::advance_slices`]. Outputs: `φ_1 = x0`, `φ_{i+1} = φ_i − θ_i`, `ω_i = x_{n+i}`,
//! shaft torques `τs_i = K_i θ_i + b_i (ω_i − ω_{i+1})`.

/// One step with `[τm, τl]` held: `x ← Φ x + Γ u` (`ad` `2n × 2n`, `bd` `2n × 2`, row-major).
#[inline]
pub fn step(ad: &[f64], bd: &[f64], x: &mut [f64], tau_m: f64, tau_l: f64, scratch: &mut [f64]) {
    crate::zoh::advance_slices(ad, bd, x, [tau_m, tau_l], scratch);
}

/// Outputs of state `x` (length `2n`) for shafts `k`, `b` (length `n − 1`): speeds into `w`,
/// angles into `phi` (length `n`), shaft torques into `tau_s` (length `n − 1`).
#[inline]
pub fn output(k: &[f64], b: &[f64], x: &[f64], w: &mut [f64], phi: &mut [f64], tau_s: &mut [f64]) {
    let n = phi.len();
    let mut angle = x[0];
    for i in 0..n {
        phi[i] = angle;
        w[i] = x[n + i];
        if i + 1 < n {
            let th = x[1 + i];
            tau_s[i] = k[i] * th + b[i] * (x[n + i] - x[n + i + 1]);
            angle -= th;
        }
    }
}
