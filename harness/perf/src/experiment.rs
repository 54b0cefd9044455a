//! Benchmark workloads that are not the papers' experiments (those are
//! [`torsion_experiments::workloads`]): the chain of `N` inertias, and a streaming recorder of a
//! description's columns.
//!
//! # Chain ([`inertia_chain`])
//! `n` inertias (J = 1e-3 kg·m²) joined by `n − 1` shafts (Ks = 1 N·m/rad, b = 1e-3 N·m·s/rad),
//! a constant 0.1 N·m on the first: `2n − 1` blocks, every one at rate 1.

use crate::error::Error;
use std::io::Write;
use torsion_blocks::{instantiate, Args};
use torsion_master::{StreamRecorder, SystemBuilder, SystemDesc};

/// A streaming CSV recorder of `d`'s recorded columns at every base step into `w`.
pub fn stream_recorder<W: Write>(d: &SystemDesc, w: W) -> StreamRecorder<W> {
    d.recording.vars.iter().fold(StreamRecorder::new(w), |r, v| r.record(&v.path, &v.alias))
}

/// A chain of `n ≥ 1` inertias joined by shafts (module docs), not yet built.
pub fn inertia_chain(n: usize) -> Result<SystemBuilder, Error> {
    if n == 0 {
        return Err(Error::BadChain { n });
    }
    let a = Args::new();
    let mut b = SystemBuilder::new();
    b.add(instantiate("drive", "Constant", &a, &[("value", 0.1)])?)?;
    for i in 0..n {
        b.add(instantiate(&format!("m{i}"), "Inertia", &a, &[("J", 1e-3)])?)?;
    }
    b.connect("drive.y", "m0.tau1")?;
    for i in 0..n.saturating_sub(1) {
        let s = format!("s{i}");
        b.add(instantiate(&s, "Shaft", &a, &[("Ks", 1.0), ("b", 1e-3)])?)?;
        let (l, r) = (format!("m{i}"), format!("m{}", i + 1));
        b.connect(&format!("{l}.phi"), &format!("{s}.phi_a"))?;
        b.connect(&format!("{l}.w"), &format!("{s}.w_a"))?;
        b.connect(&format!("{r}.phi"), &format!("{s}.phi_b"))?;
        b.connect(&format!("{r}.w"), &format!("{s}.w_b"))?;
        b.connect(&format!("{s}.tau_a"), &format!("{l}.tau2"))?;
        b.connect(&format!("{s}.tau_b"), &format!("{r}.tau3"))?;
    }
    Ok(b)
}
