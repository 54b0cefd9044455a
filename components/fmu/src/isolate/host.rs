//! The host side: a process that opens one FMU with the in-process importer
//! ([`crate::Fmu`], [`crate::FmuBlock`]) and serves the [`Block`] calls of its
//! parent's proxy over the exchange area, until told to quit (or killed).
#![forbid(unsafe_code)]

use super::link::{self, w};
use super::os::Shared;
use super::{Op, OpenReply, OpenRequest};
use crate::fmu::{Fmu, InstanceOptions};
use crate::FmuBlock;
use std::sync::atomic::Ordering;
use std::sync::{Arc, OnceLock};
use torsion_core::log::{Level, LogRecord, LogSink};
use torsion_core::{Block, BlockError};

static AREA: OnceLock<Shared> = OnceLock::new();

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
            link::push_log(a, level, &r.category, &r.message);
        }
    }
}

fn note_call(function: &'static str) {
    if let Some(a) = AREA.get() {
        link::set_call_name(a, function);
    }
}

fn answer(a: &Shared, seq: u32, r: Result<(), BlockError>) {
    let status = match r {
        Ok(()) => 0,
        Err(BlockError::BadState { expected, got }) => {
            a.word(w::EXPECTED).store(expected as u32, Ordering::Relaxed);
            a.word(w::GOT).store(got as u32, Ordering::Relaxed);
            2
        }
        Err(e) => {
            link::put_text(a, &e.to_string());
            1
        }
    };
    a.word(w::STATUS).store(status, Ordering::Relaxed);
    link::publish(a, w::RESP, w::RESP_SLEEP, seq);
}

fn open(a: &Shared) -> Result<(FmuBlock, Vec<f64>), String> {
    let req: OpenRequest = ciborium::from_reader(&link::bytes(a)[..]).map_err(|e| format!("bad request: {e}"))?;
    link::set_call_name(a, "opening the FMU");
    let fmu = Fmu::open_with(&req.path, &crate::OpenOptions { temp_root: Some(req.temp_root.clone()) })
        .map_err(|e| e.to_string())?;
    let inst = match fmu.version() {
        crate::FmiVersion::Fmi2 => "fmi2Instantiate",
        crate::FmiVersion::Fmi3 => "fmi3InstantiateCoSimulation",
    };
    link::set_call_name(a, inst);
    let opt = InstanceOptions { log: Some(Arc::new(AreaLog)), debug_log: req.debug_log };
    let block = fmu.block(&req.name, &opt).map_err(|e| e.to_string())?;
    let reply = OpenReply {
        spec: fmu.spec().clone(),
        sample_time: fmu.sample_time(),
        model: fmu.model_name().to_string(),
        v3: fmu.version() == crate::FmiVersion::Fmi3,
    };
    let mut buf = Vec::new();
    ciborium::into_writer(&reply, &mut buf).map_err(|e| e.to_string())?;
    link::put_bytes(a, &buf)?;
    let v = fmu.spec().start_values();
    Ok((block, v))
}

/// Serve the parent on the inherited exchange area; returns the exit status.
pub fn run() -> i32 {
    let Ok(area) = Shared::inherited() else { return 70 };
    let a = AREA.get_or_init(|| area);
    crate::abi::set_call_observer(note_call);
    let mut block: Option<FmuBlock> = None;
    let mut v: Vec<f64> = Vec::new();
    let mut seq = a.word(w::RESP).load(Ordering::Acquire);
    loop {
        let next = seq.wrapping_add(1);
        let _ = link::wait_for(a, w::REQ, w::REQ_SLEEP, next, None, || Ok::<(), ()>(()));
        seq = next;
        let op = Op::from_u32(a.word(w::OP).load(Ordering::Relaxed));
        let t = {
            let mut x = [0.0; 2];
            a.read_f64s(link::T, &mut x);
            x
        };
        let r = match (op, block.as_mut()) {
            (Some(Op::Open), None) => match open(a) {
                Ok((b, v0)) => {
                    block = Some(b);
                    v = v0;
                    Ok(())
                }
                Err(e) => Err(BlockError::Other(e)),
            },
            (Some(Op::Quit), _) => {
                link::set_call_name(a, "freeing the instance");
                drop(block.take());
                answer(a, seq, Ok(()));
                return 0;
            }
            (Some(Op::State), Some(b)) => {
                let mut out = Vec::new();
                b.state(&mut out).and_then(|()| link::put_f64s(a, &out).map_err(BlockError::Other))
            }
            (Some(Op::SetState), Some(b)) => {
                let mut s = vec![0.0; link::n(a)];
                a.read_f64s(link::DATA, &mut s);
                b.set_state(&s)
            }
            (Some(op), Some(b)) => {
                v.resize(link::n(a), 0.0);
                a.read_f64s(link::DATA, &mut v);
                let r = match op {
                    Op::Configure => b.configure(&v),
                    Op::Initialize => b.initialize(t[0], &mut v),
                    Op::Evaluate => b.evaluate(t[0], &mut v),
                    Op::DoStep => b.do_step(t[0], t[1], &mut v),
                    _ => Err(BlockError::Other(format!("host: request {op:?} out of order"))),
                };
                a.write_f64s(link::DATA, &v);
                r
            }
            (op, _) => Err(BlockError::Other(format!("host: request {op:?} out of order"))),
        };
        link::set_call_name(a, "");
        answer(a, seq, r);
    }
}
