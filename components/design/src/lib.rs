//! # torsion-design — the design math of both papers
//!
//! Paper 000 (Ma, Cao, Qiao): normalized two-mass plant, IP / m-IP / m-IPD loops, characteristic ratios,
//! characteristic-ratio assignment (CRA). Paper 001 (Goubej, Schlegel): damped two-mass plant, 2DoF PI/PID,
//! partial pole placement, admissible `ω*` range, indices `J1`, `J2`, robust stability. Printed vs computed
//! numbers: `docs/papers.md`. Every fallible function returns [`DesignError`] (facts in the variant); no
//! iteration is unbounded (root finding: [`roots`], Aberth with a cap; real roots: [`sturm`]).
//!
//! ## Modules
//! - [`types`]: the plain data the math and its errors share (controller kinds, gains, CRA candidates,
//!   Routh violations); [`error`]: [`DesignError`], which uses nothing else of the crate.
//! - [`poly`]: real polynomials, Routh–Hurwitz (first violated condition); [`roots`]: bounded complex roots;
//!   [`sturm`]: Sturm chains, real-root isolation.
//! - [`expm`]: the matrix exponential, bounded for every input (ZOH of the blocks and of [`tf`]).
//! - [`tf`]: rational transfer functions, exact step/impulse responses; [`freq`]: frequency response,
//!   exact H∞ norm and −3 dB bandwidth, grid + local refinement cross-checks.
//! - 000: [`normalize`] (eqs. 1–10), [`loops`] (eqs. 11, 13, 14, closed-loop TFs), [`ratios`] (eq. 16),
//!   [`cra`] (eqs. 18–46).
//! - 001: [`twomass`] (eqs. 1–5, 10–11), [`closed_loop`] (eqs. 12–14, 22, 24, 25), [`placement`]
//!   (eqs. 15–20), [`indices`] (eqs. 21–22), [`robust`] (eqs. 23–24), [`pid`] (eqs. 25–26).
//!
//! ## Public API (entry points for a script wrapper)
//!
//! Paper 000 (normalized gains `K_p*, K_i*, K_d*, T_d*`; `q ∈ (0, 1)`):
//! - [`Controller`] (`Ip`, `Mip`, `Mipd`; `.kind()` is the block kind `"IP"`, `"MIP"`, `"MIPD"`, which
//!   `str::parse` reads back) — the controller kind shared by the design math, the blocks and the scripts.
//! - [`design_ip`]`(q)`, [`design_mip`]`(q)`, [`design_mipd`]`(q)` (or [`Controller::design`]`(q)`) → [`Design`]: `.gains` ([`Gains`]
//!   `{kp, ki, kd, td}`), `.tau`, `.ratios` (`γ_1..γ_{n−1}`), `.candidates` (every real solution with its
//!   rejection reason), `.kd_negative()`, `.closed_loop()`.
//! - [`assign_ratios`]`(controller, q, targets, fixed)` (all real solutions) and [`design`] (with the
//!   selection rule: admissible, smallest `τ`), for any `γ` targets and [`Fix`]ed gains.
//! - [`Gains::denormalize`]`(jm, wa, q)` / [`Gains::normalize`] (eqs. 7–10, SI units); [`TwoMass`]
//!   `{jm, jl, ks, b}` (the one plant-parameter type of both papers; [`TwoMass::undamped`] for 000) →
//!   `q()`, `wa()`, `wr()`, `torque_base()`, `denormalize(&gains)`, `p1()`.
//! - [`ClosedLoop::new`]`(controller, q, gains)` → `.characteristic()` (eqs. 11/13/14), `.ratios()`,
//!   `.stability()` (Routh, [`RouthViolation`]), `.reference_to_motor()`, `.reference_to_load()`,
//!   `.disturbance_to_motor()`, `.disturbance_to_load()` ([`Tf`]); [`characteristic`] without validation.
//!
//! Paper 001 (normalized plant `(r, ξ_z)`, time unit `1/ω_z`):
//! - [`placement::pi_place`]`(r, xi_z, xi_star, w_star)` → [`PiPlacement`] `{kp, ki, c1, c0}` (eq. 16 by a
//!   direct solve); [`placement::omega_max`]`(&plant, xi_star)` → [`OmegaMax`] (Sturm).
//! - [`NormalizedPlant::new`]`(r, xi_z)`, [`TwoMass`] (`.normalize()`, `.r()`, `.xi_z()`), [`Scaling`] (denormalize).
//! - [`closed_loop::normalized_loops`]`(&plant, &Pid2Dof)` → [`ClosedLoops`] `{a_cl, pm, pl, sl, t, s}` and
//!   `.stability()`; [`Pid2Dof::pi`]`(kp, ki, wp)`, [`Pid2Dof::pid`]`(kp, ki, kd, tau, wp, wd)`.
//! - [`indices::j1_pi`]`(&plant, xi_star, w_star, wp, m_t)`, [`indices::j1_of`]`(&tf, m_t)`,
//!   [`indices::j2_pi`]`(&plant, xi_star, w_star)`, [`indices::j2`]`(&plant, &Pid2Dof)`, `j1_argmax`, `j2_argmin`.
//! - [`pid::shifted_ratio`]`(r, kd)` (eq. 26), [`pid::place_pid_shifted`]`(&plant, kd, tau, xi_star, w_star, wp, wd)`.
//! - [`robust::robust_norm`]`(&t, &delta)` (eq. 24), [`robust::omega_delta_max`].
//!
//! Transfer functions ([`Tf`]): `.step(t_end, dt)` and `.impulse(..)` (exact ZOH), `.freq(w)`,
//! `.freq_response(&w)`, `.hinf_norm()`, `.bandwidth_3db()`, `.poles()`, `.dc_gain()`.
#![forbid(unsafe_code)]
// `!(x > 0.0)` is used on purpose throughout: it rejects NaN, which `x <= 0.0` would let through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod expm;
pub mod poly;
pub mod roots;
pub mod tf;
// Paper 000: normalization, closed loops, characteristic ratios, CRA designs.
pub mod cra;
pub mod error;
pub mod loops;
pub mod normalize;
pub mod ratios;
// Paper 001: damped two-mass plant, 2DoF PI/PID loops, partial pole placement, J1/J2, robustness;
// Sturm chains and exact frequency-domain tools.
pub mod closed_loop;
pub mod freq;
pub mod indices;
pub mod pid;
pub mod placement;
pub mod robust;
pub mod sturm;
pub mod twomass;
// Plain data shared by the math and its errors.
pub mod types;

pub use closed_loop::{ClosedLoops, Pid2Dof};
pub use cra::{assign_ratios, design, design_ip, design_mip, design_mipd, Candidate, Design, Fix, Rejection};
pub use error::DesignError;
pub use freq::Peak;
pub use indices::{J1Eval, J1Point, DEFAULT_M_T};
pub use loops::{characteristic, ClosedLoop, Controller};
pub use normalize::{normalized_plant, Gain, Gains};
pub use placement::{pi_place, Limit, OmegaMax, PiPlacement};
pub use poly::{Poly, RouthViolation};
pub use ratios::characteristic_ratios;
pub use sturm::SturmChain;
pub use tf::Tf;
pub use twomass::{NormalizedPlant, Scaling, TwoMass};
pub use types::UnknownController;
