//! The step of an exactly discretized linear plant: `x[k+1] = Φ x[k] + Γ u[k]` with two inputs.
//!
//! `Φ = e^{A h}`, `Γ = ∫₀ʰ e^{A s} ds B` are computed by the std side (`torsion_blocks::lti`, the
//! augmented matrix exponential of `torsion_design::expm`) whenever the step `h` changes; here they
//! are plain numbers. Row `i` of the product is summed as `Γ_i0 u0 + Γ_i1 u1`, then `+ Φ_ij x_j`
//! for `j = 0, 1, …` (the order every plant of the library uses).

/// ZOH matrices of an `N`-state, 2-input plant in fixed arrays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zoh<const N: usize> {
    /// `Φ = e^{A h}` (row-major).
    pub ad: [[f64; N]; N],
    /// `Γ`, columns for the two inputs.
    pub bd: [[f64; 2]; N],
}

impl<const N: usize> Default for Zoh<N> {
    fn default() -> Self {
        Zoh { ad: [[0.0; N]; N], bd: [[0.0; 2]; N] }
    }
}

impl<const N: usize> Zoh<N> {
    /// `x ← Φ x + Γ u`.
    #[inline]
    pub fn advance(&self, x: &mut [f64; N], u: [f64; 2]) {
        let mut y = [0.0; N];
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = self.bd[i][0] * u[0] + self.bd[i][1] * u[1];
            for (a, xj) in self.ad[i].iter().zip(x.iter()) {
                s += a * xj;
            }
            *yi = s;
        }
        *x = y;
    }
}

/// `x ← Φ x + Γ u` for a size known at run time: `ad` is `Φ` row-major (`n × n`), `bd` is `Γ`
/// row-major (`n × 2`), `scratch` has the length `n` of `x`. Same operations as [`Zoh::advance`].
#[inline]
pub fn advance_slices(ad: &[f64], bd: &[f64], x: &mut [f64], u: [f64; 2], scratch: &mut [f64]) {
    let n = x.len();
    for (i, yi) in scratch.iter_mut().enumerate() {
        let row = &ad[i * n..(i + 1) * n];
        let mut s = bd[i * 2] * u[0] + bd[i * 2 + 1] * u[1];
        for (a, xj) in row.iter().zip(x.iter()) {
            s += a * xj;
        }
        *yi = s;
    }
    x.copy_from_slice(scratch);
}
