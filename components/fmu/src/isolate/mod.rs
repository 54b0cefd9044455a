//! Out-of-process FMUs: an FMU instance in a host process of its own, behind a
//! proxy [`Block`] in the caller's process, so that a crash, an `exit`, a hang or
//! runaway memory in the FMU costs that instance (an error naming the FMU, the
//! signal, the FMI function and the time), not the caller.
//!
//! ```no_run
//! use torsion_fmu::isolate::{self, IsolateOptions};
//! # fn main() -> Result<(), torsion_fmu::FmuError> {
//! isolate::serve_if_host(); // first line of `main`: this binary is also the host
//! let opt = IsolateOptions { call_timeout: std::time::Duration::from_secs(5), ..Default::default() };
//! let plant = isolate::instantiate("plant.fmu", "plant", &Default::default(), &opt)?;
//! # Ok(()) }
//! ```
//!
//! - **Host**: a binary that calls [`serve_if_host`] first in `main` (the
//!   `torsion` binary, the perf `compare` binary, `torsion-fmu-host` of this
//!   crate). Started as `<host> __torsion-fmu-host`, it opens the FMU with the
//!   in-process importer ([`crate::Fmu`], [`crate::FmuBlock`]) and runs each
//!   [`Block`] call there on a copy of the value vector: the numbers are those of
//!   the in-process importer by construction (the same code on the same bits),
//!   snapshots included.
//! - **Exchange**: one `memfd` area mapped by both (`os`), with a futex
//!   handshake per [`Block`] call (`link`; an optional spin first): one call
//!   carries the whole value vector in and out (inputs set, step, outputs read in
//!   one go); no socket, no serialization on the step path.
//! - **Faults**: the parent looks at the host between sleeps (`waitpid`); death
//!   by a signal or an exit becomes [`IsolatedBlock`]'s error (and that of every
//!   later call), a call longer than [`IsolateOptions::call_timeout`] kills the
//!   host; the host's address space is bounded (`RLIMIT_AS` =
//!   [`IsolateOptions::memory_limit`]); the bound is in every crash message. The
//!   host is killed when its parent dies (`PR_SET_PDEATHSIG`) and reaped when the
//!   proxy is dropped; its stdout and stderr go to a pipe whose last
//!   [`OUTPUT_TAIL`] bytes are kept for the crash message, never to the caller's
//!   output. The FMU's log records reach the instance's log sink after each call.
//!
//! See docs/fmi.md ("Isolation") for the cost and the limits.
#![deny(unsafe_code)] // `os` (the OS ABI) allows it locally

mod host;
mod link;
mod os;

use crate::error::FmuError;
use crate::fmu::InstanceOptions;
use link::w;
use os::Shared;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};
use torsion_core::log::{Level, LogRecord, LogSink};
use torsion_core::{Block, BlockError, BlockSpec, Causality, Instance};

/// The first argument a host is started with.
pub const HOST_ARG: &str = "__torsion-fmu-host";
/// Environment variable naming the host program (overrides the search of [`host_program`]).
pub const HOST_ENV: &str = "TORSION_FMU_HOST";
/// Default [`IsolateOptions::call_timeout`]: 60 s.
pub const DEFAULT_CALL_TIMEOUT: Duration = Duration::from_secs(60);
/// Default [`IsolateOptions::memory_limit`]: 2 GiB of address space.
pub const DEFAULT_MEMORY_LIMIT: u64 = 2 << 30;
/// Bytes of the host's stdout and stderr kept for the crash message.
pub const OUTPUT_TAIL: usize = 2048;

/// How an isolated instance is run.
#[derive(Debug, Clone, PartialEq)]
pub struct IsolateOptions {
    /// Longest a single call into the host may take (open and instantiate
    /// included); the host is killed after it. Default [`DEFAULT_CALL_TIMEOUT`].
    pub call_timeout: Duration,
    /// Bound of the host's address space in bytes (`RLIMIT_AS`; the host binary,
    /// the FMU and the exchange area of about 64 MiB count). Default [`DEFAULT_MEMORY_LIMIT`].
    pub memory_limit: u64,
    /// The host program (default: [`host_program`]).
    pub host: Option<PathBuf>,
}

impl Default for IsolateOptions {
    fn default() -> Self {
        IsolateOptions { call_timeout: DEFAULT_CALL_TIMEOUT, memory_limit: DEFAULT_MEMORY_LIMIT, host: None }
    }
}

/// A call of the proxy to the host.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Op {
    Open = 1,
    Configure,
    Initialize,
    Evaluate,
    DoStep,
    State,
    SetState,
    Quit,
}

impl Op {
    fn from_u32(x: u32) -> Option<Op> {
        [Op::Open, Op::Configure, Op::Initialize, Op::Evaluate, Op::DoStep, Op::State, Op::SetState, Op::Quit]
            .into_iter()
            .find(|o| *o as u32 == x)
    }
    /// The `Block` call, for a message when the host died outside an FMI function.
    fn what(self) -> &'static str {
        match self {
            Op::Open => "opening the FMU",
            Op::Configure => "configure",
            Op::Initialize => "initialize",
            Op::Evaluate => "evaluate",
            Op::DoStep => "do_step",
            Op::State => "saving the state",
            Op::SetState => "restoring the state",
            Op::Quit => "freeing the instance",
        }
    }
}

#[derive(Serialize, Deserialize)]
struct OpenRequest {
    path: PathBuf,
    /// The folder the host unpacks the FMU into: the proxy's, so that it is removed even when the
    /// host dies without cleaning up.
    temp_root: PathBuf,
    name: String,
    debug_log: bool,
}

#[derive(Serialize, Deserialize)]
struct OpenReply {
    spec: BlockSpec,
    sample_time: Option<f64>,
    model: String,
    v3: bool,
}

static SELF_HOST: AtomicBool = AtomicBool::new(false);

/// Call first in `main`: when the process was started as a host
/// (`<program> __torsion-fmu-host`) serve the parent and exit; otherwise note that
/// this program can be its own host ([`host_program`]) and return.
pub fn serve_if_host() {
    if std::env::args_os().nth(1).is_some_and(|a| a == HOST_ARG) {
        std::process::exit(host::run());
    }
    SELF_HOST.store(true, Ordering::Relaxed);
}

/// The host program: `$TORSION_FMU_HOST` if set; else this program if it called
/// [`serve_if_host`]; else `torsion-fmu-host` next to this program or one folder
/// up (a test binary in cargo's `target/<profile>/deps`).
pub fn host_program() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os(HOST_ENV) {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this program: {e}"))?;
    if SELF_HOST.load(Ordering::Relaxed) {
        return Ok(exe);
    }
    let name = format!("torsion-fmu-host{}", std::env::consts::EXE_SUFFIX);
    let dirs: Vec<PathBuf> = exe.parent().into_iter().flat_map(|d| [d.to_path_buf(), d.join("..")]).collect();
    dirs.iter().map(|d| d.join(&name)).find(|p| p.is_file()).ok_or_else(|| {
        let looked: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
        format!("no FMU host program: set {HOST_ENV}, or put {name} in {}", looked.join(" or "))
    })
}

/// Hosts are started from this one thread, which lives as long as the process:
/// `PR_SET_PDEATHSIG` fires when the *thread* that forked ends, so a host made by a
/// short-lived worker thread would be killed with it.
type SpawnJob = Box<dyn FnOnce() -> std::io::Result<Child> + Send>;

fn spawn_on_spawner(job: SpawnJob) -> std::io::Result<Child> {
    type Req = (SpawnJob, mpsc::Sender<std::io::Result<Child>>);
    static TX: OnceLock<Mutex<mpsc::Sender<Req>>> = OnceLock::new();
    let tx = TX.get_or_init(|| {
        let (tx, rx) = mpsc::channel::<Req>();
        std::thread::Builder::new()
            .name("torsion-fmu-spawner".into())
            .spawn(move || {
                for (job, back) in rx {
                    let _ = back.send(job());
                }
            })
            .expect("cannot start the FMU host spawner thread");
        Mutex::new(tx)
    });
    let (back, answer) = mpsc::channel();
    tx.lock()
        .unwrap_or_else(|p| p.into_inner())
        .send((job, back))
        .map_err(|_| std::io::Error::other("spawner gone"))?;
    answer.recv().map_err(|_| std::io::Error::other("spawner gone"))?
}

/// Name of a signal for messages.
fn signal_name(s: i32) -> String {
    let n = match s {
        1 => "SIGHUP",
        2 => "SIGINT",
        4 => "SIGILL",
        5 => "SIGTRAP",
        6 => "SIGABRT",
        7 => "SIGBUS",
        8 => "SIGFPE",
        9 => "SIGKILL",
        11 => "SIGSEGV",
        13 => "SIGPIPE",
        15 => "SIGTERM",
        24 => "SIGXCPU",
        25 => "SIGXFSZ",
        31 => "SIGSYS",
        _ => return format!("signal {s}"),
    };
    n.to_string()
}

/// A running host: the process, its exchange area, the tail of its output.
struct Host {
    area: Shared,
    child: Child,
    seq: u32,
    tail: Arc<Mutex<Vec<u8>>>,
    drain: Option<std::thread::JoinHandle<()>>,
}

/// Why a host is gone.
enum Death {
    /// It ended (a signal, an exit, a failure to watch it): what happened, e.g. `crashed (SIGSEGV)`.
    Ended(String),
    /// A call took longer than the timeout (s); the host was killed.
    Timeout(f64),
}

/// Why a call did not complete.
enum Fault {
    /// The host is gone or was killed.
    Dead(Death),
    /// The call returned a block error.
    Block(BlockError),
}

impl Host {
    fn start(program: &Path, opt: &IsolateOptions) -> Result<Host, String> {
        let area = Shared::create(link::AREA).map_err(|e| format!("cannot make the exchange area: {e}"))?;
        let (r, wr) = rustix::pipe::pipe_with(rustix::pipe::PipeFlags::CLOEXEC)
            .map_err(|e| format!("cannot make a pipe for the host's output: {e}"))?;
        let wr2 = wr.try_clone().map_err(|e| e.to_string())?;
        let mut cmd = Command::new(program);
        cmd.arg(HOST_ARG).stdin(Stdio::null()).stdout(Stdio::from(wr)).stderr(Stdio::from(wr2));
        let limit = opt.memory_limit;
        let dup = area.try_clone_fd().map_err(|e| e.to_string())?;
        let child = spawn_on_spawner(Box::new(move || os::spawn(&mut cmd, dup, limit)))
            .map_err(|e| format!("cannot start the FMU host {}: {e}", program.display()))?;
        let tail = Arc::new(Mutex::new(Vec::new()));
        let t2 = tail.clone();
        let drain = std::thread::Builder::new()
            .name("torsion-fmu-host-output".into())
            .spawn(move || {
                let mut f = std::fs::File::from(r);
                let mut buf = [0u8; 4096];
                while let Ok(n) = f.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    let mut t = t2.lock().unwrap_or_else(|p| p.into_inner());
                    t.extend_from_slice(&buf[..n]);
                    let excess = t.len().saturating_sub(OUTPUT_TAIL);
                    t.drain(..excess);
                }
            })
            .ok();
        Ok(Host { area, child, seq: 0, tail, drain })
    }

    /// Run one call: `op` with the operands already in the area. `Err(Fault::Dead)` when
    /// the host died, exited or was killed after `timeout`.
    fn call(&mut self, op: Op, timeout: Duration) -> Result<(), Fault> {
        let a = &self.area;
        a.word(w::OP).store(op as u32, Ordering::Relaxed);
        self.seq = self.seq.wrapping_add(1);
        let seq = self.seq;
        link::publish(a, w::REQ, w::REQ_SLEEP, seq);
        let start = Instant::now();
        let child = &mut self.child;
        let r = link::wait_for(a, w::RESP, w::RESP_SLEEP, seq, Some(link::SLICE), || {
            match child.try_wait() {
                Ok(Some(st)) => return Err(Death::Ended(Self::death(st))),
                Ok(None) => {}
                Err(e) => return Err(Death::Ended(format!("could not be watched ({e})"))),
            }
            if start.elapsed() > timeout {
                let _ = child.kill();
                let _ = child.wait();
                return Err(Death::Timeout(timeout.as_secs_f64()));
            }
            Ok(())
        });
        r.map_err(Fault::Dead)?;
        match a.word(w::STATUS).load(Ordering::Relaxed) {
            0 => Ok(()),
            2 => Err(Fault::Block(BlockError::BadState {
                expected: a.word(w::EXPECTED).load(Ordering::Relaxed) as usize,
                got: a.word(w::GOT).load(Ordering::Relaxed) as usize,
            })),
            _ => Err(Fault::Block(BlockError::Other(link::text(a)))),
        }
    }

    fn death(st: std::process::ExitStatus) -> String {
        match (st.signal(), st.code()) {
            (Some(s), _) => format!("crashed ({})", signal_name(s)),
            (None, Some(c)) => format!("ended the host process (exit status {c})"),
            _ => format!("ended the host process ({st})"),
        }
    }

    fn output_tail(&self) -> String {
        let t = self.tail.lock().unwrap_or_else(|p| p.into_inner());
        let s = String::from_utf8_lossy(&t);
        let s = s.trim();
        let mut lines: Vec<&str> = s.lines().rev().take(3).collect();
        lines.reverse();
        lines.join(" | ")
    }

    /// Stop the host (a quit request, then a kill) and reap it.
    fn stop(&mut self, timeout: Duration) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.call(Op::Quit, timeout.min(Duration::from_secs(5)));
            let until = Instant::now() + Duration::from_secs(1);
            while matches!(self.child.try_wait(), Ok(None)) && Instant::now() < until {
                std::thread::sleep(Duration::from_millis(1));
            }
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
        self.settle_output();
    }

    /// Give the output thread up to 200 ms to read what a finished host wrote (it is
    /// not joined: a process the FMU started may hold the pipe open).
    fn settle_output(&mut self) {
        let until = Instant::now() + Duration::from_millis(200);
        while self.drain.as_ref().is_some_and(|d| !d.is_finished()) && Instant::now() < until {
            std::thread::sleep(Duration::from_millis(1));
        }
        if self.drain.as_ref().is_some_and(|d| d.is_finished()) {
            let _ = self.drain.take().map(|d| d.join());
        }
    }
}

/// An FMU instance in a host process, behind [`Block`] (see the module doc).
/// `Send`, not `Sync`, like [`crate::FmuBlock`].
pub struct IsolatedBlock {
    spec: BlockSpec,
    sample_time: Option<f64>,
    model: String,
    name: String,
    path: PathBuf,
    v3: bool,
    opt: IsolateOptions,
    host: RefCell<Host>,
    /// Why the host is gone (every later call returns it).
    dead: RefCell<Option<String>>,
    /// An error of `evaluate`, returned by the next `do_step`.
    pending: Option<BlockError>,
    /// Time of the last call that had one, for the messages of calls without one.
    t: std::cell::Cell<f64>,
    log: Arc<dyn LogSink>,
    last_log: RefCell<String>,
    /// Messages of snapshots that could not be taken because the host was gone.
    snap_errors: RefCell<Vec<String>>,
    /// The FMU has outputs that depend on inputs or locals that are not fixed: its
    /// `evaluate` reads something (see [`IsolatedBlock::evaluate`]).
    evaluates: bool,
    /// A `configure` or `set_state` since the last forwarded `evaluate` (after which the
    /// in-process importer's `evaluate` reads every output).
    dirty: bool,
    /// The host's unpack folder, removed after the host (declared last: dropped after `host`).
    _unpack: tempfile::TempDir,
}

/// Start a host for the FMU at `path` and instantiate it there as `name`.
pub fn block(
    path: impl AsRef<Path>,
    name: &str,
    inst: &InstanceOptions,
    opt: &IsolateOptions,
) -> Result<IsolatedBlock, FmuError> {
    let path = std::fs::canonicalize(path.as_ref())
        .map_err(|e| FmuError::Read { path: path.as_ref().to_path_buf(), why: e.to_string() })?;
    let err = |why: String| FmuError::Host { path: path.clone(), why };
    let program = match &opt.host {
        Some(p) => p.clone(),
        None => host_program().map_err(err)?,
    };
    let unpack = tempfile::Builder::new()
        .prefix("torsion-fmu-host-")
        .tempdir()
        .map_err(|e| err(format!("cannot create a temporary folder: {e}")))?;
    let mut host = Host::start(&program, opt).map_err(err)?;
    let log = inst.log.clone().unwrap_or_else(|| Arc::new(torsion_core::log::global().clone()));
    let req = OpenRequest {
        path: path.clone(),
        temp_root: unpack.path().to_path_buf(),
        name: name.to_string(),
        debug_log: inst.debug_log,
    };
    let mut buf = Vec::new();
    ciborium::into_writer(&req, &mut buf).map_err(|e| err(e.to_string()))?;
    link::put_bytes(&host.area, &buf).map_err(err)?;
    let r = host.call(Op::Open, opt.call_timeout);
    let records = forward_log(&host.area, &*log, name);
    let reply = match r {
        Ok(()) => ciborium::from_reader::<OpenReply, _>(&link::bytes(&host.area)[..]).map_err(|e| e.to_string()),
        Err(Fault::Block(e)) => Err(e.to_string()),
        Err(Fault::Dead(death)) => {
            host.stop(Duration::ZERO);
            let at = link::call_name(&host.area);
            let at = if at.is_empty() { "opening the FMU" } else { &at };
            let out = host.output_tail();
            Err(format!(
                "{}{}{}",
                match death {
                    Death::Ended(why) => format!("the FMU {why} in {at}"),
                    Death::Timeout(s) =>
                        format!("{at} did not return within {s} s (call_timeout); the host was killed"),
                },
                if records.is_empty() { String::new() } else { format!("; last log message: {records}") },
                if out.is_empty() { String::new() } else { format!("; its output: {out}") }
            ))
        }
    };
    match reply {
        Ok(reply) => Ok(IsolatedBlock {
            evaluates: reply.spec.vars.iter().any(|v| {
                !v.depends_on.is_empty()
                    || (v.causality == Causality::Local && v.variability != torsion_core::Variability::Fixed)
            }),
            dirty: false,
            spec: reply.spec,
            sample_time: reply.sample_time,
            model: reply.model,
            name: name.to_string(),
            path,
            v3: reply.v3,
            opt: opt.clone(),
            host: RefCell::new(host),
            dead: RefCell::new(None),
            pending: None,
            t: std::cell::Cell::new(0.0),
            log,
            last_log: RefCell::new(records),
            snap_errors: RefCell::new(Vec::new()),
            _unpack: unpack,
        }),
        Err(why) => {
            host.stop(opt.call_timeout);
            Err(err(why))
        }
    }
}

/// [`block`] wrapped in a [`torsion_core::Instance`] named `name`.
pub fn instantiate(
    path: impl AsRef<Path>,
    name: &str,
    inst: &InstanceOptions,
    opt: &IsolateOptions,
) -> Result<Instance, FmuError> {
    Ok(Instance::new(name, Box::new(block(path, name, inst, opt)?)))
}

/// Hand the host's log records to `sink`; returns the last message (empty if none).
fn forward_log(a: &Shared, sink: &dyn LogSink, instance: &str) -> String {
    let (records, dropped) = link::take_log(a);
    let mut last = String::new();
    for (level, category, message) in records {
        let level = match level {
            0 => Level::Info,
            1 => Level::Warning,
            _ => Level::Error,
        };
        last.clone_from(&message);
        sink.record(LogRecord { instance: instance.to_string(), category, level, message });
    }
    if dropped > 0 {
        sink.record(LogRecord {
            instance: instance.to_string(),
            category: "torsion".into(),
            level: Level::Warning,
            message: format!(
                "{dropped} log records of the FMU host were dropped ({} KiB per call)",
                link::LOG_CAP >> 10
            ),
        });
    }
    last
}

impl IsolatedBlock {
    /// The process id of the host (while it runs).
    pub fn host_pid(&self) -> u32 {
        self.host.borrow().child.id()
    }

    /// The FMU file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `modelName` of the FMU.
    pub fn model_name(&self) -> &str {
        &self.model
    }

    /// The last message the FMU logged for this instance (`(none)` if none).
    pub fn last_log(&self) -> String {
        let l = self.last_log.borrow();
        if l.is_empty() {
            "(none)".into()
        } else {
            l.clone()
        }
    }

    fn function_name(&self, at: &str, op: Op) -> String {
        let p = if self.v3 { "fmi3" } else { "fmi2" };
        match at {
            "" => op.what().to_string(),
            "set" => format!("{p}Set{}", if self.v3 { "<type>" } else { "Real/Integer/Boolean" }),
            "get" => format!("{p}Get{}", if self.v3 { "<type>" } else { "Real/Integer/Boolean" }),
            "enter initialization mode" => format!("{p}EnterInitializationMode"),
            f => f.to_string(),
        }
    }

    /// The error of a dead host: FMU, model, what happened, where and when.
    fn dead_error(&self, death: &Death, op: Op, t: f64) -> String {
        let host = self.host.borrow();
        let at = self.function_name(&link::call_name(&host.area), op);
        let time = if t.is_finite() { format!(" at t = {t} s") } else { String::new() };
        let out = host.output_tail();
        let (name, model) = (&self.name, &self.model);
        let what = match death {
            Death::Ended(why) => format!("FMU '{name}' ({model}) {why} in {at}{time}"),
            Death::Timeout(s) => format!(
                "FMU '{name}' ({model}): {at}{time} did not return within {s} s (call_timeout); the host was killed"
            ),
        };
        format!(
            "{what} (isolated: the host's address space is bounded to {} MiB); last log message: {}{}",
            self.opt.memory_limit >> 20,
            self.last_log(),
            if out.is_empty() { String::new() } else { format!("; the host's last output: {out}") }
        )
    }

    /// One call with the value vector `v` in and (for `write_back`) out.
    fn exchange(&self, op: Op, t: f64, h: f64, v: &mut [f64], write_back: bool) -> Result<(), BlockError> {
        if let Some(e) = self.dead.borrow().as_ref() {
            return Err(BlockError::Other(e.clone()));
        }
        if t.is_finite() {
            self.t.set(t);
        }
        let r = {
            let mut host = self.host.borrow_mut();
            host.area.write_f64s(link::T, &[t, h]);
            link::put_f64s(&host.area, v).map_err(BlockError::Other)?;
            let r = host.call(op, self.opt.call_timeout);
            if !matches!(r, Err(Fault::Dead(_))) && write_back {
                host.area.read_f64s(link::DATA, v);
            }
            r
        };
        self.after(r, op, self.t.get())
    }

    /// Forward the log; turn a fault into the instance's error.
    fn after(&self, r: Result<(), Fault>, op: Op, t: f64) -> Result<(), BlockError> {
        let last = forward_log(&self.host.borrow().area, &*self.log, &self.name);
        if !last.is_empty() {
            *self.last_log.borrow_mut() = last;
        }
        match r {
            Ok(()) => Ok(()),
            Err(Fault::Block(e)) => Err(e),
            Err(Fault::Dead(death)) => {
                self.host.borrow_mut().stop(Duration::ZERO);
                let msg = self.dead_error(&death, op, t);
                *self.dead.borrow_mut() = Some(msg.clone());
                Err(BlockError::Other(msg))
            }
        }
    }
}

impl Block for IsolatedBlock {
    fn spec(&self) -> &BlockSpec {
        &self.spec
    }

    fn configure(&mut self, v: &[f64]) -> Result<(), BlockError> {
        self.dirty = true;
        let mut copy = v.to_vec();
        self.exchange(Op::Configure, f64::NAN, 0.0, &mut copy, false)
    }

    fn initialize(&mut self, t0: f64, v: &mut [f64]) -> Result<(), BlockError> {
        self.pending = None;
        self.exchange(Op::Initialize, t0, 0.0, v, true)
    }

    /// Forwarded unless it would do nothing in the host: [`crate::FmuBlock::evaluate`] reads the
    /// feedthrough outputs and the locals that are not fixed, and after a retune or a restore
    /// every output; an FMU with neither and no retune or restore since the last evaluation
    /// costs no exchange (one fewer round trip per step for a source or a plant).
    fn evaluate(&mut self, t: f64, v: &mut [f64]) -> Result<(), BlockError> {
        if !self.evaluates && !self.dirty {
            return Ok(());
        }
        self.dirty = false;
        if let Err(e) = self.exchange(Op::Evaluate, t, 0.0, v, true) {
            if self.dead.borrow().is_some() {
                for (x, s) in v.iter_mut().zip(&self.spec.vars) {
                    if matches!(s.causality, Causality::Output | Causality::Local) {
                        *x = f64::NAN;
                    }
                }
            }
            self.log.record(LogRecord {
                instance: self.name.clone(),
                category: "torsion".into(),
                level: Level::Error,
                message: e.to_string(),
            });
            self.pending.get_or_insert(e);
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, v: &mut [f64]) -> Result<(), BlockError> {
        if let Some(e) = self.pending.take() {
            return Err(e);
        }
        self.exchange(Op::DoStep, t, h, v, true)
    }

    fn sample_time(&self) -> Option<f64> {
        self.sample_time
    }

    /// The snapshot of the instance in the host ([`crate::FmuBlock::state`]), or
    /// `[2, 4, i]` when the host is gone (`i`: index of the message).
    fn state(&mut self, out: &mut Vec<f64>) -> Result<(), BlockError> {
        let r = if self.dead.borrow().is_some() {
            Err(BlockError::Other(self.dead.borrow().clone().unwrap_or_default()))
        } else {
            let r = self.host.borrow_mut().call(Op::State, self.opt.call_timeout);
            if r.is_ok() {
                let host = self.host.borrow();
                let start = out.len();
                out.resize(start + link::n(&host.area), 0.0);
                host.area.read_f64s(link::DATA, &mut out[start..]);
            }
            self.after(r, Op::State, self.t.get())
        };
        if let Err(e) = r {
            let mut errs = self.snap_errors.borrow_mut();
            errs.push(e.to_string());
            out.extend([2.0, 4.0, (errs.len() - 1) as f64]);
        }
        Ok(())
    }

    fn set_state(&mut self, s: &[f64]) -> Result<(), BlockError> {
        if let (Some(&4.0), Some(&i)) = (s.get(1), s.get(2)) {
            let msg = self.snap_errors.borrow().get(i as usize).cloned().unwrap_or_default();
            return Err(BlockError::Other(format!("the snapshot could not be taken: {msg}")));
        }
        if let Some(e) = self.dead.borrow().as_ref() {
            return Err(BlockError::Other(e.clone()));
        }
        let r = {
            let mut host = self.host.borrow_mut();
            link::put_f64s(&host.area, s).map_err(BlockError::Other)?;
            host.call(Op::SetState, self.opt.call_timeout)
        };
        self.pending = None;
        self.dirty = true;
        self.after(r, Op::SetState, self.t.get())
    }
}

impl Drop for IsolatedBlock {
    fn drop(&mut self) {
        let timeout = self.opt.call_timeout;
        let host = self.host.get_mut();
        host.stop(timeout);
        let last = forward_log(&host.area, &*self.log, &self.name);
        let _ = last;
    }
}
