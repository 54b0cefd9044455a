//! The design functions of both papers for scripts (wrapping [`torsion_design`]).
//!
//! Paper 000: CRA designs `design_ip/mip/mipd(q)` → `Gains` (normalized, eqs. 23, 41, Sec. III-C),
//! `g.physical(b)` (eqs. 7–10), characteristic ratios (eq. 16), characteristic polynomial,
//! Routh–Hurwitz stability and exact normalized step responses of eqs. 11/13/14.
//! Paper 001: PI partial pole placement (eqs. 15–16), `ω*_max`, the PID by resonance-ratio shift
//! (eq. 26), `J1` (eq. 21), `J2` (eq. 22) and exact step responses of eqs. 13, 14, 22.

use super::bench::Bench;
use super::system::Series;
use super::{err, finite, fmap, Res};
use rhai::plugin::*;
use rhai::{CustomType, Engine, Map, TypeBuilder};
use torsion_core::Num;
use torsion_design::{ClosedLoop, Controller};

/// Controller gains (normalized or physical), with the design they come from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Gains {
    /// `K_p` (physical: N.m.s/rad); normalized `K_p* = K_p q/(Jm ω_a)`.
    pub kp: f64,
    /// `K_i` (physical: N.m/rad); normalized `K_i* = K_i q/(Jm ω_a²)`.
    pub ki: f64,
    /// `K_d` (physical: N.m.s²/rad, MIPD only); normalized `K_d* = K_d q/Jm`.
    pub kd: f64,
    /// `T_d` (physical: s, MIP and MIPD); normalized `T_d* = T_d ω_a`.
    pub td: f64,
    /// `"IP"`, `"MIP"`, `"MIPD"` or `""` (gains given by hand).
    pub controller: String,
    /// `q` of the design (0 when not from a design).
    pub q: f64,
    /// `τ = K_p*/K_i*` of the design (0 when not from a design).
    pub tau: f64,
    /// `γ_1..` of the designed closed loop.
    pub ratios: Vec<f64>,
    /// The gains are the normalized (starred) ones of 000 eqs. 7–10, not physical.
    pub normalized: bool,
}

impl Gains {
    /// The four gains as the design crate's [`torsion_design::Gains`].
    pub(crate) fn core(&self) -> torsion_design::Gains {
        torsion_design::Gains { kp: self.kp, ki: self.ki, kd: self.kd, td: self.td }
    }
}

impl CustomType for Gains {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("Gains")
            .with_get("kp", |g: &mut Gains| g.kp)
            .with_get("ki", |g: &mut Gains| g.ki)
            .with_get("kd", |g: &mut Gains| g.kd)
            .with_get("td", |g: &mut Gains| g.td)
            .with_get("controller", |g: &mut Gains| g.controller.clone())
            .with_get("q", |g: &mut Gains| g.q)
            .with_get("tau", |g: &mut Gains| g.tau)
            .with_get("ratios", |g: &mut Gains| super::to_array(&g.ratios))
            .with_get("normalized", |g: &mut Gains| g.normalized)
            .with_fn("to_string", |g: &mut Gains| {
                format!(
                    "{} {}: kp = {}, ki = {}, kd = {}, td = {}",
                    if g.controller.is_empty() { "gains" } else { &g.controller },
                    if g.normalized { "(normalized)" } else { "(physical)" },
                    g.kp,
                    g.ki,
                    g.kd,
                    g.td
                )
            });
    }
}

fn controller(name: &str) -> Res<Controller> {
    name.parse().or_else(err)
}

fn from_design(d: Result<torsion_design::Design, torsion_design::DesignError>, what: &str) -> Res<Gains> {
    let d = d.or_else(|e| err(format!("{what}: {e}")))?;
    Ok(Gains {
        kp: d.gains.kp,
        ki: d.gains.ki,
        kd: d.gains.kd,
        td: d.gains.td,
        controller: Controller::kind(d.controller).into(),
        q: d.q,
        tau: d.tau,
        ratios: d.ratios,
        normalized: true,
    })
}

fn closed_loop(c: &str, q: &Dynamic, g: &Gains) -> Res<ClosedLoop> {
    if !g.normalized {
        return err("the gains are physical; the closed-loop functions of 000 take normalized (starred) gains");
    }
    let q = finite(q, "q")?;
    ClosedLoop::new(controller(c)?, q, g.core()).or_else(|e| match e {
        torsion_design::DesignError::QOutOfRange { .. } => err(format!("{c} closed loop: {e}")),
        e => err(format!("{c} closed loop at q = {}: {e}", Num(q))),
    })
}

fn plant(r: &Dynamic, xi_z: &Dynamic) -> Res<torsion_design::NormalizedPlant> {
    let (r, z) = (finite(r, "r")?, finite(xi_z, "xi_z")?);
    torsion_design::NormalizedPlant::new(r, z)
        .or_else(|e| err(format!("plant (r = {}, xi_z = {}): {e}", Num(r), Num(z))))
}

fn de<T>(r: Result<T, torsion_design::DesignError>, what: &str) -> Res<T> {
    r.or_else(|e| err(format!("{what}: {e}")))
}

fn tf_step(t: &torsion_design::Tf, t_end: &Dynamic, dt: &Dynamic, name: &str) -> Res<Series> {
    let (t_end, dt) = (finite(t_end, "t_end")?, finite(dt, "dt")?);
    if !(t_end > 0.0 && dt > 0.0 && t_end / dt <= 2e6) {
        return err(format!(
            "step response: need t_end > 0, dt > 0 and at most 2e6 points (t_end = {}, dt = {})",
            Num(t_end),
            Num(dt)
        ));
    }
    let (ts, ys) = de(t.step(t_end, dt), "step response")?;
    Series::new(name, ts, ys)
}

fn pid(kp: &Dynamic, ki: &Dynamic, kd: &Dynamic, tau: &Dynamic, wp: f64, wd: f64) -> Res<torsion_design::Pid2Dof> {
    let c = torsion_design::Pid2Dof::pid(
        finite(kp, "kp")?,
        finite(ki, "ki")?,
        finite(kd, "kd")?,
        finite(tau, "tau")?,
        wp,
        wd,
    );
    de(c.check(), "2DoF PID")?;
    Ok(c)
}

/// The 001 loops (eqs. 13, 14, 22) of the normalized plant `(r, ξ_z)` under the 2DoF PID
/// `(kp, ki, kd, τ)` with set-point weights `(w_p, w_d)`: the script's arguments in that order.
fn loops(a: [&Dynamic; 8], what: &str) -> Res<torsion_design::ClosedLoops> {
    let [r, xi_z, kp, ki, kd, tau, wp, wd] = a;
    let p = plant(r, xi_z)?;
    let c = pid(kp, ki, kd, tau, finite(wp, "wp")?, finite(wd, "wd")?)?;
    de(torsion_design::closed_loop::normalized_loops(&p, &c), what)
}

/// The design functions as rhai functions (registered by [`register`]).
#[export_module]
pub mod design_api {
    use super::*;

    /// IP design of 000 eq. 23 (normalized).
    #[rhai_fn(return_raw)]
    pub fn design_ip(q: Dynamic) -> Res<Gains> {
        from_design(torsion_design::design_ip(finite(&q, "design_ip(q): q")?), "design_ip")
    }
    /// m-IP design of 000 eq. 41 (normalized).
    #[rhai_fn(return_raw)]
    pub fn design_mip(q: Dynamic) -> Res<Gains> {
        from_design(torsion_design::design_mip(finite(&q, "design_mip(q): q")?), "design_mip")
    }
    /// m-IPD design of 000 Sec. III-C (normalized).
    #[rhai_fn(return_raw)]
    pub fn design_mipd(q: Dynamic) -> Res<Gains> {
        from_design(torsion_design::design_mipd(finite(&q, "design_mipd(q): q")?), "design_mipd")
    }
    /// Normalized gains by hand.
    #[rhai_fn(return_raw)]
    pub fn gains(kp: Dynamic, ki: Dynamic, kd: Dynamic, td: Dynamic) -> Res<Gains> {
        Ok(Gains {
            kp: finite(&kp, "kp")?,
            ki: finite(&ki, "ki")?,
            kd: finite(&kd, "kd")?,
            td: finite(&td, "td")?,
            normalized: true,
            ..Gains::default()
        })
    }
    /// Normalized → physical with the bench's `jm`, `ω_a`, `q` (000 eqs. 7–10).
    #[rhai_fn(name = "physical", return_raw)]
    pub fn physical_bench(g: &mut Gains, b: Bench) -> Res<Gains> {
        physical_of(g, b.p.jm, b.p.wa, b.p.q)
    }
    /// Normalized → physical with explicit `jm`, `ω_a`, `q`.
    #[rhai_fn(name = "physical", return_raw)]
    pub fn physical_explicit(g: &mut Gains, jm: Dynamic, wa: Dynamic, q: Dynamic) -> Res<Gains> {
        physical_of(g, finite(&jm, "jm")?, finite(&wa, "wa")?, finite(&q, "q")?)
    }
    /// `γ_1 … γ_{n−1}` (000 eq. 16).
    #[rhai_fn(return_raw)]
    pub fn char_ratios(c: &str, q: Dynamic, g: Gains) -> Res<rhai::Array> {
        let cl = closed_loop(c, &q, &g)?;
        Ok(super::super::to_array(&de(cl.ratios(), "char_ratios")?))
    }
    /// Characteristic polynomial coefficients `a_0 … a_n` (ascending).
    #[rhai_fn(return_raw)]
    pub fn char_poly(c: &str, q: Dynamic, g: Gains) -> Res<rhai::Array> {
        Ok(super::super::to_array(closed_loop(c, &q, &g)?.characteristic().coeffs()))
    }
    /// Routh–Hurwitz stability of the normalized closed loop.
    #[rhai_fn(return_raw)]
    pub fn is_stable(c: &str, q: Dynamic, g: Gains) -> Res<bool> {
        Ok(closed_loop(c, &q, &g)?.stability().is_ok())
    }
    /// `""` when stable, else the violated Routh condition.
    #[rhai_fn(return_raw)]
    pub fn stability(c: &str, q: Dynamic, g: Gains) -> Res<String> {
        Ok(match closed_loop(c, &q, &g)?.stability() {
            Ok(()) => String::new(),
            Err(v) => v.to_string(),
        })
    }
    /// Exact step response of the normalized loop; `output`: load, motor, dist_load, dist_motor.
    #[rhai_fn(return_raw)]
    pub fn cl_step(c: &str, q: Dynamic, g: Gains, output: &str, t_end: Dynamic, dt: Dynamic) -> Res<Series> {
        let cl = closed_loop(c, &q, &g)?;
        let t = match output {
            "load" => cl.reference_to_load(),
            "motor" => cl.reference_to_motor(),
            "dist_load" => cl.disturbance_to_load(),
            "dist_motor" => cl.disturbance_to_motor(),
            _ => {
                return err(format!("cl_step: output '{output}' is unknown; use load, motor, dist_load or dist_motor"))
            }
        };
        tf_step(&t, &t_end, &dt, output)
    }

    /// PI partial pole placement (001 eqs. 15–16): `#{ kp, ki, c1, c0 }`.
    #[rhai_fn(return_raw)]
    pub fn pi_place(r: Dynamic, xi_z: Dynamic, xi_star: Dynamic, w_star: Dynamic) -> Res<Map> {
        let p = plant(&r, &xi_z)?;
        let g = de(
            torsion_design::placement::place_pi(&p, finite(&xi_star, "xi_star")?, finite(&w_star, "w_star")?),
            "pi_place",
        )?;
        Ok(fmap(&[("kp", g.kp), ("ki", g.ki), ("c1", g.c1), ("c0", g.c0)]))
    }
    /// Admissible `ω*` range (001 Sec. 3): `#{ w_max, limit }`.
    #[rhai_fn(return_raw)]
    pub fn omega_max(r: Dynamic, xi_z: Dynamic, xi_star: Dynamic) -> Res<Map> {
        let p = plant(&r, &xi_z)?;
        let o = de(torsion_design::placement::omega_max(&p, finite(&xi_star, "xi_star")?), "omega_max")?;
        let limit = match o.limit {
            torsion_design::Limit::NumP => "num_p",
            torsion_design::Limit::NumI => "num_i",
            torsion_design::Limit::Den => "den",
            torsion_design::Limit::Bound => "bound",
        };
        let mut m = fmap(&[("w_max", o.w_max)]);
        m.insert("limit".into(), limit.into());
        Ok(m)
    }
    /// PID by resonance-ratio shift (001 eq. 26): `#{ kp, ki, kd, tau }`.
    #[rhai_fn(return_raw)]
    pub fn pid_place(
        r: Dynamic,
        xi_z: Dynamic,
        xi_star: Dynamic,
        w_star: Dynamic,
        kd: Dynamic,
        tau: Dynamic,
    ) -> Res<Map> {
        let p = plant(&r, &xi_z)?;
        let c = de(
            torsion_design::pid::place_pid_shifted(
                &p,
                finite(&kd, "kd")?,
                finite(&tau, "tau")?,
                finite(&xi_star, "xi_star")?,
                finite(&w_star, "w_star")?,
                1.0,
                0.0,
            ),
            "pid_place",
        )?;
        Ok(fmap(&[("kp", c.kp), ("ki", c.ki), ("kd", c.kd), ("tau", c.tau)]))
    }
    /// `J1` (001 eq. 21): `#{ j1, bandwidth, peak }`; `j1`/`bandwidth` are `()` when absent.
    #[rhai_fn(return_raw)]
    #[allow(clippy::too_many_arguments)]
    pub fn j1(
        r: Dynamic,
        xi_z: Dynamic,
        kp: Dynamic,
        ki: Dynamic,
        kd: Dynamic,
        tau: Dynamic,
        wp: Dynamic,
        wd: Dynamic,
        m_t: Dynamic,
    ) -> Res<Map> {
        let l = loops([&r, &xi_z, &kp, &ki, &kd, &tau, &wp, &wd], "j1")?;
        let e = de(torsion_design::indices::j1_of(&l.pl, finite(&m_t, "m_t")?), "j1")?;
        let mut m = fmap(&[("peak", e.peak.gain)]);
        m.insert("j1".into(), e.j1.map_or(Dynamic::UNIT, Dynamic::from_float));
        m.insert("bandwidth".into(), e.bandwidth.map_or(Dynamic::UNIT, Dynamic::from_float));
        Ok(m)
    }
    /// The PI maximizing `J1`: `#{ w_star, kp, ki, j1, bandwidth, peak }`.
    #[rhai_fn(return_raw)]
    pub fn j1_argmax(r: Dynamic, xi_z: Dynamic, xi_star: Dynamic, wp: Dynamic, m_t: Dynamic) -> Res<Map> {
        let p = plant(&r, &xi_z)?;
        let b = de(
            torsion_design::indices::j1_argmax(
                &p,
                finite(&xi_star, "xi_star")?,
                finite(&wp, "wp")?,
                finite(&m_t, "m_t")?,
                200,
            ),
            "j1_argmax",
        )?;
        Ok(fmap(&[
            ("w_star", b.w_s),
            ("kp", b.gains.kp),
            ("ki", b.gains.ki),
            ("j1", b.eval.j1.unwrap_or(f64::NAN)),
            ("bandwidth", b.eval.bandwidth.unwrap_or(f64::NAN)),
            ("peak", b.eval.peak.gain),
        ]))
    }
    /// `J2` (001 eq. 22).
    #[rhai_fn(return_raw)]
    pub fn j2(r: Dynamic, xi_z: Dynamic, kp: Dynamic, ki: Dynamic, kd: Dynamic, tau: Dynamic) -> Res<f64> {
        let p = plant(&r, &xi_z)?;
        let c = pid(&kp, &ki, &kd, &tau, 1.0, 0.0)?;
        de(torsion_design::indices::j2(&p, &c), "j2")
    }
    /// The PI minimizing `J2`: `#{ w_star, j2 }`.
    #[rhai_fn(return_raw)]
    pub fn j2_argmin(r: Dynamic, xi_z: Dynamic, xi_star: Dynamic) -> Res<Map> {
        let p = plant(&r, &xi_z)?;
        let (w, j) = de(torsion_design::indices::j2_argmin(&p, finite(&xi_star, "xi_star")?, 200), "j2_argmin")?;
        Ok(fmap(&[("w_star", w), ("j2", j)]))
    }
    /// Exact step response of a 001 loop; `output`: load (`P_l^cl`), motor (`P_m^cl`), dist_load (`S_l^cl`).
    #[rhai_fn(return_raw)]
    #[allow(clippy::too_many_arguments)]
    pub fn loop_step(
        r: Dynamic,
        xi_z: Dynamic,
        kp: Dynamic,
        ki: Dynamic,
        kd: Dynamic,
        tau: Dynamic,
        wp: Dynamic,
        wd: Dynamic,
        output: &str,
        t_end: Dynamic,
        dt: Dynamic,
    ) -> Res<Series> {
        let l = loops([&r, &xi_z, &kp, &ki, &kd, &tau, &wp, &wd], "loop_step")?;
        let t = match output {
            "load" => l.pl,
            "motor" => l.pm,
            "dist_load" => l.sl,
            _ => return err(format!("loop_step: output '{output}' is unknown; use load, motor or dist_load")),
        };
        tf_step(&t, &t_end, &dt, output)
    }
}

fn physical_of(g: &Gains, jm: f64, wa: f64, q: f64) -> Res<Gains> {
    if !g.normalized {
        return err("physical(): the gains are already physical");
    }
    let p = de(g.core().denormalize(jm, wa, q), "physical")?;
    Ok(Gains { kp: p.kp, ki: p.ki, kd: p.kd, td: p.td, normalized: false, ..g.clone() })
}

/// Register `Gains` and the design functions with `e`.
pub fn register(e: &mut Engine) {
    e.build_type::<Gains>();
    e.register_global_module(exported_module!(design_api).into());
}
