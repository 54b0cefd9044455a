//! The papers' speed controllers as sampled blocks.
//!
//! - [`ipd`]: `IP`, `MIP`, `MIPD` — the setpoint-on-I-only controllers of 000
//!   Fig. 2 (eqs. 11, 13, 14), one implementation ([`Ipd`]);
//! - [`pid2dof`]: `PI2DoF`, `PID2DoF` — the 2DoF PI / PID of 001 eqs. 12 and 25
//!   with setpoint weights `wp`, `wd` and a filtered derivative ([`Pid2Dof`]);
//! - [`engine`]: the shared sampled realization: discretization of the
//!   controller's continuous state space by `method` (0 Tustin, 1 backward Euler,
//!   2 forward Euler, 3 ZOH) through [`crate::lti`], output limit with
//!   anti-windup (`aw`: 0 none, 1 conditional integration, 2 back-calculation),
//!   and the continuous-coordinate map used for initialization and bumpless retuning,
//!   and the one `Block` implementation [`Controller`] of all kinds (a kind is a [`Law`]).
//!
//! Documentation with equations, variables, the discretization table and the
//! m-IPD stability result at `Ts = 1 ms`: `docs/blocks/control.md`.

use crate::registry::{KindInfo, Registry};

pub mod engine;
pub mod ipd;
pub mod pid2dof;

pub use engine::{AntiWindup, Controller, Law, Limits, Mats};
pub use ipd::{Ipd, IpdGains};
pub use pid2dof::{Pid2Dof, Pid2DofGains, Pid2DofKind};

#[cfg(test)]
pub(crate) mod testutil;

/// Register the kinds of this module.
pub fn register(r: &mut Registry) {
    r.add(KindInfo {
        kind: torsion_design::Controller::Ip.kind(),
        summary: "IP speed controller u = (Ki/s)(r - y) - Kp y (000 Fig. 2a), sampled, limit + anti-windup",
        structural: &[],
        make: |_| Ok(Box::new(Ipd::new(torsion_design::Controller::Ip))),
    });
    r.add(KindInfo {
        kind: torsion_design::Controller::Mip.kind(),
        summary: "m-IP speed controller u = [(Ki/s)(r - y) - Kp y]/(Td s + 1) (000 Fig. 2b), sampled",
        structural: &[],
        make: |_| Ok(Box::new(Ipd::new(torsion_design::Controller::Mip))),
    });
    r.add(KindInfo {
        kind: torsion_design::Controller::Mipd.kind(),
        summary: "m-IPD speed controller u = [(Ki/s)(r - y) - Kp y - Kd s y]/(Td s + 1) (000 Fig. 2c), sampled",
        structural: &[],
        make: |_| Ok(Box::new(Ipd::new(torsion_design::Controller::Mipd))),
    });
    r.add(KindInfo {
        kind: "PI2DoF",
        summary: "2DoF PI u = Kp(wp r - y) + (Ki/s)(r - y) (001 eq. 12), sampled, limit + anti-windup",
        structural: &[],
        make: |_| Ok(Box::new(Pid2Dof::new(Pid2DofKind::Pi))),
    });
    r.add(KindInfo {
        kind: "PID2DoF",
        summary: "2DoF PID u = Kp(wp r - y) + (Ki/s)(r - y) + Kd s/(tau s + 1)(wd r - y) (001 eq. 25), sampled",
        structural: &[],
        make: |_| Ok(Box::new(Pid2Dof::new(Pid2DofKind::Pid))),
    });
}

#[cfg(test)]
mod tests {
    use crate::registry::{create, kinds_of, Args};
    use torsion_core::Causality;

    #[test]
    fn the_ip_kinds_are_the_design_math_s_controllers_with_their_gains() {
        use torsion_design::{Controller, Gain};
        for c in Controller::ALL {
            let b = create(c.kind(), &Args::new()).unwrap_or_else(|e| panic!("{c}: {e}"));
            assert_eq!(b.spec().kind, c.kind());
            // 000 Fig. 2: Kp, Ki for all three, Td for m-IP and m-IPD, Kd for m-IPD only
            for (g, name) in [(Gain::Kp, "Kp"), (Gain::Ki, "Ki"), (Gain::Td, "Td"), (Gain::Kd, "Kd")] {
                assert_eq!(b.spec().vr(name).is_some(), c.has(g), "{c}: {name}");
            }
        }
    }

    #[test]
    fn all_controller_kinds_are_registered_sampled_with_feedthrough_on_r_and_y() {
        // exactly these kinds come from this module, so each one is checked below
        assert_eq!(kinds_of(super::register), ["IP", "MIP", "MIPD", "PI2DoF", "PID2DoF"]);
        for k in ["IP", "MIP", "MIPD", "PI2DoF", "PID2DoF"] {
            let b = create(k, &Args::new()).unwrap_or_else(|e| panic!("{k}: {e}"));
            let spec = b.spec();
            assert_eq!(spec.kind, k);
            assert_eq!(spec.validate(), Ok(()));
            assert!(!spec.variable_step, "{k} is sampled");
            let r = spec.vr("r").unwrap();
            let y = spec.vr("y").unwrap();
            assert!(!spec.vars[y as usize].has_start, "{k}: y must be connected");
            for out in ["u", "u_unsat", "at_limit"] {
                let o = &spec.vars[spec.vr(out).unwrap() as usize];
                assert_eq!(o.causality, Causality::Output);
                assert_eq!(o.depends_on, vec![r, y], "{k}.{out}");
            }
            for p in ["Ts", "method", "Kp", "Ki", "u_min", "u_max", "aw", "Kaw", "i0"] {
                assert!(spec.vr(p).is_some(), "{k} lacks {p}");
            }
        }
        let has = |k: &str, p: &str| create(k, &Args::new()).unwrap().spec().vr(p).is_some();
        assert!(!has("IP", "Td") && has("MIP", "Td") && has("MIPD", "Td"));
        assert!(!has("IP", "Kd") && !has("MIP", "Kd") && has("MIPD", "Kd"));
        assert!(!has("PI2DoF", "Kd") && has("PID2DoF", "Kd") && has("PID2DoF", "tau") && has("PID2DoF", "wd"));
        assert!(has("PI2DoF", "wp") && has("PID2DoF", "wp"));
    }

    /// Every kind keeps the variables the shared [`super::Controller`] reads at the offsets of
    /// [`super::engine::slot`] from its `u_min`.
    #[test]
    fn every_controller_kind_has_the_shared_layout() {
        use super::engine::slot;
        let names = ["u_min", "u_max", "aw", "Kaw", "i0", "r", "y", "u", "u_unsat", "at_limit", "i_term"];
        let offs = [
            slot::U_MIN,
            slot::U_MAX,
            slot::AW,
            slot::KAW,
            slot::I0,
            slot::R,
            slot::Y,
            slot::U,
            slot::U_UNSAT,
            slot::AT_LIMIT,
            slot::I_TERM,
        ];
        use super::{Ipd, Pid2Dof, Pid2DofKind};
        use torsion_core::Block;
        // the public value-reference constants name the rows of the tables
        let mipd = Ipd::new(torsion_design::Controller::Mipd);
        for (n, vr) in [("u_min", Ipd::U_MIN), ("r", Ipd::R), ("i_term", Ipd::I_TERM), ("Td", Ipd::TD), ("Kd", Ipd::KD)]
        {
            assert_eq!(mipd.spec().vars[vr].name, n, "MIPD");
        }
        let pid = Pid2Dof::new(Pid2DofKind::Pid);
        for (n, vr) in [
            ("wp", Pid2Dof::WP),
            ("u_min", Pid2Dof::U_MIN),
            ("y", Pid2Dof::Y),
            ("Kd", Pid2Dof::KD),
            ("wd", Pid2Dof::WD),
        ] {
            assert_eq!(pid.spec().vars[vr].name, n, "PID2DoF");
        }
        for k in ["IP", "MIP", "MIPD", "PI2DoF", "PID2DoF"] {
            let b = create(k, &Args::new()).unwrap();
            let spec = b.spec();
            let base = spec.vr("u_min").unwrap() as usize;
            assert_eq!((spec.vr("Ts"), spec.vr("method")), (Some(0), Some(1)), "{k}");
            for (n, o) in names.iter().zip(offs) {
                assert_eq!(spec.vars[base + o].name, *n, "{k}: offset {o}");
            }
        }
    }

    /// `do_step` only advances the state; the outputs at `t + Ts` are those of `evaluate` with the
    /// new state and the inputs present then. Through an `Instance` (as through the FMI layer, which
    /// steps and reads through one) a `get` after `do_step` therefore gives exactly the output of an
    /// independent block that is stepped and then evaluated explicitly: with the held inputs right after
    /// the step, and with the new inputs after they are set.
    #[test]
    fn instance_outputs_after_do_step_equal_an_explicit_evaluate() {
        use crate::lti::Method;
        use torsion_core::Instance;
        let h = 1e-3;
        for k in ["IP", "MIP", "MIPD", "PI2DoF", "PID2DoF"] {
            for m in Method::ALL {
                let mut params = vec![("method", m.code() as f64), ("u_max", 0.3), ("u_min", -0.3), ("r", 1.0)];
                if k == "MIPD" {
                    params.push(("Kd", -0.01));
                }
                if k == "PID2DoF" {
                    params.extend([("Kd", 0.02), ("wd", 0.5)]);
                }
                let mut inst = Instance::new("c", create(k, &Args::new()).unwrap());
                inst.set("y", 0.0).unwrap();
                crate::control::testutil::set_all(&mut inst, &params);
                inst.initialize(0.0).unwrap();
                let mut b = create(k, &Args::new()).unwrap();
                let mut v = inst.values().to_vec();
                b.configure(&v).unwrap();
                b.initialize(0.0, &mut v).unwrap();
                let spec = b.spec().clone();
                let outs = ["u", "u_unsat", "at_limit", "i_term"].map(|n| spec.vr(n).unwrap() as usize);
                let y = spec.vr("y").unwrap() as usize;
                let mut moved = 0;
                for n in 0..400 {
                    let t = n as f64 * h;
                    inst.do_step(t, h).unwrap();
                    b.do_step(t, h, &mut v).unwrap();
                    b.evaluate(t + h, &mut v).unwrap();
                    for &o in &outs {
                        let held = inst.get(&spec.vars[o].name).unwrap();
                        assert_eq!(held.to_bits(), v[o].to_bits(), "{k} {m:?} step {n}: held inputs");
                    }
                    let yn = 2.0 * (1.0 - (-(t + h) / 0.05).exp()) + 0.1 * (40.0 * t).sin();
                    inst.set("y", yn).unwrap();
                    v[y] = yn;
                    b.evaluate(t + h, &mut v).unwrap();
                    for (i, &o) in outs.iter().enumerate() {
                        let got = inst.get(&spec.vars[o].name).unwrap();
                        assert_eq!(got.to_bits(), v[o].to_bits(), "{k} {m:?} step {n}: {}", spec.vars[o].name);
                        moved += usize::from(i == 0 && n > 0 && got != 0.0);
                    }
                }
                assert!(moved > 300, "{k} {m:?}: the output moves ({moved} non-zero samples)");
            }
        }
    }
}
