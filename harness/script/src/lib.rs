//! # torsion-script — rhai experiment scripts, metrics and the runner
//!
//! (being built under issue 4; see `docs/scripting.md`)
