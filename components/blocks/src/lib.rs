//! # torsion-blocks — the block library
//!
//! Every block implements [`torsion_core::Block`]; one file per block, whose
//! module documentation carries the equations, units, sign conventions and the
//! integration or discretization method. The [`registry`] maps a kind name
//! (`"TwoMass"`, `"Encoder"`, ...) to a constructor, for the master, the rhai
//! API and the FMI export.
//!
//! Sign convention for all mechanical blocks: angles and speeds are positive in
//! one common direction of rotation; a torque input is positive when it
//! accelerates its body in that direction. Quantities of geared drivetrains are
//! referred to the motor side (see [`plant::bench`]).
//!
//! - [`mech`]: rigid inertia, shaft, gear backlash, friction (co-simulation building blocks);
//! - [`plant`]: monolithic linear plants (two-mass, N-mass chain), ZOH discretization, the 000 test bench;
//! - [`signal`]: encoder, quantizer, saturation, sources;
//! - [`control`]: the papers' sampled controllers.
#![forbid(unsafe_code)]

/// The value-reference constants of a block kind and the names of their variables, from one declaration:
/// `value_refs! { JM = 0 => "Jm", ... }` gives `pub const JM: usize = 0;` for every entry (attributes and
/// doc comments carried over) and `VALUE_REFS`, every `(value reference, variable name)` pair, which the
/// registry's tests check against the kind's variable table.
macro_rules! value_refs {
    ($($(#[$m:meta])* $c:ident = $vr:literal => $name:literal),* $(,)?) => {
        $($(#[$m])* pub const $c: usize = $vr;)*
        /// Every value-reference constant with the name of the variable it indexes.
        pub const VALUE_REFS: &'static [(usize, &'static str)] = &[$(($vr, $name)),*];
    };
}

pub mod control;
pub mod lti;
pub mod mech;
pub mod plant;
pub mod registry;
pub mod signal;

pub use registry::{create, instantiate, kinds, Arg, Args, BuildError, KindInfo};
