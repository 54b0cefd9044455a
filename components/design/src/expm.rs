//! The matrix exponential `e^M`, bounded in time and accuracy for every input.
//!
//! nalgebra's `Matrix::exp` (Padé 13 with scaling and squaring, Al-Mohy & Higham 2009) is used
//! as it is while ‖M‖₁ ≤ [`PADE_SAFE_NORM`]. Beyond that bound two things go wrong:
//!
//! - its scaling estimate (`ell`, the 1-norm of `|M 2^-s|^27`) overflows to infinity, the number
//!   of squarings becomes `u64::MAX` and the call never returns (found by the FMU fuzz target: a
//!   two-mass plant with `b/Jm` ≈ 1e300);
//! - each of the `s ≈ log2(‖M‖₁ / 4.25)` squarings doubles the relative error of the slow
//!   components of a stiff `M`, so past ‖M‖₁ ≈ 1e10 they carry more than `2^31 ε ≈ 5e-7` of it
//!   (a two-mass plant with shaft damping `b = 1e20` at `h = 1 ms` moved 500× too slowly).
//!
//! So a larger `M` is first balanced, `M_b = D⁻¹ M D` with `D` a diagonal of powers of two
//! (Parlett–Reinsch, as LAPACK `dgebal` without permutations; exact in binary), which brings a
//! badly scaled but not stiff `M` (the units of a state vector mixing rad and rad/s) down to the
//! size of its eigenvalues; then `e^M = D e^(M_b) D⁻¹`. If ‖M_b‖₁ still exceeds the bound, `M`
//! is stiff beyond what scaling and squaring computes faithfully, and it is refused
//! ([`DesignError::OutOfRange`], with the norm). A non-finite entry of `M` or of the result is
//! refused too ([`DesignError::NonFinite`]).

use crate::error::DesignError;
use nalgebra::DMatrix;

/// The largest ‖M‖₁ handed to nalgebra's `exp`: its own scaling estimate stays finite for every
/// `s ≥ 0` (‖|M 2^-s|^27‖₁ ≤ 1e270; it overflows past ‖M‖₁ ≈ 2.6e11), and the squarings lose at
/// most about `2^31 ε ≈ 5e-7` of relative accuracy in slow components.
pub const PADE_SAFE_NORM: f64 = 1e10;

/// Sweeps of the balancing iteration at most (it converges in a few for every matrix seen).
pub const BALANCE_MAX_SWEEPS: usize = 64;

fn one_norm(m: &DMatrix<f64>) -> f64 {
    m.column_iter().map(|c| c.iter().map(|x| x.abs()).sum::<f64>()).fold(0.0, f64::max)
}

/// `(D⁻¹ M D, d)` with `D = diag(d)`, `d_i` powers of two (module doc).
fn balance(m: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let n = m.nrows();
    let mut b = m.clone();
    let mut d = vec![1.0; n];
    for _ in 0..BALANCE_MAX_SWEEPS {
        let mut changed = false;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| b[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| b[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (s, mut f, mut cs) = (c + r, 1.0f64, c);
            while cs < r / 2.0 {
                f *= 2.0;
                cs *= 4.0;
            }
            while cs >= r * 2.0 {
                f /= 2.0;
                cs /= 4.0;
            }
            if (cs + r) / f < 0.95 * s {
                d[i] *= f;
                b.row_mut(i).scale_mut(1.0 / f);
                b.column_mut(i).scale_mut(f);
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    (b, d)
}

/// `e^M` of a square matrix (module doc): nalgebra's below [`PADE_SAFE_NORM`], balanced
/// above it; errors on a non-finite argument or result and on a stiffness beyond the bound.
pub fn expm(m: &DMatrix<f64>) -> Result<DMatrix<f64>, DesignError> {
    if let Some(&x) = m.iter().find(|x| !x.is_finite()) {
        return Err(DesignError::NonFinite { name: "an entry of the matrix exponential's argument", value: x });
    }
    let e = if one_norm(m) <= PADE_SAFE_NORM {
        m.exp()
    } else {
        let (b, d) = balance(m);
        let norm = one_norm(&b);
        if !(norm <= PADE_SAFE_NORM) {
            return Err(DesignError::out_of_range(
                "the 1-norm of the matrix exponential's argument (balanced)",
                norm,
                "≤ 1e10 (beyond it the scaling and squaring loses more than 5e-7 of relative accuracy)",
            ));
        }
        let mut e = b.exp();
        for ((i, j), x) in (0..m.ncols()).flat_map(|j| (0..m.nrows()).map(move |i| (i, j))).zip(e.iter_mut()) {
            *x *= d[i] / d[j];
        }
        e
    };
    match e.iter().find(|x| !x.is_finite()) {
        Some(&x) => Err(DesignError::NonFinite { name: "an entry of the matrix exponential", value: x }),
        None => Ok(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(rows: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, v.len() / rows, v)
    }

    /// Below the bound the result is nalgebra's, bit for bit (the scripts' CSVs depend on it).
    #[test]
    fn below_the_bound_it_is_nalgebras_exp() {
        let a = m(3, &[-0.1, 2.0, 0.0, -3.0, -0.2, 1.0, 0.5, 0.0, -1.0]);
        assert_eq!(expm(&a).unwrap(), a.exp());
    }

    /// A nilpotent `M` has `e^M = I + M` exactly.
    #[test]
    fn a_nilpotent_matrix_gives_i_plus_m() {
        for a in [1.0, 1e5, 1e9] {
            assert_eq!(expm(&m(2, &[0.0, a, 0.0, 0.0])).unwrap(), m(2, &[1.0, a, 0.0, 1.0]), "a = {a}");
        }
    }

    /// `M = D⁻¹ A D` with `D = diag(1, 2^40)`: ‖M‖₁ = 2.2e12 is past the bound, but the matrix is
    /// only badly scaled; balancing recovers `A`, and `e^M = D⁻¹ e^A D`.
    #[test]
    fn a_badly_scaled_matrix_is_balanced_and_matches_the_similarity() {
        let a = m(2, &[-1.0, 2.0, -3.0, -0.5]);
        let k = 2f64.powi(40);
        let big = m(2, &[-1.0, 2.0 * k, -3.0 / k, -0.5]);
        assert!(one_norm(&big) > PADE_SAFE_NORM);
        let (e, ea) = (expm(&big).unwrap(), a.exp());
        let want = m(2, &[ea[(0, 0)], ea[(0, 1)] * k, ea[(1, 0)] / k, ea[(1, 1)]]);
        for (x, w) in e.iter().zip(want.iter()) {
            assert!((x / w - 1.0).abs() < 1e-13, "{e} against {want}");
        }
    }

    /// A stiff diagonal: `e^diag(λ) = diag(e^λ)`. The slow components lose what every
    /// scaling-and-squaring method loses: each of the `s = ceil(log2(‖M‖₁ / 4.25)) = 28`
    /// squarings (θ₁₃ = 4.25) doubles their relative error, bounded by `2^s ε` = 6e-8.
    #[test]
    fn a_stiff_diagonal_matches_the_scalar_exponentials_to_the_squaring_bound() {
        let lam = [-1e9, -0.5, 0.25];
        let e = expm(&DMatrix::from_diagonal(&nalgebra::DVector::from_vec(lam.to_vec()))).unwrap();
        assert_eq!(e[(0, 0)], 0.0);
        let bound = 2f64.powf((1e9f64 / 4.25).log2().ceil()) * f64::EPSILON;
        for i in 1..3 {
            let rel = (e[(i, i)] / lam[i].exp() - 1.0).abs();
            assert!(rel <= bound, "λ = {}: relative error {rel:e} > {bound:e}", lam[i]);
        }
    }

    /// Stiffer than the bound after balancing: refused with the norm, at once. The second is
    /// the matrix on which nalgebra's own exp never returns (`|M|^27` overflows in its
    /// scaling estimate although `M² = 0`).
    #[test]
    fn stiffness_beyond_the_bound_is_refused_with_the_norm() {
        for (a, norm) in [(m(2, &[-1e12, 0.0, 0.0, 0.25]), 1e12), (m(2, &[1e100, 1e100, -1e100, -1e100]), 2e100)] {
            match expm(&a) {
                Err(DesignError::OutOfRange { value, allowed, .. }) => {
                    assert_eq!(value, norm);
                    assert!(allowed.starts_with("≤ 1e10"), "{allowed}");
                }
                r => panic!("{a}: {r:?}"),
            }
        }
    }

    #[test]
    fn non_finite_arguments_and_overflowing_results_are_refused() {
        let e = expm(&m(2, &[f64::INFINITY, 0.0, 0.0, 1.0])).unwrap_err();
        assert!(matches!(e, DesignError::NonFinite { value, .. } if value == f64::INFINITY), "{e}");
        assert!(matches!(expm(&m(1, &[f64::NAN])), Err(DesignError::NonFinite { .. })));
        let e = expm(&m(1, &[800.0])).unwrap_err().to_string();
        assert_eq!(e, "an entry of the matrix exponential = inf is not finite");
    }
}
