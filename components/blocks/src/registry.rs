//! Block kinds by name: `create("TwoMass", &args)`.
//!
//! *Structural arguments* ([`Args`]) are the few construction-time data that
//! shape the variable table or cannot be scalars: the number of masses of a
//! chain, the points of a table source. Everything else is a parameter,
//! set by name on the [`Instance`] after construction.

use std::collections::BTreeMap;
use std::sync::LazyLock;
use thiserror::Error;
use torsion_core::{Block, BlockError, Error as CoreError, Instance};

/// A structural (construction-time) argument; in JSON a number, an array of
/// `[x, y]` points, or a string.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum Arg {
    /// A number, e.g. the `n` of a chain.
    Num(f64),
    /// Points `(x, y)`, e.g. a time table.
    Table(Vec<(f64, f64)>),
    /// Text, e.g. a file path.
    Text(String),
}

/// Structural arguments by name.
pub type Args = BTreeMap<String, Arg>;

/// One registered block kind.
pub struct KindInfo {
    /// Kind name, e.g. `TwoMass`.
    pub kind: &'static str,
    /// One line: what the block is.
    pub summary: &'static str,
    /// Structural arguments it accepts: (name, description).
    pub structural: &'static [(&'static str, &'static str)],
    /// Constructor from structural arguments.
    pub make: fn(&Args) -> Result<Box<dyn Block>, BlockError>,
}

/// Errors of block construction.
#[derive(Debug, Error)]
pub enum BuildError {
    /// No kind of that name is registered.
    #[error("unknown block kind '{kind}'; known kinds: {known}")]
    UnknownKind {
        /// The name given.
        kind: String,
        /// Comma-separated registered kinds.
        known: String,
    },
    /// A structural argument the kind does not accept.
    #[error("block kind '{kind}': unknown structural argument '{arg}'; accepted: {accepted}")]
    UnknownArg {
        /// The kind.
        kind: String,
        /// The argument name given.
        arg: String,
        /// Comma-separated accepted argument names.
        accepted: String,
    },
    /// The kind's constructor refused the arguments.
    #[error("block kind '{kind}': {source}")]
    Block {
        /// The kind.
        kind: String,
        /// The constructor's error.
        source: BlockError,
    },
    /// Setting a parameter of the new instance failed.
    #[error(transparent)]
    Instance(#[from] CoreError),
}

/// Collects the kinds of every module.
pub struct Registry {
    kinds: Vec<KindInfo>,
}

impl Registry {
    /// Add a kind (its name must not be registered yet).
    pub fn add(&mut self, info: KindInfo) {
        debug_assert!(self.kinds.iter().all(|k| k.kind != info.kind), "duplicate kind {}", info.kind);
        self.kinds.push(info);
    }
}

/// The kinds one module's `register` adds, in its order.
#[cfg(test)]
pub(crate) fn kinds_of(register: fn(&mut Registry)) -> Vec<&'static str> {
    let mut r = Registry { kinds: Vec::new() };
    register(&mut r);
    r.kinds.iter().map(|k| k.kind).collect()
}

static REGISTRY: LazyLock<Vec<KindInfo>> = LazyLock::new(|| {
    let mut r = Registry { kinds: Vec::new() };
    crate::mech::register(&mut r);
    crate::plant::register(&mut r);
    crate::signal::register(&mut r);
    crate::control::register(&mut r);
    r.kinds
});

/// All registered kinds, in registration order.
pub fn kinds() -> &'static [KindInfo] {
    &REGISTRY
}

/// Construct a block of `kind` with structural arguments `args`.
pub fn create(kind: &str, args: &Args) -> Result<Box<dyn Block>, BuildError> {
    let info = kinds().iter().find(|k| k.kind == kind).ok_or_else(|| BuildError::UnknownKind {
        kind: kind.to_string(),
        known: kinds().iter().map(|k| k.kind).collect::<Vec<_>>().join(", "),
    })?;
    if let Some(arg) = args.keys().find(|a| !info.structural.iter().any(|(n, _)| n == a)) {
        return Err(BuildError::UnknownArg {
            kind: kind.to_string(),
            arg: arg.clone(),
            accepted: info.structural.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "),
        });
    }
    (info.make)(args).map_err(|source| BuildError::Block { kind: kind.to_string(), source })
}

/// Construct and wrap into a named [`Instance`], then set parameters by name.
pub fn instantiate(name: &str, kind: &str, args: &Args, params: &[(&str, f64)]) -> Result<Instance, BuildError> {
    let mut inst = Instance::new(name, create(kind, args)?);
    for (p, x) in params {
        inst.set(p, *x)?;
    }
    Ok(inst)
}

/// Read a numeric structural argument, with a default.
pub fn num_arg(args: &Args, name: &str, default: f64) -> Result<f64, BlockError> {
    match args.get(name) {
        None => Ok(default),
        Some(Arg::Num(x)) => Ok(*x),
        Some(other) => Err(BlockError::Other(format!("structural argument '{name}' must be a number, got {other:?}"))),
    }
}

#[cfg(test)]
mod value_ref_tests {
    use super::*;
    use crate::control::engine::slot;
    use crate::control::{Ipd, Pid2Dof};
    use crate::plant::TwoMass;
    use crate::signal::{Chirp, Constant, Encoder, Gain, Noise, Prbs, Quantizer, Ramp, Saturation, Sine, Step, Table};

    fn args(kind: &str) -> Args {
        let mut a = Args::new();
        if kind == "Table" {
            a.insert("table".into(), Arg::Table(vec![(0.0, 0.0), (1.0, 1.0)]));
        }
        a
    }

    #[test]
    fn value_ref_constants_index_the_variables_they_are_named_for_in_every_kind() {
        let kinds: [(&str, &[(usize, &str)]); 18] = [
            ("TwoMass", TwoMass::VALUE_REFS),
            ("IP", Ipd::VALUE_REFS),
            ("MIP", Ipd::VALUE_REFS),
            ("MIPD", Ipd::VALUE_REFS),
            ("PI2DoF", Pid2Dof::VALUE_REFS),
            ("PID2DoF", Pid2Dof::VALUE_REFS),
            ("Saturation", Saturation::VALUE_REFS),
            ("Constant", Constant::VALUE_REFS),
            ("Step", Step::VALUE_REFS),
            ("Ramp", Ramp::VALUE_REFS),
            ("Sine", Sine::VALUE_REFS),
            ("Encoder", Encoder::VALUE_REFS),
            ("Quantizer", Quantizer::VALUE_REFS),
            ("Table", Table::VALUE_REFS),
            ("Prbs", Prbs::VALUE_REFS),
            ("Chirp", Chirp::VALUE_REFS),
            ("Noise", Noise::VALUE_REFS),
            ("Gain", Gain::VALUE_REFS),
        ];
        for (kind, refs) in kinds {
            let block = create(kind, &args(kind)).unwrap_or_else(|e| panic!("{kind}: {e}"));
            let spec = block.spec();
            for &(vr, name) in refs {
                match spec.vars.get(vr) {
                    Some(v) => assert_eq!(v.name, name, "{kind}: value reference {vr}"),
                    // a constant past the table belongs to a variable this kind lacks (e.g. Td of IP)
                    None => assert_eq!(spec.vr(name), None, "{kind}: {name} has no value reference {vr}"),
                }
            }
            for v in &spec.vars {
                assert!(refs.iter().any(|&(_, n)| n == v.name), "{kind}: no constant for {}", v.name);
            }
        }
        // The shared controller rows, at their offsets from u_min in every controller kind.
        for (kind, u_min) in [("IP", Ipd::U_MIN), ("MIP", Ipd::U_MIN), ("MIPD", Ipd::U_MIN), ("PI2DoF", Pid2Dof::U_MIN)]
        {
            let block = create(kind, &Args::new()).unwrap();
            for &(off, name) in slot::VALUE_REFS {
                assert_eq!(block.spec().vars[u_min + off].name, name, "{kind}: u_min + {off}");
            }
        }
    }
}
