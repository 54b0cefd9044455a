//! The host side: a process that opens FMUs with the in-process importer
//! ([`crate::Fmu`], [`crate::FmuBlock`]) and serves the [`Block`] calls of its
//! parent's proxies over the exchange area, one call at a time, until told to
//! exit (or killed). One host serves every isolated instance of a [`super::Group`]
//! (instance `i` of the request word [`w::INST`]); an FMU file opened once is
//! shared by its instances (unpacked and loaded once per host).
#![forbid(unsafe_code)]

use super::link::{self, w};
use super::os::Shared;
use super::{Op, OpenReply, OpenRequest};
use crate::fmu::{Fmu, InstanceOptions};
use crate::me::{Interface, SolverOptions};
use crate::{FmuError, InterfaceKind};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, OnceLock};
use torsion_core::log::{Level, LogRecord, LogSink};
use torsion_core::{Block, BlockError};

static AREA: OnceLock<Shared> = OnceLock::new();
/// The instance whose call runs (its log records are tagged with it).
static SLOT: AtomicU32 = AtomicU32::new(0);

/// Forwards the FMU's log records into the exchange area (the parent hands them
/// to the instance's sink after the call).
struct AreaLog;

impl LogSink for AreaLog {
    fn record(&self, r: LogRecord) {
        if let Some(a) = AREA.get() {
            let level = match r.level {
                Level::Info => 0,
                Level::Warning => 1,
                Level::Error => 2,
            };
            link::push_log(a, SLOT.load(Ordering::Relaxed), level, &r.category, &r.message);
        }
    }
}

fn note_call(function: &'static str) {
    if let Some(a) = AREA.get() {
        link::set_call_name(a, function);
    }
}

/// Status word of an answer (see [`w::STATUS`]).
fn answer(a: &Shared, seq: u32, r: Result<(), BlockError>) {
    let status = match r {
        Ok(()) => link::status::OK,
        Err(BlockError::BadState { expected, got }) => {
            a.word(w::EXPECTED).store(expected as u32, Ordering::Relaxed);
            a.word(w::GOT).store(got as u32, Ordering::Relaxed);
            link::status::BAD_STATE
        }
        Err(BlockError::Terminated { t, reason }) => {
            a.write_f64s(link::T, &[t]);
            link::put_text(a, &reason);
            link::status::TERMINATED
        }
        Err(e) => {
            link::put_text(a, &e.to_string());
            link::status::ERROR
        }
    };
    a.word(w::STATUS).store(status, Ordering::Relaxed);
    link::publish(a, w::RESP, w::RESP_SLEEP, seq);
}

/// One instance: its block (a Co-Simulation [`crate::FmuBlock`] or a Model Exchange
/// [`crate::me::MeBlock`]) and its value vector.
struct Slot {
    block: Box<dyn Block>,
    v: Vec<f64>,
}

/// The file of an opened FMU: path, modification time, size (a file changed since is opened
/// anew), the interface it was opened for.
type FileKey = (PathBuf, Option<std::time::SystemTime>, u64, InterfaceKind);

/// What the host holds: the FMUs it opened and the live instances.
#[derive(Default)]
struct State {
    fmus: HashMap<FileKey, Arc<Fmu>>,
    slots: Vec<Option<Slot>>,
}

impl State {
    /// Open (or reuse) the FMU of the request and instantiate it; the reply is in the
    /// data area. `Err(Ok(text))`: an error; `Err(Err(text))`: the FMU may be instantiated
    /// only once per process and an instance of it is alive here.
    fn open(&mut self, a: &Shared) -> Result<(), Result<String, String>> {
        let req: OpenRequest =
            ciborium::from_reader(&link::bytes(a)[..]).map_err(|e| Ok(format!("bad request: {e}")))?;
        link::set_call_name(a, "opening the FMU");
        let interface = req.interface.interface().map_err(Ok)?;
        // Default: Co-Simulation when the FMU has it, else Model Exchange (crate::me::instantiate).
        let (fmu, solver) = match interface {
            Interface::CoSimulation => (self.fmu(&req, InterfaceKind::CoSimulation), None),
            Interface::Default => match self.fmu(&req, InterfaceKind::CoSimulation) {
                Err(FmuError::ModelExchangeOnly { .. }) => {
                    (self.fmu(&req, InterfaceKind::ModelExchange), Some(SolverOptions::default()))
                }
                r => (r, None),
            },
            Interface::ModelExchange(s) => (self.fmu(&req, InterfaceKind::ModelExchange), Some(s)),
        };
        let fmu = fmu.map_err(|e| Ok(e.to_string()))?;
        let inst = match (fmu.version(), solver.is_some()) {
            (crate::FmiVersion::Fmi2, _) => "fmi2Instantiate",
            (crate::FmiVersion::Fmi3, false) => "fmi3InstantiateCoSimulation",
            (crate::FmiVersion::Fmi3, true) => "fmi3InstantiateModelExchange",
        };
        link::set_call_name(a, inst);
        let opt = InstanceOptions { log: Some(Arc::new(AreaLog)), debug_log: req.debug_log };
        let only_once = |e: FmuError| match e {
            FmuError::OnlyOnce { .. } => Err(e.to_string()),
            e => Ok(e.to_string()),
        };
        let block: Box<dyn Block> = match &solver {
            None => Box::new(fmu.block(&req.name, &opt).map_err(only_once)?),
            Some(s) => Box::new(fmu.me_block(&req.name, &opt, s).map_err(only_once)?),
        };
        let index = self.slots.iter().position(Option::is_none).unwrap_or(self.slots.len());
        let reply = OpenReply {
            index: index as u32,
            spec: block.spec().clone(),
            sample_time: block.sample_time(),
            model: fmu.model_name().to_string(),
            v3: fmu.version() == crate::FmiVersion::Fmi3,
        };
        let mut buf = Vec::new();
        ciborium::into_writer(&reply, &mut buf).map_err(|e| Ok(e.to_string()))?;
        link::put_bytes(a, &buf).map_err(Ok)?;
        let slot = Slot { block, v: fmu.spec().start_values() };
        if index == self.slots.len() {
            self.slots.push(Some(slot));
        } else {
            self.slots[index] = Some(slot);
        }
        Ok(())
    }

    /// The steps of a batch ([`link::entry`]), one after the other, each answered in place
    /// (a host that dies in entry `j` has answered the ones before it; [`w::CUR`] is `j`).
    fn steps(&mut self, a: &Shared) -> Result<(), BlockError> {
        let f = |off: usize| {
            let mut x = [0.0];
            a.read_f64s(off, &mut x);
            x[0]
        };
        let count = f(link::DATA) as usize;
        let (mut off, mut text) = (link::DATA + 8, 0);
        for j in 0..count {
            a.word(w::CUR).store(j as u32, Ordering::Relaxed);
            let mut head = [0.0; link::ENTRY_HEAD];
            a.read_f64s(off, &mut head);
            let (slot, n) = (head[link::entry::SLOT] as usize, head[link::entry::N] as usize);
            let values = off + 8 * link::ENTRY_HEAD;
            let r = match self.slots.get_mut(slot) {
                Some(Some(Slot { block, v })) => {
                    SLOT.store(slot as u32, Ordering::Relaxed);
                    v.resize(n, 0.0);
                    a.read_f64s(values, v);
                    let r = block.do_step(head[link::entry::T], head[link::entry::H], v);
                    a.write_f64s(values, v);
                    r
                }
                _ => Err(BlockError::Other(format!("host: no instance {slot} for a step"))),
            };
            link::set_call_name(a, "");
            let (status, aux, msg) = match r {
                Ok(()) => (link::status::OK, 0.0, None),
                Err(BlockError::Terminated { t, reason }) => (link::status::TERMINATED, t, Some(reason)),
                Err(e) => (link::status::ERROR, 0.0, Some(e.to_string())),
            };
            let len = msg.map_or(0, |m| link::put_text_at(a, text, &m));
            text += len;
            head[link::entry::STATUS] = f64::from(status);
            head[link::entry::AUX] = aux;
            head[link::entry::TEXT_LEN] = len as f64;
            a.write_f64s(off, &head);
            off = values + 8 * n;
        }
        a.word(w::CUR).store(0, Ordering::Relaxed);
        Ok(())
    }

    /// The FMU of the request opened for `kind` (once per file and interface in this host).
    fn fmu(&mut self, req: &OpenRequest, kind: InterfaceKind) -> Result<Arc<Fmu>, FmuError> {
        let key = std::fs::metadata(&req.path).map(|m| (req.path.clone(), m.modified().ok(), m.len(), kind));
        if let Some(f) = key.as_ref().ok().and_then(|k| self.fmus.get(k)) {
            return Ok(f.clone());
        }
        let opt = crate::OpenOptions { temp_root: Some(req.temp_root.clone()) };
        let f = Fmu::open_as_with(&req.path, kind, &opt)?;
        if let Ok(k) = key {
            self.fmus.insert(k, f.clone());
        }
        Ok(f)
    }

    /// A call of instance `i` with the operands in the area.
    fn call(&mut self, a: &Shared, op: Op, i: usize) -> Result<(), BlockError> {
        SLOT.store(i as u32, Ordering::Relaxed);
        let t = {
            let mut x = [0.0; 2];
            a.read_f64s(link::T, &mut x);
            x
        };
        let Some(Some(Slot { block: b, v })) = self.slots.get_mut(i) else {
            return Err(BlockError::Other(format!("host: no instance {i} for request {op:?}")));
        };
        match op {
            Op::Free => {
                link::set_call_name(a, "freeing the instance");
                self.slots[i] = None;
                if self.slots.iter().all(Option::is_none) {
                    self.slots.clear();
                }
                Ok(())
            }
            Op::State => {
                let mut out = Vec::new();
                b.state(&mut out).and_then(|()| link::put_f64s(a, &out).map_err(BlockError::Other))
            }
            Op::SetState => {
                let mut s = vec![0.0; link::n(a)];
                a.read_f64s(link::DATA, &mut s);
                b.set_state(&s)
            }
            Op::Configure | Op::Initialize | Op::Evaluate | Op::DoStep => {
                v.resize(link::n(a), 0.0);
                a.read_f64s(link::DATA, v);
                let r = match op {
                    Op::Configure => b.configure(v),
                    Op::Initialize => b.initialize(t[0], v),
                    Op::Evaluate => b.evaluate(t[0], v),
                    _ => b.do_step(t[0], t[1], v),
                };
                a.write_f64s(link::DATA, v);
                r
            }
            Op::Open | Op::Exit | Op::Steps => Err(BlockError::Other(format!("host: request {op:?} out of order"))),
        }
    }
}

/// Serve the parent on the inherited exchange area; returns the exit status.
pub fn run() -> i32 {
    let Ok(area) = Shared::inherited() else { return 70 };
    let a = AREA.get_or_init(|| area);
    crate::abi::set_call_observer(note_call);
    let mut st = State::default();
    let mut seq = a.word(w::RESP).load(Ordering::Acquire);
    let mut spin = link::Spin::host();
    loop {
        let next = seq.wrapping_add(1);
        let _ = link::wait_for(a, w::REQ, w::REQ_SLEEP, next, &mut spin, None, || Ok::<(), ()>(()));
        seq = next;
        let op = Op::from_u32(a.word(w::OP).load(Ordering::Relaxed));
        let i = a.word(w::INST).load(Ordering::Relaxed) as usize;
        let r = match op {
            Some(Op::Open) => match st.open(a) {
                Ok(()) => Ok(()),
                Err(Ok(e)) => Err(BlockError::Other(e)),
                Err(Err(e)) => {
                    link::put_text(a, &e);
                    link::set_call_name(a, "");
                    a.word(w::STATUS).store(link::status::ONLY_ONCE, Ordering::Relaxed);
                    link::publish(a, w::RESP, w::RESP_SLEEP, seq);
                    continue;
                }
            },
            Some(Op::Exit) => {
                link::set_call_name(a, "freeing the instances");
                drop(st);
                answer(a, seq, Ok(()));
                return 0;
            }
            Some(Op::Steps) => st.steps(a),
            Some(op) => st.call(a, op, i),
            None => Err(BlockError::Other("host: unknown request".into())),
        };
        link::set_call_name(a, "");
        answer(a, seq, r);
    }
}
