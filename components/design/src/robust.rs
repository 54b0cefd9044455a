//! Robust stability against multiplicative uncertainty (001 eqs. 23–24).
//!
//! `P = P_n (1 + δ)` (eq. 23); by the small-gain theorem the loop stays stable if
//! `‖T δ‖∞ < 1` (eq. 24), `T = P_n C/(1 + P_n C)` the complementary sensitivity of the motor-speed
//! loop ([`crate::closed_loop::ClosedLoops::t`]; it does not depend on `w_p`). The condition is
//! sufficient, not necessary.
//!
//! `ω_δ^max` (Sec. 3, "robust performance"): the PI family `ω* ↦ (K_p, K_i)` of eq. 16 starts at
//! `T = 0` (`ω* → 0`); [`omega_delta_max`] returns the end of the first interval `(0, ω_δ^max)` on
//! which eq. 24 holds: an `n`-point scan of `(0, ω*_max]` for the first violation, then bisection
//! to `1e-12` (or to neighbouring doubles) between the last good and the first bad point
//! (`ω*_max` when no point violates).

use crate::closed_loop::{normalized_loops, Pid2Dof};
use crate::error::DesignError;
use crate::freq::Peak;
use crate::placement::{check_xi_star, omega_max, place_pi};
use crate::tf::Tf;
use crate::twomass::NormalizedPlant;

/// `‖T δ‖∞` (eq. 24); `δ` must be stable and proper. Common roots at `s = 0` are cancelled.
pub fn robust_norm(t: &Tf, delta: &Tf) -> Result<Peak, DesignError> {
    delta.check_stable()?;
    t.series(delta).cancel_origin().hinf_norm()
}

/// `‖T δ‖∞` for the PI placed at `(ξ*, ω*)`.
pub fn robust_norm_pi(plant: &NormalizedPlant, xi_s: f64, w_s: f64, delta: &Tf) -> Result<Peak, DesignError> {
    let g = place_pi(plant, xi_s, w_s)?;
    robust_norm(&normalized_loops(plant, &Pid2Dof::pi(g.kp, g.ki, 1.0))?.t, delta)
}

/// `ω_δ^max` of the PI family (module doc).
pub fn omega_delta_max(plant: &NormalizedPlant, xi_s: f64, delta: &Tf, n: usize) -> Result<f64, DesignError> {
    delta.check_stable()?;
    let w_max = omega_max(plant, check_xi_star(xi_s)?)?.w_max;
    let ok = |w: f64| robust_norm_pi(plant, xi_s, w, delta).map(|p| p.gain < 1.0);
    let n = n.max(1);
    let mut good = 0.0;
    for k in 1..=n {
        let w = w_max * k as f64 / n as f64;
        if ok(w)? {
            good = w;
            continue;
        }
        return last_good(good, w, ok);
    }
    Ok(w_max)
}

/// Bisection of `(good, bad)` for the last point where `ok` holds, to `1e-12` or to
/// neighbouring doubles (past ω ≈ 4e3 they are more than 1e-12 apart), so it always ends.
fn last_good(mut good: f64, mut bad: f64, ok: impl Fn(f64) -> Result<bool, DesignError>) -> Result<f64, DesignError> {
    while bad - good > 1e-12 {
        let m = 0.5 * (good + bad);
        if m <= good || m >= bad {
            break;
        }
        if ok(m)? {
            good = m;
        } else {
            bad = m;
        }
    }
    Ok(good)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::poly::Poly;

    fn sec4() -> NormalizedPlant {
        NormalizedPlant::new(3.0, 0.005).unwrap()
    }

    /// An unmodelled lag: `P = P_n/(τ_s s + 1)`, i.e. `δ = −τ_s s/(τ_s s + 1)`.
    fn lag(ts: f64) -> Tf {
        Tf::new(Poly::new(&[0.0, -ts]), Poly::new(&[1.0, ts]))
    }

    #[test]
    fn constant_uncertainty_scales_the_norm_of_t() {
        let t = {
            let g = place_pi(&sec4(), 1.0, 0.65).unwrap();
            normalized_loops(&sec4(), &Pid2Dof::pi(g.kp, g.ki, 1.0)).unwrap().t
        };
        let a = robust_norm(&t, &Tf::gain(0.25)).unwrap().gain;
        assert!((a - 0.25 * t.hinf_norm().unwrap().gain).abs() < 1e-12);
        assert!(robust_norm(&t, &Tf::new(Poly::constant(1.0), Poly::new(&[-1.0, 1.0]))).is_err());
    }

    #[test]
    fn omega_delta_max_bounds_the_lag_robust_family() {
        let (p, ts) = (sec4(), 5.0);
        let d = lag(ts);
        let wd = omega_delta_max(&p, 1.0, &d, 50).unwrap();
        assert!(wd > 0.0 && wd < 1.0, "{wd}");
        assert!(robust_norm_pi(&p, 1.0, wd * 0.999, &d).unwrap().gain < 1.0);
        assert!(robust_norm_pi(&p, 1.0, (wd * 1.001).min(1.0), &d).unwrap().gain >= 1.0);
        // Small gain ⇒ the actual lagged loop is stable on (0, ω_δ^max): a_cl = s²d₂(τ_s s+1) + N(Kp s + Ki).
        for k in 1..=20 {
            let g = place_pi(&p, 1.0, wd * k as f64 / 20.5).unwrap();
            let a = &(&(&Poly::new(&[0.0, 0.0, 1.0]) * &p.d2()) * &Poly::new(&[1.0, ts]))
                + &(&p.n() * &Poly::new(&[g.ki, g.kp]));
            assert!(a.roots().unwrap().iter().all(|z| z.re < 0.0), "unstable at ω* = {}", wd * k as f64 / 20.5);
        }
        // A smaller lag allows a larger ω*.
        assert!(omega_delta_max(&p, 1.0, &lag(2.0), 50).unwrap() > wd);
    }

    /// The bisection ends at the last bit also where doubles are farther apart than its
    /// tolerance (it looped forever for an interval past ω ≈ 4e3).
    #[test]
    fn the_bisection_ends_at_neighbouring_doubles_far_from_zero() {
        let edge = 1234567.891;
        let w = last_good(1e6, 2e6, |w| Ok(w < edge)).unwrap();
        assert!(w < edge && w.next_up() >= edge, "{w}");
        let w = last_good(0.0, 1.0, |w| Ok(w < 0.25)).unwrap();
        assert!((0.25 - w) <= 1e-12 && w < 0.25, "{w}");
    }
}
