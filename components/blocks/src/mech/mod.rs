//! Mechanical co-simulation building blocks: rigid [`inertia`], linear [`shaft`], gear [`backlash`]
//! and [`friction`] (viscous, Coulomb, Stribeck; Karnopp stick–slip or tanh-regularized).
//!
//! They are wired by a fixed-step master: at each communication point `t` outputs are copied to
//! inputs and the direct-feedthrough outputs are evaluated in dependency order (inertias are
//! state-only, so `Inertia → Shaft/Backlash → Friction → Inertia` has no algebraic loop), then every
//! block is stepped over `[t, t + h]` with its inputs held. A single `Inertia` is exact for held
//! torques; a composed chain is first order because the coupling torques are held (see the
//! accuracy and stability section of [`inertia`]). Equations, ports and limits: `docs/blocks/mech.md`.
//!
//! Kinds: `Inertia`, `Shaft`, `Backlash`, `Friction` (no structural arguments).

pub mod backlash;
pub mod friction;
pub mod inertia;
pub mod shaft;

pub use backlash::Backlash;
pub use friction::{Friction, FrictionModel};
pub use inertia::Inertia;
pub use shaft::Shaft;

use crate::registry::{KindInfo, Registry};

/// Register the kinds of this module.
pub fn register(r: &mut Registry) {
    r.add(KindInfo {
        kind: "Inertia",
        summary: "rigid body J dw/dt = tau1 + tau2 + tau3 - b w, exact for held torques",
        structural: &[],
        make: |_| Ok(Box::new(Inertia::new())),
    });
    r.add(KindInfo {
        kind: "Shaft",
        summary: "linear torsional spring-damper between sides a and b",
        structural: &[],
        make: |_| Ok(Box::new(Shaft::new())),
    });
    r.add(KindInfo {
        kind: "Backlash",
        summary: "gear mesh with backlash half-gap alpha and a non-adhesive spring-damper contact",
        structural: &[],
        make: |_| Ok(Box::new(Backlash::new())),
    });
    r.add(KindInfo {
        kind: "Friction",
        summary: "viscous + Coulomb + Stribeck friction, Karnopp stick-slip or tanh-regularized",
        structural: &[],
        make: |_| Ok(Box::new(Friction::new())),
    });
}

#[cfg(test)]
mod tests {
    use crate::registry::{create, instantiate, Args};

    #[test]
    fn kinds_are_registered_and_build() {
        for kind in ["Inertia", "Shaft", "Backlash", "Friction"] {
            let b = create(kind, &Args::new()).unwrap();
            assert_eq!(b.spec().kind, kind);
            assert_eq!(b.spec().validate(), Ok(()));
        }
        let mut i = instantiate("m", "Inertia", &Args::new(), &[("J", 2.0), ("w0", 1.0)]).unwrap();
        i.set("tau1", 4.0).unwrap();
        i.initialize(0.0).unwrap();
        i.step(1.0).unwrap();
        assert_eq!((i.get("phi").unwrap(), i.get("w").unwrap()), (2.0, 3.0));
    }
}
