//! Checking a system that holds FMUs without instantiating them: [`instance`] is an
//! [`Instance`] with the FMU's variable table and sample time whose block never calls the FMU
//! (it refuses to initialize), for the checks a description or a script edit makes before
//! anything runs (names, variables, causalities, types, ranges of the values set, connections).
//!
//! The table comes from [`describe`]: the archive's model description read and checked as
//! [`crate::Fmu::open_as`] reads it (bounds, version, the binary of this machine present), without
//! unpacking the archive or loading the binary — so an FMU that is to run isolated
//! ([`crate::isolate`]) is never loaded into the checking process — and kept per file
//! (canonical path, modification time, size; interface) for the next check.
#![forbid(unsafe_code)]

use crate::error::FmuError;
use crate::fmu::{read, CacheKey};
use crate::me::Interface;
use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};
use torsion_core::{Block, BlockError, BlockSpec, Instance};
use torsion_fmi_schema::InterfaceKind;

/// What a check needs of an FMU: its variable table and sample time.
#[derive(Debug)]
pub struct Described {
    /// The variable table, as [`crate::Fmu::spec`] gives it.
    pub spec: BlockSpec,
    /// As [`crate::Fmu::sample_time`].
    pub sample_time: Option<f64>,
}

/// Most files whose description [`describe`] keeps (the oldest half is dropped past it).
pub const MAX_DESCRIBED: usize = 256;

/// The described files, each with the number of its insertion (older: smaller).
type Kept = Mutex<HashMap<CacheKey, (u64, Arc<Described>)>>;

fn described() -> &'static Kept {
    static C: OnceLock<Kept> = OnceLock::new();
    C.get_or_init(Default::default)
}

/// The variable table and sample time of the FMU file `path` for the interface `kind`, read
/// once per file and interface and kept (at most [`MAX_DESCRIBED`]); no lock is held while the
/// archive is read.
pub fn describe(path: impl AsRef<Path>, kind: InterfaceKind) -> Result<Arc<Described>, FmuError> {
    let path = path.as_ref();
    let bad = |e: std::io::Error| FmuError::Read { path: path.to_path_buf(), why: e.to_string() };
    let canon = std::fs::canonicalize(path).map_err(bad)?;
    if canon.is_dir() {
        return Err(FmuError::Read { path: path.to_path_buf(), why: "it is a folder".into() });
    }
    let meta = torsion_core::output::check_regular(&canon).map_err(bad)?;
    let key = (canon.clone(), meta.modified().ok(), meta.len(), kind);
    if let Some((_, d)) = described().lock().unwrap_or_else(|p| p.into_inner()).get(&key) {
        return Ok(d.clone());
    }
    let a = read(&canon, kind)?;
    let sample_time = if a.desc.cs.can_handle_variable_step { None } else { a.desc.step_size };
    let d = Arc::new(Described { spec: a.spec, sample_time });
    let mut c = described().lock().unwrap_or_else(|p| p.into_inner());
    if c.len() >= MAX_DESCRIBED {
        let mut ages: Vec<u64> = c.values().map(|(n, _)| *n).collect();
        ages.sort_unstable();
        let cut = ages[ages.len() / 2];
        c.retain(|_, (n, _)| *n > cut);
    }
    let n = c.values().map(|(n, _)| *n).max().map_or(0, |n| n + 1);
    Ok(c.entry(key).or_insert((n, d)).1.clone())
}

/// An instance named `name` of the FMU file `path` for checking only (module doc): its
/// parameters and inputs can be set (checked against the table), it can be added to a
/// system builder and connected, but it never calls the FMU. The interface is chosen as
/// [`crate::me::instantiate`] chooses it.
pub fn instance(path: impl AsRef<Path>, name: &str, interface: &Interface) -> Result<Instance, FmuError> {
    crate::fmu::check_name(name)?;
    let path = path.as_ref();
    let d = match interface {
        Interface::CoSimulation => describe(path, InterfaceKind::CoSimulation)?,
        Interface::Default => match describe(path, InterfaceKind::CoSimulation) {
            Ok(d) => d,
            Err(FmuError::ModelExchangeOnly { .. }) => describe(path, InterfaceKind::ModelExchange)?,
            Err(e) => return Err(e),
        },
        Interface::ModelExchange(_) => describe(path, InterfaceKind::ModelExchange)?,
    };
    Ok(Instance::new(name, Box::new(Unrun(d))))
}

/// The block of [`instance`]: the table, no FMU behind it.
struct Unrun(Arc<Described>);

impl Unrun {
    fn refuse(&self) -> BlockError {
        BlockError::Other(format!(
            "{}: this instance was made to check a description (torsion_fmu::check) and cannot run",
            self.0.spec.kind
        ))
    }
}

impl Block for Unrun {
    fn spec(&self) -> &BlockSpec {
        &self.0.spec
    }
    fn configure(&mut self, _v: &[f64]) -> Result<(), BlockError> {
        Ok(())
    }
    fn initialize(&mut self, _t0: f64, _v: &mut [f64]) -> Result<(), BlockError> {
        Err(self.refuse())
    }
    fn do_step(&mut self, _t: f64, _h: f64, _v: &mut [f64]) -> Result<(), BlockError> {
        Err(self.refuse())
    }
    fn sample_time(&self) -> Option<f64> {
        self.0.sample_time
    }
    fn state(&mut self, _out: &mut Vec<f64>) -> Result<(), BlockError> {
        Err(self.refuse())
    }
    fn set_state(&mut self, _s: &[f64]) -> Result<(), BlockError> {
        Err(self.refuse())
    }
}
