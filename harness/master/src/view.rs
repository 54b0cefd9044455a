//! Variable paths, resolved variable ids, and the read-only / mutable views of
//! a system given to observers and manipulators.

use crate::error::Error;
use crate::state::{non_finite, At, Core, Seen};
use torsion_core::{Causality, Instance, ValueRef, VarType};

/// A variable resolved to indices: instance index and value reference.
/// Obtained from [`SystemView::resolve`]; reading it is one indexed load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct VarId {
    pub(crate) inst: u32,
    pub(crate) vr: u32,
}

impl VarId {
    /// Index of the instance in insertion order.
    pub fn instance_index(&self) -> usize {
        self.inst as usize
    }
    /// Value reference of the variable in its instance.
    pub fn vr(&self) -> ValueRef {
        self.vr
    }
}

/// Split `instance.variable` at the first dot (instance names contain no dot).
pub fn split_path(path: &str) -> Result<(&str, &str), Error> {
    match path.split_once('.') {
        Some((i, v)) if !i.is_empty() && !v.is_empty() => Ok((i, v)),
        _ => Err(Error::BadPath { path: path.to_string() }),
    }
}

pub(crate) fn known_names(insts: &[Instance]) -> String {
    if insts.is_empty() {
        return "(none)".into();
    }
    insts.iter().map(|i| i.name()).collect::<Vec<_>>().join(", ")
}

/// The instances' indices by name, built once per builder and system, so that resolving a
/// path costs O(1) in the number of instances (a linear search per connection and recorded
/// path made a system of n instances cost O(n²) to build).
#[derive(Debug, Clone, Default)]
pub(crate) struct Names(std::collections::HashMap<String, u32>);

impl Names {
    /// Index of the instance called `name`.
    pub fn get(&self, name: &str) -> Option<usize> {
        self.0.get(name).map(|&i| i as usize)
    }
    /// Record that instance `i` is called `name`.
    pub fn insert(&mut self, name: &str, i: usize) {
        self.0.insert(name.to_string(), i as u32);
    }
}

pub(crate) fn find_instance(insts: &[Instance], names: &Names, name: &str) -> Result<usize, Error> {
    names.get(name).ok_or_else(|| Error::UnknownInstance { name: name.to_string(), known: known_names(insts) })
}

pub(crate) fn resolve_in(insts: &[Instance], names: &Names, inst: &str, var: &str) -> Result<VarId, Error> {
    let i = find_instance(insts, names, inst)?;
    let spec = insts[i].spec();
    let vr = spec.vr(var).ok_or_else(|| match spec.array_range(var) {
        Some((array, range)) => Error::NoElement {
            instance: inst.to_string(),
            kind: spec.kind.to_string(),
            name: var.to_string(),
            range: format!("'{array}' has {range}"),
        },
        None => Error::UnknownVariable {
            instance: inst.to_string(),
            kind: spec.kind.to_string(),
            name: var.to_string(),
            known: spec.names(),
        },
    })?;
    Ok(VarId { inst: i as u32, vr })
}

pub(crate) fn path_of(insts: &[Instance], id: VarId) -> String {
    let inst = &insts[id.inst as usize];
    format!("{}.{}", inst.name(), inst.spec().vars[id.vr as usize].name)
}

/// Read-only view of a system at a communication point, for observers.
#[derive(Clone, Copy)]
pub struct SystemView<'a> {
    pub(crate) core: &'a Core,
}

impl<'a> SystemView<'a> {
    /// Current communication point `t_k = t0 + k·h`.
    pub fn time(&self) -> f64 {
        self.core.time_at(self.core.k)
    }
    /// Current base step count `k`.
    pub fn step_count(&self) -> u64 {
        self.core.k
    }
    /// Base step `h`.
    pub fn base_step(&self) -> f64 {
        self.core.h
    }
    /// Start time `t0`.
    pub fn start_time(&self) -> f64 {
        self.core.t0
    }
    /// `t0 + k·h` for any `k`.
    pub fn time_at(&self, k: u64) -> f64 {
        self.core.time_at(k)
    }
    /// Resolve `instance.variable` (any causality) once; read it with [`SystemView::value`].
    pub fn resolve(&self, path: &str) -> Result<VarId, Error> {
        let (i, v) = split_path(path)?;
        resolve_in(&self.core.insts, &self.core.names, i, v)
    }
    /// Value of a resolved variable (integers and booleans as `f64`).
    #[inline]
    pub fn value(&self, id: VarId) -> f64 {
        self.core.insts[id.inst as usize].values()[id.vr as usize]
    }
    /// Value of a resolved variable, or [`Error::NonFinite`] if it is NaN or
    /// infinite (as a connection would refuse it: instance, variable, value,
    /// and the call that made it). The recorders read through this.
    #[inline]
    pub fn checked(&self, id: VarId) -> Result<f64, Error> {
        let x = self.value(id);
        if x.is_finite() {
            return Ok(x);
        }
        let at = At { k: self.core.k, t0: self.core.t0, h: self.core.h };
        Err(non_finite(&self.core.insts, &self.core.info, (id.inst, id.vr, x), at, Seen::Leaving))
    }
    /// Value of `instance.variable` (slow path: resolves the name).
    pub fn get(&self, path: &str) -> Result<f64, Error> {
        Ok(self.value(self.resolve(path)?))
    }
    /// The `instance.variable` path of a resolved id.
    pub fn path(&self, id: VarId) -> String {
        path_of(&self.core.insts, id)
    }
    /// An instance by name.
    pub fn instance(&self, name: &str) -> Option<&'a Instance> {
        let core: &'a Core = self.core;
        core.names.get(name).map(|i| &core.insts[i])
    }
    /// All instances in insertion order.
    pub fn instances(&self) -> &'a [Instance] {
        &self.core.insts
    }
}

/// Mutable view for manipulators: checked sets through the [`Instance`] API.
pub struct SystemMut<'a> {
    pub(crate) core: &'a mut Core,
}

impl SystemMut<'_> {
    /// Read-only view of the same system.
    pub fn view(&self) -> SystemView<'_> {
        SystemView { core: self.core }
    }
    /// Value of a resolved variable.
    pub fn value(&self, id: VarId) -> f64 {
        self.view().value(id)
    }
    /// Resolve `instance.variable`.
    pub fn resolve(&self, path: &str) -> Result<VarId, Error> {
        self.view().resolve(path)
    }
    /// Set a parameter (tunable while stepping) or an unconnected input, with
    /// the instance's checks (causality, phase, type, range; a tunable
    /// parameter triggers the block's `configure`).
    pub fn set(&mut self, id: VarId, value: f64) -> Result<(), Error> {
        self.core.set_checked(id, value)
    }
    /// [`SystemMut::set`] by path.
    pub fn set_path(&mut self, path: &str, value: f64) -> Result<(), Error> {
        let id = self.resolve(path)?;
        self.set(id, value)
    }
}

impl Core {
    pub(crate) fn set_checked(&mut self, id: VarId, value: f64) -> Result<(), Error> {
        let (i, vr) = (id.inst as usize, id.vr as usize);
        let inst = self.insts.get(i).ok_or_else(|| Error::Other(format!("variable id {id:?} out of range")))?;
        let var = inst.spec().vars.get(vr).ok_or_else(|| Error::Other(format!("variable id {id:?} out of range")))?;
        if var.causality == Causality::Input {
            if let Some(c) = self.driver[i][vr] {
                let c = self.conns[c as usize];
                return Err(Error::ConnectedInput {
                    input: path_of(&self.insts, id),
                    from: path_of(&self.insts, VarId { inst: c.src, vr: c.src_vr }),
                });
            }
        }
        let ty = var.ty;
        let inst = &mut self.insts[i];
        match ty {
            VarType::Real => inst.set_real(&[id.vr], &[value])?,
            _ => {
                let name = inst.spec().vars[vr].name.clone();
                inst.set(&name, value)?
            }
        }
        Ok(())
    }
}
