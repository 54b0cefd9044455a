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
//!   and the continuous-coordinate map used for initialization and bumpless retuning.
//!
//! Documentation with equations, variables, the discretization table and the
//! m-IPD stability result at `Ts = 1 ms`: `docs/blocks/control.md`.

use crate::registry::{KindInfo, Registry};

pub mod engine;
pub mod ipd;
pub mod pid2dof;

pub use engine::{AntiWindup, Limits, Mats};
pub use ipd::{Ipd, IpdGains, IpdKind};
pub use pid2dof::{Pid2Dof, Pid2DofGains, Pid2DofKind};

#[cfg(test)]
pub(crate) mod testutil;

/// Register the kinds of this module.
pub fn register(r: &mut Registry) {
    r.add(KindInfo {
        kind: "IP",
        summary: "IP speed controller u = (Ki/s)(r - y) - Kp y (000 Fig. 2a), sampled, limit + anti-windup",
        structural: &[],
        make: |_| Ok(Box::new(Ipd::new(IpdKind::Ip))),
    });
    r.add(KindInfo {
        kind: "MIP",
        summary: "m-IP speed controller u = [(Ki/s)(r - y) - Kp y]/(Td s + 1) (000 Fig. 2b), sampled",
        structural: &[],
        make: |_| Ok(Box::new(Ipd::new(IpdKind::Mip))),
    });
    r.add(KindInfo {
        kind: "MIPD",
        summary: "m-IPD speed controller u = [(Ki/s)(r - y) - Kp y - Kd s y]/(Td s + 1) (000 Fig. 2c), sampled",
        structural: &[],
        make: |_| Ok(Box::new(Ipd::new(IpdKind::Mipd))),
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
    use crate::registry::{create, kinds, Args};
    use torsion_core::Causality;

    #[test]
    fn all_controller_kinds_are_registered_sampled_with_feedthrough_on_r_and_y() {
        for k in ["IP", "MIP", "MIPD", "PI2DoF", "PID2DoF"] {
            let b = create(k, &Args::new()).unwrap_or_else(|e| panic!("{k}: {e}"));
            let spec = b.spec();
            assert_eq!(spec.kind, k);
            assert_eq!(spec.validate(), Ok(()));
            assert!(!spec.variable_step, "{k} is sampled");
            assert!(kinds().iter().any(|i| i.kind == k));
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
}
