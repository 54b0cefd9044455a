//! [`SystemBuilder`]: instances, rates, connections and roles, checked and
//! resolved to indices; [`SystemBuilder::build`] initializes and schedules.

use crate::error::Error;
use crate::manipulate::Manipulator;
use crate::observe::{Handle, Observer};
use crate::schedule::{gauss_seidel, gcd, Conn, Schedule};
use crate::system::{Core, Coupling, InstInfo, JConn, System};
use crate::view::{path_of, resolve_in, split_path, Names, VarId};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use torsion_core::{BlockError, Causality, Instance, Phase, VarType};

static NEXT_ID: AtomicU64 = AtomicU64::new(1);

/// Collects instances, rates, connections, observers and manipulators.
///
/// ```text
/// let mut b = SystemBuilder::new();
/// b.add(motor)?.add(shaft)?.add(ctrl)?;
/// b.connect("ctrl.tau", "motor.tau")?.connect("motor.w", "ctrl.w")?;
/// b.rate("ctrl", 10)?;            // optional for sampled blocks: derived from sample_time()
/// let rec = b.observe(Recorder::new().record("motor.w", "w"));
/// let mut sys = b.build(1e-4, 0.0)?;
/// sys.run_until(1.0)?;
/// ```
pub struct SystemBuilder {
    id: u64,
    insts: Vec<Instance>,
    /// The instances' indices by name.
    names: Names,
    rates: Vec<Option<u32>>,
    strict: Vec<bool>,
    conns: Vec<Conn>,
    /// Index in `conns` of the connection into `(instance, input)`.
    driven: HashMap<(u32, u32), usize>,
    coupling: Coupling,
    observers: Vec<Option<Box<dyn Observer>>>,
    manipulators: Vec<Option<Box<dyn Manipulator>>>,
}

impl Default for SystemBuilder {
    fn default() -> Self {
        Self::new()
    }
}

impl SystemBuilder {
    /// An empty builder: no instances, Gauss–Seidel coupling.
    pub fn new() -> Self {
        SystemBuilder {
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            insts: Vec::new(),
            names: Names::default(),
            rates: Vec::new(),
            strict: Vec::new(),
            conns: Vec::new(),
            driven: HashMap::new(),
            coupling: Coupling::GaussSeidel,
            observers: Vec::new(),
            manipulators: Vec::new(),
        }
    }

    /// Add a freshly instantiated instance (names must be unique, non-empty, without `.`).
    pub fn add(&mut self, inst: Instance) -> Result<&mut Self, Error> {
        let name = inst.name();
        let bad = |why| Err(Error::BadInstanceName { name: name.to_string(), why });
        if name.is_empty() {
            return bad("it is empty");
        }
        if name.contains('.') {
            return bad("it contains '.', which separates instance and variable in paths");
        }
        if name.chars().any(char::is_whitespace) {
            return bad("it contains whitespace");
        }
        if self.names.get(name).is_some() {
            return Err(Error::DuplicateInstance { name: name.to_string() });
        }
        if inst.phase() != Phase::Instantiated {
            return Err(Error::NotInstantiated { name: name.to_string(), phase: inst.phase() });
        }
        self.names.insert(name, self.insts.len());
        self.insts.push(inst);
        self.rates.push(None);
        self.strict.push(false);
        Ok(self)
    }

    /// Make it an error when `instance` ends the simulation (a
    /// [`torsion_core::BlockError::Terminated`] of its `do_step`, e.g. an FMU's
    /// `terminateSimulation`). Default: the run ends there cleanly ([`crate::RunResult::ended`]).
    pub fn strict(&mut self, instance: &str, strict: bool) -> Result<&mut Self, Error> {
        let i = crate::view::find_instance(&self.insts, &self.names, instance)?;
        self.strict[i] = strict;
        Ok(self)
    }

    /// Step `instance` every `multiple` base steps with `h = multiple·base_step`
    /// (default 1). For a sampled block the rate is derived from its sample time
    /// when not given; when given it must match (`multiple·base == Ts` within 1e-9 relative).
    pub fn rate(&mut self, instance: &str, multiple: u32) -> Result<&mut Self, Error> {
        let i = crate::view::find_instance(&self.insts, &self.names, instance)?;
        if multiple == 0 {
            return Err(Error::BadRate { instance: instance.to_string(), multiple });
        }
        self.rates[i] = Some(multiple);
        Ok(self)
    }

    /// Coupling mode (default [`Coupling::GaussSeidel`]).
    pub fn coupling(&mut self, c: Coupling) -> &mut Self {
        self.coupling = c;
        self
    }

    /// Connect output `src` to input `dst`, both `instance.variable`.
    pub fn connect(&mut self, src: &str, dst: &str) -> Result<&mut Self, Error> {
        self.connect_vars(split_path(src)?, split_path(dst)?)
    }

    /// Connect `(instance, output)` to `(instance, input)`.
    ///
    /// Types must be equal, except that an Integer output may drive a Real input.
    pub fn connect_vars(&mut self, src: (&str, &str), dst: (&str, &str)) -> Result<&mut Self, Error> {
        let s = resolve_in(&self.insts, &self.names, src.0, src.1)?;
        let d = resolve_in(&self.insts, &self.names, dst.0, dst.1)?;
        let sv = &self.insts[s.inst as usize].spec().vars[s.vr as usize];
        let dv = &self.insts[d.inst as usize].spec().vars[d.vr as usize];
        let sp = path_of(&self.insts, s);
        let dp = path_of(&self.insts, d);
        if sv.causality != Causality::Output {
            return Err(Error::NotAnOutput { path: sp, causality: sv.causality });
        }
        if dv.causality != Causality::Input {
            return Err(Error::NotAnInput { path: dp, causality: dv.causality });
        }
        if !(sv.ty == dv.ty || (sv.ty == VarType::Integer && dv.ty == VarType::Real)) {
            return Err(Error::TypeMismatch { src: sp, src_ty: sv.ty, dst: dp, dst_ty: dv.ty });
        }
        if let Some(&c) = self.driven.get(&(d.inst, d.vr)) {
            let c = self.conns[c];
            return Err(Error::DrivenTwice {
                input: dp,
                first: path_of(&self.insts, VarId { inst: c.src, vr: c.src_vr }),
                second: sp,
            });
        }
        self.driven.insert((d.inst, d.vr), self.conns.len());
        self.conns.push(Conn { src: s.inst, src_vr: s.vr, dst: d.inst, dst_vr: d.vr });
        Ok(self)
    }

    /// Set a parameter or input of an added instance before building (checked).
    pub fn set(&mut self, path: &str, value: f64) -> Result<&mut Self, Error> {
        let (i, v) = split_path(path)?;
        let idx = crate::view::find_instance(&self.insts, &self.names, i)?;
        self.insts[idx].set(v, value)?;
        Ok(self)
    }

    /// Resolve `instance.variable` among the added instances.
    pub(crate) fn resolve(&self, instance: &str, var: &str) -> Result<VarId, Error> {
        resolve_in(&self.insts, &self.names, instance, var)
    }

    /// An added instance by name.
    pub fn instance(&self, name: &str) -> Option<&Instance> {
        self.names.get(name).map(|i| &self.insts[i])
    }
    /// An added instance by name, mutably (to set parameters before building).
    pub fn instance_mut(&mut self, name: &str) -> Option<&mut Instance> {
        self.names.get(name).map(|i| &mut self.insts[i])
    }

    /// Add an observer; it is attached at build and observes `t0`.
    pub fn observe<T: Observer>(&mut self, obs: T) -> Handle<T> {
        self.observers.push(Some(Box::new(obs)));
        Handle::new(self.observers.len() - 1, self.id)
    }

    /// Add a manipulator; it is attached at build (and, for Gauss–Seidel, runs before the point at `t0`).
    pub fn manipulate<T: Manipulator>(&mut self, m: T) -> Handle<T> {
        self.manipulators.push(Some(Box::new(m)));
        Handle::new(self.manipulators.len() - 1, self.id)
    }

    /// Check, initialize every instance at `t0` (enter + exit initialization,
    /// with start values on inputs), resolve rates, schedule, and run the
    /// initial communication point at `t0`.
    pub fn build(self, base_step: f64, t0: f64) -> Result<System, Error> {
        let h = base_step;
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::BadBaseStep { h });
        }
        if !t0.is_finite() {
            return Err(Error::BadStartTime { t0 });
        }
        let SystemBuilder { id, mut insts, names, rates, strict, conns, coupling, observers, manipulators, .. } = self;

        let mut driver: Vec<Vec<Option<u32>>> = insts.iter().map(|i| vec![None; i.spec().vars.len()]).collect();
        for (c, x) in conns.iter().enumerate() {
            driver[x.dst as usize][x.dst_vr as usize] = Some(c as u32);
        }
        let mut unconnected = Vec::new();
        for (i, inst) in insts.iter().enumerate() {
            for (vr, v) in inst.spec().vars.iter().enumerate() {
                if v.causality == Causality::Input && !v.has_start && driver[i][vr].is_none() {
                    unconnected.push(format!("{}.{}", inst.name(), v.name));
                }
            }
        }
        if !unconnected.is_empty() {
            return Err(Error::Unconnected { inputs: unconnected });
        }

        let sched = match coupling {
            Coupling::GaussSeidel => gauss_seidel(&insts, &conns)?,
            Coupling::Jacobi => Schedule { events: vec![], copies: vec![], late: vec![] },
        };

        for inst in &mut insts {
            inst.enter_initialization(t0)?;
            inst.exit_initialization().map_err(|e| init_error(inst, e))?;
        }

        let mut info = Vec::with_capacity(insts.len());
        let mut outs = Vec::new();
        for (i, inst) in insts.iter().enumerate() {
            let rate = resolve_rate(inst, rates[i], h)?;
            let start = outs.len() as u32;
            for (vr, v) in inst.spec().vars.iter().enumerate() {
                if matches!(v.causality, Causality::Output | Causality::Local) {
                    outs.push(vr as u32);
                }
            }
            let ft = inst.spec().has_feedthrough();
            info.push(InstInfo { rate, ft, outs: (start, outs.len() as u32), strict: strict[i] });
        }
        let n_held = outs.len();
        let slow = (0..insts.len() as u32).filter(|&i| info[i as usize].rate > 1).collect();
        let jconns = match coupling {
            Coupling::Jacobi => {
                let mut v: Vec<JConn> = conns
                    .iter()
                    .map(|&c| {
                        let (a, b) = (info[c.src as usize].rate as u64, info[c.dst as usize].rate as u64);
                        JConn { c, period: a / gcd(a, b) * b }
                    })
                    .collect();
                v.sort_by_key(|j| (j.c.dst, j.c.dst_vr));
                v
            }
            Coupling::GaussSeidel => Vec::new(),
        };
        let gs_ops = sched.ops(&info.iter().map(|f| f.rate).collect::<Vec<_>>());
        let n_posted = insts.len();
        let core = Core {
            insts,
            names,
            info,
            outs,
            held: vec![0.0; n_held],
            pending: vec![0.0; n_held],
            slow,
            conns,
            driver,
            gs_ops,
            jconns,
            coupling,
            h,
            t0,
            k: 0,
            end: None,
            posted: Vec::with_capacity(n_posted),
        };
        let mut sys = System { core, observers, manipulators, id, failed: None, terminated: false, ended: None };
        sys.start()?;
        Ok(sys)
    }
}

/// A non-finite output at initialization becomes [`Error::NonFinite`].
fn init_error(inst: &Instance, e: torsion_core::Error) -> Error {
    match e {
        torsion_core::Error::Block { source: BlockError::NonFinite { var, value }, time, .. } => Error::NonFinite {
            instance: inst.name().to_string(),
            kind: inst.kind().to_string(),
            var,
            value,
            time,
            step: 0,
            during: "initialization",
        },
        e => e.into(),
    }
}

fn resolve_rate(inst: &Instance, given: Option<u32>, h: f64) -> Result<u32, Error> {
    let name = || inst.name().to_string();
    match (given, inst.sample_time()) {
        (Some(m), Some(ts)) => {
            if ((m as f64) * h - ts).abs() <= 1e-9 * ts.abs() {
                Ok(m)
            } else {
                Err(Error::RateMismatch { instance: name(), multiple: m, base: h, ts })
            }
        }
        (None, Some(ts)) => {
            let q = (ts / h).round();
            if ts.is_finite() && q >= 1.0 && q <= u32::MAX as f64 && (q * h - ts).abs() <= 1e-9 * ts.abs() {
                Ok(q as u32)
            } else {
                Err(Error::SampleTimeNotMultiple { instance: name(), ts, base: h })
            }
        }
        (Some(m), None) => Ok(m),
        (None, None) => Ok(1),
    }
}
